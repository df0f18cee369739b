//! The control-tick schedule of docs/method.md §6.2, the one definition for trainer, simulator and
//! firmware.
//!
//! Sample `n` (1-based) is taken at time `n / rate`. Tick `k` (1-based) fires on the first
//! sample whose time reaches `k · period`:
//!
//! `n_k = ceil(k · period_us · rate_mhz / 10⁹)`
//!
//! (`n / (rate_mhz/1000)` s ≥ `k · period_us / 10⁶` s ⇔ `n · 10⁹ ≥ k · period_us · rate_mhz`).
//! [`TickSchedule`] streams it with an integer fractional accumulator (no drift, no float);
//! [`tick_sample_index`] computes it directly. At 2667.683 Hz and 10 ms a tick falls every
//! 26.67683 samples on average (26 or 27).

use crate::units::MilliHertz;

/// The shipped control period, 10 ms (docs/method.md §6.1).
pub const DEFAULT_CONTROL_PERIOD_US: u32 = 10_000;

/// `period_us · rate_mhz` units per sample: one sample lasts 10⁹ / rate_mhz µs.
const PER_SAMPLE: u64 = 1_000_000_000;

/// Why a schedule was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ScheduleError {
    /// The sampling rate is 0.
    ZeroRate,
    /// The control period is 0.
    ZeroPeriod,
    /// The control period is shorter than one sample period (at most one tick per sample).
    PeriodShorterThanSample,
}

impl core::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ZeroRate => write!(f, "sampling rate is 0"),
            Self::ZeroPeriod => write!(f, "control period is 0"),
            Self::PeriodShorterThanSample => {
                write!(f, "control period is shorter than one sample period")
            }
        }
    }
}

impl core::error::Error for ScheduleError {}

/// The time of sample `n` (1-based) in µs since sampling began at `rate`, `n · 10⁹ /
/// rate_mhz` rounded down: the clock every simulated board and the SIL controller give the
/// core. A zero rate counts as 1 mHz; saturates at `u64::MAX` (unreachable, as above).
pub fn sample_time_us(rate: MilliHertz, n: u64) -> u64 {
    let rate_mhz = rate.get();
    // n = q·rate + r: n·10⁹/rate = q·10⁹ + r·10⁹/rate, with r·10⁹ < 2⁶², so no u128
    // division (a Cortex-M image would link one for it).
    let rate = u64::from(rate_mhz.max(1));
    let (q, r) = (n / rate, n % rate);
    q.saturating_mul(PER_SAMPLE)
        .saturating_add(r * PER_SAMPLE / rate)
}

/// `n_k`, the 1-based sample on which tick `k` fires (0 for `k = 0`); saturates at
/// `u64::MAX` (unreachable: 2⁶⁴ samples are millennia at any rate).
pub fn tick_sample_index(rate: MilliHertz, period_us: u32, k: u64) -> u64 {
    let step = u128::from(period_us) * u128::from(rate.get());
    let total = u128::from(k) * step;
    let n = total.div_ceil(u128::from(PER_SAMPLE));
    u64::try_from(n).unwrap_or(u64::MAX)
}

/// The streaming schedule: call [`TickSchedule::on_sample`] once per sample.
///
/// With `step = period_us · rate_mhz = Q·10⁹ + R`, the remainder `k·step − n·10⁹` of the
/// module docs is at most 10⁹ exactly on tick samples; between two ticks it falls by 10⁹ a
/// sample, so the gap is `Q` or `Q + 1` samples and follows from the remainder at the last
/// tick alone. The per-sample work is one countdown; the remainder is updated on ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TickSchedule {
    rate: MilliHertz,
    period_us: u32,
    /// `Q = step / 10⁹` (≥ 1: `step ≥ 10⁹`).
    step_samples: u64,
    /// `R = step mod 10⁹`.
    step_rest: u32,
    /// Samples without a tick before the next tick's sample: `countdown_high · 2³² +
    /// countdown_low`, split so that the usual sample tests and decrements one word.
    countdown_low: u32,
    countdown_high: u32,
    /// `k · step − n_k · 10⁹` for the next tick `k` on its sample `n_k`: in `(0, 10⁹]`.
    tick_rest: u32,
    ticks: u64,
}

impl TickSchedule {
    /// The schedule of ticks every `period_us` microseconds over samples at `rate`, before
    /// the first sample; refused if either is 0 or the period is shorter than one sample.
    pub fn new(rate: MilliHertz, period_us: u32) -> Result<Self, ScheduleError> {
        let rate_mhz = rate.get();
        if rate_mhz == 0 {
            return Err(ScheduleError::ZeroRate);
        }
        if period_us == 0 {
            return Err(ScheduleError::ZeroPeriod);
        }
        let step = u64::from(period_us) * u64::from(rate_mhz);
        if step < PER_SAMPLE {
            return Err(ScheduleError::PeriodShorterThanSample);
        }
        let mut s = TickSchedule {
            rate,
            period_us,
            step_samples: step / PER_SAMPLE,
            // < 10⁹: fits u32.
            step_rest: (step % PER_SAMPLE) as u32,
            countdown_low: 0,
            countdown_high: 0,
            tick_rest: 0,
            ticks: 0,
        };
        s.reset();
        Ok(s)
    }

