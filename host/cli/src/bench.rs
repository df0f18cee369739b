//! `myogrip export-mjcf` and `myogrip bench sim`: the simulated hand for other simulators,
//! and what its physics costs. The hand itself lives in `myogrip_world::physics`.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};

use myogrip_world::bench::pickup;
use myogrip_world::physics::{self, HandWorld, WorldConfig};
use myogrip_world::schedule::{EPISODE_STEPS, env2_base_height_m};
use myogrip_world::world::World;

/// Arguments of `myogrip export-mjcf`.
#[derive(clap::Args, Debug)]
pub struct ExportMjcfArgs {
    /// Where to write the MJCF file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Add this object (by name) as a free body resting on the floor.
    #[arg(long, value_name = "NAME")]
    pub object: Option<String>,
    /// Object position index (0 = nominal spot under the palm).
    #[arg(long, default_value_t = 0)]
    pub position: u32,
    /// Object file (default: the built-in host/world/data/objects.toml).
    #[arg(long, value_name = "FILE")]
    pub objects: Option<PathBuf>,
}

/// `myogrip bench …`.
#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// Physics cost of the paper's pickup episode (1200 steps, scripted grasp–lift–release
    /// on Cuboid0), per 0.01 s control step on one core.
    Sim(BenchSimArgs),
}

/// Arguments of `myogrip bench sim`.
#[derive(clap::Args, Debug)]
pub struct BenchSimArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Timed episodes (after one warm-up episode); the world is reset between them.
    #[arg(long, default_value_t = 5)]
    pub episodes: u32,
    /// The object to pick up.
    #[arg(long, default_value = "Cuboid0")]
    pub object: String,
}

fn objects(path: Option<&PathBuf>) -> anyhow::Result<physics::ObjectSet> {
    match path {
        Some(p) => physics::objects::load(p),
        None => Ok(physics::objects::builtin()),
    }
}

pub fn export_mjcf(args: &ExportMjcfArgs) -> anyhow::Result<()> {
    let set = objects(args.objects.as_ref())?;
    let object = match &args.object {
        Some(name) => Some((
            set.get(name)
                .with_context(|| format!("no object named {name} in the object file"))?,
            args.position,
        )),
        None => None,
    };
    let xml = myogrip_world::bench::mjcf::export(&WorldConfig::default(), object);
    std::fs::write(&args.out, xml).with_context(|| format!("writing {}", args.out.display()))
}

/// What `bench sim` measured.
struct BenchResult {
    us_per_step_contact: f64,
    us_per_step_episode: f64,
    us_per_step_env1: f64,
    us_build: f64,
    us_reset: f64,
    contact_steps: u32,
    held: bool,
    released: bool,
}

fn measure(args: &BenchSimArgs) -> anyhow::Result<BenchResult> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let set = physics::objects::builtin();
    let spec = set
        .get(&args.object)
        .with_context(|| format!("no object named {}", args.object))?;
    let cfg = WorldConfig::default();
    let t0 = Instant::now();
    let mut world = HandWorld::new(&cfg, Some(spec), 0);
    let us_build = t0.elapsed().as_secs_f64() * 1e6;
    let (warm, _) = pickup::timed_pickup(&mut world);

    let (mut total, mut contact, mut steps, mut contact_steps) = (0.0, 0.0, 0u64, 0u32);
    let mut reset_s = 0.0;
    for _ in 0..args.episodes {
        let t = Instant::now();
        world.reset();
        reset_s += t.elapsed().as_secs_f64();
        let (out, timing) = pickup::timed_pickup(&mut world);
        if out != warm {
            bail!("episodes after reset differ from the first: the world is not deterministic");
        }
        total += timing.total_s;
        contact += timing.contact_s;
        steps += u64::from(timing.steps);
        contact_steps += timing.contact_steps;
    }

    // Environment 1: the same hand and script without the object.
    let mut empty = HandWorld::new(&cfg, None, 0);
    let t = Instant::now();
    for step in 1..=EPISODE_STEPS {
        empty.step(&pickup::scripted_targets(step), env2_base_height_m(step));
    }
    let env1_s = t.elapsed().as_secs_f64();

    Ok(BenchResult {
        us_per_step_contact: if contact_steps == 0 {
            0.0
        } else {
            contact * 1e6 / f64::from(contact_steps)
        },
        us_per_step_episode: total * 1e6 / steps as f64,
        us_per_step_env1: env1_s * 1e6 / f64::from(EPISODE_STEPS),
        us_build,
        us_reset: reset_s * 1e6 / f64::from(args.episodes),
        contact_steps: contact_steps / args.episodes,
        held: warm.held,
        released: warm.released,
    })
}

pub fn bench_sim(args: &BenchSimArgs) -> anyhow::Result<()> {
    let r = measure(args)?;
    let steps_per_s_core = 1e6 / r.us_per_step_episode;
    if args.json {
        let v = serde_json::json!({
            "us_per_step_contact": round2(r.us_per_step_contact),
            "us_per_step_episode": round2(r.us_per_step_episode),
            "steps_per_s_core": steps_per_s_core.round(),
            "us_per_step_env1": round2(r.us_per_step_env1),
            "us_build": round2(r.us_build),
            "us_reset": round2(r.us_reset),
            "contact_steps_per_episode": r.contact_steps,
            "object": args.object,
            "held": r.held,
            "released": r.released,
        });
        println!("{v}");
    } else {
        println!(
            "pickup of {} ({} steps, {} in contact; held {}, released {}):",
            args.object, EPISODE_STEPS, r.contact_steps, r.held, r.released
        );
        println!("  {:.1} µs per step in contact", r.us_per_step_contact);
        println!(
            "  {:.1} µs per step over the episode ({steps_per_s_core:.0} steps/s/core)",
            r.us_per_step_episode
        );
        println!("  {:.1} µs per step without an object", r.us_per_step_env1);
        println!(
            "  world build {:.0} µs, reset {:.1} µs",
            r.us_build, r.us_reset
        );
    }
    Ok(())
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

pub fn run_bench(cmd: &BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Sim(args) => bench_sim(args),
    }
}
