//! What a task needs from a world (the rapier hand with its floor and object), and nothing
//! more: joint targets and the base height in, sensors out, one control step at a time.
use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};

/// docs/method.md §6.1: one control step, shared's control period in seconds (0.01 s;
/// physics may sub-step inside it).
pub const CONTROL_STEP_S: f32 = DEFAULT_CONTROL_PERIOD_US as f32 / 1e6;

/// What the sensors read after a step (docs/method.md §4.1, §6.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Eq. 2: each distal phalanx touches the floor or the object. Controller input c(t).
    pub touch: [bool; TOUCH_COUNT],
    /// Eq. 3: `r = 1 - d/dmax` per fingertip ray (dmax = 0.08 m) to the object, 0 when
    /// the ray does not hit it within dmax (the floor is not seen). Fitness only.
    pub rays: [f32; TOUCH_COUNT],
    /// The object's centre height above the floor in metres; `None` without an object.
    /// Fitness only.
    pub object_height_m: Option<f32>,
    /// Whether the object touches the floor (the success rule, docs/method.md §6.12); false
    /// without an object.
    pub object_on_floor: bool,
    /// Whether any fingertip touch sensor touches the object ("released", docs/method.md §6.12).
    pub object_touched: bool,
    /// Current joint angles in degrees, joint order of `shared::joints`.
    pub joint_angles_deg: [f32; JOINT_COUNT],
}

/// One simulated hand in its world.
pub trait World {
    /// Advances one control step of [`CONTROL_STEP_S`]: the joint motors run Eq. 20
    /// towards `targets_centideg` (the CAN joint-target quantisation, 0.01°) while the
    /// hand's base is driven to `base_height_m` above its start pose; returns the sensors
    /// after the step.
    fn step(&mut self, targets_centideg: &[i16; JOINT_COUNT], base_height_m: f32) -> Sensors;

    /// The sensors now, without stepping (the state before the first step).
    fn sensors(&self) -> Sensors;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_control_step_is_the_f32_of_a_hundredth_of_a_second() {
        // The physics (and its golden hash) was tuned with the literal 0.01: the derived
        // constant must be the same f32, bit for bit.
        assert_eq!(CONTROL_STEP_S.to_bits(), 0.01f32.to_bits());
    }
}
