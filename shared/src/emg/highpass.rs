//! The software high-pass (paper Table 1d, docs/method.md §6.4): a 2nd-order Butterworth biquad
//! designed at configuration time by the bilinear transform, in fixed point ([`Highpass`]) and f32
//! ([`HighpassF32`]). Formats, the choice of filter and the overflow proof: module docs of
//! [`crate::emg`].

use super::FeatureParamsError;
use crate::units::MilliHertz;

/// Fractional bits of the fixed-point coefficients (Q2.30 in `i32`, range [-2, 2)).
pub const HP_COEFF_FRAC_BITS: u32 = 30;
/// Fractional bits of a filtered sample and of the filter state (`i32`, ADC counts).
pub const FILTERED_FRAC_BITS: u32 = 12;
/// Saturation bound of a filtered sample: just under 131072 counts (2²⁹ in Q12), four times
/// the `i16` range and above the filter's largest output for any `i16` input.
pub const FILTERED_MAX: i32 = (1 << 29) - 1;
/// The cut-off must be at least rate / this (see the module docs of [`crate::emg`]).
pub const MAX_RATE_PER_CUTOFF: u32 = 1000;

/// `cutoff_hz` is 0 (off) or in `[rate / MAX_RATE_PER_CUTOFF, rate / 4]`.
pub(super) fn check_cutoff(rate: MilliHertz, cutoff_hz: u16) -> Result<(), FeatureParamsError> {
    let rate_mhz = rate.get();
    if cutoff_hz == 0 {
        return Ok(());
    }
    if rate_mhz == 0 {
        return Err(FeatureParamsError::ZeroRate);
    }
    let cutoff_mhz = u64::from(cutoff_hz) * 1000;
    if 2 * cutoff_mhz >= u64::from(rate_mhz) {
        return Err(FeatureParamsError::HighpassNotBelowNyquist {
            highpass_hz: cutoff_hz,
        });
    }
    if 4 * cutoff_mhz > u64::from(rate_mhz) {
        return Err(FeatureParamsError::HighpassAboveQuarterRate {
            highpass_hz: cutoff_hz,
        });
    }
    if u64::from(rate_mhz) > cutoff_mhz * u64::from(MAX_RATE_PER_CUTOFF) {
        return Err(FeatureParamsError::HighpassTooLow {
            highpass_hz: cutoff_hz,
        });
    }
    Ok(())
}

/// The validated design both arithmetics quantise: `None` when the filter is off.
fn checked_design(
    rate: MilliHertz,
    cutoff_hz: u16,
) -> Result<Option<(f64, f64, f64)>, FeatureParamsError> {
    if rate.get() == 0 {
        return Err(FeatureParamsError::ZeroRate);
    }
    check_cutoff(rate, cutoff_hz)?;
    Ok((cutoff_hz != 0).then(|| design_f64(rate.get(), cutoff_hz)))
}

/// Ideal coefficients `(b0, a1, a2)` of `H(z) = b0 (1 - 2z⁻¹ + z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`,
/// the bilinear transform of `s² / (s² + √2 ω s + ω²)` with the cut-off pre-warped
/// (`K = tan(π fc / fs)`). f64 in software: the same bits on every target.
fn design_f64(rate_mhz: u32, cutoff_hz: u16) -> (f64, f64, f64) {
    let fs = f64::from(rate_mhz) / 1000.0;
    let k = tan_to_pi_4(core::f64::consts::PI * f64::from(cutoff_hz) / fs);
    let k2 = k * k;
    let sqrt2k = core::f64::consts::SQRT_2 * k;
    let norm = 1.0 + sqrt2k + k2;
    (
        1.0 / norm,
        2.0 * (k2 - 1.0) / norm,
        (1.0 - sqrt2k + k2) / norm,
    )
}

