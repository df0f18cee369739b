//! The fitness terms of paper Eq. 10–13 (docs/method.md §4.4), pure functions of one step.
//!
//! `T(s) = tanh((s − θgrasp)/ωθ)`, `A = T(θmax)`, `B = T(0)`, `s` = θsum, the sum of the
//! current joint angles in degrees. Heights are metres (the object's centre above the
//! floor), touch is the count of touching fingertips, rays the sum of Eq. 3's `r`.
use crate::emg_data::Motion;
use crate::world::Sensors;

/// θmax: the sum of the joints' maxima (docs/method.md §5: 1440°).
pub const THETA_MAX_DEG: f64 = 1440.0;
/// θgrasp: the sum of the grasp posture's target angles.
pub const THETA_GRASP_DEG: f64 = 720.0;
/// ωθ: the width of the tanh.
pub const OMEGA_THETA_DEG: f64 = 400.0;
/// Eq. 11: weight of the opening term in environment 2.
pub const OPEN_WEIGHT_ENV2: f64 = 3.5;
/// Eq. 12: weight of the object height (per metre).
pub const HEIGHT_WEIGHT_PER_M: f64 = 10.0;

/// `T(s)`.
pub fn posture(theta_sum_deg: f64) -> f64 {
    ((theta_sum_deg - THETA_GRASP_DEG) / OMEGA_THETA_DEG).tanh()
}

/// `A = tanh((θmax − θgrasp)/ωθ)`.
pub fn posture_closed() -> f64 {
    posture(THETA_MAX_DEG)
}

/// `B = tanh(−θgrasp/ωθ)`.
pub fn posture_open() -> f64 {
    posture(0.0)
}

/// f1 (Eq. 10, environment 1): grasping `(T − B)/(A − B)`, opening `(A − T)/(A − B)`;
/// 1 at the posture the motion asks for (fist / flat hand), 0 at the other extreme.
pub fn f1(motion: Motion, theta_sum_deg: f64) -> f64 {
    let (a, b, t) = (posture_closed(), posture_open(), posture(theta_sum_deg));
    match motion {
        Motion::Grasp => (t - b) / (a - b),
        Motion::Open => (a - t) / (a - b),
    }
}

/// f2-1 (Eq. 11, environment 2): grasping as f1, opening 3.5 × f1's opening term.
pub fn f2_1(motion: Motion, theta_sum_deg: f64) -> f64 {
    match motion {
        Motion::Grasp => f1(Motion::Grasp, theta_sum_deg),
        Motion::Open => OPEN_WEIGHT_ENV2 * f1(Motion::Open, theta_sum_deg),
    }
}

/// f2-2 (Eq. 12): grasping `10h + Σc + Σr`, opening `10h − Σc + Σr`.
pub fn f2_2(motion: Motion, height_m: f64, touch_count: f64, ray_sum: f64) -> f64 {
    let touch = match motion {
        Motion::Grasp => touch_count,
        Motion::Open => -touch_count,
    };
    HEIGHT_WEIGHT_PER_M * height_m + touch + ray_sum
}

/// f2 = f2-1 + f2-2 (Eq. 13; docs/method.md §6.9: the sum of the fitness uses f2, not only
/// the f2-1 printed in Eq. 15).
pub fn f2(
    motion: Motion,
    theta_sum_deg: f64,
    height_m: f64,
    touch_count: f64,
    ray_sum: f64,
) -> f64 {
    f2_1(motion, theta_sum_deg) + f2_2(motion, height_m, touch_count, ray_sum)
}

/// θsum of a step's sensors, degrees.
pub fn theta_sum_deg(sensors: &Sensors) -> f64 {
    sensors.joint_angles_deg.iter().map(|&a| f64::from(a)).sum()
}

/// Environment 1's term of one step: f1 on the sensors after the step.
pub fn env1_step(motion: Motion, sensors: &Sensors) -> f64 {
    f1(motion, theta_sum_deg(sensors))
}

/// Environment 2's term of one step: f2 on the sensors after the step. Without an object
/// the height reads 0 (the episode runner refuses such a world for environment 2).
pub fn env2_step(motion: Motion, sensors: &Sensors) -> f64 {
    let touch = sensors.touch.iter().filter(|&&t| t).count() as f64;
    let rays: f64 = sensors.rays.iter().map(|&r| f64::from(r)).sum();
    let height = sensors.object_height_m.map_or(0.0, f64::from);
    f2(motion, theta_sum_deg(sensors), height, touch, rays)
}

