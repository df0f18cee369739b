//! `cargo xtask …`: myogrip's one entry point for set-up, cross builds and CI.
//!
//! Every command says what it runs before running it, and fails with the step that failed.
#![forbid(unsafe_code)]
mod ci;
mod demo;
mod fuzz;
mod fw;
mod mpi;
mod nostd;
mod setup;
mod sh;
mod sil;
mod size;
mod soup;
mod toolchain;

use std::process::ExitCode;

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  setup         install what is missing (a Rust for Cortex-M, QEMU for Arm, the vcan VM), idempotent
  build-nostd   build myogrip-shared for thumbv7em-none-eabihf and print its .text size
  ci            everything CI checks (setup, fmt, clippy, tests, build-nostd, fw build, fw test,
                fw bench against its budgets, fuzz, sil); runs every step, reports all failures
  fw            firmware: `fw build [--board qemu|stm32] [--release]`, `fw test` (QEMU), `fw bench`
  sil           SIL tests over vcan0, each test binary in its own boot of the vcan VM
  fuzz          build the fuzz targets (fuzz/), replay their corpus, fuzz each briefly
                (`--run-secs N`, default 10)
  mpi           `mpi check`: the `mpi` feature built, `mpirun -n 3` training, Table 3 and Table 4
                byte-compared with one process, a killed rank resumed; `mpi bench`: 1-3 ranks
  soup          the third-party components of the firmware image and the CLI into
                docs/soup.md (`--check`: fail if it is out of date)
  demo          the main job: real EMG features, a quick training from scratch, its evaluation,
                the new model flashed over vcan0 in the SIL VM and one pickup per object
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("setup") => setup::run(),
        Some("build-nostd") => nostd::run().map(|_| ()),
        Some("ci") => ci::run(),
        Some("demo") => demo::run(),
        Some("fw") => fw::run(&args[1..]),
        Some("sil") => sil::run(&args[1..]),
        Some("fuzz") => fuzz::run(&args[1..]),
        Some("soup") => soup::run(&args[1..]),
        Some("mpi") => mpi::run(&args[1..]),
        Some("-h" | "--help" | "help") => {
            print!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(anyhow::anyhow!("unknown command `{other}`\n\n{USAGE}")),
        None => Err(anyhow::anyhow!("no command given\n\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("xtask: error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
