//! The paper's schedule (docs/method.md §2, §6.6, §6.12): the two environments, the episode
//! length Tgen, when the grasp EMG ends, the hand base's height above its start pose per
//! step (the controller never lifts, the base moves by itself), and the steps the success
//! rule looks at. Nothing here depends on the rest of the crate: the episodes, the success
//! rule, the scripted bench pickup and the MuJoCo export all read their timing from here.

/// The two environments of paper §2.4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Env {
    /// Open/close learning, no object.
    One,
    /// Pickup of one object.
    Two,
}

/// Tgen (docs/method.md §2).
pub const EPISODE_STEPS: u32 = 1200;
/// Last step of sequence 2's grasp EMG (1-based).
pub const GRASP_END_STEP: u32 = 750;
/// The lift of environment 2 (docs/method.md §6.6; m).
pub const LIFT_M: f32 = 0.10;
/// Steps in which the object must not touch the floor (the hold in the air; docs/method.md
/// §6.12, 1-based, inclusive).
pub const HOLD_STEPS: std::ops::RangeInclusive<u32> = 551..=650;
/// The step at which the object must have been released.
pub const RELEASE_STEP: u32 = 1200;

/// Environment 1's base height above the start pose (m). **Decision:** held at the start
/// pose for the whole episode, in the world the simulator builds for environment 1 (the
/// start pose over the floor, no object: `physics::WorldConfig::floor` documents why the floor
/// stays), so the hand never moves by itself and no step of the base disturbs the fingers.
pub const ENV1_BASE_HEIGHT_M: f32 = 0.0;

/// docs/method.md §6.6: environment 2's base height above its start pose at 1-based `step`:
/// 0 for 1–450, rising linearly to 0.10 m over 451–550, held over 551–650, descending
/// linearly over 651–750, 0 after. The network episodes, the scripted bench pickup and the
/// MuJoCo bench all use it.
pub fn env2_base_height_m(step: u32) -> f32 {
    match step {
        0..=450 => 0.0,
        451..=550 => LIFT_M * (step - 450) as f32 / 100.0,
        551..=650 => LIFT_M,
        651..=750 => LIFT_M * (750 - step) as f32 / 100.0,
        _ => 0.0,
    }
}

/// The base height commanded at `step` (1-based) in `env`.
pub fn base_height_m(env: Env, step: usize) -> f32 {
    match env {
        Env::One => ENV1_BASE_HEIGHT_M,
        Env::Two => env2_base_height_m(u32::try_from(step).unwrap_or(u32::MAX)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_trajectory_is_spec_4() {
        assert_eq!(env2_base_height_m(1), 0.0);
        assert_eq!(env2_base_height_m(450), 0.0);
        assert!((env2_base_height_m(500) - 0.05).abs() < 1e-7);
        assert!((env2_base_height_m(550) - 0.10).abs() < 1e-7);
        assert_eq!(env2_base_height_m(600), LIFT_M);
        assert!((env2_base_height_m(700) - 0.05).abs() < 1e-7);
        assert_eq!(env2_base_height_m(750), 0.0);
        assert_eq!(env2_base_height_m(1200), 0.0);
    }

    #[test]
    fn environment_2_follows_the_spec_profile() {
        let h = |s| base_height_m(Env::Two, s);
        for s in [1, 200, 450] {
            assert_eq!(h(s), 0.0, "step {s}");
        }
        // 451: 0.10·1/100 = 0.001; 500: 0.10·50/100 = 0.05; 550: 0.10.
        assert!((h(451) - 0.001).abs() < 1e-7);
        assert!((h(500) - 0.05).abs() < 1e-7);
        assert_eq!(h(550), 0.10);
        for s in [551, 600, 650] {
            assert_eq!(h(s), 0.10, "step {s}");
        }
        // 651: 0.10·99/100 = 0.099; 700: 0.05; 749: 0.001; 750: 0.
        assert!((h(651) - 0.099).abs() < 1e-7);
        assert!((h(700) - 0.05).abs() < 1e-7);
        assert!((h(749) - 0.001).abs() < 1e-7);
        for s in [750, 751, 1000, 1200, 5000] {
            assert_eq!(h(s), 0.0, "step {s}");
        }
        // Monotone up, then down.
        for s in 451..=550 {
            assert!(h(s) > h(s - 1));
        }
        for s in 651..=750 {
            assert!(h(s) < h(s - 1));
        }
    }

    #[test]
    fn environment_1_holds_at_the_start_pose() {
        assert!((1..=1200).all(|s| base_height_m(Env::One, s) == ENV1_BASE_HEIGHT_M));
        assert_eq!(ENV1_BASE_HEIGHT_M, 0.0);
    }
}
