//! Joint targets from network outputs, Eq. 19 with θmin (docs/method.md §4.6, §6.5):
//! `θ = θmin + (0.5·y + 0.5)(θmax − θmin)`.

use crate::fixed::ACT_ONE;
use crate::joints::{JOINT_COUNT, JOINTS, Joint};
use crate::units::{Centidegrees, Q2_14};

/// A joint's range in centidegrees (0.01°, the CAN joint-target resolution).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointRangeCentideg {
    /// θmin of Eq. 19, the target of output −1, centidegrees.
    pub min: i16,
    /// θmax of Eq. 19, the target of output +1, centidegrees; above `min` in every
    /// accepted model's joint table.
    pub max: i16,
}

/// [`JOINTS`] in centidegrees, built at compile time (which fails if a limit is not a
/// whole number of centidegrees).
pub const JOINT_RANGES_CENTIDEG: [JointRangeCentideg; JOINT_COUNT] = {
    let mut ranges = [JointRangeCentideg { min: 0, max: 0 }; JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        ranges[i] = JointRangeCentideg {
            min: centideg(JOINTS[i].min_deg),
            max: centideg(JOINTS[i].max_deg),
        };
        i += 1;
    }
    ranges
};

const fn centideg(deg: f32) -> i16 {
    let scaled = deg * 100.0;
    // Round half away from zero (`as` truncates), then insist the value was exact.
    let cd = if scaled >= 0.0 {
        (scaled + 0.5) as i16
    } else {
        (scaled - 0.5) as i16
    };
    assert!(
        cd as f32 == scaled,
        "joint limit is not a whole number of centidegrees"
    );
    cd
}

/// Eq. 19 in exact integer arithmetic: `y` is a Q2.14 output, clamped to `[-1, 1]`;
/// the result is `min + round((y + 1)/2 · (max − min))` centidegrees, rounded half up
/// (toward +∞), so `y = -1, 0, 1` give `min`, the midpoint (exact when the span is even,
/// as for every joint in the table) and `max` exactly. Always within `[min, max]`.
pub fn target_centideg(range: JointRangeCentideg, y: Q2_14) -> Centidegrees {
    let (low, high) = (range.min.min(range.max), range.max.max(range.min));
    let span = i32::from(range.max) - i32::from(range.min); // |span| ≤ 65535
    let target = eq19(i32::from(range.min), span, y.get()).clamp(i32::from(low), i32::from(high));
    // Within [low, high] ⊂ i16 after the clamp.
    Centidegrees::new(target as i16)
}

/// `min + round((y + 1)/2 · span)` before [`target_centideg`]'s final clamp.
#[inline(always)]
fn eq19(min: i32, span: i32, y: i16) -> i32 {
    let u = i32::from(y.clamp(-ACT_ONE, ACT_ONE)) + i32::from(ACT_ONE); // 0..=32768
    // |u · span| ≤ 32768 · 65535 = 2147450880 and + 16384 stays below i32::MAX.
    let offset = (u * span + (1 << 14)) >> 15;
    min + offset
}

/// `(min, span)` of every joint of [`JOINT_RANGES_CENTIDEG`]. Building it fails at compile
/// time unless every range has `min ≤ max`: then `0 ≤ offset ≤ span` (`u ≤ 32768` gives
/// `offset ≤ (32768 · span + 2^14) >> 15 = span`), so [`target_centideg`]'s final clamp
/// never binds and [`targets_centideg`] leaves it out.
const EQ19_JOINTS: [(i32, i32); JOINT_COUNT] = {
    let mut joints = [(0, 0); JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        let r = JOINT_RANGES_CENTIDEG[i];
        assert!(r.min <= r.max, "a joint range is reversed");
        joints[i] = (r.min as i32, r.max as i32 - r.min as i32);
        i += 1;
    }
    joints
};

/// [`target_centideg`] for every joint of [`JOINTS`], in joint order. Raw words in and out
/// (Q2.14 outputs, centidegree targets): the arrays the kernels and the rate limit work on.
pub fn targets_centideg(outputs: &[i16; JOINT_COUNT]) -> [i16; JOINT_COUNT] {
    let mut targets = [0; JOINT_COUNT];
    for ((target, &y), &(min, span)) in targets.iter_mut().zip(outputs).zip(&EQ19_JOINTS) {
        // In [min, max] ⊂ i16 (see EQ19_JOINTS).
        *target = eq19(min, span, y) as i16;
    }
    targets
}

/// Eq. 19 in f32 degrees, `y` clamped to `[-1, 1]` (NaN stays NaN).
pub fn target_deg(joint: &Joint, y: f32) -> f32 {
    let y = y.clamp(-1.0, 1.0);
    joint.min_deg + (0.5 * y + 0.5) * (joint.max_deg - joint.min_deg)
}

