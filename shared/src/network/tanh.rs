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
//! - Cost on Cortex-M4: layer shifts 9..=14 (the trainer's models: 14) take a 32-bit path
//!   (the accumulator fits i32 unless it is saturated, the Q.23 input is one right shift,
//!   the rounding folds into the interpolation): about 20 instructions a neuron, against
//!   about 40 for the 64-bit path every other shift takes. Both give the same bits
//!   (tested against each other).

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

/// `round(65536 · tanh(k / 128))`; see the module doc. Public for a target's own layer
/// kernel ([`super::PackedLayer`]), which must interpolate in this very table.
pub static TANH_TABLE: [u16; TABLE_LEN] = build_table();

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
    if (WORD_MIN_FRAC_BITS..=WORD_MAX_FRAC_BITS).contains(&frac_bits) {
        tanh_act_word(acc, frac_bits - X_FRAC_BITS)
    } else {
        tanh_act_wide(acc, frac_bits)
    }
}

/// The layer weight shifts whose neurons take the 32-bit path: for them `tanh_act` is
/// `±ACT_ONE` if the accumulator does not fit i32 or `x23 = |acc| >> (shift - 9)` is at
/// least `(TANH_TABLE.len() - 1) · 2^16`, else the interpolation of `interpolate_q2_14`
/// at `x23`, negated for a negative accumulator (what a kernel may rely on).
pub const WORD_PATH_SHIFTS: core::ops::RangeInclusive<u8> =
    (WORD_MIN_FRAC_BITS - ACT_FRAC_BITS) as u8..=(WORD_MAX_FRAC_BITS - ACT_FRAC_BITS) as u8;

/// The smallest scale of the 32-bit path: at `f ≥ 23` the Q.23 input is `|acc| >> (f - 23)`,
/// a right shift only.
const WORD_MIN_FRAC_BITS: u32 = X_FRAC_BITS;
/// The largest scale of the 32-bit path: up to `f = 28` (shift 14) the saturation limit
/// `LAST_INDEX · 2^(f-7) ≤ 798 · 2^21 < 2^31`, so an accumulator outside i32 is saturated.
const WORD_MAX_FRAC_BITS: u32 = 28;
const _: () = assert!(((LAST_INDEX as u64) << (WORD_MAX_FRAC_BITS - STEP_BITS)) < 1 << 31);
/// The Q.23 input at and beyond which the result is exactly ±1.
const X_LIMIT: u32 = (LAST_INDEX as u32) << 16;

/// [`tanh_act_wide`] for `frac_bits = 23 + down`, `down ≤ 5`, in 32-bit arithmetic.
///
/// Same bits: `|acc| ≥ 2^31` is at or beyond the limit (above); below it the magnitude is
/// `|acc as i32|` and `x23 = magnitude >> down` exactly, and `x23 ≥ X_LIMIT` iff
/// `magnitude ≥ LAST_INDEX · 2^(f-7)` (the limit is a multiple of `2^down`). The
/// interpolation and rounding then equal the wide path's (see [`interpolate_q2_14`]).
#[inline]
fn tanh_act_word(acc: i64, down: u32) -> i16 {
    let low = acc as i32;
    let x23 = if i64::from(low) == acc {
        low.unsigned_abs() >> (down & 31)
    } else {
        X_LIMIT
    };
    let rounded = if x23 < X_LIMIT {
        interpolate_q2_14(x23)
    } else {
        ACT_ONE
    };
    if acc < 0 { -rounded } else { rounded }
}

/// `tanh(x23 · 2^-23)` rounded to Q2.14, for `x23 < X_LIMIT`: the wide path's
/// `(t0·2^16 + (t1-t0)·fraction + 2^17) >> 18` written as `(t0 + q) >> 2` with
/// `q = ((t1-t0)·fraction + 2^17) >> 16`, which is the same floor (the low 16 bits dropped
/// from `q` cannot carry into bit 18) and cannot overflow (`(t1-t0)·fraction < 2^26`).
#[inline]
fn interpolate_q2_14(x23: u32) -> i16 {
    let index = (x23 >> 16) as usize;
    let fraction = x23 & 0xFFFF;
    let (t0, t1) = match TANH_TABLE.get(index..index + 2) {
        Some(&[t0, t1]) => (u32::from(t0), u32::from(t1)),
        _ => return ACT_ONE,
    };
    // The table is non-decreasing (tested): no underflow.
    let q = ((t1 - t0) * fraction + (1 << 17)) >> 16;
    // ≤ (65535 + 65536 · 2^-6 + 2) / 4 < 2^15.
    ((t0 + q) >> 2) as i16
}

/// The general path (any scale): 64-bit magnitude, then [`tanh_magnitude_q32`].
#[inline]
fn tanh_act_wide(acc: i64, frac_bits: u32) -> i16 {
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

    /// The 32-bit path against the general one: every scale it takes, edges of i32 and
    /// of the saturation limit, every table index at many fractions, random accumulators.
    #[test]
    fn word_path_equals_wide_path() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for f in WORD_MIN_FRAC_BITS..=WORD_MAX_FRAC_BITS {
            let down = f - X_FRAC_BITS;
            let limit = i64::from(X_LIMIT) << down;
            let check = |acc: i64| {
                assert_eq!(
                    tanh_act_word(acc, down),
                    tanh_act_wide(acc, f),
                    "acc {acc} f {f}"
                );
                assert_eq!(tanh_act(acc, f), tanh_act_wide(acc, f), "acc {acc} f {f}");
            };
            for edge in [0, limit, 1 << 31, 1 << 32, 1 << 40, i64::MAX] {
                for d in -3..=3 {
                    check(edge.saturating_add(d));
                    check(-edge.saturating_add(d));
                }
            }
            check(i64::MIN);
            for index in 0..LAST_INDEX as i64 {
                for fraction in [0, 1, 2, 3, 0x7FFF, 0x8000, 0xFFFD, 0xFFFE, 0xFFFF] {
                    let x23 = index << 16 | fraction;
                    for low in [0, (1 << down) - 1] {
                        check((x23 << down) + low);
                        check(-((x23 << down) + low));
                    }
                }
            }
            for _ in 0..200_000 {
                let acc = rng.random_range(-(limit + limit / 8)..=limit + limit / 8);
                check(acc);
            }
        }
        // Every Q.23 input below the limit (f = 23, down = 0), strided over the fraction.
        for x23 in (0..X_LIMIT).step_by(13) {
            let acc = i64::from(x23);
            assert_eq!(tanh_act_word(acc, 0), tanh_act_wide(acc, 23), "x23 {x23}");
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
