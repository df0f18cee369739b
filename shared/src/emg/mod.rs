//! The iEMG feature chain (docs/method.md §4.7, §6.4), streaming, in fixed point with an f32
//! reference, and the control-tick sample schedule ([`schedule`], docs/method.md §6.2).
//!
//! # The chain
//!
//! One sample per channel per ADC interrupt goes in; one feature frame per channel comes out
//! every TEMG samples (`GFE = GSC ∘ GNM ∘ GiEMG`, Eq. 26, after the software high-pass):
//!
//! | stage | fixed point (firmware, trainer) | f32 reference |
//! | --- | --- | --- |
//! | input sample | `i16` ADC counts (14-bit ADC: `-8192..=8191`; any `i16` is safe) | `f32`, any unit consistent with `emgmax` |
//! | 50 Hz high-pass ([`Highpass`]) | 2nd-order Butterworth, Q30 coefficients, `i64` accumulator, output and state `i32` Q12 counts ([`FILTERED_FRAC_BITS`]), saturated to ±[`FILTERED_MAX`] | same biquad in f32 ([`HighpassF32`]) |
//! | iEMG (Eq. 21–22, [`IemgWindow`]) | `u32` sum of `|y|` rounded to Q4 counts ([`IEMG_FRAC_BITS`]) over exactly TEMG samples | `f32` sum of `|y|` ([`iemg_sum_f32`]) |
//! | normalise (Eq. 23) | `i16` Q2.14, one multiply + shift ([`FrameScaler::iemg_nm`]) | [`normalise_f32`] |
//! | scale (Eq. 25) | `i16` Q2.14 in `[-16384, 16384]`, one multiply + shift + clamp per channel ([`FrameScaler::feature`]) | [`scale_f32`] |
//!
//! The top-level streaming types are [`FeatureExtractor`] (fixed) and [`FeatureExtractorF32`].
//! Everything is `no_std`, no alloc; the channel count is a runtime parameter up to
//! [`MAX_CHANNELS`]. No f32/f64 runs per sample or per frame in the fixed path: floats are
//! used only at configuration, through `libm` (pure software, so the same bits on x86_64 and
//! thumbv7em).
//!
//! # Decisions
//!
//! - **Windows** (docs/method.md §6.4): exactly TEMG samples, non-overlapping.
//! - **TEMG range** 1..=[`TEMG_MAX`] (64): the window sum stays far inside `u32`
//!   (64 · 2²¹ < 2²⁸) and 64 samples already span 24 ms at 2667 Hz.
//! - **High-pass**: 2nd-order Butterworth by the bilinear transform with pre-warping. A
//!   2nd-order filter attenuates motion artefacts and baseline drift (the energy the software
//!   high-pass is there to remove) at 12 dB/octave instead of 6 for a 1st-order one (at 10 Hz:
//!   −28 dB against −14 dB) for two more multiply-accumulates per sample; Butterworth because
//!   it is maximally flat above the cut-off, so the EMG band keeps its amplitude. Direct form
//!   I, so the only recursive state is the output, kept with 12 fractional bits. **Valid
//!   cut-offs:** 0 (off) or `rate/`[`MAX_RATE_PER_CUTOFF`]` ≤ fc ≤ rate/4`. Below the lower
//!   limit the poles crowd `z = 1` and the fixed-point noise gain grows with (rate/fc)²;
//!   above a quarter of the rate `b0 → 0` (2.5·10⁻¹⁰ just below Nyquist, which rounds to 0
//!   in Q30), the poles crowd `z = −1`, and less than an octave of band is left. A quarter
//!   still admits 50 Hz on a 200 Hz armband. At or above Nyquist is its own error.
//! - **Overflow proof** (any `i16` input sequence): `|b0| ≤ 2³⁰`, `|x0 − 2x1 + x2| ≤ 2¹⁷`,
//!   so the input term `b0·Σx·2¹²` is below 2⁵⁹; `|a1| ≤ 2³¹` and `|a2| ≤ 2³⁰` against
//!   `|y| ≤ 2²⁹` add at most 2⁶⁰ + 2⁵⁹: the `i64` accumulator stays below 2⁶¹. The new output
//!   is saturated to ±[`FILTERED_MAX`] (131072 counts, 4× the `i16` range); the filter's L1
//!   gain is below 2.5 for every valid design, so saturation never triggers for `i16` input and
//!   is only a safety net. The firmware computes the same rounding as the high word of 4× the
//!   accumulator (no 64-bit shift; [`Highpass::process`] has the bound for that form).
//! - **Frames per tick**: [`FeatureExtractor::push_sums`] is the per-sample part (filters and
//!   window sums); the Eq. 23/25 scaling ([`FeatureExtractor::update_frame`]) depends on the
//!   window sums alone, so the firmware runs it once per control tick, out of the sample
//!   interrupt, with the same frame as scaling at every window.
//! - **iEMG in Q4**: `|y|` is rounded from Q12 to Q4 before summing, keeping the sum a `u32`
//!   with one add per sample. The error, at most TEMG/32 counts per window, is 0.125 Q2.14
//!   LSB of a feature at `iemgmax = 1` and 1.25 LSB at `iemgmax = −0.8` (paper parameters).
//!   Measured against the f32 chain (`chain_tests`): at most 1, 1 and 2 LSB for `iemgmax` =
//!   1, 0 and −0.8 on synthetic EMG and random signals.
//! - **Eq. 23 + 25 as one multiply**: `x = min((iemg_nm + 1)·2/(1 + iemgmax) − 1, 1)` equals
//!   Eq. 25 (the linear branch reaches 1 exactly at `iemg_nm = iemgmax`), and
//!   `(iemg_nm + 1) = 2·iemg/(emgmax·TEMG)` is linear in the sum, so per channel
//!   `x = clamp(sum·m − 1, −1, 1)` with `m` precomputed as a `u32` mantissa and a shift
//!   ([`Multiplier`]). The firmware's form of that multiply and clamp is a
//!   [`ClampedMultiplier`] per channel ([`FeatureScaler`]): the same values for every sum,
//!   without a 64-bit shift.
//! - **Default `iemgmax` = 1.0** ([`DEFAULT_IEMGMAX`]): Eq. 25 is then the identity
//!   (`x = iemg_nm`), the neutral choice before a user has been calibrated ([`Calibrator`]).
//! - **Calibration** uses the f32 reference chain and clamps into
//!   `[`[`IEMGMAX_FLOOR`]`, 1]`: see [`Calibrator`].

