//! Calibration of `iemgmax` (Eq. 25): "the maximum value for each channel" of `iemg_nm` over
//! a user's recording.

use super::extractor::FeatureExtractorF32;
use super::{FeatureParams, FeatureParamsError, MAX_CHANNELS};

/// Smallest calibrated `iemgmax`. Eq. 25's gain `2/(1 + iemgmax)` is unbounded as
/// `iemgmax → -1` (a silent or disconnected channel); at -0.999 it is capped at 2000, where
/// a mean |emg| of 0.05 % of full scale (4 counts on the 14-bit ADC) already saturates.
pub const IEMGMAX_FLOOR: f32 = -0.999;

/// Why a calibration produced nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CalibrationError {
    /// No complete frame was pushed.
    NoFrames,
}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NoFrames => write!(f, "the calibration recording holds no complete iEMG frame"),
        }
    }
}

impl core::error::Error for CalibrationError {}

/// Which statistic of a channel's `iemg_nm` frames becomes its `iemgmax` (docs/method.md §6.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CalibrationStatistic {
    /// The loudest single frame: Eq. 25's "maximum value for each channel", literally.
    Max,
    /// The frame value that `per_mille` thousandths of the frames do not exceed (a robust
    /// maximum: one loud outlier frame no longer sets the gain).
    Percentile {
        /// The share of frames at or below the result, in thousandths: `1..=1000`
        /// ([`CalibrationStatistic::is_valid`]).
        per_mille: u16,
    },
}

impl CalibrationStatistic {
    /// Ok unless a percentile is outside `1..=1000` ‰.
    pub const fn is_valid(self) -> bool {
        match self {
            CalibrationStatistic::Max => true,
            CalibrationStatistic::Percentile { per_mille } => per_mille >= 1 && per_mille <= 1000,
        }
    }
}

/// Histogram bins of [`CalibrationStatistic::Percentile`] over `iemg_nm ∈ [-1, 1]`: a bin
/// is 2/1024 ≈ 0.002 wide, a tenth of the smallest feature step that matters (the
/// synthetic participants' grasp/open contrast is 0.2–0.5).
const BINS: usize = 1024;

/// Streaming calibration: push raw samples (through the f32 reference chain, the
/// trainer's arithmetic) or ready `iemg_nm` frames, then [`Calibrator::finish`].
///
/// **Decision:** the result per channel is the [`CalibrationStatistic`] of its `iemg_nm`
/// frames (by default the maximum) clamped into `[IEMGMAX_FLOOR, 1]`: above 1 (possible
/// through filter overshoot) Eq. 25 could never saturate a frame of the valid range, and
/// see [`IEMGMAX_FLOOR`] for the floor. Non-finite `iemg_nm` values are ignored. A
/// percentile is read from a 1024-bin histogram per channel (the upper edge of the bin
/// that reaches it, never above the maximum), so it needs no allocation.
#[derive(Clone, Debug)]
pub struct Calibrator {
    params: FeatureParams,
    statistic: CalibrationStatistic,
    chain: FeatureExtractorF32,
    max_nm: [f32; MAX_CHANNELS],
    counts: [u32; MAX_CHANNELS],
    histogram: [[u32; BINS]; MAX_CHANNELS],
    frames: u32,
}

impl Calibrator {
    /// Calibrates for `params` (its own `iemgmax` is ignored and replaced).
    pub fn new(params: &FeatureParams) -> Result<Self, FeatureParamsError> {
        Self::with_statistic(params, CalibrationStatistic::Max)
    }

    /// [`Calibrator::new`] with another statistic (an invalid percentile is clamped into
    /// `1..=1000` ‰).
    pub fn with_statistic(
        params: &FeatureParams,
        statistic: CalibrationStatistic,
    ) -> Result<Self, FeatureParamsError> {
        let statistic = match statistic {
            CalibrationStatistic::Percentile { per_mille } => CalibrationStatistic::Percentile {
                per_mille: per_mille.clamp(1, 1000),
            },
            max => max,
        };
        Ok(Calibrator {
            params: *params,
            statistic,
            chain: FeatureExtractorF32::new(params)?,
            max_nm: [f32::NEG_INFINITY; MAX_CHANNELS],
            counts: [0; MAX_CHANNELS],
            histogram: [[0; BINS]; MAX_CHANNELS],
            frames: 0,
        })
    }

    /// One raw sample per channel, ADC counts.
    pub fn push_sample(&mut self, sample: &[i16]) {
        let mut nm = [0.0; MAX_CHANNELS];
        let channels = self.params.used_channels();
        if self.chain.push_counts(sample).is_some() {
            nm[..channels].copy_from_slice(self.chain.latest_iemg_nm());
            self.push_iemg_nm(&nm[..channels]);
        }
    }

    /// One frame of `iemg_nm` (Eq. 23), one per channel; extra entries are ignored.
    pub fn push_iemg_nm(&mut self, iemg_nm: &[f32]) {
        let channels = self.params.used_channels();
        for (ch, &value) in iemg_nm.iter().enumerate().take(channels) {
            // NaN and infinities are skipped.
            if !value.is_finite() {
                continue;
            }
            self.max_nm[ch] = self.max_nm[ch].max(value);
            self.counts[ch] = self.counts[ch].saturating_add(1);
            self.histogram[ch][bin(value)] += 1;
        }
        self.frames = self.frames.saturating_add(1);
    }

    /// The statistic this calibrator computes.
    pub fn statistic(&self) -> CalibrationStatistic {
        self.statistic
    }