/// `tan(x)` for `0 ≤ x ≤ π/4`, bit for bit what `libm::tan` returns there: libm's kernel
/// (FreeBSD `k_tan.c`, below) with its reduced argument's tail 0, which is the path
/// `libm::tan` itself takes for `2⁻²⁷ ≤ |x| ≤ π/4`. Valid cut-offs give
/// `π/1000 ≤ x ≤ π/4` (`fc ≤ fs/4`; the high word of x stays ≤ that of π/4 even with the
/// rounding of `π·fc/fs`). Calling `libm::tan` instead links its argument reduction for huge
/// arguments (`rem_pio2_large`), ≈ 7 KB of flash that this range never uses.
///
/// Kernel: Copyright 2004 Sun Microsystems, Inc. All Rights Reserved. Permission to use,
/// copy, modify, and distribute this software is freely granted, provided that this notice
/// is preserved. (Via the `libm` crate, `src/math/k_tan.rs`.)
// The constants are the kernel's own decimal spellings, kept verbatim so they can be checked
// against it (they round to the same f64s; the test compares results bit for bit).
#[allow(clippy::excessive_precision)]
fn tan_to_pi_4(x: f64) -> f64 {
    const T: [f64; 13] = [
        3.33333333333334091986e-01,
        1.33333333333201242699e-01,
        5.39682539762260521377e-02,
        2.18694882948595424599e-02,
        8.86323982359930005737e-03,
        3.59207910759131235356e-03,
        1.45620945432529025516e-03,
        5.88041240820264096874e-04,
        2.46463134818469906812e-04,
        7.81794442939557092300e-05,
        7.14072491382608190305e-05,
        -1.85586374855275456654e-05,
        2.59073051863633712884e-05,
    ];
    // 0x3FE921FB54442D18, the kernel's PIO4.
    const PIO4: f64 = core::f64::consts::FRAC_PI_4;
    const PIO4_LO: f64 = 3.06161699786838301793e-17;
    let mut x = x;
    // |x| ≥ 0.6744: tan(x) = tan(π/4 − y) from tan(y), for accuracy (x ≥ 0 here).
    let big = (x.to_bits() >> 32) as u32 & 0x7fff_ffff >= 0x3FE5_9428;
    if big {
        x = (PIO4 - x) + PIO4_LO;
    }
    let z = x * x;
    let w = z * z;
    let r = T[1] + w * (T[3] + w * (T[5] + w * (T[7] + w * (T[9] + w * T[11]))));
    let v = z * (T[2] + w * (T[4] + w * (T[6] + w * (T[8] + w * (T[10] + w * T[12])))));
    let s = z * x;
    let r = z * (s * (r + v)) + s * T[0];
    let w = x + r;
    if big {
        return 1.0 - 2.0 * (x + (r - w * w / (w + 1.0)));
    }
    w
}

/// `v` in Q2.30, rounded, saturated to the `i32` range (never reached: the cut-off rules keep
/// `a1` in `[-2 + 2·10⁻⁶, 0]`).
fn to_q30(v: f64) -> i32 {
    let scaled = libm::round(v * f64::from(1u32 << HP_COEFF_FRAC_BITS));
    // `as` saturates: exactly the documented behaviour.
    scaled as i32
}

/// Fixed-point coefficients, Q2.30. For valid cut-offs `b0 ∈ [0.29, 1)`, `a1 ∈ (-2, 0]`,
/// `a2 ∈ [0.17, 1)`.
///
/// [`HighpassQ30::design`] is the only way to make one (the fields are private), so every
/// value has `0 ≤ b0 ≤ 2³⁰`, `-2³¹ < a1 ≤ 0` and `0 ≤ a2 ≤ 2³⁰`: `b0` and `a2` are
/// quotients `(…)/norm` of a numerator not above `norm` (f64 rounding is monotone, so the
/// quotient never exceeds 1.0), and `a1 + 2 = (4K² + 2√2·K)/norm ≥ 0.008` for every valid
/// cut-off (`K = tan(π·fc/fs) ≥ tan(π/1000)`). The accumulator bound of
/// [`Highpass::process`] rests on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HighpassQ30 {
    b0: i32,
    a1: i32,
    a2: i32,
}

impl HighpassQ30 {
    /// The filter for sampling `rate` and `cutoff_hz`; `None` when `cutoff_hz` is 0 (off).
    pub fn design(rate: MilliHertz, cutoff_hz: u16) -> Result<Option<Self>, FeatureParamsError> {
        let Some((b0, a1, a2)) = checked_design(rate, cutoff_hz)? else {
            return Ok(None);
        };
        Ok(Some(HighpassQ30 {
            b0: to_q30(b0),
            a1: to_q30(a1),
            a2: to_q30(a2),
        }))
    }

    /// Input gain `b0`, Q2.30, in `[0, 2³⁰]`.
    pub const fn b0(&self) -> i32 {
        self.b0
    }

