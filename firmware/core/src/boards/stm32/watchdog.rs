//! The independent watchdog ([`Watchdog`]): the IWDG, clocked by the LSI, resets the MCU
//! unless fed within [`TIMEOUT_MS`].
use stm32f4xx_hal::{pac, prelude::*, watchdog::IndependentWatchdog};

use super::flash::LONGEST_STALL_MS;
use crate::controller::ports::Watchdog;

/// Nominal timeout. The LSI is 32 kHz nominal but 17–47 kHz over parts and temperature
/// (datasheet), so the real timeout is as short as 32/47 of this: 4 s × 32/47 = 2.72 s.
/// That must outlast the longest time nobody can feed it: a flash sector erase, which
/// stalls the CPU ([`LONGEST_STALL_MS`]), plus [`MARGIN_MS`] of other work in the same
/// gap (at boot: installing the default model is an erase plus ≈ 60 ms of programming).
/// The hand itself does not depend on this timeout: the joint motors stop on their own
/// when the controller's heartbeat stops.
pub const TIMEOUT_MS: u32 = 4_000;
/// Work besides the erase between two feeds, at most.
pub const MARGIN_MS: u32 = 500;
const LSI_MAX_HZ: u32 = 47_000;
const LSI_NOMINAL_HZ: u32 = 32_000;
const _: () = assert!(TIMEOUT_MS * LSI_NOMINAL_HZ / LSI_MAX_HZ > LONGEST_STALL_MS + MARGIN_MS);

pub struct Iwdg(IndependentWatchdog);

impl Iwdg {
    /// Starts the IWDG (it cannot be stopped again). It pauses while a debugger halts the
    /// core, so stepping through code does not reset the board.
    pub fn start(iwdg: pac::IWDG, dbgmcu: &pac::DBGMCU) -> Iwdg {
        let mut dog = IndependentWatchdog::new(iwdg);
        dog.stop_on_debug(dbgmcu, true);
        dog.start(TIMEOUT_MS.millis());
        Iwdg(dog)
    }
}

impl Watchdog for Iwdg {
    fn feed(&mut self) {
        self.0.feed();
    }
}
