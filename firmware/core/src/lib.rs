//! myogrip firmware core: the hardware-independent part of what is flashed onto the
//! prosthesis MCU, built and tested on the host (the root workspace) and built for the MCU
//! with one of its boards by the images of the firmware's own workspace (firmware/images).
//!
//! - [`controller`]: the hardware-independent core — EMG sampling, network tick, CAN joint
//!   bus, A/B model updates, fault states — generic over small traits, tested on the host.
//! - [`kernels`]: the Cortex-M4 kernels of the tick (network layers, targets), shared's
//!   portable code on any other CPU.
//! - `controller::sim` (Cargo feature `sim`): the simulated ports.
//! - `boards` (MCU builds only): the QEMU `mps2-an386` board used by the on-target tests
//!   and the real STM32 board; their images are the firmware workspace's `images`.
#![cfg_attr(not(test), no_std)]
// Every unsafe block says why it is sound (`// SAFETY:`), checked by clippy.
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod controller;
pub mod kernels;

#[cfg(target_os = "none")]
pub mod boards;
