//! The scripted grasp–lift–release (`bench::pickup::pickup`) over the training objects at
//! jittered positions 0–7, for the tuned physics and variants of it: how many positions
//! hold through the lift and release, and the cost per step. The numbers behind
//! `WorldConfig`'s documented choices. `cargo run --release -p myogrip-world --example hold_sweep`
use std::time::Instant;

use myogrip_world::bench::pickup;
use myogrip_world::physics::{self, HandWorld, WorldConfig};

fn main() {
    let objects = physics::objects::builtin();
    let base = WorldConfig::default();
    let variants: Vec<(&str, WorldConfig)> = vec![
        ("default", base),
        (
            "solver_iterations 2",
            WorldConfig {
                solver_iterations: 2,
                ..base
            },
        ),
        (
            "hand_friction 1.5",
            WorldConfig {
                hand_friction: 1.5,
                ..base
            },
        ),
        (
            "motor_velocity_factor 1.0",
            WorldConfig {
                motor_velocity_factor: 1.0,
                ..base
            },
        ),
        (
            "motor_torque_cap_nm 0.5",
            WorldConfig {
                motor_torque_cap_nm: 0.5,
                ..base
            },
        ),
    ];
    for (name, cfg) in variants {
        for obj in ["Cuboid0", "Sphere2"] {
            let spec = objects.get(obj).expect("training object");
            let (mut held, mut released, mut steps) = (0, 0, 0u32);
            let t = Instant::now();
            for pos in 0..8 {
                let mut w = HandWorld::new(&cfg, Some(spec), pos);
                let out = pickup::pickup(&mut w, |_, _| steps += 1);
                held += u32::from(out.held);
                released += u32::from(out.held && out.released);
            }
            let us = t.elapsed().as_secs_f64() * 1e6 / f64::from(steps);
            println!(
                "{{\"config\":\"{name}\",\"object\":\"{obj}\",\"held\":{held},\"held_and_released\":{released},\"of\":8,\"us_per_step\":{us:.2}}}"
            );
        }
    }
}