/// [`target_deg`] for every joint of [`JOINTS`], in joint order.
pub fn targets_deg(outputs: &[f32; JOINT_COUNT]) -> [f32; JOINT_COUNT] {
    let mut targets = [0.0; JOINT_COUNT];
    for ((target, &y), joint) in targets.iter_mut().zip(outputs).zip(&JOINTS) {
        *target = target_deg(joint, y);
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed::act_to_f32;

    #[test]
    fn ranges_are_the_joint_table_in_centidegrees() {
        for (range, joint) in JOINT_RANGES_CENTIDEG.iter().zip(&JOINTS) {
            assert_eq!(
                f32::from(range.min),
                joint.min_deg * 100.0,
                "{}",
                joint.name
            );
            assert_eq!(
                f32::from(range.max),
                joint.max_deg * 100.0,
                "{}",
                joint.name
            );
        }
        assert_eq!(
            JOINT_RANGES_CENTIDEG[6],
            JointRangeCentideg {
                min: -4500,
                max: 9000
            }
        );
    }

    #[test]
    fn eq19_endpoints_and_midpoint_are_exact_for_every_joint() {
        let at = |y: i16| targets_centideg(&[y; JOINT_COUNT]);
        let at_deg = |y: f32| targets_deg(&[y; JOINT_COUNT]);
        for (i, joint) in JOINTS.iter().enumerate() {
            let r = JOINT_RANGES_CENTIDEG[i];
            assert_eq!(at(-ACT_ONE)[i], r.min, "{}", joint.name);
            assert_eq!(at(ACT_ONE)[i], r.max, "{}", joint.name);
            assert_eq!(at(0)[i], (r.min + r.max) / 2, "{}", joint.name);
            assert_eq!(2 * i32::from(at(0)[i]), i32::from(r.min) + i32::from(r.max));
            assert_eq!(at_deg(-1.0)[i], joint.min_deg, "{}", joint.name);
            assert_eq!(at_deg(1.0)[i], joint.max_deg, "{}", joint.name);
            assert_eq!(
                at_deg(0.0)[i],
                (joint.min_deg + joint.max_deg) / 2.0,
                "{}",
                joint.name
            );
        }
    }

    #[test]
    fn out_of_range_outputs_clamp_to_the_joint_range() {
        for (i, joint) in JOINTS.iter().enumerate() {
            let r = JOINT_RANGES_CENTIDEG[i];
            assert_eq!(targets_centideg(&[i16::MAX; JOINT_COUNT])[i], r.max);
            assert_eq!(targets_centideg(&[i16::MIN; JOINT_COUNT])[i], r.min);
            assert_eq!(targets_deg(&[5.0; JOINT_COUNT])[i], joint.max_deg);
            assert_eq!(targets_deg(&[-5.0; JOINT_COUNT])[i], joint.min_deg);
        }
    }

    #[test]
    fn fixed_and_f32_agree_to_half_a_centidegree_and_are_monotone() {
        for (i, joint) in JOINTS.iter().enumerate() {
            let mut last = i16::MIN;
            for y in (-ACT_ONE..=ACT_ONE).step_by(7) {
                let fixed = target_centideg(JOINT_RANGES_CENTIDEG[i], Q2_14::from_bits(y)).get();
                let float = target_deg(joint, act_to_f32(y)) * 100.0;
                assert!(
                    (f32::from(fixed) - float).abs() <= 0.5 + 1e-3,
                    "{} y {y}",
                    joint.name
                );
                assert!(fixed >= last);
                last = fixed;
            }
        }
    }

    #[test]
    fn targets_of_the_joint_table_equal_target_centideg_for_every_output() {
        for y in i16::MIN..=i16::MAX {
            let targets = targets_centideg(&[y; JOINT_COUNT]);
            for (i, &range) in JOINT_RANGES_CENTIDEG.iter().enumerate() {
                assert_eq!(
                    targets[i],
                    target_centideg(range, Q2_14::from_bits(y)).get(),
                    "joint {i} y {y}"
                );
            }
        }
    }

    #[test]
    fn any_range_is_safe_even_reversed_or_full_width() {
        let wide = JointRangeCentideg {
            min: i16::MIN,
            max: i16::MAX,
        };
        assert_eq!(
            target_centideg(wide, Q2_14::from_bits(-ACT_ONE)).get(),
            i16::MIN
        );
        assert_eq!(target_centideg(wide, Q2_14::ONE).get(), i16::MAX);
        let reversed = JointRangeCentideg {
            min: 1000,
            max: -1000,
        };
        for y in [i16::MIN, -ACT_ONE, 0, ACT_ONE, i16::MAX] {
            let t = target_centideg(reversed, Q2_14::from_bits(y)).get();
            assert!((-1000..=1000).contains(&t));
        }
        assert_eq!(target_centideg(reversed, Q2_14::ONE).get(), -1000);
    }
}
