//! The recurrent controller (docs/method.md §4.2, §6.5), fixed point plus an f32 reference,
//! and Eq. 19.
//!
//! Eq. 4 with τ = 1: `y_i(t) = tanh(y_i(t-1) + Σ_j w_ij y_j)`. Every neuron adds its own
//! previous state. In the paper's layered network ([`Wiring::Layered`]) a hidden neuron
//! sums this step's inputs and an output neuron this step's hidden states, nothing else;
//! [`Wiring::LayeredBias`] adds a bias per neuron, and [`Wiring::Full`] also gives every
//! hidden neuron the previous step's hidden states. Inputs are the EMG features, then the
//! touch bits.
//!
//! # Formats
//! - Activations, inputs and states: `i16` Q2.14 ([`crate::fixed`], 1.0 = 16384); touch
//!   bits are 0 or 16384; states stay in `[-16384, 16384]` after a step.
//! - Weights ([`QuantWeights`]): LE `i16` bytes, the hidden rows then the output rows in the
//!   layouts of [`Wiring`] (full: `[inputs.., hidden(t-1).., bias]`, `[hidden(t).., bias]`),
//!   each layer with one shift `0..=MAX_WEIGHT_SHIFT`
//!   (`w = q · 2^-shift`). [`NetworkQ`] borrows them (flash on the MCU) and keeps its state in
//!   a [`NetState`] (two `[hidden | 1.0 | inputs]` activation buffers that take turns, the
//!   layered wirings' `[inputs | 1.0]` buffer, and the outputs; 384 bytes, no copy per
//!   step). [`PackedNet`] runs the same step on a copy
//!   of the weights in a packed layout (rows reordered to the buffers' order and zero-padded
//!   to groups of [`PACK_LANES`]), which the firmware keeps in RAM. Its layers run through a
//!   [`PackedLayer`] kernel: [`PortableLayer`] here, whose dot products compile to `SMLALD`
//!   on Cortex-M4 (two exact MACs per instruction; ≈ 6.3k instructions per step), or a
//!   target's own one that keeps the contract (the firmware's assembly kernel: ≈ 2.9k
//!   instructions for 8-30-16 full, 2.1k layered; `cargo xtask fw bench`); bit-identical (test
//!   `packed_steps_equal_file_steps_bit_for_bit`, and the firmware's on-target tests).
//! - Accumulation: exact, in i64, at scale `2^-(14 + shift)`: `Σ q·a + bias·2^14 +
//!   y(t-1)·2^shift`. Exact integer sums do not depend on the summation order, so a packed
//!   `SMLALD` loop on Cortex-M (or any other order) gives the same bits. `|acc| < 2^40`
//!   for any weights and inputs (proof at `fixed_net::neuron`), so nothing can wrap or
//!   panic; an i32 accumulator would not suffice (78 · 2^30 > 2^31).
//! - tanh (`tanh.rs`): a 799-entry u16 Q0.16 table over `[0, 6.234]` (step 2^-7, built at
//!   compile time, tested entry by entry against `libm::tanh`), exact linear interpolation
//!   on the Q.23 magnitude, exactly ±1 beyond; the only rounding is the final one to Q2.14
//!   (nearest, ties away from zero; `tanh(-x) = -tanh(x)` exactly). Error before that
//!   rounding: ≤ 2^-16 required, **1.03e-5 (2^-16.6) measured**. Weight shifts 9..=14
//!   ([`WORD_PATH_SHIFTS`], the trainer's models) compute it in 32-bit arithmetic, the
//!   others in 64-bit; same bits (tested).
//! - [`NetworkF32`]: the same equations in f32 with `libm::tanhf`, summing in layout order
//!   from the own state. [`quantize_layer`] / [`dequantize_layer`] (and the whole-model
//!   [`quantize`] / [`dequantize`]) convert; rounding is to nearest, ties away from zero,
//!   and the shift is the largest at which every weight of the layer fits `i16`, so each
//!   weight is within `2^-(shift+1)` of its quantised value.
//! - Joint targets (`targets.rs`, Eq. 19 with θmin): `θ = θmin + (0.5·y + 0.5)(θmax − θmin)`.
//!   Fixed point: Q2.14 output → i16 centidegrees (the CAN resolution), `y` clamped to
//!   `[-1, 1]`, exact i32 arithmetic rounded half up, so ±1 and 0 map exactly to θmin, θmax
//!   and the midpoint. f32: degrees.
//!
//! # Accuracy (default topology 8-30-16, weights N(0, σ²), seeded; `tests.rs`)
//! One step from the same random state and inputs, 2000 steps per σ, max |fixed − f32|:
//!
//! | σ | hidden, f32 on dequantised weights | outputs, same | hidden, unquantised f32 | outputs, unquantised |
//! | --- | --- | --- | --- | --- |
//! | 0.5 | 4.0e-5 | 2.0e-4 | 4.8e-4 | 8.0e-4 |
//! | 1 | 4.0e-5 | 3.3e-4 | 9.7e-4 | 2.7e-3 |
//! | 2 | 4.1e-5 | 5.4e-4 | 8.5e-4 | 3.7e-3 |
//!
//! Asserted: ≤ 2^-10 = 9.8e-4 against the dequantised weights (what ships; this measures
//! arithmetic), ≤ 2^-6 against the unquantised ones (adds the weight rounding). A hidden
//! state is off by its own rounding (2^-15) plus the tanh error; an output additionally sees
//! the rounding of the 30 hidden states it reads, amplified by its weights, so its error grows
//! with σ (at σ = 2 the margin to 2^-10 is 1.8×).
//!
//! Over 1000 steps from rest, every step of the fixed trajectory stays within 2^-10 of the
//! f32 step from the same state (max 1.9e-4 / 3.4e-4 / 5.1e-4 for σ = 0.5 / 1 / 2). Free
//! running, the two trajectories do diverge (gap > 0.1 after 16–101 steps), and so does the
//! f32 network from a copy started 2^-15 away (after 16–118 steps): Eq. 4's self-coupling of
//! exactly 1 puts every neuron at the edge of stability, so random networks are chaotic or
//! multistable and any rounding picks a branch. Bit-exact agreement over time holds between
//! fixed-point runs only (trainer, simulator and firmware all run [`NetworkQ`]).