#[cfg(test)]
mod tests {
    use super::*;
    use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};

    // Hand arithmetic (6 significant digits, by calculator from e^x):
    //   A = tanh((1440 − 720)/400) = tanh(1.8) = (e^3.6 − 1)/(e^3.6 + 1)
    //     = 35.598234/37.598234 = 0.946806;   B = tanh(−1.8) = −0.946806;   A − B = 1.893612.
    //   T(1120) = tanh(1.0) = (e² − 1)/(e² + 1) = 6.389056/8.389056 = 0.761594.
    //   T(320)  = tanh(−1.0) = −0.761594.
    const A: f64 = 0.946806;
    const TANH_1: f64 = 0.761594;
    const TOL: f64 = 2e-6;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < TOL
    }

    #[test]
    fn bounds_are_tanh_of_1_8() {
        assert!(close(posture_closed(), A), "{}", posture_closed());
        assert!(close(posture_open(), -A), "{}", posture_open());
        assert!(close(posture(1120.0), TANH_1));
        assert_eq!(posture(720.0), 0.0);
    }

    #[test]
    fn f1_at_hand_computed_points() {
        // s = θmax: T = A → grasp (A − B)/(A − B) = 1, open (A − A)/… = 0.
        assert!(close(f1(Motion::Grasp, 1440.0), 1.0));
        assert!(close(f1(Motion::Open, 1440.0), 0.0));
        // s = 0: T = B → grasp 0, open 1.
        assert!(close(f1(Motion::Grasp, 0.0), 0.0));
        assert!(close(f1(Motion::Open, 0.0), 1.0));
        // s = θgrasp: T = 0 → (0 + A)/(2A) = 0.5 for both.
        assert!(close(f1(Motion::Grasp, 720.0), 0.5));
        assert!(close(f1(Motion::Open, 720.0), 0.5));
        // s = 1120: grasp (0.761594 + 0.946806)/1.893612 = 1.708400/1.893612 = 0.902191,
        //           open  (0.946806 − 0.761594)/1.893612 = 0.185212/1.893612 = 0.097809.
        assert!(close(f1(Motion::Grasp, 1120.0), 0.902191));
        assert!(close(f1(Motion::Open, 1120.0), 0.097809));
        // s = 320: T = −0.761594 → grasp (−0.761594 + 0.946806)/1.893612 = 0.097809.
        assert!(close(f1(Motion::Grasp, 320.0), 0.097809));
        // Beyond the range (negative joint angles exist): s = −80 → T = tanh(−2) = −0.964028,
        // grasp (−0.964028 + 0.946806)/1.893612 = −0.017222/1.893612 = −0.009095.
        assert!(close(f1(Motion::Grasp, -80.0), -0.009095));
    }

    #[test]
    fn f2_1_weights_opening_by_3_5() {
        assert!(close(f2_1(Motion::Grasp, 1120.0), 0.902191));
        // 3.5 × 0.097809 = 0.342332; 3.5 × 1 = 3.5; 3.5 × 0.5 = 1.75.
        assert!(close(f2_1(Motion::Open, 1120.0), 0.342332));
        assert!(close(f2_1(Motion::Open, 0.0), 3.5));
        assert!(close(f2_1(Motion::Open, 720.0), 1.75));
    }

    #[test]
    fn f2_2_and_f2_by_hand() {
        // h = 0.05 m, 3 touches, rays 1.2: grasp 10·0.05 + 3 + 1.2 = 4.7; open 0.5 − 3 + 1.2 = −1.3.
        assert!(close(f2_2(Motion::Grasp, 0.05, 3.0, 1.2), 4.7));
        assert!(close(f2_2(Motion::Open, 0.05, 3.0, 1.2), -1.3));
        assert_eq!(f2_2(Motion::Open, 0.0, 0.0, 0.0), 0.0);
        // f2 at s = 720: grasp 0.5 + 4.7 = 5.2; open 1.75 − 1.3 = 0.45.
        assert!(close(f2(Motion::Grasp, 720.0, 0.05, 3.0, 1.2), 5.2));
        assert!(close(f2(Motion::Open, 720.0, 0.05, 3.0, 1.2), 0.45));
    }

    fn sensors(angle: f32, touches: usize, ray: f32, height: Option<f32>) -> Sensors {
        let mut touch = [false; TOUCH_COUNT];
        touch[..touches].fill(true);
        Sensors {
            touch,
            rays: [ray; TOUCH_COUNT],
            object_height_m: height,
            object_on_floor: false,
            object_touched: touches > 0,
            joint_angles_deg: [angle; JOINT_COUNT],
        }
    }

    #[test]
    fn step_terms_read_the_sensors() {
        // 16 joints at 70° → s = 1120: f1 grasp 0.902191.
        let s = sensors(70.0, 2, 0.25, Some(0.125));
        assert!(close(theta_sum_deg(&s), 1120.0));
        assert!(close(env1_step(Motion::Grasp, &s), 0.902191));
        // f2 grasp: 0.902191 + 10·0.125 + 2 + 5·0.25 = 0.902191 + 1.25 + 2 + 1.25 = 5.402191.
        assert!(close(env2_step(Motion::Grasp, &s), 5.402191));
        // f2 open: 0.342332 + 1.25 − 2 + 1.25 = 0.842332.
        assert!(close(env2_step(Motion::Open, &s), 0.842332));
        // No object: the height term is 0: 0.902191 + 0 + 2 + 1.25 = 4.152191.
        let s = sensors(70.0, 2, 0.25, None);
        assert!(close(env2_step(Motion::Grasp, &s), 4.152191));
    }
}
