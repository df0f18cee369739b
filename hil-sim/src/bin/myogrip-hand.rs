//! `myogrip-hand`: the simulated hand (16 joint motors + 5 touch sensors) on a CAN
//! interface, backed by the trainer's rapier hand. See docs/sil.md.
#![forbid(unsafe_code)]
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use myogrip_hil_sim::buslog::BusLog;
use myogrip_hil_sim::hand::{self, Hand, HandOptions, Outputs, Pacing, RunLimits};

#[derive(Parser, Debug)]
#[command(
    name = "myogrip-hand",
    version,
    about = "The simulated myogrip hand as CAN nodes"
)]
struct Args {
    /// CAN interface (vcan0, can0); not needed with --replay.
    #[arg(long, required_unless_present = "replay")]
    iface: Option<String>,
    /// Object to pick up (environment 2); without one, environment 1 (no object).
    #[arg(long)]
    object: Option<String>,
    /// Object position index (0: nominal).
    #[arg(long, default_value_t = 0)]
    position: u32,
    /// Advance one control period per complete set of target frames (the default).
    #[arg(long, conflicts_with = "realtime")]
    lockstep: bool,
    /// Advance one control period per 10 ms of wall clock.
    #[arg(long)]
    realtime: bool,
    /// Log the bus (candump -l format).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write each finished episode's trace (CSV, myogrip_world::episode::trace_csv).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Replay a candump log through the hand offline, in lock-step.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Exit after this many finished episodes.
    #[arg(long)]
    episodes: Option<u32>,
    /// Steps per episode.
    #[arg(long, default_value_t = hand::EPISODE_STEPS)]
    steps: u32,
    /// Drop this percentage of received joint-target frames (seeded).
    #[arg(long, default_value_t = 0.0)]
    drop_targets: f64,
    /// Seed of the frame loss.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// From this episode step on the motor nodes stop sending joint states.
    #[arg(long)]
    silence_motors_at: Option<u32>,
    /// Exit after this many seconds of wall clock.
    #[arg(long)]
    max_wall_s: Option<f64>,
    /// Print one JSON line per finished episode.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("myogrip-hand: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let opts = HandOptions {
        object: args.object.clone(),
        position: args.position,
        steps: args.steps,
        drop_targets: args.drop_targets / 100.0,
        seed: args.seed,
        silence_motors_at: args.silence_motors_at,
    };
    let mut hand = Hand::new(opts)?;
    if let Some(path) = &args.replay {
        let text = std::fs::read_to_string(path)?;
        let traces = hand::replay(&text, &mut hand)?;
        for trace in &traces {
            let o = trace.outcome();
            println!(
                "{}",
                serde_json::json!({"episode_steps": trace.steps.len(), "lifted": o.lifted,
                    "released": o.released, "success": o.success, "max_height_m": o.max_height_m})
            );
        }
        if let (Some(path), Some(trace)) = (&args.trace, traces.last()) {
            myogrip_world::episode::trace_csv::write_file(path, trace)?;
        }
        return Ok(());
    }
    let iface = args.iface.as_deref().unwrap_or("vcan0");
    let mut link = myogrip_can::link::open(iface)?;
    let pacing = if args.realtime {
        Pacing::Realtime
    } else {
        Pacing::Lockstep
    };
    let mut outputs = Outputs {
        trace: args.trace.clone(),
        log: match &args.log {
            Some(p) => Some(BusLog::create(p, iface)?),
            None => None,
        },
        json: args.json,
    };
    let limits = RunLimits {
        episodes: args.episodes,
        wall: args.max_wall_s.map(Duration::from_secs_f64),
    };
    // The readiness line (docs/sil.md): printed once the CAN socket is open; the SIL
    // tests wait for it before they send.
    eprintln!(
        "myogrip-hand: on {iface}, {:?}, environment {:?}, {}",
        pacing,
        hand.env(),
        args.object.as_deref().unwrap_or("no object")
    );
    hand::run(&mut link, &mut hand, pacing, &limits, &mut outputs)?;
    Ok(())
}
