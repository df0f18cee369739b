//! iEMG (Eq. 21–22), normalisation (Eq. 23) and scaling (Eq. 25): the window sum stage and
//! the per-frame arithmetic, fixed point and f32. Formats: module docs of [`crate::emg`].

use super::highpass::FILTERED_FRAC_BITS;
use super::{FeatureParams, MAX_CHANNELS};
use crate::fixed::ACT_ONE;

/// Fractional bits of an iEMG window sum (`u32`, ADC counts).
pub const IEMG_FRAC_BITS: u32 = 4;

/// One sample's contribution to the fixed-point iEMG: `|y|` of a Q12 filtered sample,
/// rounded to Q4. At most 2²¹ + 1 for any filtered sample (|y| ≤ 2²⁹).
#[inline]
pub fn iemg_term(filtered_q12: i32) -> u32 {
    iemg_term_of_magnitude(filtered_q12.unsigned_abs())
}

/// [`iemg_term`] from `|y|` (Q12), for a caller that has the magnitude already.
#[inline]
pub fn iemg_term_of_magnitude(magnitude_q12: u32) -> u32 {
    const DROP: u32 = FILTERED_FRAC_BITS - IEMG_FRAC_BITS;
    // |y| ≤ 2³¹ even for i32::MIN, so the rounding add cannot overflow u32.
    (magnitude_q12 + (1 << (DROP - 1))) >> DROP
}

/// Eq. 21 step in f32: the running sum plus `|y|`.
#[inline]
pub fn iemg_add_f32(sum: f32, filtered: f32) -> f32 {
    sum + libm::fabsf(filtered)
}

/// Eq. 21 in f32 over one window of filtered samples, summed in order (so it equals the
/// streaming [`IemgWindowF32`] bit for bit).
pub fn iemg_sum_f32(window: &[f32]) -> f32 {
    window.iter().fold(0.0, |sum, &y| iemg_add_f32(sum, y))
}

/// Eq. 23 in f32: `2·iemg / (emgmax·temg) - 1`.
#[inline]
pub fn normalise_f32(iemg: f32, emgmax: f32, temg: f32) -> f32 {
    2.0 * iemg / (emgmax * temg) - 1.0
}

/// Eq. 25 in f32: `1` if `iemg_nm > iemgmax`, else `(iemg_nm + 1)·2/(1 + iemgmax) - 1`.
#[inline]
pub fn scale_f32(iemg_nm: f32, iemgmax: f32) -> f32 {
    if iemg_nm > iemgmax {
        1.0
    } else {
        (iemg_nm + 1.0) * 2.0 / (1.0 + iemgmax) - 1.0
    }
}

/// Fixed-point window sum of one channel: every `temg`-th push returns the sum (Q4 counts)
/// of the last `temg` terms and starts the next window (non-overlapping).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IemgWindow {
    temg: u16,
    count: u16,
    sum: u32,
}

impl IemgWindow {
    /// A window of `temg` samples (0 is treated as 1 so that no input can stall it).
    pub const fn new(temg: u16) -> Self {
        IemgWindow {
            temg: if temg == 0 { 1 } else { temg },
            count: 0,
            sum: 0,
        }
    }

    /// Adds one Q12 filtered sample; `Some(sum)` when the window is complete.
    #[inline]
    pub fn push(&mut self, filtered_q12: i32) -> Option<u32> {
        // Saturating only matters past 2047 samples per window; validate allows 64.
        self.sum = self.sum.saturating_add(iemg_term(filtered_q12));
        self.count += 1;
        if self.count < self.temg {
            return None;
        }
        let sum = self.sum;
        self.sum = 0;
        self.count = 0;
        Some(sum)
    }
}

/// f32 window sum of one channel (the reference of [`IemgWindow`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IemgWindowF32 {
    temg: u16,
    count: u16,
    sum: f32,
}

