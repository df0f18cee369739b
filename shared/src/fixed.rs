//! The one activation format shared by the feature chain and the network.
//!
//! Features, touch inputs and neuron states are `i16` in **Q2.14**: `1.0 == 16384`,
//! representable range `[-2, 2)`. Q2.14 rather than Q1.15 so that the values the
//! controller sees most often — a saturated feature (`x = 1`, Eq. 25), a closed
//! touch sensor (`c = 1`) and a saturated neuron — are exact.

/// Fractional bits of an activation.
pub const ACT_FRAC_BITS: u32 = 14;
/// `1.0` as an activation.
pub const ACT_ONE: i16 = 1 << ACT_FRAC_BITS;

/// An activation as f32 (exact: every Q2.14 value is an f32).
#[inline]
pub fn act_to_f32(q: i16) -> f32 {
    f32::from(q) / f32::from(ACT_ONE)
}

/// The nearest activation to `x`, saturating to the representable range; NaN maps to 0.
#[inline]
pub fn act_from_f32(x: f32) -> i16 {
    let scaled = libm::roundf(x * f32::from(ACT_ONE));
    // `as` saturates on overflow and maps NaN to 0: exactly the documented behaviour.
    scaled as i16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_is_exact_and_conversion_round_trips() {
        assert_eq!(act_to_f32(ACT_ONE), 1.0);
        assert_eq!(act_from_f32(1.0), ACT_ONE);
        assert_eq!(act_from_f32(-1.0), -ACT_ONE);
        for q in [i16::MIN, -12345, -1, 0, 1, 777, i16::MAX] {
            assert_eq!(act_from_f32(act_to_f32(q)), q);
        }
    }

    #[test]
    fn conversion_saturates_and_never_wraps() {
        assert_eq!(act_from_f32(5.0), i16::MAX);
        assert_eq!(act_from_f32(-5.0), i16::MIN);
        assert_eq!(act_from_f32(f32::INFINITY), i16::MAX);
        assert_eq!(act_from_f32(f32::NAN), 0);
    }
}
