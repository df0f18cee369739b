//! `myogrip-controller`: the firmware core as a host process on a CAN interface, fed with
//! the trainer's EMG sample stream on a virtual clock. See docs/sil.md.
#![forbid(unsafe_code)]
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use myogrip_hil_sim::buslog::BusLog;
use myogrip_hil_sim::controller::{self, ControllerOptions, Injections};
use myogrip_world::emg_data::Dataset;
use myogrip_world::emg_data::args::EmgArgs;

#[derive(Parser, Debug)]
#[command(
    name = "myogrip-controller",
    version,
    about = "The myogrip firmware core on a host CAN interface"
)]
struct Args {
    #[arg(long)]
    iface: String,
    #[command(flatten)]
    emg: EmgArgs,
    /// The dataset the model was trained on; the stream is the other one's sequence 2.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    dataset: u8,
    /// Keep the model flash in this folder (DIR/flash.bin) between runs.
    #[arg(long)]
    model_store: Option<PathBuf>,
    /// Provision this model file at boot.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Wait for the hand's report after every tick.
    #[arg(long)]
    lockstep: bool,
    /// Wall-clock bound of a lock-step wait, ms.
    #[arg(long, default_value_t = 200)]
    lockstep_timeout_ms: u64,
    /// Log the bus (candump -l format, bus-time stamps).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write JSON-line events (activation, states, fault frames, EMG step, bus-off).
    #[arg(long)]
    events: Option<PathBuf>,
    /// Ticks of an episode (the hand's --steps).
    #[arg(long, default_value_t = controller::EPISODE_TICKS)]
    episode_ticks: u64,
    /// Exit this many ticks after an episode ended.
    #[arg(long)]
    exit_after_episode: Option<u64>,
    /// Exit after this many seconds of wall clock.
    #[arg(long)]
    max_wall_s: Option<f64>,
    /// Fault injection: EMG channel CH reads 0 from episode tick T on (`CH:T`).
    #[arg(long)]
    flat_channel: Option<String>,
    /// Fault injection: bus-off at episode tick T for MS ms of bus time (`T:MS`).
    #[arg(long)]
    bus_off: Option<String>,
    /// Rest EMG for this many ms before the stream (latency measurement).
    #[arg(long, default_value_t = 0)]
    rest_prelude_ms: u64,
}

fn pair(text: &str, what: &str) -> anyhow::Result<(u64, u64)> {
    let (a, b) = text
        .split_once(':')
        .ok_or_else(|| anyhow::anyhow!("{what}: expected A:B, got `{text}`"))?;
    Ok((a.trim().parse()?, b.trim().parse()?))
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("myogrip-controller: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let source = args.emg.source()?;
    let recording = source.load()?;
    let mut injections = Injections {
        rest_prelude_ms: args.rest_prelude_ms,
        ..Injections::default()
    };
    if let Some(text) = &args.flat_channel {
        let (ch, at) = pair(text, "--flat-channel")?;
        injections.flat_channel = Some((ch as usize, at));
    }
    if let Some(text) = &args.bus_off {
        injections.bus_off = Some(pair(text, "--bus-off")?);
    }
    let model = match &args.model {
        Some(p) => Some(std::fs::read(p)?),
        None => None,
    };
    let link = myogrip_can::link::open(&args.iface)?;
    let opts = ControllerOptions {
        recording,
        trained_on: Dataset::from_number(args.dataset)?,
        lockstep: args.lockstep,
        lockstep_timeout: Duration::from_millis(args.lockstep_timeout_ms),
        model,
        store: args.model_store.clone(),
        injections,
        episode_ticks: args.episode_ticks,
        exit_after_episode: args.exit_after_episode,
        max_wall: args.max_wall_s.map(Duration::from_secs_f64),
        log: match &args.log {
            Some(p) => Some(BusLog::create(p, &args.iface)?),
            None => None,
        },
        events: args.events.clone(),
    };
    // The readiness line (docs/sil.md): printed once the CAN socket is open; the SIL
    // tests wait for it before they send.
    eprintln!(
        "myogrip-controller: on {}, {}",
        args.iface,
        source.describe()
    );
    let state = controller::run(link, opts)?;
    eprintln!("myogrip-controller: stopped in state {state:?}");
    Ok(())
}