    /// Sets the countdown and remainder for a tick whose remainder before its first
    /// sample is `(Q − 1)·10⁹ + rest`, `0 < rest < 2·10⁹`.
    #[inline]
    fn schedule_next(&mut self, rest: u32) {
        // 10⁹ fits u32.
        let one = PER_SAMPLE as u32;
        let countdown = if rest <= one {
            self.tick_rest = rest;
            self.step_samples - 1
        } else {
            self.tick_rest = rest - one;
            self.step_samples
        };
        // Split into words: truncation intended.
        self.countdown_low = countdown as u32;
        self.countdown_high = (countdown >> 32) as u32;
    }

    fn countdown(&self) -> u64 {
        u64::from(self.countdown_high) << 32 | u64::from(self.countdown_low)
    }

    /// Advances by one sample; `true` when a control tick falls on it.
    #[inline]
    pub fn on_sample(&mut self) -> bool {
        if self.countdown_low != 0 {
            self.countdown_low -= 1;
            return false;
        }
        if self.countdown_high != 0 {
            self.countdown_high -= 1;
            self.countdown_low = u32::MAX;
            return false;
        }
        // The next remainder before its first sample is step − 10⁹ + tick_rest
        // = (Q − 1)·10⁹ + R + tick_rest, and 0 < R + tick_rest < 2·10⁹ < 2³².
        self.schedule_next(self.step_rest + self.tick_rest);
        // Counter: 2⁶⁴ ticks never happen; wrapping only to stay panic-free.
        self.ticks = self.ticks.wrapping_add(1);
        true
    }

    /// Samples seen: those before the next tick's sample less the countdown.
    pub fn samples(&self) -> u64 {
        self.tick_sample_index(self.ticks.wrapping_add(1)) - 1 - self.countdown()
    }

    /// Ticks fired.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// [`tick_sample_index`] for this schedule's rate and period.
    pub fn tick_sample_index(&self, k: u64) -> u64 {
        tick_sample_index(self.rate, self.period_us, k)
    }