    /// First feedback coefficient `a1`, Q2.30, in `(-2³¹, 0]`.
    pub const fn a1(&self) -> i32 {
        self.a1
    }

    /// Second feedback coefficient `a2`, Q2.30, in `[0, 2³⁰]`.
    pub const fn a2(&self) -> i32 {
        self.a2
    }
}

/// [`HighpassQ30`] in the form the step multiplies with: the feedback coefficients negated
/// (exact: `a1 > -2³¹`, `|a2| ≤ 2³⁰`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct HighpassTaps {
    b0: i32,
    minus_a1: i32,
    minus_a2: i32,
}

impl HighpassTaps {
    #[inline]
    pub(super) const fn new(c: &HighpassQ30) -> Self {
        HighpassTaps {
            b0: c.b0,
            minus_a1: -c.a1,
            minus_a2: -c.a2,
        }
    }

    /// One biquad step on one channel's memory: `x` in ADC counts; the result in Q12 counts,
    /// saturated to ±[`FILTERED_MAX`], with its magnitude. Formula and bounds:
    /// [`Highpass::process`].
    #[inline(always)]
    pub(super) fn step(&self, m: &mut HighpassMemory, x: i16) -> Filtered {
        let HighpassMemory { x1, x2, y1x4, y2x4 } = *m;
        let x = i32::from(x);
        let x_sum = x - 2 * x1 + x2;
        m.x1 = x;
        m.x2 = x1;
        let acc = (1i64 << 31)
            + i64::from(self.b0) * i64::from(x_sum << (FILTERED_FRAC_BITS + 2))
            + i64::from(self.minus_a1) * i64::from(y1x4)
            + i64::from(self.minus_a2) * i64::from(y2x4);
        let h = (acc >> 32) as i32;
        let above = h.clamp(0, FILTERED_MAX);
        let below = (-h).clamp(0, FILTERED_MAX);
        let y = above - below;
        m.y1x4 = 4 * y;
        m.y2x4 = y1x4;
        Filtered {
            value: y,
            // Both in [0, FILTERED_MAX], at most one non-zero: the sum is |y|.
            magnitude: (above + below) as u32,
        }
    }
}

/// One filtered sample (Q12 counts) and its magnitude, which the iEMG sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Filtered {
    pub(super) value: i32,
    pub(super) magnitude: u32,
}

/// One channel's filter memory: the last two inputs (ADC counts) and the last two outputs
/// times 4 (Q12 counts), the factors the accumulator takes ([`Highpass::process`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct HighpassMemory {
    x1: i32,
    x2: i32,
    y1x4: i32,
    y2x4: i32,
}

impl HighpassMemory {
    pub(super) const ZERO: HighpassMemory = HighpassMemory {
        x1: 0,
        x2: 0,
        y1x4: 0,
        y2x4: 0,
    };

    /// One step of the high-pass with `taps`, or the pass-through when it is off.
    #[inline(always)]
    pub(super) fn process(&mut self, taps: Option<&HighpassTaps>, x: i16) -> Filtered {
        match taps {
            Some(t) => t.step(self, x),
            None => self.pass(x),
        }
    }

    /// The high-pass off: `x` in Q12 (remembered as the last output).
    #[inline(always)]
    pub(super) fn pass(&mut self, x: i16) -> Filtered {
        let value = i32::from(x) << FILTERED_FRAC_BITS;
        self.y1x4 = 4 * value;
        Filtered {
            value,
            magnitude: value.unsigned_abs(),
        }
    }

    /// The last output, Q12 counts (0 before the first sample).
    #[inline]
    pub(super) fn last_output(&self) -> i32 {
        // y1x4 = 4·y exactly: the shift is exact.
        self.y1x4 >> 2
    }
}

/// One channel's fixed-point high-pass (direct form I). With no coefficients it passes the
/// input through, converted to Q12.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Highpass {
    taps: Option<HighpassTaps>,
    memory: HighpassMemory,
}

impl Highpass {
    /// A filter with `coeffs` (`None`: the pass-through), its memory at rest.
    pub const fn new(coeffs: Option<HighpassQ30>) -> Self {
        let taps = match &coeffs {
            Some(c) => Some(HighpassTaps::new(c)),
            None => None,
        };
        Highpass {
            taps,
            memory: HighpassMemory::ZERO,
        }
    }