mod error;
mod fixed_net;
mod quantize;
mod reference;
mod tanh;
mod targets;
#[cfg(test)]
mod tests;

pub use error::{Layer, MAX_WEIGHT_SHIFT, NetworkError};
pub use fixed_net::{
    MAX_ROW_GROUPS, NetState, NetworkQ, PACK_LANES, PackedLayer, PackedNet, PortableLayer,
    dot_packed,
};
pub use quantize::{dequantize, dequantize_layer, quantize, quantize_layer};
pub use reference::NetworkF32;
pub use tanh::{TANH_TABLE, WORD_PATH_SHIFTS};
pub use targets::{
    JOINT_RANGES_CENTIDEG, JointRangeCentideg, target_centideg, target_deg, targets_centideg,
    targets_deg,
};

use crate::emg::MAX_CHANNELS;
use crate::joints::{JOINT_COUNT, TOUCH_COUNT};

/// Most inputs a topology may have: every EMG channel plus the touch sensors.
pub const MAX_INPUTS: usize = MAX_CHANNELS + TOUCH_COUNT;
/// Most hidden neurons a topology may have.
pub const MAX_HIDDEN: usize = 64;
/// Most outputs a topology may have: one per joint.
pub const MAX_OUTPUTS: usize = JOINT_COUNT;

/// Which connections a network has besides its layers' feed-forward weights (docs/method.md §6.5).
///
/// Every hidden and output neuron always adds its own previous state with weight 1
/// (Eq. 4). The wirings differ in what else a neuron sums:
///
/// | wiring | hidden row | output row | 8-30-16 |
/// | --- | --- | --- | --- |
/// | [`Wiring::Layered`] (the paper's network) | `[inputs..]` | `[hidden(t)..]` | 720 |
/// | [`Wiring::LayeredBias`] | `[inputs.., bias]` | `[hidden(t).., bias]` | 766 |
/// | [`Wiring::Full`] | `[inputs.., hidden(t-1).., bias]` | `[hidden(t).., bias]` | 1666 |
///
/// `Full` is the project's first reading of the paper: a 30×30 hidden recurrence and
/// biases that Eq. 4/5 never mention (docs/training.md, "Wiring").
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Wiring {
    /// Layered, own state as the only recurrence, no biases: the paper's Eq. 4/5.
    Layered,
    /// [`Wiring::Layered`] plus one bias per neuron.
    LayeredBias,
    /// Every hidden neuron also sums all hidden states of the previous step; biases.
    Full,
}

impl Wiring {
    /// Every wiring, in model-file variant order.
    pub const ALL: [Wiring; 3] = [Wiring::Layered, Wiring::LayeredBias, Wiring::Full];

    /// Whether a hidden neuron reads the previous step's hidden states.
    pub const fn hidden_recurrence(self) -> bool {
        matches!(self, Wiring::Full)
    }

    /// Whether every neuron has a bias weight (the last of its row).
    pub const fn bias(self) -> bool {
        !matches!(self, Wiring::Layered)
    }

