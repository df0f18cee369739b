//! A short scripted rollout, hashed bit for bit and pinned: any change to the physics
//! (geometry, parameters, rapier version or features) changes this hash and must be made
//! deliberately (update GOLDEN with the new value and say why in the commit). Also: the
//! same rollout twice in one process, and after `reset`, gives identical bits
//! (rapier's `enhanced-determinism`).
use myogrip_world::bench::pickup;
use myogrip_world::physics::{self, HandWorld, WorldConfig};
use myogrip_world::schedule::env2_base_height_m;
use myogrip_world::world::World;

/// FNV-1a 64 of the rollout below, recorded from this code (not derived by hand).
const GOLDEN: u64 = 0x7ff7_f32f_6eab_f594;

fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

/// 200 steps of the scripted pickup from step 351 (closing, then the first half of the
/// lift), hashing joint angles, touch, and the object's pose bits after every step.
fn rollout(world: &mut HandWorld) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325u64;
    for step in 351..551 {
        let s = world.step(&pickup::scripted_targets(step), env2_base_height_m(step));
        for a in s.joint_angles_deg {
            fnv(&mut h, &a.to_bits().to_le_bytes());
        }
        fnv(&mut h, &s.touch.map(u8::from));
        let p = world.object_pose().expect("an object");
        for v in [p.translation.x, p.translation.y, p.translation.z] {
            fnv(&mut h, &v.to_bits().to_le_bytes());
        }
        for v in [p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w] {
            fnv(&mut h, &v.to_bits().to_le_bytes());
        }
    }
    h
}

fn world() -> HandWorld {
    let objects = physics::objects::builtin();
    HandWorld::new(&WorldConfig::default(), objects.get("Cuboid0"), 0)
}

#[test]
fn rollout_is_deterministic_and_reset_restores_the_start() {
    let mut a = world();
    let first = rollout(&mut a);
    let mut b = world();
    assert_eq!(rollout(&mut b), first, "two fresh worlds differ");
    a.reset();
    assert_eq!(
        rollout(&mut a),
        first,
        "reset world differs from a fresh one"
    );
}

#[test]
fn rollout_matches_the_pinned_hash() {
    let got = rollout(&mut world());
    assert_eq!(got, GOLDEN, "physics changed: rollout hash is {got:#018x}");
}
