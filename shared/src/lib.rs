//! myogrip's shared core: everything the firmware and the trainer must agree on.
//!
//! `no_std`, no alloc. This crate is the only home of
//! - [`emg`]: the iEMG feature chain (docs/method.md §4.7) in fixed point plus an f32 reference,
//!   and the control-tick sample schedule (docs/method.md §6.2);
//! - [`network`]: the recurrent controller (docs/method.md §4.2) in fixed point plus an f32
//!   reference;
//! - [`joints`]: the one joint table of the hand (docs/method.md §5);
//! - [`limits`]: the clamp and rate limit every joint target passes, in firmware and trainer;
//! - [`model`]: the model file format;
//! - [`protocol`]: the CAN protocol between controller and hand;
//! - [`text`]: the one reader of CSV and candump text (build script, QEMU image, tests, host);
//! - [`units`]: the unit newtypes of the public APIs ([`units::MilliHertz`],
//!   [`units::Centidegrees`], [`units::Q2_14`]).
//!
//! # Dual paths
//!
//! Where the firmware's instruction budgets (per control tick and per sample without a
//! tick: `BUDGETS` in xtask/src/fw/bench.rs, checked by `cargo xtask fw bench`) need a
//! faster form of a formula, the fast form and a plainer reference are both kept, and a test
//! proves them bit for bit equal. Shared tests run under `cargo test -p myogrip-shared`; the
//! firmware's run on the target under QEMU (`cargo xtask fw test`, suite `vectors`:
//! firmware/images/tests/vectors.rs).
//!
//! | fast path | reference | where | equivalence test |
//! | --- | --- | --- | --- |
//! | `DspLayer`: one `asm!` block per layer (`LDM` + `SMLALD`, the 32-bit tanh) | [`PortableLayer`](network::PortableLayer) | firmware/core/src/kernels/cortex_m4.rs; network/fixed_net.rs | `dsp_layer_equals_portable_layer` (firmware/images/tests/vectors.rs) |
//! | `limit_targets`: Eq. 19, rate limit and clamp two joints at a time in `asm!` | [`limits::limited_targets`] | firmware/core/src/kernels/cortex_m4.rs; limits.rs | `dsp_targets_equal_shared_targets` (firmware/images/tests/vectors.rs) |
//! | [`FeatureScaler`](emg::FeatureScaler): [`ClampedMultiplier`](emg::ClampedMultiplier), high word and no 64-bit shift | [`FrameScaler::feature`](emg::FrameScaler::feature): [`Multiplier::apply`](emg::Multiplier::apply), then the clamp | emg/iemg.rs | `feature_scaler_equals_frame_scaler`, `clamped_multiplier_equals_apply_then_min` (emg/iemg.rs) |
//! | tanh word path `tanh_act_word` (32-bit, shifts [`WORD_PATH_SHIFTS`](network::WORD_PATH_SHIFTS)) | tanh wide path `tanh_act_wide` (64-bit, any shift) | network/tanh.rs | `word_path_equals_wide_path` (network/tanh.rs) |
//! | high-pass kernel `HighpassTaps::step` (high word of 4× the accumulator) | `reference_step`, a test function (`i64` accumulator, rounding shift by 30, `i64` clamp) | emg/highpass.rs | `kernel_equals_the_reference_formula_on_random_and_extreme_states`, `kernel_equals_the_reference_formula_for_every_input_sum`, `streams_equal_the_reference_formula` (emg/highpass.rs) |
//! | [`PackedNet`](network::PackedNet): packed rows in RAM, a [`PackedLayer`](network::PackedLayer) kernel | [`NetworkQ`](network::NetworkQ): the model file's rows, borrowed (flash on the MCU) | network/fixed_net.rs | `packed_steps_equal_file_steps_bit_for_bit` (network/tests.rs) |
//!
//! Paths without a directory are under shared/src/.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod crc32;
pub mod emg;
pub mod fixed;
pub mod joints;
pub mod limits;
pub mod model;
pub mod network;
pub mod protocol;
pub mod text;
pub mod units;