    /// The name the CLI and reports use.
    pub const fn name(self) -> &'static str {
        match self {
            Wiring::Layered => "layered",
            Wiring::LayeredBias => "layered-bias",
            Wiring::Full => "full",
        }
    }

    /// The wiring called `name` ([`Wiring::name`]).
    pub fn from_name(name: &str) -> Option<Wiring> {
        Wiring::ALL.into_iter().find(|w| w.name() == name)
    }
}

/// Network shape. Inputs are the EMG features then the touch sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Topology {
    /// Input count, `1..=`[`MAX_INPUTS`] ([`Topology::check`]); a model's is its EMG
    /// channels plus [`TOUCH_COUNT`].
    pub inputs: u8,
    /// Hidden neuron count, `1..=`[`MAX_HIDDEN`].
    pub hidden: u8,
    /// Output neuron count, `1..=`[`MAX_OUTPUTS`]; a model's is [`JOINT_COUNT`].
    pub outputs: u8,
    /// The connections besides the feed-forward weights.
    pub wiring: Wiring,
}

impl Topology {
    /// The paper's network (docs/method.md §6.5): 3 EMG + 5 touch inputs, 30 hidden, 16 outputs,
    /// layered (720 weights).
    pub const PAPER: Topology = Topology {
        inputs: 8,
        hidden: 30,
        outputs: 16,
        wiring: Wiring::Layered,
    };

    /// 8-30-16 with the full hidden recurrence and biases (1666 parameters): the shape
    /// the test vectors and the firmware's worst-case budgets use.
    pub const DEFAULT: Topology = Topology {
        wiring: Wiring::Full,
        ..Topology::PAPER
    };

    /// The default shape for `channels` EMG channels.
    pub const fn for_channels(channels: u8) -> Topology {
        Topology {
            inputs: channels + TOUCH_COUNT as u8,
            ..Topology::DEFAULT
        }
    }

    /// Weights per hidden neuron: inputs, then (full wiring) previous hidden states, then
    /// the bias if the wiring has one.
    pub const fn hidden_row_len(&self) -> usize {
        self.inputs as usize + self.hidden_recurrent_len() + self.wiring.bias() as usize
    }

    /// Weights per hidden row that read the previous hidden states (0 unless full).
    pub const fn hidden_recurrent_len(&self) -> usize {
        if self.wiring.hidden_recurrence() {
            self.hidden as usize
        } else {
            0
        }
    }

    /// Weights per output neuron: hidden states of this step, then the bias if any.
    pub const fn output_row_len(&self) -> usize {
        self.hidden as usize + self.wiring.bias() as usize
    }

    /// Total parameter count.
    pub const fn param_count(&self) -> usize {
        self.hidden as usize * self.hidden_row_len() + self.outputs as usize * self.output_row_len()
    }
}

#[cfg(test)]
mod topology_tests {
    use super::*;

    #[test]
    fn parameter_counts_follow_the_wiring() {
        assert_eq!(Topology::DEFAULT.param_count(), 1666);
        assert_eq!(Topology::PAPER.param_count(), 720);
        let bias = Topology {
            wiring: Wiring::LayeredBias,
            ..Topology::PAPER
        };
        assert_eq!(bias.param_count(), 766);
        assert_eq!(Topology::for_channels(3), Topology::DEFAULT);
        assert_eq!(Topology::for_channels(2).inputs, 7);
        for w in Wiring::ALL {
            assert_eq!(Wiring::from_name(w.name()), Some(w));
        }
        assert_eq!(Wiring::from_name("dense"), None);
    }
}

/// Quantised weights as stored in a model file: little-endian `i16`, the hidden layer's
/// rows then the output layer's rows (row layouts: [`Topology::hidden_row_len`],
/// [`Topology::output_row_len`]). A weight is `q · 2^-shift` with one shift per layer.
/// Borrowed, so that on the MCU the weights stay in flash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QuantWeights<'a> {
    /// The hidden layer's shift, `0..=`[`MAX_WEIGHT_SHIFT`] ([`NetworkQ::new`] checks).
    pub hidden_shift: u8,
    /// The output layer's shift, `0..=`[`MAX_WEIGHT_SHIFT`] ([`NetworkQ::new`] checks).
    pub output_shift: u8,
    /// `2 ·` [`Topology::param_count`] bytes: the weights `q` as LE `i16`.
    pub bytes: &'a [u8],
}

impl Topology {
    /// Number of hidden-layer weights (including biases).
    pub const fn hidden_weight_count(&self) -> usize {
        self.hidden as usize * self.hidden_row_len()
    }

    /// Number of output-layer weights (including biases).
    pub const fn output_weight_count(&self) -> usize {
        self.outputs as usize * self.output_row_len()
    }
}
