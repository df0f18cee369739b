//! Why a network, a model's weights or a step's inputs were rejected.

use super::{MAX_HIDDEN, MAX_INPUTS, MAX_OUTPUTS, Topology};

/// The largest per-layer weight shift (`w = q · 2^-shift`). A resolution of `2^-24` is
/// below f32's ulp at 1.0 already; the cap keeps the accumulator's fractional bits at
/// `14 + shift ≤ 38`, leaving the i64 accumulator more than 20 bits of headroom.
pub const MAX_WEIGHT_SHIFT: u8 = 24;

/// One of the two weight layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Layer {
    /// The hidden layer: its rows read the inputs (and, full wiring, the previous hidden
    /// states).
    Hidden,
    /// The output layer: its rows read this step's hidden states.
    Output,
}

/// Every way a network, its weights or its inputs can be rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NetworkError {
    /// A layer is empty or beyond `MAX_INPUTS` / `MAX_HIDDEN` / `MAX_OUTPUTS`.
    TopologyOutOfRange(Topology),
    /// A weight buffer (bytes or values) does not have the length the topology needs.
    WeightLengthMismatch {
        /// The length the topology needs (bytes or values, as given).
        expected: usize,
        /// The length given.
        actual: usize,
    },
    /// A layer's shift exceeds [`MAX_WEIGHT_SHIFT`].
    ShiftOutOfRange {
        /// The layer whose shift it is.
        layer: Layer,
        /// The shift given.
        shift: u8,
    },
    /// The weight at `index` (within the slice given) is NaN or infinite.
    NonFiniteWeight {
        /// Position in the slice given.
        index: usize,
    },
    /// The weight at `index` is too large for `i16` even at shift 0 (|w| > 32767.5).
    WeightOutOfRange {
        /// Position in the slice given.
        index: usize,
    },
    /// `step` was given a number of inputs other than `Topology::inputs`.
    InputLengthMismatch {
        /// The topology's inputs.
        expected: usize,
        /// The inputs given.
        actual: usize,
    },
    /// `set_state` was given slices whose lengths are not `(hidden, outputs)`.
    StateLengthMismatch {
        /// The topology's hidden neurons, the length the hidden states must have.
        hidden: usize,
        /// The topology's outputs, the length the output states must have.
        outputs: usize,
    },
}

impl Topology {
    /// Ok if every layer is non-empty and within the compile-time maxima.
    pub const fn check(&self) -> Result<(), NetworkError> {
        let inputs = self.inputs as usize;
        let hidden = self.hidden as usize;
        let outputs = self.outputs as usize;
        if inputs == 0
            || inputs > MAX_INPUTS
            || hidden == 0
            || hidden > MAX_HIDDEN
            || outputs == 0
            || outputs > MAX_OUTPUTS
        {
            return Err(NetworkError::TopologyOutOfRange(*self));
        }
        Ok(())
    }
}

/// Ok if `actual == expected`, as a [`NetworkError::WeightLengthMismatch`] otherwise.
pub(crate) const fn check_len(expected: usize, actual: usize) -> Result<(), NetworkError> {
    if expected == actual {
        Ok(())
    } else {
        Err(NetworkError::WeightLengthMismatch { expected, actual })
    }
}

/// Ok if `shift ≤ MAX_WEIGHT_SHIFT`.
pub(crate) const fn check_shift(layer: Layer, shift: u8) -> Result<(), NetworkError> {
    if shift <= MAX_WEIGHT_SHIFT {
        Ok(())
    } else {
        Err(NetworkError::ShiftOutOfRange { layer, shift })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topology_limits_are_inclusive_and_empty_layers_rejected() {
        assert_eq!(Topology::DEFAULT.check(), Ok(()));
        let max = Topology {
            inputs: MAX_INPUTS as u8,
            hidden: MAX_HIDDEN as u8,
            outputs: MAX_OUTPUTS as u8,
            wiring: super::super::Wiring::Full,
        };
        assert_eq!(max.check(), Ok(()));
        for bad in [
            Topology {
                inputs: MAX_INPUTS as u8 + 1,
                ..max
            },
            Topology {
                hidden: MAX_HIDDEN as u8 + 1,
                ..max
            },
            Topology {
                outputs: MAX_OUTPUTS as u8 + 1,
                ..max
            },
            Topology { inputs: 0, ..max },
            Topology { hidden: 0, ..max },
            Topology { outputs: 0, ..max },
            Topology {
                inputs: 255,
                hidden: 255,
                outputs: 255,
                ..max
            },
        ] {
            assert_eq!(bad.check(), Err(NetworkError::TopologyOutOfRange(bad)));
        }
    }

    #[test]
    fn shift_limit_is_inclusive() {
        assert_eq!(check_shift(Layer::Hidden, MAX_WEIGHT_SHIFT), Ok(()));
        assert_eq!(
            check_shift(Layer::Output, MAX_WEIGHT_SHIFT + 1),
            Err(NetworkError::ShiftOutOfRange {
                layer: Layer::Output,
                shift: MAX_WEIGHT_SHIFT + 1
            })
        );
    }
}