impl IemgWindowF32 {
    /// A window of `temg` samples (0 is treated as 1).
    pub const fn new(temg: u16) -> Self {
        IemgWindowF32 {
            temg: if temg == 0 { 1 } else { temg },
            count: 0,
            sum: 0.0,
        }
    }

    /// Adds one filtered sample; `Some(sum)` when the window is complete.
    #[inline]
    pub fn push(&mut self, filtered: f32) -> Option<f32> {
        self.sum = iemg_add_f32(self.sum, filtered);
        self.count += 1;
        if self.count < self.temg {
            return None;
        }
        let sum = self.sum;
        self.sum = 0.0;
        self.count = 0;
        Some(sum)
    }
}

/// A positive real multiplier as `mul · 2^-shift`: `apply(s) = round(s · mul / 2^shift)`.
/// `mul` is normalised into `[2³¹, 2³²)` when the shift range allows, so the relative
/// rounding of the multiplier is below 2⁻³¹.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Multiplier {
    /// The mantissa; 0 for a zero multiplier.
    pub mul: u32,
    /// The power of two `mul` is divided by: `0..=48` from [`Multiplier::from_f64`]
    /// ([`Multiplier::apply`] takes up to 63).
    pub shift: u8,
}

impl Multiplier {
    /// Largest shift used; with it the smallest multiplier represented is 2⁻⁴⁸.
    const MAX_SHIFT: u8 = 48;

    /// Zero for a non-positive or NaN `m`; `u32::MAX` with shift 0 (saturating every
    /// non-zero input) when `m ≥ 2³²`.
    pub fn from_f64(m: f64) -> Multiplier {
        // NaN is neither > 0 nor finite-positive: it lands here too.
        if m.is_nan() || m <= 0.0 {
            return Multiplier { mul: 0, shift: 0 };
        }
        let mut shift = Self::MAX_SHIFT;
        loop {
            let scaled = libm::round(libm::ldexp(m, i32::from(shift)));
            if scaled < 4_294_967_296.0 {
                // In range by the test just made.
                return Multiplier {
                    mul: scaled as u32,
                    shift,
                };
            }
            if shift == 0 {
                return Multiplier {
                    mul: u32::MAX,
                    shift: 0,
                };
            }
            shift -= 1;
        }
    }

    /// `round(s · mul / 2^shift)` in `u64`: `s · mul < 2⁶⁴`, the rounding add saturates.
    #[inline]
    pub fn apply(self, s: u32) -> u64 {
        let half = (1u64 << self.shift) >> 1;
        (u64::from(s) * u64::from(self.mul)).saturating_add(half) >> self.shift
    }
}

impl Multiplier {
    /// `min(self.apply(s), limit)` for every `s`, precomputed ([`ClampedMultiplier`]).
    pub fn clamped(self, limit: u16) -> ClampedMultiplier {
        ClampedMultiplier::new(self, limit)
    }
}

/// `min(m.apply(s), limit)` of a [`Multiplier`] `m`, the same value for every `u32` sum, in a
/// form for a 32-bit core: one 32×64-bit multiply-add, the high word and a constant shift,
/// instead of a saturating add and a variable 64-bit shift.
///
/// `apply(s) = floor(P / 2^shift)` with `P = s·mul + 2^(shift−1)` (saturated at 2⁶⁴ − 1) is
/// non-decreasing in `s`. Up to `last_exact`, the largest `s` with `P < 2⁶⁴` and
/// `apply(s) < limit`, it is the high word of `s·wide + add` shifted right by `high_shift`:
/// for `shift ≥ 32`, `wide = mul`, `add = 2^(shift−1)`, `high_shift = shift − 32` (a floor of
/// a floor); for `shift < 32`, `wide = mul·2^(32−shift)`, `add = 2^(shift−1)·2^(32−shift)`,
/// `high_shift = 0` (`P` scaled up to 32 fractional bits; `P·2^(32−shift) < limit·2³²`, no
/// overflow). Past `last_exact` every result is the same: `limit` if the clamp is reached
/// before `P` saturates, else the saturated value (which, `apply` being non-decreasing, is
/// then below `limit` for every `s`): in both cases `min(apply(u32::MAX), limit)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ClampedMultiplier {
    wide: u64,
    add: u64,
    last_exact: u32,
    high_shift: u8,
    beyond: u16,
}

