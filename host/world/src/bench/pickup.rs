//! The paper's pickup episode with a scripted hand instead of a network: the base
//! trajectory of docs/method.md §6.6, a grasp posture for steps 1–750 and the open hand after. Used
//! by `myogrip bench sim`, by `bench/mujoco_ratio.sh` (which replays the same script in
//! MuJoCo) and by the hold test.
use std::time::Instant;

use myogrip_shared::joints::{JOINT_COUNT, JOINTS};

use crate::episode::success;
use crate::schedule::{EPISODE_STEPS, GRASP_END_STEP, HOLD_STEPS, env2_base_height_m};
use crate::world::{Sensors, World};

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
    posture_targets(grasp_targets_centideg(), step)
}

/// `grasp` through step 750, open (all 0) after.
fn posture_targets(grasp: [i16; JOINT_COUNT], step: u32) -> [i16; JOINT_COUNT] {
    if step <= GRASP_END_STEP {
        grasp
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
    /// hand open (the release rule of docs/method.md §6.12, `episode::success::released_at`).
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
        if HOLD_STEPS.contains(&step) {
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
pub fn pickup(world: &mut impl World, each: impl FnMut(u32, &Sensors)) -> PickupOutcome {
    posture_pickup(world, grasp_targets_centideg(), each)
}

/// The scripted pickup with `grasp` (joint targets in centidegrees) as its posture.
pub fn posture_pickup(
    world: &mut impl World,
    grasp: [i16; JOINT_COUNT],
    mut each: impl FnMut(u32, &Sensors),
) -> PickupOutcome {
    let mut judge = Judge::new();
    let mut last = world.sensors();
    for step in 1..=EPISODE_STEPS {
        last = world.step(&posture_targets(grasp, step), env2_base_height_m(step));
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
        let h = env2_base_height_m(step);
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
    fn grasp_targets_are_inside_the_joint_table() {
        let g = grasp_targets_centideg();
        for (j, t) in g.iter().enumerate() {
            let deg = f32::from(*t) / 100.0;
            assert!(deg > 0.0 && deg <= JOINTS[j].max_deg);
        }
        assert_eq!(scripted_targets(751), [0; JOINT_COUNT]);
    }
}
