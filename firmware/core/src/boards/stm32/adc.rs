//! EMG sampling: TIM2 triggers ADC1's injected group at 2667.683 Hz; the end-of-group
//! interrupt moves one sample of every channel into a small ring that
//! [`TimerAdc::read`] drains ([`EmgAdc`]).
//!
//! # Rate
//!
//! TIM2 (32-bit) counts the 90 MHz APB1 timer clock with prescaler 1 and period
//! [`TIMER_PERIOD_TICKS`] = round(90 000 000 / 2667.683) = 33 737 (ARR = 33 736); its
//! update event is TRGO, which starts the injected group on its rising edge. Achieved
//! rate: 90 000 000 / 33 737 = 2667.6942 Hz, +0.0112 Hz = +4.2 ppm from the paper's
//! 2667.683 Hz — below the clock source's own tolerance (a crystal is tens of ppm). The
//! controller counts samples, not time, so this error is a 4.2 ppm frequency scale of
//! the signal, never a drift of the schedule.
//!
//! # Conversion
//!
//! Injected group, scan mode, 3 channels: ADC1_IN0 (PA0), ADC1_IN1 (PA1), ADC1_IN4 (PA4)
//! — Arduino A0, A1, A2 on a Nucleo-64. With JL = 2 the hardware converts JSQ2, JSQ3,
//! JSQ4 into JDR1, JDR2, JDR3 (RM0390 §13.13.12). ADC clock 90 MHz / 4 = 22.5 MHz (max
//! 36); 480-cycle sampling (the slowest, for a high-impedance front end) + 12 conversion
//! cycles = 21.9 µs per channel, 65.6 µs for the group: well inside the 374.9 µs period.
//! The injected group needs no DMA: each result has its own data register.
//!
//! The front end (notch + band-pass, docs/method.md §8) must centre 0 V of EMG on VDDA/2 and map
//! ±2.5 V onto 0..3.3 V; [`to_emg`] then maps the 12-bit code onto the 14-bit signed
//! range the controller expects.
use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use critical_section::Mutex;
use heapless::Deque;
use stm32f4xx_hal::{
    gpio::{Analog, PA0, PA1, PA4},
    pac,
    rcc::{Enable, Rcc, Reset},
};

use super::clocks::TIMCLK1_HZ;
use crate::controller::ports::EmgAdc;

/// The paper's sampling rate in mHz (docs/method.md §5).
pub const TARGET_RATE_MILLIHZ: u64 = 2_667_683;
/// TIM2 counts per sample: the integer nearest TIMCLK1 / rate.
pub const TIMER_PERIOD_TICKS: u32 =
    ((TIMCLK1_HZ as u64 * 1000 + TARGET_RATE_MILLIHZ / 2) / TARGET_RATE_MILLIHZ) as u32;
/// The rate the timer actually produces, in mHz (truncated).
pub const ACHIEVED_RATE_MILLIHZ: u64 = TIMCLK1_HZ as u64 * 1000 / TIMER_PERIOD_TICKS as u64;
/// [`ACHIEVED_RATE_MILLIHZ`] as the controller's [`DeviceConfig`](crate::controller::DeviceConfig) takes it.
pub const ACHIEVED_RATE: myogrip_shared::units::MilliHertz =
    myogrip_shared::units::MilliHertz::new(ACHIEVED_RATE_MILLIHZ as u32);
const _: () = assert!(ACHIEVED_RATE_MILLIHZ <= u32::MAX as u64);
/// |achieved − target| in parts per billion.
pub const RATE_ERROR_PPB: u64 =
    ACHIEVED_RATE_MILLIHZ.abs_diff(TARGET_RATE_MILLIHZ) * 1_000_000_000 / TARGET_RATE_MILLIHZ;
const _: () = assert!(TIMER_PERIOD_TICKS == 33_737);
// The integer period cannot do better than half a tick in 33 737 (15 ppm); 10 ppm is the
// bound this clock tree must meet.
const _: () = assert!(RATE_ERROR_PPB < 10_000);

/// EMG channels converted per trigger.
pub const CHANNELS: usize = 3;
/// ADC1 input of each EMG channel, in channel order.
const ADC_INPUTS: [u8; CHANNELS] = [0, 1, 4];
/// Samples buffered between the interrupt and the main loop: 16 = 6 ms, ≈ 100 times the
/// control tick's compute time, so only a stall (a flash erase) can overrun it.
pub const RING_DEPTH: usize = 16;

/// 12-bit ADC mid-scale: the front end's 0 V.
const MID_SCALE: i16 = 2048;