mod calibrate;
mod extractor;
mod highpass;
mod iemg;
pub mod schedule;

#[cfg(test)]
mod chain_tests;

use crate::units::MilliHertz;
pub use calibrate::{CalibrationError, CalibrationStatistic, Calibrator, IEMGMAX_FLOOR};
pub use extractor::{FeatureExtractor, FeatureExtractorF32, PerChannel};
pub use highpass::{
    FILTERED_FRAC_BITS, FILTERED_MAX, HP_COEFF_FRAC_BITS, Highpass, HighpassCoeffsF32, HighpassF32,
    HighpassQ30, MAX_RATE_PER_CUTOFF,
};
pub use iemg::{
    ClampedMultiplier, FeatureScaler, FrameScaler, IEMG_FRAC_BITS, IemgWindow, IemgWindowF32,
    Multiplier, iemg_add_f32, iemg_sum_f32, iemg_term, iemg_term_of_magnitude, normalise_f32,
    scale_f32,
};

pub use schedule::{ScheduleError, TickSchedule, sample_time_us, tick_sample_index};

/// Compile-time maximum of EMG channels (a model uses 1–8).
pub const MAX_CHANNELS: usize = 8;

/// Feature parameters of a model (docs/method.md §6.4): stored with its weights.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FeatureParams {
    /// Sampling rate (2667.683 Hz in the paper).
    pub rate: MilliHertz,
    /// Samples per iEMG window (TEMG).
    pub temg: u16,
    /// EMG channels in use, 1..=MAX_CHANNELS.
    pub channels: u8,
    /// Software high-pass cut-off in Hz (50 in the paper); 0 disables the filter.
    pub highpass_hz: u16,
    /// Full-scale |emg| in ADC counts (8192 for the 14-bit ADC).
    pub emgmax: u16,
    /// Per-channel calibration maximum in normalised units (Eq. 25); entries past
    /// `channels` are 0.
    pub iemgmax: [f32; MAX_CHANNELS],
}

/// Largest valid TEMG (see the module docs).
pub const TEMG_MAX: u16 = 64;
/// The paper's sampling rate, 2667.683 Hz (Table 1d).
pub const PAPER_RATE: MilliHertz = MilliHertz::new(2_667_683);
/// The paper's iEMG window (Table 1c).
pub const PAPER_TEMG: u16 = 5;
/// The paper's software high-pass cut-off (Table 1d).
pub const PAPER_HIGHPASS_HZ: u16 = 50;
/// Full scale of the paper's 14-bit ADC in counts.
pub const PAPER_EMGMAX: u16 = 8192;
/// `iemgmax` of an uncalibrated channel: 1.0 makes Eq. 25 the identity.
pub const DEFAULT_IEMGMAX: f32 = 1.0;

