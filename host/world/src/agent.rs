//! An individual as the thing that ships: CMA-ES's f64 weight vector, quantised by
//! `shared`'s model quantisation into the i16 weights of a model file, run by `shared`'s
//! fixed-point [`NetworkQ`] (the firmware's network). The f32 network is a test reference
//! only; nothing here trains it.
use myogrip_shared::model::Model;
use myogrip_shared::network::{NetworkError, NetworkQ, QuantWeights, Topology, quantize};

/// A quantised agent: the weights bytes and shifts a model file would hold (the network
/// under training or evaluation, not a device controller).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QuantizedAgent {
    topology: Topology,
    hidden_shift: u8,
    output_shift: u8,
    bytes: Vec<u8>,
}

/// The f32 weights a model file is built from (`model_file::encode_model` takes these):
/// each f64 rounded to the nearest f32.
pub fn weights_f32(weights: &[f64]) -> Vec<f32> {
    // Rounding to nearest; |w| beyond f32 becomes ∞, which quantisation rejects.
    weights.iter().map(|&w| w as f32).collect()
}

impl QuantizedAgent {
    /// Quantises `weights` (in the model's storage order, `topology.param_count()` long)
    /// exactly as `model_file::encode_model` does for the shipped file.
    pub fn from_weights(
        topology: Topology,
        weights: &[f64],
    ) -> Result<QuantizedAgent, NetworkError> {
        let weights = weights_f32(weights);
        let mut bytes = vec![0u8; 2 * weights.len()];
        let quant = quantize(&topology, &weights, &mut bytes)?;
        let (hidden_shift, output_shift) = (quant.hidden_shift, quant.output_shift);
        Ok(QuantizedAgent {
            topology,
            hidden_shift,
            output_shift,
            bytes,
        })
    }

    /// The agent of a decoded model file.
    pub fn from_model(model: &Model<'_>) -> QuantizedAgent {
        let quant = model.quant_weights();
        QuantizedAgent {
            topology: model.topology,
            hidden_shift: quant.hidden_shift,
            output_shift: quant.output_shift,
            bytes: quant.bytes.to_vec(),
        }
    }

    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// The weights as a model file stores them.
    pub fn quant_weights(&self) -> QuantWeights<'_> {
        QuantWeights {
            hidden_shift: self.hidden_shift,
            output_shift: self.output_shift,
            bytes: &self.bytes,
        }
    }

    /// A fixed-point network at rest over these weights.
    pub fn network(&self) -> Result<NetworkQ<'_>, NetworkError> {
        NetworkQ::new(self.topology, self.quant_weights())
    }
}