    /// Filters one sample (ADC counts) into Q12 counts, saturated to ±[`FILTERED_MAX`].
    ///
    /// The formula (module docs of [`crate::emg`]) is
    /// `y = clamp((acc + 2²⁹) >> 30)` with `acc = b0·Σx·2¹² − a1·y1 − a2·y2`. Multiplied by
    /// 4 inside the floor, that is the high word `h` of
    /// `2³¹ + b0·(Σx·2¹⁴) + (−a1)·(4·y1) + (−a2)·(4·y2)`: three 32×32→64 multiply-accumulates
    /// and no 64-bit shift (the memory keeps `4·y`). Every factor fits `i32`: `|Σx| ≤
    /// 131070`, so `Σx·2¹⁴ < 2³¹`; `|y| ≤ FILTERED_MAX < 2²⁹`, so `|4y| < 2³¹`. No `i64`
    /// overflow: with `|b0|, |a2| ≤ 2³⁰` and `|a1| < 2³¹` ([`HighpassQ30`]) the sum stays
    /// below `2⁶¹ + 2⁶² + 2⁶¹ = 2⁶³` by more than 2⁴⁴, so `h` is the exact floor and
    /// `|h| < 2³¹ − 2¹²`.
    ///
    /// The clamp is `clamp(h, 0, M) − clamp(−h, 0, M)` (`M` = [`FILTERED_MAX`]; one of the
    /// two is 0), two unsigned saturations on Cortex-M, and their sum is `|y|`, which the
    /// iEMG takes.
    #[inline]
    pub fn process(&mut self, x: i16) -> i32 {
        self.memory.process(self.taps.as_ref(), x).value
    }

    /// Clears the filter's memory (as after power-up).
    pub fn reset(&mut self) {
        self.memory = HighpassMemory::ZERO;
    }
}

/// f32 coefficients of the reference filter (the ideal f64 design rounded to f32).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HighpassCoeffsF32 {
    /// Input gain `b0` of `H(z) = b0 (1 - 2z⁻¹ + z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`; in
    /// `[0.29, 1)` for valid cut-offs.
    pub b0: f32,
    /// Feedback coefficient `a1` of the same `H(z)`; in `(-2, 0]` for valid cut-offs.
    pub a1: f32,
    /// Feedback coefficient `a2` of the same `H(z)`; in `[0.17, 1)` for valid cut-offs.
    pub a2: f32,
}

impl HighpassCoeffsF32 {
    /// The filter for sampling `rate` and `cutoff_hz`; `None` when `cutoff_hz` is 0 (off).
    pub fn design(rate: MilliHertz, cutoff_hz: u16) -> Result<Option<Self>, FeatureParamsError> {
        let Some((b0, a1, a2)) = checked_design(rate, cutoff_hz)? else {
            return Ok(None);
        };
        Ok(Some(HighpassCoeffsF32 {
            b0: b0 as f32,
            a1: a1 as f32,
            a2: a2 as f32,
        }))
    }
}

/// One channel's f32 reference high-pass (direct form I, same structure as [`Highpass`]).
/// With no coefficients it passes the input through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighpassF32 {
    coeffs: Option<HighpassCoeffsF32>,
    x1: f32,
    x2: f32,
    y1: f32,
    y2: f32,
}

impl HighpassF32 {
    /// A filter with `coeffs` (`None`: the pass-through), its memory at rest.
    pub const fn new(coeffs: Option<HighpassCoeffsF32>) -> Self {
        HighpassF32 {
            coeffs,
            x1: 0.0,
            x2: 0.0,
            y1: 0.0,
            y2: 0.0,
        }
    }

    /// Filters one sample (in the input's units).
    #[inline]
    pub fn process(&mut self, x: f32) -> f32 {
        let Some(c) = self.coeffs else {
            return x;
        };
        let y = c.b0 * (x - 2.0 * self.x1 + self.x2) - c.a1 * self.y1 - c.a2 * self.y2;
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }

