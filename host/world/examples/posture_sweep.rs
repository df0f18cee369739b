//! Which objects can this hand lift at all with a fixed posture? For every object of the
//! built-in file, the scripted pickup (`bench::pickup::posture_pickup`: the posture through step 750, open
//! after) with uniform postures (every joint at 50–100 % of its maximum), pinch, tripod and
//! wrap shapes (the thumb and the fingers each at 50–100 %) and seeded random ones (every
//! joint its own fraction), at positions 0 … N − 1; prints per object the best
//! posture's positions held and released, as a JSON line. A lower bound on what a
//! controller could do: a network may also time its fingers.
//! `cargo run --release -p myogrip-world --example posture_sweep [RANDOM_POSTURES [POSITIONS [OBJECT…]]]`
//! (defaults 40 and 8; every object)
use myogrip_shared::joints::{JOINT_COUNT, JOINTS};
use myogrip_world::bench::pickup;
use myogrip_world::physics::{self, HandWorld, WorldConfig};

fn targets(fractions: &[f32; JOINT_COUNT]) -> [i16; JOINT_COUNT] {
    core::array::from_fn(|j| (JOINTS[j].max_deg * fractions[j] * 100.0).round() as i16)
}

/// Held through the hold window and released at the end, at `position`.
fn pickup(
    cfg: &WorldConfig,
    spec: &physics::ObjectSpec,
    position: u32,
    grasp: [i16; JOINT_COUNT],
) -> (bool, bool) {
    let mut w = HandWorld::new(cfg, Some(spec), position);
    let out = pickup::posture_pickup(&mut w, grasp, |_, _| {});
    (out.held, out.held && out.released)
}

fn main() {
    let random: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("RANDOM_POSTURES is a count"))
        .unwrap_or(40);
    let mut postures: Vec<(String, [f32; JOINT_COUNT])> = [0.5f32, 0.6, 0.7, 0.8, 0.9, 1.0]
        .iter()
        .map(|&f| (format!("uniform {f}"), [f; JOINT_COUNT]))
        .collect();
    // xorshift: the same postures every run.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    // Finger subsets (thumb and index; with the middle finger; all), the thumb and the
    // fingers each at their own fraction: pinch, tripod and wrap shapes.
    let fingers: [(&str, usize); 3] = [("pinch", 7), ("tripod", 10), ("all", JOINT_COUNT)];
    for (subset, end) in fingers {
        for t in [0.5f32, 0.6, 0.7, 0.8, 0.9, 1.0] {
            for f in [0.5f32, 0.6, 0.7, 0.8, 0.9, 1.0] {
                let p = core::array::from_fn(|j| match j {
                    0..4 => t,
                    j if j < end => f,
                    _ => 0.0,
                });
                postures.push((format!("{subset} thumb {t} fingers {f}"), p));
            }
        }
    }
    for k in 0..random {
        postures.push((format!("random {k}"), core::array::from_fn(|_| next())));
    }
    let cfg = WorldConfig::default();
    let positions: u32 = std::env::args()
        .nth(2)
        .map(|a| a.parse().expect("POSITIONS is a count"))
        .unwrap_or(8);
    let only: Vec<String> = std::env::args().skip(3).collect();
    for spec in physics::objects::builtin().iter() {
        if !only.is_empty() && !only.contains(&spec.name) {
            continue;
        }
        let mut best = (0u32, 0u32, String::new());
        for (name, f) in &postures {
            let grasp = targets(f);
            let (mut held, mut both) = (0, 0);
            for p in 0..positions {
                let (h, b) = pickup(&cfg, spec, p, grasp);
                held += u32::from(h);
                both += u32::from(b);
            }
            if (both, held) > (best.1, best.0) {
                best = (held, both, name.clone());
            }
        }
        println!(
            "{{\"object\":\"{}\",\"postures\":{},\"positions\":{positions},\"best_held\":{},\"best_held_and_released\":{},\"best_posture\":\"{}\"}}",
            spec.name,
            postures.len(),
            best.0,
            best.1,
            best.2
        );
    }
}
