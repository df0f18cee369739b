//! The `myogrip` command line: one module per subcommand, each parsing its flags and calling
//! the libraries below it (`myogrip-train`, `myogrip-world`, `myogrip-replay`, `myogrip-can`,
//! `myogrip-keys`). Nothing else
//! depends on this crate; the only logic here that is not argument handling is
//! [`vectors`], the test-vector writer, which only `myogrip vectors` uses.
#![forbid(unsafe_code)]
use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod bench;
pub mod eval;
pub mod features;
pub mod flash;
pub mod keys;
pub mod model;
pub mod ranks;
pub mod replay;
pub mod reproduce;
pub mod train;
pub mod vectors;

#[derive(Parser, Debug)]
#[command(
    name = "myogrip",
    version,
    about = "EMG-driven adaptive grasping for a 16-joint prosthetic hand"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// iEMG features of a raw EMG recording (CSV), through shared's feature chain.
    Features(features::FeaturesArgs),
    /// Create and inspect model files.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// Check (or --regenerate) the test vectors: EMG → features → network → frames.
    Vectors(vectors::VectorsArgs),
    /// Write the simulated hand (joints, limits, Eq. 20 motors) as MuJoCo MJCF.
    ExportMjcf(bench::ExportMjcfArgs),
    /// Evolve a controller with CMA-ES in the simulated hand (docs/training.md).
    Train(Box<train::TrainArgs>),
    /// Closed-loop pickup of objects by a model on held-out EMG, judged by docs/method.md §6.12.
    Eval(Box<eval::EvalArgs>),
    /// Benchmarks (physics cost of the pickup episode).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// The clinic's signing keys.
    #[command(subcommand)]
    Keys(keys::KeysCommand),
    /// Sign a model file with the clinic's key (in place), with an anti-rollback counter.
    Sign(keys::SignArgs),
    /// Send a model file to the controller over CAN (SocketCAN: vcan0, can0).
    Flash(flash::FlashArgs),
    /// A PNG still of one step of a replay page (`eval --replay`), from headless Chromium.
    ReplayStill(replay::ReplayStillArgs),
    /// Regenerate the paper's results (Table 3 with Fig. 4).
    #[command(subcommand)]
    Reproduce(reproduce::ReproduceCommand),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = ranks::join().and_then(|cluster| {
        let result = run(cli.command, cluster.clone());
        if let Err(err) = &result
            && cluster.size() > 1
        {
            // The other ranks may wait on this one in a collective call: end them all.
            eprintln!("error on rank {}: {err:#}", cluster.rank());
            cluster.abort(1);
        }
        result
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(
    command: Command,
    cluster: std::rc::Rc<dyn myogrip_train::cluster::Cluster>,
) -> anyhow::Result<()> {
    let solo = |name: &str| ranks::refuse(name, &*cluster);
    match command {
        Command::Train(args) => train::run(&args, cluster),
        Command::Reproduce(cmd) => reproduce::run(&cmd, &*cluster),
        Command::Features(args) => solo("features").and_then(|()| features::run(&args)),
        Command::Model(cmd) => solo("model").and_then(|()| model::run(&cmd)),
        Command::Vectors(args) => solo("vectors").and_then(|()| vectors::run(&args)),
        Command::ExportMjcf(args) => solo("export-mjcf").and_then(|()| bench::export_mjcf(&args)),
        Command::Bench(cmd) => solo("bench").and_then(|()| bench::run_bench(&cmd)),
        Command::Eval(args) => solo("eval").and_then(|()| eval::run(&args)),
        Command::Keys(cmd) => solo("keys").and_then(|()| keys::run(&cmd)),
        Command::Sign(args) => solo("sign").and_then(|()| keys::sign(&args)),
        Command::Flash(args) => solo("flash").and_then(|()| flash::run(&args)),
        Command::ReplayStill(args) => solo("replay-still").and_then(|()| replay::still(&args)),
    }
}
