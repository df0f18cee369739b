//! Helpers shared by the `model_*` tests.
#![allow(dead_code)] // each test file uses a different subset

use myogrip_shared::model::{
    CRC, FORMAT_VERSION, MAGIC, MAX_MODEL_BYTES, Model, SIGNATURE_BLOCK_LEN, SignatureBlock,
};
use myogrip_shared::network::{QuantWeights, Topology, quantize_layer};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A complete file around `body`: the documented header (magic, version, flags 0, body
/// length), a correct CRC and an unsigned signature block. Lets tests reach the body parser and the validation with
/// bodies the encoder would never write.
pub fn frame(body: &[u8]) -> Vec<u8> {
    let mut file = Vec::with_capacity(body.len() + 16);
    file.extend_from_slice(&MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&0u16.to_le_bytes());
    file.extend_from_slice(&(body.len() as u32).to_le_bytes());
    file.extend_from_slice(body);
    let crc = CRC.checksum(&file);
    file.extend_from_slice(&crc.to_le_bytes());
    file.extend_from_slice(&SignatureBlock::UNSIGNED.to_bytes());
    file
}

/// Recomputes the CRC of a current-version file in place (after a deliberate edit).
pub fn fix_crc(file: &mut [u8]) {
    let n = file.len() - 4 - SIGNATURE_BLOCK_LEN;
    let crc = CRC.checksum(&file[..n]);
    file[n..n + 4].copy_from_slice(&crc.to_le_bytes());
}

/// postcard body of `model` without any validation.
pub fn raw_body(model: &Model<'_>) -> Vec<u8> {
    // postcard is built without alloc here: size it, then write into a Vec.
    let mut body = vec![0u8; model.encoded_len().unwrap() - 16 - SIGNATURE_BLOCK_LEN];
    let n = postcard::to_slice(model, &mut body).unwrap().len();
    assert_eq!(n, body.len());
    body
}

/// Quantised N(0, 0.5²) weights for `topology` from `seed`: (bytes, hidden shift, output shift).
pub fn random_weights(topology: Topology, seed: u64) -> (Vec<u8>, u8, u8) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0f32, 0.5).unwrap();
    let w: Vec<f32> = (0..topology.param_count())
        .map(|_| normal.sample(&mut rng))
        .collect();
    let mut bytes = vec![0u8; 2 * w.len()];
    let (hw, ow) = w.split_at(topology.hidden_weight_count());
    let (hb, ob) = bytes.split_at_mut(2 * hw.len());
    let hs = quantize_layer(hw, hb).unwrap();
    let os = quantize_layer(ow, ob).unwrap();
    (bytes, hs, os)
}

/// The default (3-channel) model file with seeded weights.
pub fn default_file(seed: u64) -> Vec<u8> {
    let (bytes, hs, os) = random_weights(Topology::DEFAULT, seed);
    let q = QuantWeights {
        hidden_shift: hs,
        output_shift: os,
        bytes: &bytes,
    };
    encode_vec(&Model::with_defaults(3, q))
}

pub fn encode_vec(model: &Model<'_>) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_MODEL_BYTES];
    let n = model.encode(&mut buf).unwrap();
    buf.truncate(n);
    buf
}
