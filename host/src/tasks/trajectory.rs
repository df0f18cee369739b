//! The hand base's height above its start pose per step (docs/method.md §6.6): the controller never
//! lifts, the base moves by itself.
use super::Env;

/// The lift of environment 2 (m).
pub use crate::sim::episode::LIFT_M;
/// Environment 1's base height above the start pose (m). **Decision:** held at the start
/// pose for the whole episode, in the world the simulator builds for environment 1 (the
/// start pose over the floor, no object: `sim::WorldConfig::floor` documents why the floor
/// stays), so the hand never moves by itself and no step of the base disturbs the fingers.
pub const ENV1_BASE_HEIGHT_M: f32 = 0.0;

/// The base height commanded at `step` (1-based). Environment 2 follows the lift of
/// docs/method.md §6.6, defined once in [`crate::sim::episode::base_height_m`] (the scripted
/// episode, the MuJoCo bench and the tasks all use it).
pub fn base_height_m(env: Env, step: usize) -> f32 {
    match env {
        Env::One => ENV1_BASE_HEIGHT_M,
        Env::Two => crate::sim::episode::base_height_m(u32::try_from(step).unwrap_or(u32::MAX)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
