//! tanh for the fixed-point network: a u16 table with linear interpolation.
//!
//! - Table: `TANH_TABLE[k] = round(65536 · tanh(k / 128))` (Q0.16), k = 0..=798, i.e.
//!   `x ∈ [0, 6.234]`; 798 is the last k whose entry fits a u16 (beyond it the value
//!   rounds to 65536). 1598 bytes of flash, built at compile time by `build_table` from a
//!   `const fn` tanh and checked entry by entry against `libm::tanh` by a test, so it
//!   cannot rot.
//! - Input: the pre-activation magnitude in Q.23 (`x23 = |x| · 2^23`, truncated), so
//!   `x23 >> 16` is the table index and the low 16 bits the interpolation fraction.
//!   `|x| ≥ 798/128` gives exactly ±1 (`1 - tanh(798/128) = 7.7e-6`).
//! - Interpolation is exact integer arithmetic in u32 (Q0.32); the only rounding is the
//!   final one to Q2.14, on the magnitude (ties away from zero), so `tanh(-x) == -tanh(x)`.
//! - Error before the final rounding, against `libm::tanh` of the exact pre-activation:
//!   entry rounding ≤ 2^-17, chord error ≤ h²/8 · max|tanh''| = 2^-17 · 0.770, input
//!   truncation ≤ 2^-23; measured max **1.03e-5 = 2^-16.6**, at x ≈ 0.677
//!   where |tanh''| peaks (test `error_before_rounding_is_within_2_pow_minus_16`); the
//!   requirement is 2^-16 = 1.53e-5. After rounding to Q2.14: ≤ 0.5 + 0.17 LSB.
//! - Cost per neuron on Cortex-M4 (estimated from the operations, not yet measured on the
//!   target): |acc|, one compare against the saturation limit, one shift to Q.23, two
//!   `ldrh`, `sub`, `mla`, the rounding shift and a conditional negate: about 15
//!   instructions, a few more for the 64-bit |acc| and shift.

use crate::fixed::{ACT_FRAC_BITS, ACT_ONE};

/// Table spacing is `2^-STEP_BITS`.
const STEP_BITS: u32 = 7;
/// Index of the last entry: the largest k with `65536 · tanh(k/128) < 65535.5`, i.e.
/// `k < 128 · 9 ln 2 = 798.6`. Inputs at or beyond it return exactly 1.
const LAST_INDEX: usize = 798;
const TABLE_LEN: usize = LAST_INDEX + 1;
/// Fractional bits of the interpolation input: index bits plus a 16-bit fraction.
const X_FRAC_BITS: u32 = STEP_BITS + 16;
/// The largest accumulator scale callers pass (`14 + MAX_WEIGHT_SHIFT`).
const MAX_FRAC_BITS: u32 = ACT_FRAC_BITS + super::MAX_WEIGHT_SHIFT as u32;

/// `round(65536 · tanh(k / 128))`; see the module doc.
pub(crate) static TANH_TABLE: [u16; TABLE_LEN] = build_table();

/// Compile-time table generator (f64 only at compile time, none at run time).
const fn build_table() -> [u16; TABLE_LEN] {
    let mut table = [0u16; TABLE_LEN];
    let mut k = 0;
    while k < TABLE_LEN {
        let x = k as f64 / (1u32 << STEP_BITS) as f64;
        // Round half up; the value is ≥ 0 and `as` truncates.
        let rounded = (const_tanh(x) * 65536.0 + 0.5) as u32;
        assert!(rounded <= 65535, "LAST_INDEX is too large for a u16 table");
        table[k] = rounded as u16;
        k += 1;
    }
    table
}

/// tanh for `0 ≤ x ≤ 8` in a `const fn`: `(1 - e) / (1 + e)`, `e = exp(-2x)`.
const fn const_tanh(x: f64) -> f64 {
    let e = const_exp_neg(2.0 * x);
    (1.0 - e) / (1.0 + e)
}

/// `exp(-y)` for `0 ≤ y ≤ 16`: Taylor series at `y / 1024` (|arg| ≤ 1/64, 12 terms, far
/// below f64 precision), then ten squarings (relative error ≲ 2^10 · 2^-52).
const fn const_exp_neg(y: f64) -> f64 {
    let z = y / 1024.0;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut n = 1;
    while n <= 12 {
        term = term * -z / n as f64;
        sum += term;
        n += 1;
    }
    let mut squarings = 0;
    while squarings < 10 {
        sum *= sum;
        squarings += 1;
    }
    sum
}

/// `tanh(|acc| · 2^-frac_bits)` in Q0.32, before any rounding (`1 << 32` is 1.0).
/// `frac_bits` is the accumulator's scale, `14..=38` (values outside are clamped; callers
/// only pass validated shifts).
#[inline]
pub(crate) fn tanh_magnitude_q32(magnitude: u64, frac_bits: u32) -> u64 {
    let f = frac_bits.clamp(ACT_FRAC_BITS, MAX_FRAC_BITS);
    // 7 ≤ f - 7 ≤ 31: the limit LAST_INDEX · 2^(f-7) < 2^41 fits u64 with room to spare.
    if magnitude >= (LAST_INDEX as u64) << (f - STEP_BITS) {
        return 1 << 32;
    }
    // magnitude < 2^(f+3) ≤ 2^41, so x23 < 2^26 fits u32. One right shift for both
    // directions: m · 2^(23-f) = (m · 2^9) / 2^(f-14) with f - 14 ≥ 0 and m · 2^9 < 2^50
    // (a single variable 64-bit shift on Cortex-M4 instead of two and a select).
    let x23 = ((magnitude << (X_FRAC_BITS - ACT_FRAC_BITS)) >> (f - ACT_FRAC_BITS)) as u32;
    // x23 < LAST_INDEX · 2^16 makes index + 1 ≤ LAST_INDEX; `min` lets the compiler see it.
    let index = ((x23 >> 16) as usize).min(LAST_INDEX - 1);
    let fraction = x23 & 0xFFFF;
    let t0 = TANH_TABLE[index];
    let t1 = TANH_TABLE[index + 1];
    // The table is non-decreasing (tested), so the difference is exact, and
    // t0·2^16 + (t1-t0)·fraction < t1·2^16 ≤ 65535·2^16 < 2^32: no overflow.
    let slope = u32::from(t1.saturating_sub(t0));
    u64::from((u32::from(t0) << 16) + slope * fraction)
}

