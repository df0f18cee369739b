//! Building model files on the host (the format itself is `myogrip_shared::model`).
use anyhow::anyhow;
use myogrip_shared::emg::FeatureParams;
use myogrip_shared::model::{FORMAT_VERSION, MAX_MODEL_BYTES, Model, TimeBase};
use myogrip_shared::network::{Topology, quantize};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// docs/method.md §6.10: CMA-ES starts from mean 0 with σ0 = 0.5, so a fresh model's weights
/// are drawn from N(0, 0.5²).
pub const INIT_SIGMA: f32 = 0.5;

/// `param_count` draws from N(0, σ0²), in the weights' storage order, from ChaCha8 seeded
/// by `seed`.
pub fn random_weights(topology: Topology, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0f32, INIT_SIGMA).expect("σ0 is finite and positive");
    (0..topology.param_count())
        .map(|_| normal.sample(&mut rng))
        .collect()
}

/// The bytes of a model file with the given f32 weights (quantised per layer), the default
/// topology for `features.channels` and every other field at its default.
pub fn encode_model(features: FeatureParams, weights: &[f32]) -> anyhow::Result<Vec<u8>> {
    let topology = Topology::for_channels(features.channels);
    encode_model_in(features, topology, weights, TimeBase::Realtime)
}

/// [`encode_model`] for a model of `topology` trained in `time_base`.
pub fn encode_model_in(
    features: FeatureParams,
    topology: Topology,
    weights: &[f32],
    time_base: TimeBase,
) -> anyhow::Result<Vec<u8>> {
    let mut quantised = vec![0u8; 2 * weights.len()];
    let quant = quantize(&topology, weights, &mut quantised)
        .map_err(|e| anyhow!("quantising the weights: {e:?}"))?;
    let mut model = Model::with_defaults(features.channels, quant);
    model.features = features;
    model.time_base = time_base;
    model.topology = topology;
    let mut file = vec![0u8; MAX_MODEL_BYTES];
    let len = model
        .encode(&mut file)
        .map_err(|e| anyhow!("encoding the model: {e}"))?;
    file.truncate(len);
    Ok(file)
}

/// `file` in the current format version: the same bytes if it already is, else the model
/// decoded (an older version the host reads) and encoded again; with the version it had.
pub fn in_current_format(file: &[u8]) -> anyhow::Result<(u16, Vec<u8>)> {
    let (header, model) = Model::decode_with_header(file).map_err(|e| anyhow!("{e}"))?;
    if header.version == FORMAT_VERSION {
        return Ok((header.version, file.to_vec()));
    }
    let mut out = vec![0u8; MAX_MODEL_BYTES];
    let n = model
        .encode(&mut out)
        .map_err(|e| anyhow!("re-encoding: {e}"))?;
    out.truncate(n);
    Ok((header.version, out))
}

/// A model with seeded random weights N(0, σ0²).
pub fn random_model(features: FeatureParams, seed: u64) -> anyhow::Result<Vec<u8>> {
    random_model_of(features, Topology::for_channels(features.channels), seed)
}

/// [`random_model`] of `topology`.
pub fn random_model_of(
    features: FeatureParams,
    topology: Topology,
    seed: u64,
) -> anyhow::Result<Vec<u8>> {
    let weights = random_weights(topology, seed);
    encode_model_in(features, topology, &weights, TimeBase::Realtime)
}
