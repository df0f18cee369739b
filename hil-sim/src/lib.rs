//! myogrip hil-sim: the simulated CAN hand and the firmware core as a host process, the two
//! halves of software-in-the-loop over SocketCAN (docs/sil.md).
//!
//! - [`hand`]: the hand's 16 joint motors and 5 touch sensors as CAN nodes, backed by the
//!   trainer's rapier hand ([`myogrip_world::physics::HandWorld`], the same module), in lock-step
//!   or real time; bin `myogrip-hand`.
//! - [`board`]: the host "board" of the firmware core: a [`myogrip_can::link::CanLink`]
//!   as the core's `CanBus + BusHealth` (with an injectable bus-off), and a file-backed
//!   model flash.
//! - [`controller`]: the firmware core (`myogrip_firmware::controller`, unchanged) fed with
//!   the trainer's EMG sample stream on a virtual clock; bin `myogrip-controller`.
//! - [`buslog`]: the candump log both write.
//! - [`memory_loop`]: one episode of both on the in-process bus (tests, measurements).
//!
//! Why the host board lives here and not in `firmware/core/src/boards/host`: its EMG source is
//! the trainer's own sample stream (`myogrip_world::emg_data`), and the firmware crate must
//! not depend on the trainer (rapier, rayon) nor on SocketCAN; the board is ~150 lines of
//! glue over the same `Controller`.
#![forbid(unsafe_code)]
pub mod board;
pub mod buslog;
pub mod controller;
pub mod hand;
pub mod memory_loop;

/// SplitMix64: the seeded generator of the fault injectors.
pub fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from the generator.
pub fn uniform(state: &mut u64) -> f64 {
    (splitmix(state) >> 11) as f64 / (1u64 << 53) as f64
}

/// Wall-clock µs since the Unix epoch (candump's time stamps).
pub fn wall_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}
