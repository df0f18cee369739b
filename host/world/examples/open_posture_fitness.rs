//! What the fitness pays for each opening posture (the measurement behind the rays seeing
//! the object only: docs/lab-notes/2026-12-20-before-the-recipe.md): the scripted grasp
//! (80 % of every joint's maximum) through step 750 of the pickup, then every target at a
//! fraction of it; prints the opening phase's (steps 751–1200) f2 and its parts for Cuboid0
//! and Sphere2 at position 0, and θsum at step 1200.
//! `cargo run --release -p myogrip-world --example open_posture_fitness`
use myogrip_world::bench::pickup::grasp_targets_centideg;
use myogrip_world::emg_data::Motion;
use myogrip_world::episode::fitness::{HEIGHT_WEIGHT_PER_M, env2_step, f2_1, theta_sum_deg};
use myogrip_world::physics::{HandWorld, WorldConfig, objects};
use myogrip_world::schedule::{EPISODE_STEPS, GRASP_END_STEP, env2_base_height_m};
use myogrip_world::world::World;

const FRACTIONS: [f32; 7] = [0.0, 0.25, 0.4, 0.5, 0.6, 0.75, 1.0];

fn main() {
    let set = objects::builtin();
    let grasp = grasp_targets_centideg();
    println!("object   open  f2_open  f2-1   -Σc    Σr    10h  θsum@1200");
    for name in ["Cuboid0", "Sphere2"] {
        let mut world = HandWorld::new(&WorldConfig::default(), set.get(name), 0);
        for fraction in FRACTIONS {
            world.reset();
            let open: [i16; 16] =
                core::array::from_fn(|j| (f32::from(grasp[j]) * fraction).round() as i16);
            let mut sums = [0.0f64; 5];
            let mut theta = 0.0;
            for step in 1..=EPISODE_STEPS {
                let targets = if step <= GRASP_END_STEP { grasp } else { open };
                let s = world.step(&targets, env2_base_height_m(step));
                theta = theta_sum_deg(&s);
                if step > GRASP_END_STEP {
                    let touches = s.touch.iter().filter(|&&t| t).count() as f64;
                    let parts = [
                        env2_step(Motion::Open, &s),
                        f2_1(Motion::Open, theta),
                        -touches,
                        s.rays.iter().map(|&r| f64::from(r)).sum(),
                        HEIGHT_WEIGHT_PER_M * f64::from(s.object_height_m.unwrap_or(0.0)),
                    ];
                    for (sum, p) in sums.iter_mut().zip(parts) {
                        *sum += p;
                    }
                }
            }
            let [f2, f21, touch, rays, height] = sums;
            println!(
                "{name:8} {fraction:4.2} {f2:8.0} {f21:6.0} {touch:6.0} {rays:5.0} {height:5.0} {theta:8.0}"
            );
        }
    }
}
