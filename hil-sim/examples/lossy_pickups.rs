//! The SIL lossy pickup (tests/src/bin/sil.rs `lossy`: 5 % of the JointTargets frames
//! dropped, seeded) on the in-process bus instead of vcan0, for several loss seeds: does a
//! model still lift and release Cuboid0 and Sphere2? The closed loop is the same code as
//! in the VM (lock-step, bit for bit), so this answers before a 10-minute VM run.
//!
//! `cargo run --release -p myogrip-hil-sim --example lossy_pickups -- [--participant P]
//! MODEL [SEED…]` (participant A by default, as the SIL flies; the model trained on dataset
//! 1; default seeds 1 2 3 7). One JSON line per object and seed.
use std::time::Duration;

use anyhow::{Context, Result};
use myogrip_hil_sim::hand::HandOptions;
use myogrip_hil_sim::memory_loop;
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_world::emg_data::{Dataset, Participant, synthetic};
use myogrip_world::episode::Trace;

const LOSS: f64 = 0.05;
const STEPS: u32 = 1200;

fn episode(image: &[u8], participant: Participant, object: &str, seed: u64) -> Result<Trace> {
    let hand = HandOptions {
        object: Some(object.to_owned()),
        steps: STEPS,
        drop_targets: LOSS,
        seed,
        ..HandOptions::default()
    };
    let recording = synthetic::recording(participant, 1);
    memory_loop::episode(
        image,
        &recording,
        Dataset::One,
        hand,
        Duration::from_secs(600),
    )
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1).peekable();
    let mut participant = Participant::A;
    if args.peek().map(String::as_str) == Some("--participant") {
        args.next();
        participant = Participant::parse(&args.next().context("--participant needs A..F")?)?;
    }
    let path = args
        .next()
        .context("usage: lossy_pickups [--participant P] MODEL [SEED…]")?;
    let image = std::fs::read(&path).with_context(|| format!("reading {path}"))?;
    let mut seeds: Vec<u64> = args.map(|a| a.parse()).collect::<Result<_, _>>()?;
    if seeds.is_empty() {
        seeds = vec![1, 2, 3, 7];
    }
    for object in ["Cuboid0", "Sphere2"] {
        for &seed in &seeds {
            let trace = episode(&image, participant, object, seed)?;
            let o = trace.outcome();
            let theta: f32 = trace.steps.last().map_or(0.0, |s| {
                s.sensors.joint_angles_deg[..JOINT_COUNT].iter().sum()
            });
            println!(
                "{{\"object\":\"{object}\",\"loss\":{LOSS},\"seed\":{seed},\"lifted\":{},\"released\":{},\"success\":{},\"max_height_m\":{:.4},\"theta_sum_deg\":{theta:.0}}}",
                o.lifted, o.released, o.success, o.max_height_m
            );
        }
    }
    Ok(())
}
