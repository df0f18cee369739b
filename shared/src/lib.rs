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
//! - [`protocol`]: the CAN protocol between controller and hand.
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
