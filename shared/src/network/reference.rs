//! The f32 reference network: the same equations as [`super::NetworkQ`] in floating point.

use super::error::{NetworkError, check_len};
use super::{MAX_HIDDEN, MAX_OUTPUTS, Topology};

/// The recurrent controller in f32, with `libm::tanhf`. `weights` use the layout of
/// [`super::QuantWeights`] (the hidden rows, then the output rows, as [`super::Wiring`]
/// lays them out), as values instead of i16 bytes.
#[derive(Clone, Debug)]
pub struct NetworkF32<'a> {
    topology: Topology,
    hidden_weights: &'a [f32],
    output_weights: &'a [f32],
    hidden: [f32; MAX_HIDDEN],
    outputs: [f32; MAX_OUTPUTS],
}

impl<'a> NetworkF32<'a> {
    /// A network at rest after checking the topology, `weights.len() == param_count`
    /// and that every weight is finite.
    pub fn new(topology: Topology, weights: &'a [f32]) -> Result<Self, NetworkError> {
        topology.check()?;
        check_len(topology.param_count(), weights.len())?;
        if let Some(index) = weights.iter().position(|w| !w.is_finite()) {
            return Err(NetworkError::NonFiniteWeight { index });
        }
        let (hidden_weights, output_weights) = weights.split_at(topology.hidden_weight_count());
        Ok(NetworkF32 {
            topology,
            hidden_weights,
            output_weights,
            hidden: [0.0; MAX_HIDDEN],
            outputs: [0.0; MAX_OUTPUTS],
        })
    }

    /// The validated shape of the network.
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// Back to rest: every state 0.
    pub fn reset(&mut self) {
        self.hidden = [0.0; MAX_HIDDEN];
        self.outputs = [0.0; MAX_OUTPUTS];
    }

    /// The current `(hidden, outputs)` states.
    pub fn state(&self) -> (&[f32], &[f32]) {
        (
            &self.hidden[..self.topology.hidden as usize],
            self.outputs(),
        )
    }

    /// The current output states.
    pub fn outputs(&self) -> &[f32] {
        &self.outputs[..self.topology.outputs as usize]
    }

    /// Overwrites both states.
    pub fn set_state(&mut self, hidden: &[f32], outputs: &[f32]) -> Result<(), NetworkError> {
        let (h, o) = (
            self.topology.hidden as usize,
            self.topology.outputs as usize,
        );
        if hidden.len() != h || outputs.len() != o {
            return Err(NetworkError::StateLengthMismatch {
                hidden: h,
                outputs: o,
            });
        }
        self.hidden[..h].copy_from_slice(hidden);
        self.outputs[..o].copy_from_slice(outputs);
        Ok(())
    }

    /// One tick; `inputs` are the EMG features then the touch bits (0.0 or 1.0).
    pub fn step(&mut self, inputs: &[f32]) -> Result<&[f32], NetworkError> {
        let t = self.topology;
        let (n_inputs, n_hidden, n_outputs) =
            (t.inputs as usize, t.hidden as usize, t.outputs as usize);
        if inputs.len() != n_inputs {
            return Err(NetworkError::InputLengthMismatch {
                expected: n_inputs,
                actual: inputs.len(),
            });
        }
        let previous = self.hidden;
        let previous = &previous[..t.hidden_recurrent_len()];
        let hidden_rows = self.hidden_weights.chunks_exact(t.hidden_row_len());
        for (state, row) in self.hidden[..n_hidden].iter_mut().zip(hidden_rows) {
            *state = neuron(row, [inputs, previous], *state);
        }
        let hidden = &self.hidden[..n_hidden];
        let output_rows = self.output_weights.chunks_exact(t.output_row_len());
        for (state, row) in self.outputs[..n_outputs].iter_mut().zip(output_rows) {
            *state = neuron(row, [hidden, &[]], *state);
        }
        Ok(&self.outputs[..n_outputs])
    }
}

/// `tanhf(y(t-1) + Σ w·a)`: `row` has one weight per activation of `sources`, then the
/// bias if it is one longer. Summed in layout order, starting from the own state.
fn neuron(row: &[f32], sources: [&[f32]; 2], previous: f32) -> f32 {
    let mut sum = previous;
    let mut weights = row;
    for source in sources {
        let (these, rest) = weights.split_at(source.len().min(weights.len()));
        for (w, a) in these.iter().zip(source) {
            sum += w * a;
        }
        weights = rest;
    }
    if let Some(bias) = weights.first() {
        sum += bias;
    }
    libm::tanhf(sum)
}
