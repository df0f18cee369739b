//! The paper's pickup episode with a scripted hand instead of a network: the base
//! trajectory of docs/method.md §6.6, a grasp posture for steps 1–750 and the open hand after. Used
//! by `myogrip bench sim`, by `bench/mujoco_ratio.sh` (which replays the same script in
//! MuJoCo) and by the hold test.
use std::time::Instant;

use myogrip_shared::joints::{JOINT_COUNT, JOINTS};

use crate::episode::world::{Sensors, World};
use crate::tasks::success;

/// Tgen (docs/method.md §2).
pub const EPISODE_STEPS: u32 = 1200;
/// Last step of sequence 2's grasp EMG (1-based).
pub const GRASP_END_STEP: u32 = 750;
/// The lift of docs/method.md §6.6 (m).
pub const LIFT_M: f32 = 0.10;
/// The hold-in-the-air window of the success rule (docs/method.md §6.12; 1-based, inclusive).
pub const HOLD_WINDOW: (u32, u32) = (*success::HOLD_STEPS.start(), *success::HOLD_STEPS.end());

/// docs/method.md §6.6: the base height above its start pose at 1-based `step`: 0 for
/// 1–450, rising linearly to 0.10 m over 451–550, held over 551–650, descending linearly
/// over 651–750, 0 after.
pub fn base_height_m(step: u32) -> f32 {
    match step {
        0..=450 => 0.0,
        451..=550 => LIFT_M * (step - 450) as f32 / 100.0,
        551..=650 => LIFT_M,
        651..=750 => LIFT_M * (750 - step) as f32 / 100.0,
        _ => 0.0,
    }
}

/// The scripted grasp: this fraction of every joint's maximum (docs/method.md §6.6: the maxima are
/// the fist). 0.8 held Cuboid0 and Sphere2 each at 7 of 8 positions (indices 0–7);
/// 0.9 and 1.0 held 5–7 of 8.
pub const GRASP_FRACTION: f32 = 0.8;

/// Joint targets of the scripted grasp in centidegrees (the CAN quantisation).
pub fn grasp_targets_centideg() -> [i16; JOINT_COUNT] {
    core::array::from_fn(|j| (JOINTS[j].max_deg * GRASP_FRACTION * 100.0).round() as i16)
}

/// The scripted targets at 1-based `step`: the grasp through step 750, open (all 0) after.
pub fn scripted_targets(step: u32) -> [i16; JOINT_COUNT] {
    if step <= GRASP_END_STEP {
        grasp_targets_centideg()
    } else {
        [0; JOINT_COUNT]
    }
}

/// What a scripted pickup did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickupOutcome {
    /// The object never touched the floor during the hold window (docs/method.md §6.12).
    pub held: bool,
    /// The object rests on the floor at the last step, untouched by any fingertip, with the
    /// hand open (the release rule of docs/method.md §6.12, `tasks::success::released_at`).
    pub released: bool,
    /// Highest object centre reached (m above the floor).
    pub max_height_m: f32,
    /// Lowest object centre during the hold window (m).
    pub min_hold_height_m: f32,
    /// Sensors after the last step.
    pub last: Sensors,
}

/// Timing of one episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickupTiming {
    pub steps: u32,
    pub total_s: f64,
    /// Steps in which any fingertip touched the object, and the time they took.
    pub contact_steps: u32,
    pub contact_s: f64,
}

/// Accumulates a [`PickupOutcome`] step by step.
struct Judge {
    held: bool,
    max_height_m: f32,
    min_hold_height_m: f32,
}

impl Judge {
    fn new() -> Self {
        Self {
            held: true,
            max_height_m: f32::MIN,
            min_hold_height_m: f32::MAX,
        }
    }

    fn record(&mut self, step: u32, s: &Sensors) {
        let h = s.object_height_m.unwrap_or(0.0);
        self.max_height_m = self.max_height_m.max(h);
        if (HOLD_WINDOW.0..=HOLD_WINDOW.1).contains(&step) {
            self.held &= success::held_at(s);
            self.min_hold_height_m = self.min_hold_height_m.min(h);
        }
    }

    fn finish(self, last: Sensors) -> PickupOutcome {
        PickupOutcome {
            held: self.held,
            released: success::released_at(&last),
            max_height_m: self.max_height_m,
            min_hold_height_m: self.min_hold_height_m,
            last,
        }
    }
}

/// Runs the scripted pickup on `world` (already reset), calling `each` after every step.
pub fn pickup(world: &mut impl World, mut each: impl FnMut(u32, &Sensors)) -> PickupOutcome {
    let mut judge = Judge::new();
    let mut last = world.sensors();
    for step in 1..=EPISODE_STEPS {
        last = world.step(&scripted_targets(step), base_height_m(step));
        judge.record(step, &last);
        each(step, &last);
    }
    judge.finish(last)
}

/// Runs the scripted pickup and times every step (wall clock, this thread).
pub fn timed_pickup(world: &mut impl World) -> (PickupOutcome, PickupTiming) {
    let mut timing = PickupTiming {
        steps: 0,
        total_s: 0.0,
        contact_steps: 0,
        contact_s: 0.0,
    };
    let mut judge = Judge::new();
    let mut last = world.sensors();
    for step in 1..=EPISODE_STEPS {
        let targets = scripted_targets(step);
        let h = base_height_m(step);
        let t0 = Instant::now();
        last = world.step(&targets, h);
        let dt = t0.elapsed().as_secs_f64();
        timing.steps += 1;
        timing.total_s += dt;
        if last.object_touched {
            timing.contact_steps += 1;
            timing.contact_s += dt;
        }
        judge.record(step, &last);
    }
    (judge.finish(last), timing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_trajectory_is_spec_4() {
        assert_eq!(base_height_m(1), 0.0);
        assert_eq!(base_height_m(450), 0.0);
        assert!((base_height_m(500) - 0.05).abs() < 1e-7);
        assert!((base_height_m(550) - 0.10).abs() < 1e-7);
        assert_eq!(base_height_m(600), LIFT_M);
        assert!((base_height_m(700) - 0.05).abs() < 1e-7);
        assert_eq!(base_height_m(750), 0.0);
        assert_eq!(base_height_m(1200), 0.0);
    }

    #[test]
    fn grasp_targets_are_inside_the_joint_table() {
        let g = grasp_targets_centideg();
        for (j, t) in g.iter().enumerate() {
            let deg = f32::from(*t) / 100.0;
            assert!(deg > 0.0 && deg <= JOINTS[j].max_deg);
        }
        assert_eq!(scripted_targets(751), [0; JOINT_COUNT]);
    }
}
