//! The motor law (Eq. 20), the base, the fingertip rays and the touch sensors, checked
//! against numbers computed independently of the physics: the discrete Eq. 20 recurrence
//! and the hand model's own forward kinematics.
use myogrip_shared::joints::{JOINT_COUNT, JOINTS, TOUCH_COUNT};
use myogrip_world::physics::hand::HandModel;
use myogrip_world::physics::objects::Shape;
use myogrip_world::physics::{HandWorld, WorldConfig};
use myogrip_world::world::World;
use rapier3d::math::Vector;

/// Eq. 20 with ωv = 2 s⁻¹, held for each 0.01 s step: the error shrinks by (1 − 0.02) per
/// step, so after k steps θ = θt·(1 − 0.98^k). No contact, well below the torque cap.
/// The thumb's 1st and 2nd joints, which swing the whole thumb, may deviate by up to 15 %
/// while moving (gravity, and rapier's one Gauss–Seidel pass per substep over a coupled
/// chain, see `WorldConfig::motor_velocity_factor`); every joint must settle on its target.
#[test]
fn free_joints_follow_eq_20() {
    let cfg = WorldConfig {
        floor: false,
        ..WorldConfig::default()
    };
    let mut world = HandWorld::new(&cfg, None, 0);
    let targets: [i16; JOINT_COUNT] =
        core::array::from_fn(|j| (JOINTS[j].max_deg * 50.0).round() as i16); // half range
    let mut s = world.sensors();
    for _ in 0..50 {
        s = world.step(&targets, 0.0);
    }
    let expected_fraction = 1.0 - 0.98f32.powi(50);
    for j in 0..JOINT_COUNT {
        let want = f32::from(targets[j]) / 100.0 * expected_fraction;
        let got = s.joint_angles_deg[j];
        let thumb_base = j < 2;
        let tolerance = if thumb_base { 0.15 } else { 0.04 };
        assert!(
            (got - want).abs() <= want * tolerance + 0.3,
            "{}: {got}° after 0.5 s, Eq. 20 gives {want}°",
            JOINTS[j].name
        );
    }
    for _ in 0..250 {
        s = world.step(&targets, 0.0);
    }
    // Settled: within 1°, except where gravity loads the soft servo (stiffness
    // (kv + d)·ωv = 0.6 N·m/rad): the whole thumb hanging on its 1st and 2nd joints sags by
    // up to ~3° (0.08 kg at ~6 cm).
    for j in 0..JOINT_COUNT {
        let want = f32::from(targets[j]) / 100.0 * (1.0 - 0.98f32.powi(300));
        let tolerance = if j < 2 { 4.0 } else { 1.0 };
        assert!(
            (s.joint_angles_deg[j] - want).abs() < tolerance,
            "{}: {}° after 3 s, Eq. 20 gives {want}°",
            JOINTS[j].name,
            s.joint_angles_deg[j]
        );
    }
    assert_eq!(s.touch, [false; TOUCH_COUNT]);
    assert_eq!(s.rays, [0.0; TOUCH_COUNT]);
    assert_eq!(s.object_height_m, None);
}

/// Targets beyond the joint table are clamped to it: the hand never leaves its range.
#[test]
fn targets_outside_the_table_stay_inside_the_limits() {
    let cfg = WorldConfig {
        floor: false,
        ..WorldConfig::default()
    };
    let mut world = HandWorld::new(&cfg, None, 0);
    let mut s = world.sensors();
    for _ in 0..300 {
        s = world.step(&[i16::MAX; JOINT_COUNT], 0.0);
    }
    for (j, a) in s.joint_angles_deg.iter().enumerate() {
        assert!(*a <= JOINTS[j].max_deg + 1.0, "{}: {a}", JOINTS[j].name);
        assert!(*a > JOINTS[j].max_deg - 5.0, "{}: {a}", JOINTS[j].name);
    }
}

