//! Time on the QEMU board: SysTick on the core clock, extended to 64 bits in software.
//! Under `qemu-system-arm -icount shift=N` the core clock advances with executed
//! instructions, so time is deterministic and tracks the work done.
use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

use crate::controller::ports::Clock;

/// mps2-an386's core clock (QEMU's `SYSCLK` for the AN385/AN386 images).
pub const CORE_HZ: u32 = 25_000_000;
const RELOAD: u32 = 0x00FF_FFFF; // SysTick is a 24-bit down counter

/// Free-running SysTick. `now_us` must be called at least once per 2²⁴ cycles (0.67 s)
/// to see every wrap: the firmware loop polls far more often than that.
pub struct SysTickClock {
    _syst: SYST,
    last: u32,
    cycles: u64,
}

impl SysTickClock {
    /// Starts SysTick counting core cycles (no interrupt).
    pub fn start(mut syst: SYST) -> SysTickClock {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_counter();
        SysTickClock {
            _syst: syst,
            last: RELOAD,
            cycles: 0,
        }
    }

    /// Core cycles since [`SysTickClock::start`].
    pub fn cycles(&mut self) -> u64 {
        let now = SYST::get_current();
        // Down counter: elapsed = last - now, modulo the 24-bit period.
        let elapsed = self.last.wrapping_sub(now) & RELOAD;
        self.last = now;
        self.cycles = self.cycles.wrapping_add(u64::from(elapsed));
        self.cycles
    }
}

impl Clock for SysTickClock {
    fn now_us(&mut self) -> u64 {
        self.cycles() / u64::from(CORE_HZ / 1_000_000)
    }
}
