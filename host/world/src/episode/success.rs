//! The success rule of docs/method.md §6.12 (paper §3.3) as a pure function of a trace.
use super::fitness::theta_sum_deg;
use super::trace::Trace;
use crate::schedule::{HOLD_STEPS, RELEASE_STEP};
use crate::world::Sensors;

/// docs/method.md §6.12: "the hand has opened" = joint-angle sum below this (degrees).
pub const RELEASED_MAX_THETA_SUM_DEG: f64 = 360.0;

/// The verdict on one environment-2 episode (serde: it travels between MPI ranks).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outcome {
    /// The object touched the floor at no step of 551–650 (and the trace covers them).
    pub lifted: bool,
    /// At step 1200 the object rests on the floor, no fingertip touch sensor touches it and
    /// the joint-angle sum is below 360° (an object leaning on the open palm still counts).
    pub released: bool,
    /// `lifted && released`.
    pub success: bool,
    /// The paper's release rule (§3.3): on the floor and untouched at step 1200, without
    /// our θsum bound, so Table 3 can be compared on the paper's own terms.
    pub released_paper_rule: bool,
    /// `lifted && released_paper_rule`.
    pub success_paper_rule: bool,
    /// The highest object centre above the floor over the steps (m; 0 without an object).
    pub max_height_m: f32,
    /// The highest rise of the object centre above its height before step 1 (m).
    pub max_lift_m: f32,
}

/// One step of the hold window is good: the object exists and is off the floor.
pub fn held_at(s: &Sensors) -> bool {
    s.object_height_m.is_some() && !s.object_on_floor
}

/// The paper's release condition at the last step: the object rests on the floor and no
/// fingertip touches it (the hand may still be closed around it).
pub fn released_paper_rule_at(s: &Sensors) -> bool {
    s.object_height_m.is_some() && s.object_on_floor && !s.object_touched
}

impl Trace {
    /// The success rule (docs/method.md §6.12) on this trace.
    pub fn outcome(&self) -> Outcome {
        judge(self)
    }
}

/// The release condition at the last step (docs/method.md §6.12): the paper's rule and the
/// hand has opened.
pub fn released_at(s: &Sensors) -> bool {
    released_paper_rule_at(s) && theta_sum_deg(s) < RELEASED_MAX_THETA_SUM_DEG
}