impl ClampedMultiplier {
    fn new(m: Multiplier, limit: u16) -> ClampedMultiplier {
        if limit == 0 {
            // Every result is 0: the exact path with a zero multiplier gives it.
            return ClampedMultiplier {
                wide: 0,
                add: 0,
                last_exact: u32::MAX,
                high_shift: 0,
                beyond: 0,
            };
        }
        let shift = u32::from(m.shift);
        let half = (1u64 << shift) >> 1;
        let (wide, add, high_shift) = if shift >= 32 {
            // shift ≤ 63: high_shift fits u8.
            (u64::from(m.mul), half, (shift - 32) as u8)
        } else {
            (u64::from(m.mul) << (32 - shift), half << (32 - shift), 0)
        };
        let limit_u64 = u64::from(limit);
        let exact = |s: u32| {
            u64::from(s)
                .checked_mul(u64::from(m.mul))
                .and_then(|p| p.checked_add(half))
                .is_some()
                && m.apply(s) < limit_u64
        };
        // `exact` holds for 0 (apply(0) = half >> shift = 0 < limit) and then for a prefix of
        // the sums (apply is non-decreasing): bisect for its end.
        let last_exact = if exact(u32::MAX) {
            u32::MAX
        } else {
            let (mut lo, mut hi) = (0u32, u32::MAX);
            // Invariant: exact(lo), !exact(hi).
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if exact(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        ClampedMultiplier {
            wide,
            add,
            last_exact,
            high_shift,
            // ≤ limit after the min: fits u16.
            beyond: m.apply(u32::MAX).min(limit_u64) as u16,
        }
    }

    /// `min(m.apply(sum), limit)`.
    #[inline]
    pub fn apply(&self, sum: u32) -> u32 {
        if sum > self.last_exact {
            return u32::from(self.beyond);
        }
        // No overflow for sum ≤ last_exact (type docs); the high word, truncation intended.
        let scaled = u64::from(sum) * self.wide + self.add;
        ((scaled >> 32) as u32) >> self.high_shift
    }
}

/// Eq. 25 after Eq. 23 per channel, as [`FrameScaler::feature`] computes it, with
/// [`ClampedMultiplier`]s: the control tick's frame scaling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeatureScaler {
    scale: [ClampedMultiplier; MAX_CHANNELS],
}

impl FeatureScaler {
    /// `scaler`'s per-channel Eq. 25 multipliers, each as a [`ClampedMultiplier`] with the
    /// clamp at `x = 1`.
    pub fn new(scaler: &FrameScaler) -> FeatureScaler {
        FeatureScaler {
            // 2·ACT_ONE = 32768 fits u16.
            scale: scaler.scale.map(|m| m.clamped(2 * ACT_ONE as u16)),
        }
    }

    /// [`FrameScaler::feature`] of the same parameters, for every channel and sum.
    #[inline]
    pub fn feature(&self, channel: usize, sum_q4: u32) -> i16 {
        let Some(m) = self.scale.get(channel) else {
            return -ACT_ONE;
        };
        // ≤ 32768: the result is in [-16384, 16384].
        (m.apply(sum_q4) as i32 - i32::from(ACT_ONE)) as i16
    }
}

/// The per-frame fixed-point arithmetic of Eq. 23 and 25, precomputed per channel from a
/// [`FeatureParams`]. Input: window sums in Q4 counts; output: Q2.14.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameScaler {
    /// `(iemg_nm + 1)` in Q14 per unit of sum.
    nm: Multiplier,
    /// `(x + 1)` in Q14 per unit of sum, per channel (0 for unused channels).
    scale: [Multiplier; MAX_CHANNELS],
}