    /// Channel `ch`'s statistic before clamping (-inf without finite frames).
    fn statistic_of(&self, ch: usize) -> f32 {
        let max = self.max_nm[ch];
        let CalibrationStatistic::Percentile { per_mille } = self.statistic else {
            return max;
        };
        // The smallest rank r with r ≥ per_mille/1000 · n (at least 1).
        let n = u64::from(self.counts[ch]);
        let rank = (n * u64::from(per_mille)).div_ceil(1000).max(1);
        let mut seen = 0u64;
        for (i, &count) in self.histogram[ch].iter().enumerate() {
            seen += u64::from(count);
            if seen >= rank {
                return upper_edge(i).min(max);
            }
        }
        max
    }

    /// Frames seen so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The calibrated parameters: `params` with `iemgmax` set per channel.
    pub fn finish(self) -> Result<FeatureParams, CalibrationError> {
        if self.frames == 0 {
            return Err(CalibrationError::NoFrames);
        }
        let mut params = self.params;
        let channels = params.used_channels();
        for (ch, value) in params.iemgmax.iter_mut().enumerate() {
            *value = if ch < channels {
                // A channel with only non-finite frames stays at -inf and takes the floor.
                self.statistic_of(ch).clamp(IEMGMAX_FLOOR, 1.0)
            } else {
                0.0
            };
        }
        Ok(params)
    }
}

/// The histogram bin of a finite `iemg_nm` (values beyond ±1 go to the end bins).
fn bin(value: f32) -> usize {
    let scaled = (value + 1.0) * (BINS as f32 / 2.0);
    if scaled <= 0.0 {
        0
    } else {
        (scaled as usize).min(BINS - 1)
    }
}

/// The upper edge of bin `i` in `iemg_nm`.
fn upper_edge(i: usize) -> f32 {
    (i + 1) as f32 * (2.0 / BINS as f32) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maximum_per_channel_clamped() {
        let params = FeatureParams::paper_default(3);
        let mut cal = Calibrator::new(&params).unwrap();
        assert_eq!(cal.clone().finish(), Err(CalibrationError::NoFrames));
        cal.push_iemg_nm(&[-0.9, -1.0, 0.2]);
        cal.push_iemg_nm(&[-0.7, -1.0, 1.7]);
        cal.push_iemg_nm(&[-0.8, f32::NAN, f32::INFINITY]);
        assert_eq!(cal.frames(), 3);
        let out = cal.finish().unwrap();
        assert_eq!(&out.iemgmax[..3], &[-0.7, IEMGMAX_FLOOR, 1.0]);
        assert!(out.iemgmax[3..].iter().all(|&v| v == 0.0));
        assert_eq!(out.validate(), Ok(()));
        assert_eq!(
            FeatureParams {
                iemgmax: params.iemgmax,
                ..out
            },
            params
        );
    }

    #[test]
    fn percentile_ignores_the_loudest_frames() {
        let params = FeatureParams::paper_default(1);
        let stat = CalibrationStatistic::Percentile { per_mille: 900 };
        let mut cal = Calibrator::with_statistic(&params, stat).unwrap();
        assert_eq!(cal.statistic(), stat);
        // 100 frames at -0.8 + k/100 (k = 0..99): the 90th is -0.8 + 0.89 = 0.09; one
        // outlier at 0.9 would be the maximum.
        for k in 0..100 {
            cal.push_iemg_nm(&[-0.8 + k as f32 / 100.0]);
        }
        cal.push_iemg_nm(&[0.9]);
        let out = cal.clone().finish().unwrap();
        // Rank ceil(0.9 · 101) = 91: the frame -0.8 + 0.90 = 0.10, to the bin's width.
        assert!(
            (out.iemgmax[0] - 0.10).abs() <= 2.0 / BINS as f32,
            "{}",
            out.iemgmax[0]
        );
        // 1000 ‰ is the maximum; a percentile never exceeds it.
        let max = CalibrationStatistic::Percentile { per_mille: 1000 };
        let mut cal_max = Calibrator::with_statistic(&params, max).unwrap();
        for v in [-0.5, -0.25, 0.3] {
            cal_max.push_iemg_nm(&[v]);
        }
        assert_eq!(cal_max.finish().unwrap().iemgmax[0], 0.3);
        assert!(!CalibrationStatistic::Percentile { per_mille: 0 }.is_valid());
        assert!(CalibrationStatistic::Max.is_valid());
        assert_eq!((bin(-7.0), bin(7.0), bin(-1.0)), (0, BINS - 1, 0));
    }

    #[test]
    fn from_samples_finds_the_loudest_frame() {
        let mut params = FeatureParams::paper_default(2);
        params.highpass_hz = 0;
        let mut cal = Calibrator::new(&params).unwrap();
        // Channel 0: 5 quiet frames then one frame of |x| = 2048 (nm = 2·2048·5/40960 - 1);
        // channel 1: constant |x| = 100.
        for n in 0..30 {
            let loud = n >= 25;
            let sign = if n % 2 == 0 { 1 } else { -1 };
            cal.push_sample(&[sign * if loud { 2048 } else { 10 }, sign * 100]);
        }
        assert_eq!(cal.frames(), 6);
        let out = cal.finish().unwrap();
        assert_eq!(out.iemgmax[0], -0.5);
        assert!((out.iemgmax[1] - (2.0 * 500.0 / 40960.0 - 1.0)).abs() < 1e-6);
    }
}
