//! The controller's ports to the hardware. Each has a real implementation on a board and a
//! simulated one for host tests and the QEMU board; the controller is generic over them.
//! Model: rust-embedded/embedded-hal `embedded-can/src/blocking.rs` — small traits, one job
//! each.

/// The CAN bus: classic frames, non-blocking (`embedded_can::nb::Can`).
pub use embedded_can::nb::Can as CanBus;
/// Model storage: the A/B slots live in NOR flash (`embedded_storage::nor_flash`).
pub use embedded_storage::nor_flash::NorFlash as ModelFlash;

/// The EMG ADC: one conversion of every channel per sampling interrupt.
pub trait EmgAdc {
    /// Channels converted per sample.
    fn channels(&self) -> usize;
    /// Writes the newest sample of every channel (14-bit range, signed) into `out` and
    /// returns true, or returns false when no new sample is ready.
    fn read(&mut self, out: &mut [i16]) -> bool;
}

/// A monotonic microsecond counter. u64: it never wraps in the life of a device.
pub trait Clock {
    fn now_us(&mut self) -> u64;
}

/// The independent watchdog: reset unless fed in time.
pub trait Watchdog {
    fn feed(&mut self);
}

/// The CAN controller's bus-off state, which `embedded_can` does not model (its
/// `ErrorKind` has no bus-off). Added because a controller that went bus-off (transmit
/// error counter past 255) sends nothing until it is recovered, and the core must count,
/// report and recover it. Both methods have defaults for a bus that never goes bus-off
/// (a loopback), so `impl BusHealth for MyBus {}` is enough there.
pub trait BusHealth {
    /// True while the CAN controller is bus-off.
    fn is_bus_off(&mut self) -> bool {
        false
    }
    /// Starts the bus-off recovery (128 × 11 recessive bits, then error-active again).
    /// Called once per bus-off event; the core then polls [`BusHealth::is_bus_off`].
    fn start_recovery(&mut self) {}
}
