//! The independent watchdog ([`Watchdog`]): the IWDG, clocked by the LSI, resets the MCU
//! unless fed within [`TIMEOUT_MS`].
use stm32f4xx_hal::{pac, prelude::*, watchdog::IndependentWatchdog};

use crate::controller::ports::Watchdog;
use crate::controller::safety::IWDG_TIMEOUT_MS;

/// Nominal timeout ([`IWDG_TIMEOUT_MS`]; its shortest real value and the budget it must
/// outlast — one flash erase plus a margin — are checked in `controller::safety`). The
/// hand itself does not depend on this timeout: the joint motors stop on their own when
/// the controller's heartbeat stops.
pub const TIMEOUT_MS: u32 = IWDG_TIMEOUT_MS;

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