/// Judges a trace whose record `i` is step `i + 1`. A trace without steps 551–650 is not
/// lifted; one without step 1200 is not released.
pub fn judge(trace: &Trace) -> Outcome {
    let at = |step: u32| trace.steps.iter().find(|r| r.step == step);
    let lifted = HOLD_STEPS
        .clone()
        .all(|s| at(s).is_some_and(|r| held_at(&r.sensors)));
    let last = at(RELEASE_STEP).map(|r| &r.sensors);
    let released = last.is_some_and(released_at);
    let released_paper_rule = last.is_some_and(released_paper_rule_at);
    let start = trace.initial.object_height_m.unwrap_or(0.0);
    let heights = trace.steps.iter().filter_map(|r| r.sensors.object_height_m);
    let max_height_m = heights.clone().fold(0.0f32, f32::max);
    let max_lift_m = heights.map(|h| h - start).fold(0.0f32, f32::max);
    Outcome {
        lifted,
        released,
        success: lifted && released,
        released_paper_rule,
        success_paper_rule: lifted && released_paper_rule,
        max_height_m,
        max_lift_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emg_data::Motion;
    use crate::episode::trace::StepRecord;
    use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};

    /// Rests at 0.03 m; lifted by 0.10 during 451–750 (on the floor only outside
    /// 460–740); released open at the end: a successful episode by construction.
    fn good_trace() -> Trace {
        let sensors = |height: f32, on_floor: bool, touched: bool, angle: f32| Sensors {
            touch: [touched; TOUCH_COUNT],
            rays: [0.0; TOUCH_COUNT],
            object_height_m: Some(height),
            object_on_floor: on_floor,
            object_touched: touched,
            joint_angles_deg: [angle; JOINT_COUNT],
        };
        let steps = (1..=1200u32)
            .map(|step| {
                let airborne = (460..=740).contains(&step);
                let height = if airborne { 0.13 } else { 0.03 };
                let closed = step <= 760;
                StepRecord {
                    step,
                    motion: if step <= 750 {
                        Motion::Grasp
                    } else {
                        Motion::Open
                    },
                    base_height_m: 0.0,
                    targets_centideg: [0; JOINT_COUNT],
                    sensors: sensors(height, !airborne, closed, if closed { 70.0 } else { 10.0 }),
                    fitness: 0.0,
                }
            })
            .collect();
        Trace {
            initial: sensors(0.03, true, false, 0.0),
            steps,
        }
    }

    fn edit(trace: &mut Trace, step: u32, f: impl FnOnce(&mut Sensors)) {
        f(&mut trace.steps[step as usize - 1].sensors);
    }

    #[test]
    fn a_lift_held_and_released_succeeds() {
        let outcome = good_trace().outcome();
        assert!(
            outcome.lifted && outcome.released && outcome.success,
            "{outcome:?}"
        );
        assert_eq!(outcome.max_height_m, 0.13);
        // 0.13 − 0.03 = 0.10 (f32 rounding of both).
        assert!((outcome.max_lift_m - 0.10).abs() < 1e-6);
    }

    #[test]
    fn touching_the_floor_once_in_551_to_650_fails_the_lift() {
        for step in [551, 600, 650] {
            let mut trace = good_trace();
            edit(&mut trace, step, |s| s.object_on_floor = true);
            let outcome = trace.outcome();
            assert!(!outcome.lifted && !outcome.success, "step {step}");
            assert!(outcome.released);
        }
        // Outside the hold window the floor does not matter.
        for step in [550, 651] {
            let mut trace = good_trace();
            edit(&mut trace, step, |s| s.object_on_floor = true);
            assert!(trace.outcome().success, "step {step}");
        }
    }

    #[test]
    fn release_needs_floor_no_fingertip_and_an_open_hand() {
        let mut trace = good_trace();
        edit(&mut trace, 1200, |s| s.object_on_floor = false);
        assert!(!trace.outcome().released);
        let mut trace = good_trace();
        edit(&mut trace, 1200, |s| s.object_touched = true);
        assert!(!trace.outcome().released);
        // θsum = 16 · 22.5 = 360: not below 360 → not released; 16 · 22.4 = 358.4 → released.
        let mut trace = good_trace();
        edit(&mut trace, 1200, |s| {
            s.joint_angles_deg = [22.5; JOINT_COUNT]
        });
        assert!(!trace.outcome().released);
        edit(&mut trace, 1200, |s| {
            s.joint_angles_deg = [22.4; JOINT_COUNT]
        });
        assert!(trace.outcome().released);
        // Only step 1200 counts: a touch at 1199 is fine.
        let mut trace = good_trace();
        edit(&mut trace, 1199, |s| s.object_touched = true);
        assert!(trace.outcome().success);
    }

    #[test]
    fn the_paper_rule_drops_only_the_open_hand_bound() {
        let s = |on_floor: bool, touched: bool, angle: f32| Sensors {
            touch: [false; TOUCH_COUNT],
            rays: [0.0; TOUCH_COUNT],
            object_height_m: Some(0.03),
            object_on_floor: on_floor,
            object_touched: touched,
            joint_angles_deg: [angle; JOINT_COUNT],
        };
        // θsum 16 · 70 = 1120 ≥ 360: the paper's release, not ours.
        assert!(released_paper_rule_at(&s(true, false, 70.0)));
        assert!(!released_at(&s(true, false, 70.0)));
        // Open hand: both.
        assert!(
            released_paper_rule_at(&s(true, false, 10.0)) && released_at(&s(true, false, 10.0))
        );
        // Off the floor or touched: neither.
        for bad in [s(false, false, 10.0), s(true, true, 10.0)] {
            assert!(!released_paper_rule_at(&bad) && !released_at(&bad));
        }
        let no_object = Sensors {
            object_height_m: None,
            ..s(true, false, 10.0)
        };
        assert!(!released_paper_rule_at(&no_object));
        // In a trace: a closed hand at step 1200 succeeds by the paper's rule only.
        let mut trace = good_trace();
        edit(&mut trace, 1200, |s| {
            s.joint_angles_deg = [70.0; JOINT_COUNT]
        });
        let outcome = trace.outcome();
        assert!(
            !outcome.success && outcome.success_paper_rule,
            "{outcome:?}"
        );
        assert!(good_trace().outcome().success_paper_rule);
        // A failed lift fails both.
        edit(&mut trace, 600, |s| s.object_on_floor = true);
        assert!(!trace.outcome().success_paper_rule);
    }

    #[test]
    fn short_traces_and_worlds_without_an_object_fail() {
        let mut trace = good_trace();
        trace.steps.truncate(1199);
        let outcome = trace.outcome();
        assert!(outcome.lifted && !outcome.released);
        trace.steps.truncate(600);
        assert!(!trace.outcome().lifted);
        let mut trace = good_trace();
        for r in &mut trace.steps {
            r.sensors.object_height_m = None;
        }
        let outcome = trace.outcome();
        assert!(!outcome.lifted && !outcome.released);
        assert_eq!(outcome.max_height_m, 0.0);
    }
}
