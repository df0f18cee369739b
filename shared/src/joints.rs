//! The hand's one joint table (paper Table 1a, docs/method.md §5) and its sensor counts.
//!
//! Order is fixed and is the order of network outputs, joint-target frames and joint-state
//! frames: thumb 1st–4th, then index, middle, ring, little, each 1st–3rd (proximal first).
//! All joints at 0° is an open flat hand, all at their maximum a fist.

/// Number of actuated joints.
pub const JOINT_COUNT: usize = 16;
/// Number of fingertip touch sensors (one per distal phalanx).
pub const TOUCH_COUNT: usize = 5;

/// One joint's name and range of motion in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Finger and phalanx, e.g. `"index_1"` (1 = proximal).
    pub name: &'static str,
    /// Lower end of the range of motion, degrees (≤ 0: 0° is the open flat hand).
    pub min_deg: f32,
    /// Upper end of the range of motion, degrees (> `min_deg`; the maximum is the fist).
    pub max_deg: f32,
}

const fn joint(name: &'static str, min_deg: f32, max_deg: f32) -> Joint {
    Joint {
        name,
        min_deg,
        max_deg,
    }
}

/// Paper Table 1a. The sum of maxima is 1440° (θmax of the fitness, docs/method.md §4.4).
pub const JOINTS: [Joint; JOINT_COUNT] = [
    joint("thumb_1", -10.0, 80.0),
    joint("thumb_2", -10.0, 60.0),
    joint("thumb_3", 0.0, 90.0),
    joint("thumb_4", 0.0, 90.0),
    joint("index_1", -10.0, 90.0),
    joint("index_2", 0.0, 100.0),
    joint("index_3", -45.0, 90.0),
    joint("middle_1", -10.0, 90.0),
    joint("middle_2", 0.0, 100.0),
    joint("middle_3", -45.0, 90.0),
    joint("ring_1", -10.0, 90.0),
    joint("ring_2", 0.0, 100.0),
    joint("ring_3", -45.0, 90.0),
    joint("little_1", -10.0, 90.0),
    joint("little_2", 0.0, 100.0),
    joint("little_3", -45.0, 90.0),
];

/// Names of the touch sensors, in input order.
pub const TOUCH_NAMES: [&str; TOUCH_COUNT] = ["thumb", "index", "middle", "ring", "little"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_spec() {
        let max_sum: f32 = JOINTS.iter().map(|j| j.max_deg).sum();
        assert_eq!(max_sum, 1440.0);
        assert!(JOINTS.iter().all(|j| j.min_deg < j.max_deg));
        assert!(JOINTS.iter().all(|j| j.min_deg <= 0.0 && j.max_deg > 0.0));
    }
}
