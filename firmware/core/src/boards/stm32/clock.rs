//! The microsecond clock ([`Clock`]): TIM5, a 32-bit timer, counts 1 MHz (90 MHz / 90);
//! software extends it to 64 bits by counting wraps.
//!
//! The 32-bit counter wraps every 2^32 µs = 71.6 minutes; a wrap is seen as the counter
//! going backwards, so [`MicrosClock::now_us`] must be called at least once per wrap.
//! The main loop calls it every iteration; the longest stall (a flash sector erase,
//! ≤ 2 s) is far shorter.
use stm32f4xx_hal::{
    pac,
    rcc::{Enable, Rcc, Reset},
};

use super::clocks::TIMCLK1_HZ;
use crate::controller::ports::Clock;

/// Counter rate.
pub const TICK_HZ: u32 = 1_000_000;
const PRESCALER: u32 = TIMCLK1_HZ / TICK_HZ;
const _: () = assert!(TIMCLK1_HZ % TICK_HZ == 0 && PRESCALER <= 65_536);

pub struct MicrosClock {
    tim: pac::TIM5,
    wraps: u32,
    last: u32,
}

impl MicrosClock {
    pub fn start(tim: pac::TIM5, rcc: &mut Rcc) -> MicrosClock {
        pac::TIM5::enable(rcc);
        pac::TIM5::reset(rcc);
        tim.psc().write(|w| w.psc().set((PRESCALER - 1) as u16));
        tim.arr().write(|w| w.arr().set(u32::MAX));
        // Load the prescaler now (it is buffered until an update event).
        tim.egr().write(|w| w.ug().set_bit());
        tim.cr1().write(|w| w.cen().set_bit());
        MicrosClock {
            tim,
            wraps: 0,
            last: 0,
        }
    }
}

impl Clock for MicrosClock {
    fn now_us(&mut self) -> u64 {
        let now = self.tim.cnt().read().cnt().bits();
        if now < self.last {
            // 2^32 wraps of 71.6 min are 584 000 years: wrapping_add is never reached.
            self.wraps = self.wraps.wrapping_add(1);
        }
        self.last = now;
        (u64::from(self.wraps) << 32) | u64::from(now)
    }
}
