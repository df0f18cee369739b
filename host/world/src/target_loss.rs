//! Joint-target frames lost on the way to the hand, in training: the loss the SIL's
//! frame-loss test injects in the hand's receive path (hil-sim `HandOptions::drop_targets`),
//! here a wrapper around any [`World`]. The targets go to the hand in one frame per
//! [`JointGroup`]; a lost frame leaves its joints at the target the hand last received,
//! the others move on.
//!
//! The loss pattern is seeded and starts again at every [`ResetWorld::reset_world`], so an
//! individual's fitness stays a function of its weights alone (common random numbers, as
//! the fixed training placements are).
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::protocol::JointGroup;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::episode::ResetWorld;
use crate::world::{Sensors, World};

/// A world whose joint-target frames are each lost with probability `per_mille / 1000`.
#[derive(Clone)]
pub struct TargetLoss<W> {
    inner: W,
    per_mille: u16,
    seed: u64,
    rng: ChaCha8Rng,
    /// What the hand holds: the targets of the frames that arrived.
    received: [i16; JOINT_COUNT],
}

impl<W> TargetLoss<W> {
    /// `per_mille` 0 passes every frame (the world as it is). The hand starts holding the
    /// open posture (all targets 0), as hil-sim's hand does.
    pub fn new(inner: W, per_mille: u16, seed: u64) -> TargetLoss<W> {
        TargetLoss {
            inner,
            per_mille: per_mille.min(1000),
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            received: [0; JOINT_COUNT],
        }
    }

    pub fn inner(&self) -> &W {
        &self.inner
    }
}

impl<W: World> World for TargetLoss<W> {
    fn step(&mut self, targets_centideg: &[i16; JOINT_COUNT], base_height_m: f32) -> Sensors {
        for group in JointGroup::ALL {
            let lost = self.per_mille > 0 && self.rng.random_range(0..1000) < self.per_mille;
            if !lost {
                let joints = group.joints();
                self.received[joints.clone()].copy_from_slice(&targets_centideg[joints]);
            }
        }
        self.inner.step(&self.received, base_height_m)
    }

    fn sensors(&self) -> Sensors {
        self.inner.sensors()
    }
}

impl<W: ResetWorld> ResetWorld for TargetLoss<W> {
    fn reset_world(&mut self) {
        self.inner.reset_world();
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.received = [0; JOINT_COUNT];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records the targets it is stepped with.
    #[derive(Default)]
    struct Recorder {
        seen: Vec<[i16; JOINT_COUNT]>,
    }

    impl World for Recorder {
        fn step(&mut self, targets: &[i16; JOINT_COUNT], _: f32) -> Sensors {
            self.seen.push(*targets);
            self.sensors()
        }
        fn sensors(&self) -> Sensors {
            Sensors {
                touch: [false; 5],
                rays: [0.0; 5],
                object_height_m: None,
                object_on_floor: false,
                object_touched: false,
                joint_angles_deg: [0.0; JOINT_COUNT],
            }
        }
    }

    impl ResetWorld for Recorder {
        fn reset_world(&mut self) {
            self.seen.clear();
        }
    }

    /// Steps `w` with targets that name their step, and counts the frames that arrived.
    fn drive(w: &mut TargetLoss<Recorder>, steps: i16) -> usize {
        for t in 1..=steps {
            w.step(&[t; JOINT_COUNT], 0.0);
        }
        let mut arrived = 0;
        let mut held = [0i16; JOINT_COUNT];
        for (k, seen) in w.inner().seen.iter().enumerate() {
            for group in JointGroup::ALL {
                let joints = group.joints();
                let now = &seen[joints.clone()];
                // A frame arrives whole or not at all: its joints are this step's or
                // all still what they held.
                if now.iter().all(|&a| a == k as i16 + 1) {
                    arrived += 1;
                } else {
                    assert_eq!(now, &held[joints.clone()], "step {k} {group:?}");
                }
                held[joints.clone()].copy_from_slice(now);
            }
        }
        arrived
    }

    #[test]
    fn about_the_asked_share_of_frames_is_lost_and_a_lost_frame_holds_its_joints() {
        let mut w = TargetLoss::new(Recorder::default(), 50, 7);
        let frames = 4000 * JointGroup::ALL.len();
        let lost = frames - drive(&mut w, 4000);
        // 5 % of 16 000 frames: 800 expected, σ ≈ 28.
        assert!((700..=900).contains(&lost), "{lost} of {frames} lost");
    }

    #[test]
    fn no_loss_passes_every_target_and_a_reset_replays_the_same_pattern() {
        let mut clean = TargetLoss::new(Recorder::default(), 0, 7);
        assert_eq!(drive(&mut clean, 100), 100 * JointGroup::ALL.len());
        let mut w = TargetLoss::new(Recorder::default(), 100, 7);
        drive(&mut w, 300);
        let first = w.inner().seen.clone();
        w.reset_world();
        drive(&mut w, 300);
        assert_eq!(w.inner().seen, first);
        let mut other = TargetLoss::new(Recorder::default(), 100, 8);
        drive(&mut other, 300);
        assert_ne!(other.inner().seen, first, "another seed, another pattern");
    }
}