/// Eq. 3's rays see the object only. With the fingers bent towards the floor and no
/// object, the hand model's forward kinematics (at the angles the physics reports) puts the
/// floor within dmax = 0.08 m of every finger's tip along its distal phalanx, and every ray
/// still reads 0. Then lowering the base until the fingertips reach the floor sets all five
/// touch sensors (touch does see the floor, Eq. 2).
#[test]
fn rays_ignore_the_floor_and_touch_fires_on_it() {
    let cfg = WorldConfig::default();
    let mut world = HandWorld::new(&cfg, None, 0);
    let mut targets = [0i16; JOINT_COUNT];
    targets[0] = 2000; // thumb opposed 20° towards the palm side
    for f in 0..4 {
        targets[4 + 3 * f] = 4500; // MCP 45°
    }
    let mut s = world.sensors();
    for _ in 0..400 {
        s = world.step(&targets, 0.0);
    }
    let model = HandModel::paper();
    let angles: [f32; JOINT_COUNT] = core::array::from_fn(|j| s.joint_angles_deg[j].to_radians());
    let poses = model.poses(&angles);
    for t in 1..TOUCH_COUNT {
        let seg = model.touch_segment(t).unwrap();
        let tip = poses[seg].transform_point(model.segments[seg].tip_local());
        let dir = poses[seg].rotation * Vector::X;
        let height = tip.y + cfg.start_height_m + world.base_height_m();
        assert!(
            dir.y < -1e-3 && height / -dir.y < 0.07,
            "finger {t} should point at the floor within dmax"
        );
    }
    assert_eq!(
        s.rays, [0.0; TOUCH_COUNT],
        "the floor is not an object of Eq. 3"
    );
    assert_eq!(s.touch, [false; TOUCH_COUNT]);
    // Lower the base until every fingertip presses on the floor.
    for k in 1..=200 {
        s = world.step(&targets, -0.0005 * k as f32);
        if s.touch.iter().all(|t| *t) {
            break;
        }
    }
    assert_eq!(s.touch, [true; TOUCH_COUNT], "{s:?}");
}

/// Over Sphere2, fingers bent towards it (70 % of every maximum) read rays whose hit
/// points, tip + d·direction with d = (1 − r)·dmax, lie on the sphere's surface; rays that
/// read 0 miss the sphere within dmax. The geometry is the world's own segment and object
/// poses and the object file's diameter.
#[test]
fn rays_measure_the_distance_to_the_object() {
    let objects = myogrip_world::physics::objects::builtin();
    let cfg = WorldConfig::default();
    let sphere = objects.get("Sphere2").unwrap();
    let Shape::Sphere { diameter_m } = sphere.shape else {
        panic!("Sphere2 is not a sphere: {:?}", sphere.shape);
    };
    let mut world = HandWorld::new(&cfg, Some(sphere), 0);
    let targets: [i16; JOINT_COUNT] =
        core::array::from_fn(|j| (JOINTS[j].max_deg * 70.0).round() as i16); // 70 % of max
    let mut s = world.sensors();
    for _ in 0..150 {
        s = world.step(&targets, 0.0);
    }
    let model = HandModel::paper();
    let centre = world.object_pose().unwrap().translation;
    let radius = diameter_m / 2.0;
    let (mut hits, mut at_a_distance) = (0, 0);
    for t in 0..TOUCH_COUNT {
        let seg = model.touch_segment(t).unwrap();
        let pose = world.segment_pose(seg).unwrap();
        let tip = pose.transform_point(model.segments[seg].tip_local());
        let dir = pose.rotation * Vector::X;
        // Ray–sphere: |tip + d·dir − c|² = ρ², the nearest root d ≥ 0; a tip pressed into
        // the sphere reads d = 0 (a solid ray starting inside).
        let oc = tip - centre;
        let b = oc.dot(dir);
        let c = oc.dot(oc) - radius * radius;
        let disc = b * b - c;
        let geometric = if c <= 0.0 {
            Some(0.0)
        } else {
            (disc >= 0.0)
                .then(|| -b - disc.sqrt())
                .filter(|d| (0.0..0.08).contains(d))
        };
        match geometric {
            Some(d) => {
                hits += 1;
                at_a_distance += usize::from(d > 0.005);
                let want = 1.0 - d / 0.08;
                assert!(
                    (s.rays[t] - want).abs() < 0.01,
                    "ray {t}: {} vs ray–sphere {want}",
                    s.rays[t]
                );
            }
            None => assert_eq!(s.rays[t], 0.0, "ray {t} misses the sphere: {:?}", s.rays),
        }
    }
    assert!(
        hits >= 3,
        "fingers at 70 % point at the sphere: {:?}",
        s.rays
    );
    assert!(
        at_a_distance >= 1,
        "some ray sees the sphere from afar: {:?}",
        s.rays
    );
}