/// Why a [`FeatureParams`] was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FeatureParamsError {
    /// `rate` is 0.
    ZeroRate,
    /// `temg` is outside 1..=[`TEMG_MAX`].
    TemgOutOfRange {
        /// The TEMG given, in samples.
        temg: u16,
    },
    /// `channels` is outside 1..=[`MAX_CHANNELS`].
    ChannelsOutOfRange {
        /// The channel count given.
        channels: u8,
    },
    /// `emgmax` is 0.
    ZeroEmgmax,
    /// A used channel's `iemgmax` is not finite or not in (-1, 1].
    IemgmaxOutOfRange {
        /// The channel, 0-based.
        channel: u8,
    },
    /// An unused channel's `iemgmax` is not exactly +0.0 (so a model file has one encoding).
    UnusedIemgmaxNotZero {
        /// The channel, 0-based, at or past `channels`.
        channel: u8,
    },
    /// The high-pass cut-off is at or above Nyquist (rate / 2).
    HighpassNotBelowNyquist {
        /// The cut-off given, Hz.
        highpass_hz: u16,
    },
    /// The high-pass cut-off is below Nyquist but above a quarter of the rate.
    HighpassAboveQuarterRate {
        /// The cut-off given, Hz.
        highpass_hz: u16,
    },
    /// The high-pass cut-off is below rate / [`MAX_RATE_PER_CUTOFF`].
    HighpassTooLow {
        /// The cut-off given, Hz.
        highpass_hz: u16,
    },
}

impl core::fmt::Display for FeatureParamsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::ZeroRate => write!(f, "sampling rate is 0"),
            Self::TemgOutOfRange { temg } => write!(f, "TEMG {temg} is outside 1..={TEMG_MAX}"),
            Self::ChannelsOutOfRange { channels } => {
                write!(f, "{channels} channels is outside 1..={MAX_CHANNELS}")
            }
            Self::ZeroEmgmax => write!(f, "emgmax is 0"),
            Self::IemgmaxOutOfRange { channel } => {
                write!(
                    f,
                    "iemgmax of channel {channel} is not finite or not in (-1, 1]"
                )
            }
            Self::UnusedIemgmaxNotZero { channel } => {
                write!(f, "iemgmax of unused channel {channel} is not 0")
            }
            Self::HighpassNotBelowNyquist { highpass_hz } => {
                write!(f, "high-pass cut-off {highpass_hz} Hz is not below Nyquist")
            }
            Self::HighpassAboveQuarterRate { highpass_hz } => {
                write!(
                    f,
                    "high-pass cut-off {highpass_hz} Hz is above a quarter of the rate"
                )
            }
            Self::HighpassTooLow { highpass_hz } => write!(
                f,
                "high-pass cut-off {highpass_hz} Hz is below rate/{MAX_RATE_PER_CUTOFF}"
            ),
        }
    }
}

impl core::error::Error for FeatureParamsError {}

impl FeatureParams {
    /// The paper's parameters (2667.683 Hz, TEMG 5, 50 Hz high-pass, emgmax 8192) for
    /// `channels` channels, each uncalibrated ([`DEFAULT_IEMGMAX`]). Not validated: a
    /// `channels` outside 1..=[`MAX_CHANNELS`] is reported by [`FeatureParams::validate`].
    pub fn paper_default(channels: u8) -> FeatureParams {
        let mut iemgmax = [0.0; MAX_CHANNELS];
        for value in iemgmax.iter_mut().take(usize::from(channels)) {
            *value = DEFAULT_IEMGMAX;
        }
        FeatureParams {
            rate: PAPER_RATE,
            temg: PAPER_TEMG,
            channels,
            highpass_hz: PAPER_HIGHPASS_HZ,
            emgmax: PAPER_EMGMAX,
            iemgmax,
        }
    }

    /// Checks every field (rules on [`FeatureParamsError`]); the first failure is returned.
    pub fn validate(&self) -> Result<(), FeatureParamsError> {
        if self.rate.get() == 0 {
            return Err(FeatureParamsError::ZeroRate);
        }
        if self.temg == 0 || self.temg > TEMG_MAX {
            return Err(FeatureParamsError::TemgOutOfRange { temg: self.temg });
        }
        if self.channels == 0 || usize::from(self.channels) > MAX_CHANNELS {
            return Err(FeatureParamsError::ChannelsOutOfRange {
                channels: self.channels,
            });
        }
        if self.emgmax == 0 {
            return Err(FeatureParamsError::ZeroEmgmax);
        }
        for (index, &value) in self.iemgmax.iter().enumerate() {
            // index < MAX_CHANNELS = 8: fits u8.
            let channel = index as u8;
            if channel < self.channels {
                if !(value.is_finite() && value > -1.0 && value <= 1.0) {
                    return Err(FeatureParamsError::IemgmaxOutOfRange { channel });
                }
            } else if value != 0.0 || value.is_sign_negative() {
                return Err(FeatureParamsError::UnusedIemgmaxNotZero { channel });
            }
        }
        highpass::check_cutoff(self.rate, self.highpass_hz)
    }