impl FrameScaler {
    /// From `params` (expected validated; any value still gives defined, saturating
    /// output).
    pub fn new(params: &FeatureParams) -> FrameScaler {
        let one = f64::from(ACT_ONE);
        let sum_unit = f64::from(1u32 << IEMG_FRAC_BITS);
        let full = f64::from(params.emgmax) * f64::from(params.temg) * sum_unit;
        // iemg_nm + 1 = 2·iemg/(emgmax·TEMG).
        let nm = Multiplier::from_f64(2.0 * one / full);
        let mut scale = [Multiplier { mul: 0, shift: 0 }; MAX_CHANNELS];
        for (m, &iemgmax) in scale
            .iter_mut()
            .zip(params.iemgmax.iter())
            .take(params.used_channels())
        {
            // x + 1 = (iemg_nm + 1)·2/(1 + iemgmax) = 4·iemg / (emgmax·TEMG·(1 + iemgmax)).
            *m = Multiplier::from_f64(4.0 * one / (full * (1.0 + f64::from(iemgmax))));
        }
        FrameScaler { nm, scale }
    }

    /// Eq. 23: `iemg_nm` in Q2.14, saturated to the `i16` range (filter overshoot can push it
    /// above 1).
    #[inline]
    pub fn iemg_nm(&self, sum_q4: u32) -> i16 {
        let plus_one = self.nm.apply(sum_q4).min(i16::MAX as u64 + ACT_ONE as u64);
        // ≤ 49151 after the min: the subtraction lands in i16.
        (plus_one as i32 - i32::from(ACT_ONE)) as i16
    }