    /// Clears the filter's memory.
    pub fn reset(&mut self) {
        *self = HighpassF32::new(self.coeffs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gain of the ideal filter at `f_hz`, from the f64 design.
    fn gain_f64(rate_mhz: u32, cutoff_hz: u16, f_hz: f64) -> f64 {
        let (b0, a1, a2) = design_f64(rate_mhz, cutoff_hz);
        let w = 2.0 * core::f64::consts::PI * f_hz * 1000.0 / f64::from(rate_mhz);
        let (c1, s1, c2, s2) = (w.cos(), w.sin(), (2.0 * w).cos(), (2.0 * w).sin());
        let num = (b0 * (1.0 - 2.0 * c1 + c2), b0 * (2.0 * s1 - s2));
        let den = (1.0 + a1 * c1 + a2 * c2, -(a1 * s1 + a2 * s2));
        ((num.0 * num.0 + num.1 * num.1) / (den.0 * den.0 + den.1 * den.1)).sqrt()
    }

    #[test]
    fn design_is_butterworth_at_the_cut_off() {
        for (rate, cut) in [
            (2_667_683, 50),
            (1_000_000, 50),
            (200_000, 50),
            (2_667_683, 10),
        ] {
            let at_cut = gain_f64(rate, cut, f64::from(cut));
            assert!(
                (at_cut - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
                "{at_cut}"
            );
            // One octave below: -12 dB/octave asymptote, 1/sqrt(1+16) for an analogue
            // Butterworth; the bilinear warp changes it only slightly at these ratios.
            // One octave below: the analogue prototype |H(jΩ)| = Ω²/√(1 + Ω⁴) at the
            // bilinear-warped frequency Ω = tan(π f/fs) / tan(π fc/fs).
            let fs = f64::from(rate) / 1000.0;
            let pi = core::f64::consts::PI;
            let f = f64::from(cut) / 2.0;
            let omega = (pi * f / fs).tan() / (pi * f64::from(cut) / fs).tan();
            let expected = omega * omega / (1.0 + omega.powi(4)).sqrt();
            let octave_below = gain_f64(rate, cut, f);
            assert!(
                (octave_below - expected).abs() < 1e-9,
                "{octave_below} vs {expected}"
            );
            assert!(gain_f64(rate, cut, 0.0) < 1e-12);
        }
    }

    #[test]
    fn tan_is_libm_tan_bit_for_bit_on_the_design_range() {
        // Every x that a valid design can pass: (0, π/4] densely, the ends, and the
        // arguments of every rate/cut-off pair the vectors, the trainer and the tests use.
        let pi_4 = core::f64::consts::FRAC_PI_4;
        let mut xs: Vec<f64> = (1..=200_000)
            .map(|i| pi_4 * f64::from(i) / 200_000.0)
            .collect();
        xs.extend([
            pi_4,
            f64::from_bits(pi_4.to_bits() + 1),
            0.6744,
            0.67434,
            3e-3,
        ]);
        for rate in [2_667_683u32, 1_000_000, 200_000, 4_000_000, 2_000_000] {
            for cut in 1..=(rate / 4000) as u16 {
                if check_cutoff(MilliHertz::new(rate), cut).is_ok() {
                    let fs = f64::from(rate) / 1000.0;
                    xs.push(core::f64::consts::PI * f64::from(cut) / fs);
                }
            }
        }
        for x in xs {
            assert_eq!(
                tan_to_pi_4(x).to_bits(),
                libm::tan(x).to_bits(),
                "x = {x:e}"
            );
        }
    }

    #[test]
    fn paper_coefficients_match_hand_computation() {
        // K = tan(π·50/2667.683) = 0.058951…, norm = 1 + √2K + K² = 1.086843…
        let c = HighpassQ30::design(MilliHertz::new(2_667_683), 50)
            .unwrap()
            .unwrap();
        let k = (core::f64::consts::PI * 50.0 / 2667.683).tan();
        let norm = 1.0 + 2f64.sqrt() * k + k * k;
        let q = |v: f64| (v * 2f64.powi(30)).round() as i32;
        assert_eq!(c.b0(), q(1.0 / norm));
        assert_eq!(c.a1(), q(2.0 * (k * k - 1.0) / norm));
        assert_eq!(c.a2(), q((1.0 - 2f64.sqrt() * k + k * k) / norm));
        assert!((f64::from(c.b0()) / 2f64.powi(30) - 0.9201).abs() < 1e-4);
        assert!((f64::from(c.a1()) / 2f64.powi(30) + 1.8338).abs() < 1e-4);
    }

    #[test]
    fn off_is_a_pass_through() {
        assert_eq!(HighpassQ30::design(MilliHertz::new(2_667_683), 0), Ok(None));
        let mut hp = Highpass::new(None);
        for x in [i16::MIN, -1, 0, 7, i16::MAX] {
            assert_eq!(hp.process(x), i32::from(x) * 4096);
        }
        let mut hp = HighpassF32::new(None);
        assert_eq!(hp.process(-3.5), -3.5);
    }

    #[test]
    fn rejects_invalid_cut_offs() {
        assert_eq!(
            HighpassQ30::design(MilliHertz::new(0), 50),
            Err(FeatureParamsError::ZeroRate)
        );
        assert_eq!(
            HighpassQ30::design(MilliHertz::new(100_000), 50),
            Err(FeatureParamsError::HighpassNotBelowNyquist { highpass_hz: 50 })
        );
        assert_eq!(
            HighpassQ30::design(MilliHertz::new(199_999), 50),
            Err(FeatureParamsError::HighpassAboveQuarterRate { highpass_hz: 50 })
        );
        assert!(
            HighpassQ30::design(MilliHertz::new(200_000), 50)
                .unwrap()
                .is_some()
        );
        assert_eq!(
            HighpassCoeffsF32::design(MilliHertz::new(1_000_001), 1),
            Err(FeatureParamsError::HighpassTooLow { highpass_hz: 1 })
        );
        assert!(
            HighpassCoeffsF32::design(MilliHertz::new(1_000_000), 1)
                .unwrap()
                .is_some()
        );
    }

    /// L1 norm of the impulse response of the ideal design, in f64.
    fn l1_gain(rate_mhz: u32, cutoff_hz: u16) -> f64 {
        let (b0, a1, a2) = design_f64(rate_mhz, cutoff_hz);
        let (mut x1, mut x2, mut y1, mut y2, mut sum) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0);
        let n = (f64::from(rate_mhz) / f64::from(cutoff_hz) / 1000.0 * 200.0) as usize + 1000;
        for i in 0..n {
            let x = if i == 0 { 1.0 } else { 0.0 };
            let y = b0 * (x - 2.0 * x1 + x2) - a1 * y1 - a2 * y2;
            sum += y.abs();
            (x2, x1, y2, y1) = (x1, x, y1, y);
        }
        sum
    }

    #[test]
    fn saturation_is_out_of_reach_for_i16_input() {
        // The output for any i16 input is at most L1 · 32768 counts; FILTERED_MAX is 131072.
        let mut worst: f64 = 0.0;
        for (rate, cut) in [
            (2_667_683, 50),
            (2_667_683, 3),
            (2_667_683, 666),
            (1_000_000, 1),
            (1_000_000, 250),
            (200_000, 50),
            (4_000_000, 4000),
        ] {
            worst = worst.max(l1_gain(rate, cut));
        }
        assert!(worst < 2.5, "L1 gain {worst}");
        assert!(worst * 32768.0 * 4096.0 < f64::from(FILTERED_MAX));
    }

    #[test]
    fn extreme_inputs_never_overflow_and_stay_bounded() {
        // The worst-case input for the output bound: the sign of the impulse response,
        // reversed, at full i16 scale; then a full-scale square wave near Nyquist.
        for (rate, cut) in [
            (2_667_683, 50),
            (2_667_683, 666),
            (200_000, 50),
            (1_000_000, 1),
        ] {
            let c = HighpassQ30::design(MilliHertz::new(rate), cut).unwrap();
            let mut hp = Highpass::new(c);
            let mut peak = 0i32;
            for n in 0..20_000 {
                let x = if (n / 3) % 2 == 0 { i16::MAX } else { i16::MIN };
                peak = peak.max(hp.process(x).abs());
            }
            for n in 0..20_000 {
                let x = if n % 2 == 0 { i16::MIN } else { i16::MAX };
                peak = peak.max(hp.process(x).abs());
            }
            assert!(peak < FILTERED_MAX, "{rate} {cut}: {peak}");
            assert!(peak > 16384 * 4096, "full-scale swings must pass: {peak}");
        }
    }

    #[test]
    fn fixed_filter_removes_dc_and_passes_the_emg_band() {
        let c = HighpassQ30::design(MilliHertz::new(2_667_683), 50).unwrap();
        let mut hp = Highpass::new(c);
        let mut last = 0;
        for _ in 0..5000 {
            last = hp.process(3000);
        }
        // DC is gone to within the rounding noise (a few Q12 LSBs).
        assert!(last.abs() < 64, "{last}");
        // 300 Hz passes with gain ≈ 1 (ideal: gain_f64 > 0.99).
        let mut hp = Highpass::new(c);
        let mut peak = 0i32;
        for n in 0..10_000 {
            let t = n as f64 / 2667.683;
            let x = (4000.0 * (2.0 * core::f64::consts::PI * 300.0 * t).sin()).round() as i16;
            let y = hp.process(x);
            if n > 2000 {
                peak = peak.max(y.abs());
            }
        }
        let peak_counts = f64::from(peak) / 4096.0;
        let ideal = 4000.0 * gain_f64(2_667_683, 50, 300.0);
        assert!(
            (peak_counts - ideal).abs() < 40.0,
            "{peak_counts} vs {ideal}"
        );
    }

    #[test]
    fn reset_clears_memory() {
        let c = HighpassQ30::design(MilliHertz::new(2_667_683), 50).unwrap();
        let mut a = Highpass::new(c);
        let first = a.process(1000);
        a.process(-2000);
        a.reset();
        assert_eq!(a.process(1000), first);
        let mut f =
            HighpassF32::new(HighpassCoeffsF32::design(MilliHertz::new(2_667_683), 50).unwrap());
        let first = f.process(1000.0);
        f.process(5.0);
        f.reset();
        assert_eq!(f.process(1000.0), first);
    }

    /// The biquad step as first written (Q12 state, `i64` accumulator, rounding shift by
    /// 30, `i64` clamp): the reference [`HighpassTaps::step`] must equal bit for bit.
    fn reference_step(c: &HighpassQ30, x: i16, x1: i16, x2: i16, y1: i32, y2: i32) -> i32 {
        let x_sum = i64::from(x) - 2 * i64::from(x1) + i64::from(x2);
        let acc = i64::from(c.b0) * x_sum * (1 << FILTERED_FRAC_BITS)
            - i64::from(c.a1) * i64::from(y1)
            - i64::from(c.a2) * i64::from(y2);
        let rounded = (acc + (1 << (HP_COEFF_FRAC_BITS - 1))) >> HP_COEFF_FRAC_BITS;
        rounded.clamp(-i64::from(FILTERED_MAX), i64::from(FILTERED_MAX)) as i32
    }

    /// One step of the kernel from an explicit state; checks the memory it leaves too.
    fn kernel_step(c: &HighpassQ30, x: i16, x1: i16, x2: i16, y1: i32, y2: i32) -> i32 {
        let mut m = HighpassMemory {
            x1: i32::from(x1),
            x2: i32::from(x2),
            y1x4: 4 * y1,
            y2x4: 4 * y2,
        };
        let out = HighpassTaps::new(c).step(&mut m, x);
        assert_eq!(out.magnitude, out.value.unsigned_abs());
        let expected = HighpassMemory {
            x1: i32::from(x),
            x2: i32::from(x1),
            y1x4: 4 * out.value,
            y2x4: 4 * y1,
        };
        assert_eq!(m, expected);
        assert_eq!(m.last_output(), out.value);
        out.value
    }

    /// Coefficients at the edges of what a design can hold (`0 ≤ b0, a2 ≤ 2³⁰`,
    /// `-2³¹ < a1 ≤ 0`), and designed ones.
    fn coefficient_sets() -> Vec<HighpassQ30> {
        let mut sets = vec![
            HighpassQ30 {
                b0: 1 << 30,
                a1: i32::MIN + 1,
                a2: 1 << 30,
            },
            HighpassQ30 {
                b0: 1 << 30,
                a1: 0,
                a2: 0,
            },
            HighpassQ30 {
                b0: 0,
                a1: i32::MIN + 1,
                a2: 0,
            },
            HighpassQ30 {
                b0: 1,
                a1: -1,
                a2: 1,
            },
            HighpassQ30 {
                b0: 0,
                a1: 0,
                a2: 0,
            },
        ];
        for (rate, cut) in [
            (2_667_683, 50),
            (2_667_683, 666),
            (1_000_000, 1),
            (200_000, 50),
        ] {
            sets.push(
                HighpassQ30::design(MilliHertz::new(rate), cut)
                    .unwrap()
                    .unwrap(),
            );
        }
        sets
    }

    #[test]
    fn kernel_equals_the_reference_formula_on_random_and_extreme_states() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(30);
        let edge_x = [i16::MIN, i16::MIN + 1, -1, 0, 1, i16::MAX - 1, i16::MAX];
        let edge_y = [
            -FILTERED_MAX,
            -FILTERED_MAX + 1,
            -1,
            0,
            1,
            FILTERED_MAX - 1,
            FILTERED_MAX,
        ];
        let mut sets = coefficient_sets();
        for _ in 0..200 {
            sets.push(HighpassQ30 {
                b0: rng.random_range(0..=1 << 30),
                a1: rng.random_range(i32::MIN + 1..=0),
                a2: rng.random_range(0..=1 << 30),
            });
        }
        let mut saturated = 0;
        for c in &sets {
            // Every combination of edge values (saturates both ways for large coefficients).
            for &x in &edge_x {
                for &x1 in &edge_x {
                    for &x2 in &edge_x {
                        for &y1 in &edge_y {
                            for &y2 in &edge_y {
                                let r = reference_step(c, x, x1, x2, y1, y2);
                                saturated += usize::from(r.abs() == FILTERED_MAX);
                                assert_eq!(kernel_step(c, x, x1, x2, y1, y2), r, "{c:?}");
                            }
                        }
                    }
                }
            }
            for _ in 0..2_000 {
                let (x, x1, x2) = (rng.random(), rng.random(), rng.random());
                let y1 = rng.random_range(-FILTERED_MAX..=FILTERED_MAX);
                let y2 = rng.random_range(-FILTERED_MAX..=FILTERED_MAX);
                let r = reference_step(c, x, x1, x2, y1, y2);
                assert_eq!(kernel_step(c, x, x1, x2, y1, y2), r, "{c:?}");
            }
        }
        // Both clamp bounds were exercised.
        assert!(saturated > 1000, "{saturated}");
    }

    #[test]
    fn kernel_equals_the_reference_formula_for_every_input_sum() {
        // Every x − 2·x1 + x2 from −131070 to 131070, at the largest coefficients and the
        // paper's filter, with feedback of both signs.
        let paper = HighpassQ30::design(MilliHertz::new(2_667_683), 50)
            .unwrap()
            .unwrap();
        for c in [coefficient_sets()[0], paper] {
            for sum in -131_070i32..=131_070 {
                let x1 = (-sum / 2).clamp(-32768, 32767);
                let rest = sum + 2 * x1;
                let x = (rest / 2).clamp(-32768, 32767);
                let (x, x1, x2) = (x as i16, x1 as i16, i16::try_from(rest - x).unwrap());
                assert_eq!(i32::from(x) - 2 * i32::from(x1) + i32::from(x2), sum);
                for (y1, y2) in [(12_345, -67_890), (-FILTERED_MAX, FILTERED_MAX), (0, 0)] {
                    let r = reference_step(&c, x, x1, x2, y1, y2);
                    assert_eq!(kernel_step(&c, x, x1, x2, y1, y2), r, "{c:?} {sum}");
                }
            }
        }
    }

    #[test]
    fn streams_equal_the_reference_formula() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        for c in coefficient_sets() {
            let mut hp = Highpass::new(Some(c));
            let (mut x1, mut x2, mut y1, mut y2) = (0i16, 0i16, 0i32, 0i32);
            for n in 0..20_000 {
                let x = match n / 5000 {
                    0 => rng.random(),
                    1 => {
                        if (n / 7) % 2 == 0 {
                            i16::MAX
                        } else {
                            i16::MIN
                        }
                    }
                    _ => rng.random_range(-8192..=8191),
                };
                let y = reference_step(&c, x, x1, x2, y1, y2);
                assert_eq!(hp.process(x), y, "{c:?} n {n}");
                (x2, x1, y2, y1) = (x1, x, y1, y);
            }
        }
    }

    #[test]
    fn every_design_keeps_the_kernel_s_coefficient_bounds() {
        for rate in [
            2_667_683u32,
            1_000_000,
            200_000,
            4_000_000,
            2_000_000,
            100_001,
        ] {
            for cut in 1..=(rate / 4000) as u16 {
                let Ok(Some(c)) = HighpassQ30::design(MilliHertz::new(rate), cut) else {
                    continue;
                };
                assert!((0..=1 << 30).contains(&c.b0()), "{rate} {cut}: {c:?}");
                assert!(c.a1() > i32::MIN && c.a1() <= 0, "{rate} {cut}: {c:?}");
                assert!((0..=1 << 30).contains(&c.a2()), "{rate} {cut}: {c:?}");
            }
        }
    }
}