static RING: Mutex<RefCell<Deque<[i16; CHANNELS], RING_DEPTH>>> =
    Mutex::new(RefCell::new(Deque::new()));
/// Samples dropped because the ring was full (the oldest are kept: they are the next
/// ones the filters must see, a gap is then one jump).
static OVERRUNS: AtomicU32 = AtomicU32::new(0);

/// 12-bit unsigned code → 14-bit signed sample: mid-scale is 0, full scale ±8192.
/// Codes above 4095 cannot come from the hardware; they saturate rather than wrap.
pub fn to_emg(code: u16) -> i16 {
    let code = code.min(4095) as i16; // ≤ 4095 fits i16
    (code - MID_SCALE) * 4 // −8192..=8188, fits i16
}

/// Samples the ring dropped since boot.
pub fn overruns() -> u32 {
    OVERRUNS.load(Ordering::Relaxed)
}

/// The sampling hardware, owned so nothing else reconfigures it. Reading is through
/// the ring the interrupt fills.
pub struct TimerAdc {
    _adc: pac::ADC1,
    _tim: pac::TIM2,
    _pins: (PA0<Analog>, PA1<Analog>, PA4<Analog>),
}

impl TimerAdc {
    /// Configures ADC1 and TIM2 and starts sampling. Unmask the `ADC` interrupt (and
    /// call [`on_interrupt`] from it) for samples to arrive.
    pub fn start(
        adc: pac::ADC1,
        common: pac::ADC_COMMON,
        tim: pac::TIM2,
        pins: (PA0<Analog>, PA1<Analog>, PA4<Analog>),
        rcc: &mut Rcc,
    ) -> TimerAdc {
        pac::ADC1::enable(rcc);
        pac::ADC1::reset(rcc);
        pac::TIM2::enable(rcc);
        pac::TIM2::reset(rcc);

        common.ccr().modify(|_, w| w.adcpre().div4());
        adc.cr1().write(|w| w.scan().set_bit().jeocie().set_bit());
        adc.smpr2().write(|w| {
            for ch in ADC_INPUTS {
                w.smp(ch).cycles480();
            }
            w
        });
        // SAFETY: channel numbers 0, 1, 4 are valid 5-bit JSQ values (0..=18).
        adc.jsqr().write(|w| unsafe {
            w.jl().set(CHANNELS as u8 - 1);
            w.jsq2().bits(ADC_INPUTS[0]);
            w.jsq3().bits(ADC_INPUTS[1]);
            w.jsq4().bits(ADC_INPUTS[2])
        });
        adc.cr2().write(|w| {
            w.jextsel().tim2trgo();
            w.jexten().rising_edge();
            w.adon().set_bit()
        });

        tim.psc().write(|w| w.psc().set(0));
        tim.arr().write(|w| w.arr().set(TIMER_PERIOD_TICKS - 1));
        tim.cr2().write(|w| w.mms().update());
        tim.egr().write(|w| w.ug().set_bit());
        tim.cr1().write(|w| w.cen().set_bit());

        TimerAdc {
            _adc: adc,
            _tim: tim,
            _pins: pins,
        }
    }
}

/// The `ADC` interrupt's work: take the injected group's results into the ring.
pub fn on_interrupt() {
    // SAFETY: ADC1 is owned by the `TimerAdc`; this handler only reads the status and the
    // injected data registers and clears JEOC (rc_w0: writing the other bits as 1 keeps
    // them), which the owner never touches after `start`.
    let adc = unsafe { &*pac::ADC1::ptr() };
    if adc.sr().read().jeoc().bit_is_clear() {
        return;
    }
    let sample = [
        to_emg(adc.jdr1().read().jdata().bits()),
        to_emg(adc.jdr2().read().jdata().bits()),
        to_emg(adc.jdr3().read().jdata().bits()),
    ];
    adc.sr().write(|w| w.jeoc().clear());
    critical_section::with(|cs| {
        if RING.borrow_ref_mut(cs).push_back(sample).is_err() {
            OVERRUNS.fetch_add(1, Ordering::Relaxed);
        }
    });
}

impl EmgAdc for TimerAdc {
    fn channels(&self) -> usize {
        CHANNELS
    }

    fn read(&mut self, out: &mut [i16]) -> bool {
        let Some(sample) = critical_section::with(|cs| RING.borrow_ref_mut(cs).pop_front()) else {
            return false;
        };
        for (dst, src) in out.iter_mut().zip(sample) {
            *dst = src;
        }
        true
    }
}