    /// Number of channels in use as an index bound, never above [`MAX_CHANNELS`].
    pub fn used_channels(&self) -> usize {
        usize::from(self.channels).min(MAX_CHANNELS)
    }
}

#[cfg(test)]
mod params_tests {
    use super::*;

    #[test]
    fn paper_default_is_valid_for_every_channel_count() {
        for channels in 1..=MAX_CHANNELS as u8 {
            let params = FeatureParams::paper_default(channels);
            assert_eq!(params.validate(), Ok(()));
            assert_eq!(params.rate, MilliHertz::new(2_667_683));
            assert_eq!(params.temg, 5);
            assert_eq!(params.highpass_hz, 50);
            assert_eq!(params.emgmax, 8192);
            let used = usize::from(channels);
            assert!(params.iemgmax[..used].iter().all(|&v| v == 1.0));
            assert!(params.iemgmax[used..].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn each_rule_is_reported_precisely() {
        let ok = FeatureParams::paper_default(3);
        let check = |edit: fn(&mut FeatureParams), expected: FeatureParamsError| {
            let mut params = ok;
            edit(&mut params);
            assert_eq!(params.validate(), Err(expected), "{params:?}");
        };
        check(
            |p| p.rate = MilliHertz::new(0),
            FeatureParamsError::ZeroRate,
        );
        check(
            |p| p.temg = 0,
            FeatureParamsError::TemgOutOfRange { temg: 0 },
        );
        check(
            |p| p.temg = 65,
            FeatureParamsError::TemgOutOfRange { temg: 65 },
        );
        check(
            |p| p.channels = 0,
            FeatureParamsError::ChannelsOutOfRange { channels: 0 },
        );
        check(
            |p| p.channels = 9,
            FeatureParamsError::ChannelsOutOfRange { channels: 9 },
        );
        check(|p| p.emgmax = 0, FeatureParamsError::ZeroEmgmax);
        check(
            |p| p.iemgmax[1] = -1.0,
            FeatureParamsError::IemgmaxOutOfRange { channel: 1 },
        );
        check(
            |p| p.iemgmax[2] = 1.0001,
            FeatureParamsError::IemgmaxOutOfRange { channel: 2 },
        );
        check(
            |p| p.iemgmax[0] = f32::NAN,
            FeatureParamsError::IemgmaxOutOfRange { channel: 0 },
        );
        check(
            |p| p.iemgmax[0] = f32::INFINITY,
            FeatureParamsError::IemgmaxOutOfRange { channel: 0 },
        );
        check(
            |p| p.iemgmax[3] = 0.5,
            FeatureParamsError::UnusedIemgmaxNotZero { channel: 3 },
        );
        check(
            |p| p.iemgmax[7] = -0.0,
            FeatureParamsError::UnusedIemgmaxNotZero { channel: 7 },
        );
        // Nyquist of 2667.683 Hz is 1333.8415 Hz.
        check(
            |p| p.highpass_hz = 1334,
            FeatureParamsError::HighpassNotBelowNyquist { highpass_hz: 1334 },
        );
        check(
            |p| p.highpass_hz = 1333,
            FeatureParamsError::HighpassAboveQuarterRate { highpass_hz: 1333 },
        );
        check(
            |p| p.highpass_hz = 2,
            FeatureParamsError::HighpassTooLow { highpass_hz: 2 },
        );
    }

    #[test]
    fn boundaries_that_are_valid() {
        let mut params = FeatureParams::paper_default(2);
        params.iemgmax[0] = 1.0;
        params.iemgmax[1] = -0.999_999;
        params.temg = 64;
        params.highpass_hz = 666; // 2667.683 / 4 = 666.92
        assert_eq!(params.validate(), Ok(()));
        params.highpass_hz = 3; // 2667.683 / 3 < 1000
        assert_eq!(params.validate(), Ok(()));
        params.highpass_hz = 0;
        assert_eq!(params.validate(), Ok(()));
        // 200 Hz armband, 50 Hz high-pass (a quarter of the rate).
        params.rate = MilliHertz::new(200_000);
        params.highpass_hz = 50;
        assert_eq!(params.validate(), Ok(()));
        params.highpass_hz = 51;
        assert_eq!(
            params.validate(),
            Err(FeatureParamsError::HighpassAboveQuarterRate { highpass_hz: 51 })
        );
        params.highpass_hz = 100;
        assert_eq!(
            params.validate(),
            Err(FeatureParamsError::HighpassNotBelowNyquist { highpass_hz: 100 })
        );
    }
}