    /// Eq. 25 after Eq. 23: the feature `x` of `channel` in Q2.14, in `[-16384, 16384]`.
    /// An unused or out-of-range channel gives -1.
    #[inline]
    pub fn feature(&self, channel: usize, sum_q4: u32) -> i16 {
        let Some(m) = self.scale.get(channel) else {
            return -ACT_ONE;
        };
        let plus_one = m.apply(sum_q4).min(2 * ACT_ONE as u64);
        // ≤ 32768 after the min: the result is in [-16384, 16384].
        (plus_one as i32 - i32::from(ACT_ONE)) as i16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_rounds_q12_to_q4() {
        assert_eq!(iemg_term(0), 0);
        assert_eq!(iemg_term(127), 0);
        assert_eq!(iemg_term(128), 1);
        assert_eq!(iemg_term(-128), 1);
        assert_eq!(iemg_term(4096), 16);
        assert_eq!(iemg_term(-4096 * 8191), 16 * 8191);
        assert_eq!(iemg_term(i32::MIN), 1 << 23);
    }

    #[test]
    fn windows_are_exactly_temg_samples_and_do_not_overlap() {
        let mut w = IemgWindow::new(5);
        let mut wf = IemgWindowF32::new(5);
        let mut sums = [0u32; 3];
        let mut sums_f = [0f32; 3];
        let mut k = 0;
        for n in 0..15i32 {
            let y = (n + 1) * if n % 2 == 0 { 4096 } else { -4096 };
            let out = w.push(y);
            let out_f = wf.push(y as f32 / 4096.0);
            assert_eq!(out.is_some(), n % 5 == 4);
            assert_eq!(out_f.is_some(), n % 5 == 4);
            if let (Some(s), Some(sf)) = (out, out_f) {
                sums[k] = s;
                sums_f[k] = sf;
                k += 1;
            }
        }
        // 1+..+5, 6+..+10, 11+..+15, in Q4.
        assert_eq!(sums, [15 * 16, 40 * 16, 65 * 16]);
        assert_eq!(sums_f, [15.0, 40.0, 65.0]);
        assert_eq!(iemg_sum_f32(&[1.0, -2.0, 3.0, -4.0, 5.0]), 15.0);
        let mut one = IemgWindow::new(0);
        assert_eq!(one.push(4096), Some(16));
    }

    #[test]
    fn f32_formulas_are_eq_23_and_25() {
        assert_eq!(normalise_f32(0.0, 8192.0, 5.0), -1.0);
        assert_eq!(normalise_f32(8192.0 * 5.0, 8192.0, 5.0), 1.0);
        assert_eq!(normalise_f32(8192.0 * 2.5, 8192.0, 5.0), 0.0);
        assert_eq!(scale_f32(0.5, 0.25), 1.0);
        assert_eq!(scale_f32(0.25, 0.25), 1.0);
        assert_eq!(scale_f32(-1.0, 0.25), -1.0);
        assert_eq!(scale_f32(-0.375, 0.25), 0.0);
        // iemgmax = 1 is the identity.
        for nm in [-1.0f32, -0.3, 0.0, 0.7, 1.0] {
            assert!((scale_f32(nm, 1.0) - nm).abs() < 1e-6);
        }
    }

    #[test]
    fn multiplier_is_normalised_and_rounds() {
        let m = Multiplier::from_f64(0.75);
        assert_eq!(
            m,
            Multiplier {
                mul: 3 << 30,
                shift: 32
            }
        );
        assert_eq!(m.apply(4), 3);
        assert_eq!(m.apply(2), 2); // 1.5 rounds up
        assert_eq!(Multiplier::from_f64(-1.0).apply(100), 0);
        assert_eq!(Multiplier::from_f64(f64::NAN).apply(100), 0);
        let huge = Multiplier::from_f64(1e12);
        assert_eq!(
            huge,
            Multiplier {
                mul: u32::MAX,
                shift: 0
            }
        );
        assert_eq!(
            huge.apply(u32::MAX),
            (u64::from(u32::MAX)) * u64::from(u32::MAX)
        );
        let tiny = Multiplier::from_f64(1e-20);
        assert_eq!(tiny.apply(u32::MAX), 0);
    }

    #[test]
    fn frame_scaler_matches_the_formulas_at_exact_points() {
        let mut params = FeatureParams::paper_default(3);
        params.iemgmax = [1.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
        let s = FrameScaler::new(&params);
        let full_q4 = 8192 * 5 * 16; // iemg = emgmax·TEMG → iemg_nm = 1
        assert_eq!(s.iemg_nm(0), -16384);
        assert_eq!(s.iemg_nm(full_q4 / 2), 0);
        assert_eq!(s.iemg_nm(full_q4), 16384);
        assert_eq!(s.iemg_nm(u32::MAX), i16::MAX);
        // Channel 0 (iemgmax 1): x = iemg_nm.
        assert_eq!(s.feature(0, 0), -16384);
        assert_eq!(s.feature(0, full_q4 / 4), -8192);
        assert_eq!(s.feature(0, full_q4), 16384);
        assert_eq!(s.feature(0, u32::MAX), 16384);
        // Channel 1 (iemgmax 0): x = 2·(nm + 1) - 1, saturating at nm = 0.
        assert_eq!(s.feature(1, full_q4 / 4), 0);
        assert_eq!(s.feature(1, full_q4 / 2), 16384);
        assert_eq!(s.feature(1, full_q4), 16384);
        // Channel 2 (iemgmax -0.5): x = 4·(nm + 1) - 1; nm = -0.75 → x = 0.
        assert_eq!(s.feature(2, full_q4 / 8), 0);
        assert_eq!(s.feature(2, full_q4 / 4), 16384);
        // Unused and out-of-range channels.
        assert_eq!(s.feature(3, full_q4), -16384);
        assert_eq!(s.feature(99, full_q4), -16384);
    }

    #[test]
    fn frame_scaler_tracks_f32_over_all_sums() {
        let mut params = FeatureParams::paper_default(2);
        params.iemgmax[0] = 0.3;
        params.iemgmax[1] = -0.9;
        let s = FrameScaler::new(&params);
        for sum in (0..=(8192u32 * 5 * 16 * 2)).step_by(97) {
            let iemg = sum as f32 / 16.0;
            let nm = normalise_f32(iemg, 8192.0, 5.0);
            let expected_nm = ((nm * 16384.0).round() as i32).min(i32::from(i16::MAX));
            assert!(
                (i32::from(s.iemg_nm(sum)) - expected_nm).abs() <= 1,
                "sum {sum}"
            );
            for ch in 0..2 {
                let x = scale_f32(nm, params.iemgmax[ch]);
                let diff = i32::from(s.feature(ch, sum)) - (x * 16384.0).round() as i32;
                assert!(diff.abs() <= 1, "sum {sum} ch {ch}: {diff}");
            }
        }
    }

    /// `min(apply(s), limit)`, the definition [`ClampedMultiplier`] must equal.
    fn clamped_reference(m: Multiplier, limit: u16, s: u32) -> u32 {
        // ≤ limit after the min.
        m.apply(s).min(u64::from(limit)) as u32
    }

    fn check_clamped(m: Multiplier, limit: u16, rng: &mut impl rand::RngExt) {
        let c = m.clamped(limit);
        let mut sums = vec![0, 1, 2, u32::MAX - 1, u32::MAX, 1 << 28, (1 << 28) - 1];
        for edge in [c.last_exact, c.last_exact.saturating_add(1)] {
            for d in 0..64 {
                sums.push(edge.saturating_sub(d));
                sums.push(edge.saturating_add(d));
            }
        }
        sums.extend((0..200).map(|_| rng.random::<u32>()));
        sums.extend((0..200).map(|_| rng.random::<u32>() >> rng.random_range(0..32)));
        for s in sums {
            assert_eq!(
                c.apply(s),
                clamped_reference(m, limit, s),
                "{m:?} {limit} {s}"
            );
        }
    }

    #[test]
    fn clamped_multiplier_equals_apply_then_min() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let limits = [0u16, 1, 2, 16384, 32768, 49151, u16::MAX];
        // Every shift, including past MAX_SHIFT (where the sum saturates before the
        // clamp), with edge and random multipliers.
        for shift in 0..64u8 {
            let mut muls = vec![0, 1, 2, 3, u32::MAX, u32::MAX - 1, 1 << 31, (1 << 31) + 1];
            muls.extend((0..20).map(|_| rand::RngExt::random::<u32>(&mut rng)));
            for mul in muls {
                for limit in limits {
                    check_clamped(Multiplier { mul, shift }, limit, &mut rng);
                }
            }
        }
        // The multipliers of real parameters.
        for m in [0.75, 1e-5, 0.05, 3.0, 2048.0, 1e12, 4.9e-4] {
            for limit in limits {
                check_clamped(Multiplier::from_f64(m), limit, &mut rng);
            }
        }
    }

    #[test]
    fn feature_scaler_equals_frame_scaler() {
        let mut params = FeatureParams::paper_default(MAX_CHANNELS as u8);
        params.iemgmax = [1.0, 0.0, -0.5, -0.999_999, 0.3, -0.9, 0.999, -0.8];
        for (emgmax, temg) in [(8192, 5), (1, 1), (1, 64), (u16::MAX, 64), (300, 7)] {
            params.emgmax = emgmax;
            params.temg = temg;
            let reference = FrameScaler::new(&params);
            let fast = FeatureScaler::new(&reference);
            for ch in 0..MAX_CHANNELS + 2 {
                // Every sum a window can hold (< 2²⁸) in steps, the ends, and around each
                // channel's clamp point.
                let mut sums: Vec<u32> = (0..1u32 << 28).step_by(4099).collect();
                sums.extend([u32::MAX, u32::MAX - 1, 1 << 28]);
                if let Some(m) = fast.scale.get(ch) {
                    sums.extend((0..512).map(|d| m.last_exact.saturating_sub(256) + d));
                }
                for s in sums {
                    assert_eq!(
                        fast.feature(ch, s),
                        reference.feature(ch, s),
                        "emgmax {emgmax} temg {temg} ch {ch} sum {s}"
                    );
                }
            }
        }
    }
}
