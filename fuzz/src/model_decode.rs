//! `Model::decode` on arbitrary bytes. A decoded model re-encodes (it passed `validate`,
//! which `encode` repeats), the encoding decodes to an equal model, and encoding that
//! again gives the same bytes: decode ∘ encode is the identity the model tests assert.
//! (Not asserted: that the encoding equals the input — postcard accepts some
//! non-canonical bodies.)
//!
//! The file's CRC stops almost every mutation before the body parser, so each input is
//! also decoded with its body (the bytes between a header's and a CRC's length, or all of
//! it when shorter) re-framed with a correct header and CRC: that reaches postcard and
//! `validate` with bodies the encoder would never write.

use myogrip_shared::model::{
    CRC, CRC_LEN, FORMAT_VERSION, HEADER_LEN, MAGIC, MAX_MODEL_BYTES, Model,
};

pub fn run(input: &[u8]) {
    check(input);
    let body = input
        .get(HEADER_LEN..input.len().saturating_sub(CRC_LEN))
        .unwrap_or(input);
    check(&frame(body));
}

/// A file around `body` with the documented header and a correct CRC.
fn frame(body: &[u8]) -> Vec<u8> {
    let mut file = Vec::with_capacity(body.len() + HEADER_LEN + CRC_LEN);
    file.extend_from_slice(&MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&0u16.to_le_bytes());
    file.extend_from_slice(&(body.len() as u32).to_le_bytes());
    file.extend_from_slice(body);
    let crc = CRC.checksum(&file);
    file.extend_from_slice(&crc.to_le_bytes());
    file
}

fn check(input: &[u8]) {
    let Ok(model) = Model::decode(input) else {
        return;
    };
    let mut first = vec![0u8; MAX_MODEL_BYTES];
    let n = model.encode(&mut first).expect("a decoded model encodes");
    assert_eq!(model.encoded_len(), Some(n));
    let first = &first[..n];
    let again = Model::decode(first).expect("an encoded model decodes");
    assert_eq!(again, model);
    let mut second = vec![0u8; MAX_MODEL_BYTES];
    let m = again.encode(&mut second).expect("re-encodes");
    assert_eq!(&second[..m], first);
}
