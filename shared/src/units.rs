//! Units at public API boundaries: a sampling rate in millihertz, a joint angle in
//! centidegrees, an activation in Q2.14.
//!
//! Each is a `#[repr(transparent)]` newtype over the integer the wire, the model file and
//! the kernels carry, with `const fn` constructors and accessors, so a value keeps its unit
//! across a call and compiles to the bare integer. Serde sees the integer (the model file's
//! bytes do not depend on the wrapper). The bit-exact kernels take the raw integers (from
//! [`MilliHertz::get`], [`Centidegrees::get`], [`Q2_14::get`]) and do their own arithmetic.
//!
//! Where they stand: every sampling rate ([`FeatureParams::rate`](crate::emg::FeatureParams),
//! [`TickSchedule::new`](crate::emg::TickSchedule::new),
//! [`sample_time_us`](crate::emg::sample_time_us), the high-pass designs); the decoded
//! joint frames ([`JointAngles::angles`](crate::protocol::JointAngles)); Eq. 19 for one
//! joint ([`target_centideg`](crate::network::target_centideg): `Q2_14` in, `Centidegrees`
//! out). The 16-joint arrays and the feature frames stay `i16` words: they are the
//! kernels' operands.
//!
//! Why not the `fixed` crate (`I2F14` and friends) or `uom`: the kernels need their own
//! rounding and saturation on raw words (bit-exact with the test vectors and with the
//! `asm!` paths), so a library's arithmetic would sit unused; what is wanted at the
//! boundaries is only a name for the unit, which these few lines give without new
//! dependencies or a `defmt::Format` gap on the firmware. `uom`'s float quantities do not
//! fit integer wire formats at all.

use crate::fixed::{ACT_FRAC_BITS, act_from_f32, act_to_f32};

/// A frequency in millihertz (`2_667_683` = 2667.683 Hz): integer so that the tick schedule
/// is exact integer arithmetic on every target.
#[repr(transparent)]
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(transparent)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MilliHertz(u32);

impl MilliHertz {
    /// `millihertz` mHz.
    pub const fn new(millihertz: u32) -> MilliHertz {
        MilliHertz(millihertz)
    }

    /// The frequency in mHz.
    pub const fn get(self) -> u32 {
        self.0
    }

    /// The frequency in Hz (exact: every `u32` is an `f64`).
    pub fn hz(self) -> f64 {
        f64::from(self.0) / 1000.0
    }
}

impl core::fmt::Display for MilliHertz {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}.{:03} Hz", self.0 / 1000, self.0 % 1000)
    }
}

/// A joint angle in centidegrees (0.01°, `-327.68°..=327.67°`): the CAN protocol's unit.
#[repr(transparent)]
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(transparent)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Centidegrees(i16);

impl Centidegrees {
    /// `centidegrees` × 0.01°.
    pub const fn new(centidegrees: i16) -> Centidegrees {
        Centidegrees(centidegrees)
    }

    /// The angle in centidegrees.
    pub const fn get(self) -> i16 {
        self.0
    }

    /// The angle in degrees (exact to f32 rounding of `cdeg / 100`).
    pub fn degrees(self) -> f32 {
        f32::from(self.0) / 100.0
    }
}

/// An activation in Q2.14 (`1.0 == 16384`, range `[-2, 2)`; [`crate::fixed`]): the format
/// of features, touch inputs, neuron states and network outputs.
#[repr(transparent)]
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(transparent)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[allow(non_camel_case_types)] // the format's usual name
pub struct Q2_14(i16);

impl Q2_14 {
    /// Fractional bits.
    pub const FRAC_BITS: u32 = ACT_FRAC_BITS;
    /// `1.0`.
    pub const ONE: Q2_14 = Q2_14(1 << ACT_FRAC_BITS);

    /// The activation whose raw word is `raw` (`raw / 16384`).
    pub const fn from_bits(raw: i16) -> Q2_14 {
        Q2_14(raw)
    }

    /// The raw word.
    pub const fn get(self) -> i16 {
        self.0
    }

    /// The value as f32 (exact).
    pub fn to_f32(self) -> f32 {
        act_to_f32(self.0)
    }

    /// The nearest activation to `x`, saturating; NaN maps to 0 ([`act_from_f32`]).
    pub fn from_f32(x: f32) -> Q2_14 {
        Q2_14(act_from_f32(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrappers_keep_the_integer_and_print_the_unit() {
        let rate = MilliHertz::new(2_667_683);
        assert_eq!(rate.get(), 2_667_683);
        assert_eq!(rate.hz(), 2667.683);
        assert_eq!(std::format!("{rate}"), "2667.683 Hz");
        assert_eq!(
            std::format!("{}", MilliHertz::new(1_000_005)),
            "1000.005 Hz"
        );
        assert_eq!(Centidegrees::new(-1234).degrees(), -12.34);
        assert_eq!(Q2_14::ONE.to_f32(), 1.0);
        assert_eq!(Q2_14::from_f32(-0.5).get(), -8192);
    }

    #[test]
    fn serde_sees_the_bare_integer() {
        let mut a = [0u8; 8];
        let mut b = [0u8; 8];
        let wrapped = postcard::to_slice(&MilliHertz::new(2_667_683), &mut a).unwrap();
        let bare = postcard::to_slice(&2_667_683u32, &mut b).unwrap();
        assert_eq!(wrapped, bare);
        let wrapped = postcard::to_slice(&Centidegrees::new(-300), &mut a).unwrap();
        let bare = postcard::to_slice(&-300i16, &mut b).unwrap();
        assert_eq!(wrapped, bare);
    }
}