    /// Back to before the first sample.
    pub fn reset(&mut self) {
        // Before the first sample the remainder is step = (Q − 1)·10⁹ + (R + 10⁹).
        self.schedule_next(self.step_rest + PER_SAMPLE as u32);
        self.ticks = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_follow_the_rate_and_round_down() {
        // 2667.683 Hz: one sample lasts 374.857… µs.
        assert_eq!(sample_time_us(MilliHertz::new(2_667_683), 0), 0);
        assert_eq!(sample_time_us(MilliHertz::new(2_667_683), 1), 374);
        assert_eq!(
            sample_time_us(MilliHertz::new(2_667_683), 2_667_683),
            1_000_000_000
        );
        assert_eq!(sample_time_us(MilliHertz::new(1_000_000), 3), 3_000);
        assert_eq!(sample_time_us(MilliHertz::new(0), 1), 1_000_000_000);
        assert_eq!(sample_time_us(MilliHertz::new(1), u64::MAX), u64::MAX);
        // The split is exact: the same as the u128 formula.
        for (rate, n) in [
            (2_667_683u32, 123_456_789u64),
            (7, 1 << 40),
            (u32::MAX, u64::MAX / 3),
        ] {
            let wide = u128::from(n) * 1_000_000_000 / u128::from(rate);
            assert_eq!(
                u128::from(sample_time_us(MilliHertz::new(rate), n)),
                wide.min(u128::from(u64::MAX))
            );
        }
    }

    #[test]
    fn a_tick_fires_on_the_first_sample_whose_time_reaches_it() {
        for k in 1..200u64 {
            let n = tick_sample_index(MilliHertz::new(2_667_683), DEFAULT_CONTROL_PERIOD_US, k);
            let due = k * u64::from(DEFAULT_CONTROL_PERIOD_US);
            // Sample n is at or after the tick's time (exactly: n·10⁹ ≥ k·period·rate), n − 1
            // before it.
            assert!(u128::from(n) * 1_000_000_000 >= u128::from(due) * 2_667_683);
            assert!(sample_time_us(MilliHertz::new(2_667_683), n - 1) < due);
        }
    }

    fn agree_over(rate_mhz: u32, period_us: u32, samples: u64) -> TickSchedule {
        let mut s = TickSchedule::new(MilliHertz::new(rate_mhz), period_us).unwrap();
        let mut next = s.tick_sample_index(1);
        for n in 1..=samples {
            let tick = s.on_sample();
            assert_eq!(tick, n == next, "rate {rate_mhz} mHz, sample {n}");
            if tick {
                next = s.tick_sample_index(s.ticks() + 1);
            }
        }
        assert_eq!(s.samples(), samples);
        s
    }

    #[test]
    fn streaming_and_pure_agree_for_hours_at_the_paper_rate() {
        // 10⁷ samples = 62.5 min at 2667.683 Hz.
        let s = agree_over(2_667_683, 10_000, 10_000_000);
        // floor(10⁷ · 10⁹ / (10⁴ · 2 667 683)) = 374 857 ticks of 26.67683 samples.
        assert_eq!(s.ticks(), 374_857);
        let mean = s.samples() as f64 / s.ticks() as f64;
        assert!((mean - 26.676_83).abs() < 1e-4, "{mean}");
    }

    #[test]
    fn armband_rates_and_odd_periods() {
        let s = agree_over(200_000, 10_000, 1_000_000);
        assert_eq!(s.ticks(), 500_000); // exactly 2 samples per tick
        let s = agree_over(1_000_000, 10_000, 1_000_000);
        assert_eq!(s.ticks(), 100_000);
        agree_over(1_000_000, 3_333, 200_000);
        agree_over(999_999, 20_000, 200_000);
        // One sample per tick is the fastest allowed schedule.
        let s = agree_over(100_000, 10_000, 1000);
        assert_eq!(s.ticks(), 1000);
        assert_eq!(
            TickSchedule::new(MilliHertz::new(100_000), 9_999),
            Err(ScheduleError::PeriodShorterThanSample)
        );
        assert_eq!(
            TickSchedule::new(MilliHertz::new(0), 10_000),
            Err(ScheduleError::ZeroRate)
        );
        assert_eq!(
            TickSchedule::new(MilliHertz::new(1), 0),
            Err(ScheduleError::ZeroPeriod)
        );
    }

    #[test]
    fn mean_samples_per_tick_is_exact() {
        // n_k / k → period · rate: 26.67683 at 2667.683 Hz / 10 ms, exactly at k = 10⁵.
        assert_eq!(
            tick_sample_index(MilliHertz::new(2_667_683), 10_000, 100_000),
            2_667_683
        );
        assert_eq!(tick_sample_index(MilliHertz::new(2_667_683), 10_000, 1), 27);
        assert_eq!(tick_sample_index(MilliHertz::new(2_667_683), 10_000, 2), 54); // 53.35 → 54
        assert_eq!(tick_sample_index(MilliHertz::new(2_667_683), 10_000, 3), 81); // 80.03 → 81
        assert_eq!(tick_sample_index(MilliHertz::new(2_667_683), 10_000, 0), 0);
        let k = 1u64 << 40;
        let mean = tick_sample_index(MilliHertz::new(2_667_683), 10_000, k) as f64 / k as f64;
        assert!((mean - 26.676_83).abs() < 1e-9, "{mean}");
        assert_eq!(tick_sample_index(MilliHertz::new(200_000), 10_000, 7), 14);
        assert_eq!(tick_sample_index(MilliHertz::new(1_000_000), 10_000, 7), 70);
        // Extreme parameters neither overflow nor panic.
        assert_eq!(
            tick_sample_index(MilliHertz::new(u32::MAX), u32::MAX, u64::MAX),
            u64::MAX
        );
        let mut s = TickSchedule::new(MilliHertz::new(u32::MAX), u32::MAX).unwrap();
        assert!(!s.on_sample());
    }

    #[test]
    fn gaps_are_26_or_27_samples_and_reset_restarts() {
        let mut s =
            TickSchedule::new(MilliHertz::new(2_667_683), DEFAULT_CONTROL_PERIOD_US).unwrap();
        let mut last = 0;
        for n in 1..=100_000u64 {
            if s.on_sample() {
                let gap = n - last;
                assert!(gap == 26 || gap == 27 || last == 0, "{gap}");
                last = n;
            }
        }
        s.reset();
        assert_eq!((s.samples(), s.ticks()), (0, 0));
        let first = (1..=30).find(|_| s.on_sample());
        assert_eq!(first, Some(27));
    }

    #[test]
    fn countdown_crosses_its_word_boundary() {
        // 2³² and more samples per tick only with absurd parameters, so the high word is
        // tested by starting a countdown near the boundary: 2³² + 1 samples to go.
        let mut s = TickSchedule::new(MilliHertz::new(u32::MAX), u32::MAX).unwrap();
        s.countdown_high = 1;
        s.countdown_low = 1;
        assert_eq!(s.countdown(), (1 << 32) + 1);
        assert!(!s.on_sample());
        assert_eq!(s.countdown(), 1 << 32);
        assert!(!s.on_sample());
        assert_eq!((s.countdown_high, s.countdown_low), (0, u32::MAX));
        s.countdown_low = 1;
        assert!(!s.on_sample());
        assert!(s.on_sample());
        assert_eq!(s.ticks(), 1);
        // The next countdown is the full gap, split into both words.
        let step = u64::from(u32::MAX) * u64::from(u32::MAX);
        let gap = s.countdown() + 1;
        assert!(
            gap == step / PER_SAMPLE || gap == step / PER_SAMPLE + 1,
            "{gap}"
        );
        assert!(s.countdown_high > 0);
    }

    #[test]
    fn samples_counts_every_sample_between_ticks() {
        let mut s =
            TickSchedule::new(MilliHertz::new(2_667_683), DEFAULT_CONTROL_PERIOD_US).unwrap();
        for n in 1..=1_000u64 {
            s.on_sample();
            assert_eq!(s.samples(), n);
        }
    }
}