/// `tanh(acc · 2^-frac_bits)` as a Q2.14 activation in `[-16384, 16384]`, rounded to
/// nearest with ties away from zero.
#[inline]
pub(crate) fn tanh_act(acc: i64, frac_bits: u32) -> i16 {
    let magnitude = tanh_magnitude_q32(acc.unsigned_abs(), frac_bits);
    // Q0.32 → Q2.14, `(m + 2^17) >> 18`, in u32 (magnitude ≤ 2^32; only 2^32 itself, i.e.
    // ±1, misses u32): `((m >> 1) + 2^16) >> 17` is the same floor, since adding the
    // dropped half bit cannot reach the next multiple of 2^17.
    let rounded = match u32::try_from(magnitude) {
        Ok(m) => (((m >> 1) + (1 << 16)) >> 17) as i16,
        Err(_) => ACT_ONE,
    };
    debug_assert!(rounded <= ACT_ONE);
    if acc < 0 { -rounded } else { rounded }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn table_matches_libm_entry_by_entry() {
        for (k, &entry) in TANH_TABLE.iter().enumerate() {
            let x = k as f64 / 128.0;
            let expected = libm::round(libm::tanh(x) * 65536.0);
            assert_eq!(f64::from(entry), expected, "entry {k}");
        }
        assert_eq!(TANH_TABLE[0], 0);
        assert_eq!(TANH_TABLE[LAST_INDEX], 65535);
        let next = (LAST_INDEX + 1) as f64 / 128.0;
        assert_eq!(
            libm::round(libm::tanh(next) * 65536.0),
            65536.0,
            "LAST_INDEX is maximal"
        );
        assert!(
            TANH_TABLE.windows(2).all(|w| w[0] <= w[1]),
            "table must be monotone"
        );
    }

    /// The error of `tanh_magnitude_q32` against libm at `magnitude · 2^-f`.
    fn error_at(magnitude: u64, f: u32) -> f64 {
        let x = magnitude as f64 / libm::pow(2.0, f64::from(f));
        let approx = tanh_magnitude_q32(magnitude, f) as f64 / 4294967296.0;
        (approx - libm::tanh(x)).abs()
    }

    #[test]
    fn error_before_rounding_is_within_2_pow_minus_16() {
        let mut max_error = 0.0f64;
        let mut worst_x = 0.0;
        // Dense sweep of [0, 9) in steps of 2^-13 at scale 23 (exact table input), plus
        // every chord midpoint, where the interpolation error peaks.
        for m in (0u64..9 << 23)
            .step_by(1 << 10)
            .chain((0..1024u64).map(|k| (k << 16) + (1 << 15)))
        {
            let e = error_at(m, 23);
            if e > max_error {
                max_error = e;
                worst_x = m as f64 / 8388608.0;
            }
        }
        // Every accumulator scale, random magnitudes (including truncation of the input).
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..100_000 {
            let f = rng.random_range(ACT_FRAC_BITS..=MAX_FRAC_BITS);
            let m = rng.random_range(0..9u64 << f);
            max_error = max_error.max(error_at(m, f));
        }
        println!("tanh max error before rounding {max_error:.3e} (at x ≈ {worst_x:.4})");
        assert!(max_error <= libm::pow(2.0, -16.0), "{max_error:e}");
    }

    #[test]
    fn rounded_result_is_odd_bounded_and_close() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..50_000 {
            let f = rng.random_range(ACT_FRAC_BITS..=MAX_FRAC_BITS);
            let acc = rng.random_range(-(10i64 << f)..=10i64 << f);
            let y = tanh_act(acc, f);
            assert_eq!(tanh_act(-acc, f), -y);
            assert!((-ACT_ONE..=ACT_ONE).contains(&y));
            let exact = libm::tanh(acc as f64 / libm::pow(2.0, f64::from(f))) * 16384.0;
            // Half an output LSB from rounding plus 2^-16 (a quarter LSB) of approximation.
            assert!((f64::from(y) - exact).abs() <= 0.75, "acc {acc} f {f}");
        }
    }

    #[test]
    fn extremes_saturate_exactly_and_never_panic() {
        for f in [0, ACT_FRAC_BITS, MAX_FRAC_BITS, 63, 64, u32::MAX] {
            assert_eq!(tanh_act(i64::MAX, f), ACT_ONE);
            assert_eq!(tanh_act(i64::MIN, f), -ACT_ONE);
            assert_eq!(tanh_act(0, f), 0);
        }
        assert_eq!(tanh_act(8 << 20, 20), ACT_ONE);
        assert_eq!(
            tanh_act((8 << 20) - 1, 20),
            ACT_ONE,
            "0.99998 rounds to 1.0"
        );
    }
}
