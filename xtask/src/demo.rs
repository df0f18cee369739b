//! `cargo xtask demo`: the main job — the most complete end-to-end run that exists today.
//!
//! A real EMG recording → iEMG features (shared's chain) → a model calibrated on that
//! recording → its inspection → the test vectors (EMG → features → network → CAN frames)
//! checked against the current code → a short training run → the shipped agent's evaluation
//! on held-out EMG → the closed loop over vcan0 in the SIL VM. Outputs go to `target/demo/`.
use std::process::Command;

use anyhow::{Context, Result};

use crate::sh;

const RECORDING: &str = "host/cli/tests/data/emg/biceps_bursts_1khz.csv";
/// The trained agent the SIL tests fly (docs/training.md says how it was made).
pub const AGENT: &str = "tests/data/agent-A1.myogrip";

fn myogrip() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.args(["run", "--quiet", "-p", "myogrip", "--bin", "myogrip", "--"])
        .current_dir(sh::root());
    cmd
}

pub fn run() -> Result<()> {
    let out = sh::root().join("target/demo");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let features = out.join("features.csv");
    let model = out.join("model.myogrip");

    println!("demo 1/6: iEMG features of a real biceps recording (1 kHz, 16-bit counts)");
    sh::run(
        myogrip()
            .args(["features", "--input", RECORDING, "--rate", "1000"])
            .args(["--normalise", "--full-scale", "32768", "--out"])
            .arg(&features),
    )?;
    let text = std::fs::read_to_string(&features)?;
    let rows: Vec<&str> = text.lines().collect();
    println!(
        "  {} windows of 5 samples written to {}",
        rows.len() - 1,
        features.display()
    );
    for row in rows.iter().step_by(200).take(8) {
        println!("  {row}");
    }

    println!("\ndemo 2/6: a seeded random model calibrated on the same recording, inspected");
    sh::run(
        myogrip()
            .args([
                "model",
                "init",
                "--seed",
                "1",
                "--force",
                "--calibrate",
                RECORDING,
            ])
            .args(["--rate", "1000", "--emgmax", "32768", "--out"])
            .arg(&model),
    )?;

    sh::run(myogrip().args(["model", "inspect"]).arg(&model))?;

    println!("\ndemo 3/6: test vectors (EMG -> features -> network -> CAN frames) match the code");
    sh::run(myogrip().arg("vectors"))?;

    println!(
        "\ndemo 4/6: training in the rapier hand (participant A; 3 generations of 8, to show \
         the run; `--preset quick` or the paper's defaults train for real)"
    );
    let run = out.join("train");
    if run.exists() {
        std::fs::remove_dir_all(&run).with_context(|| format!("removing {}", run.display()))?;
    }
    sh::run(
        myogrip()
            .args(["train", "--participant", "A", "--seed", "1", "--quiet"])
            .args(["--population", "8", "--generations", "3", "--out"])
            .arg(&run),
    )?;
    for file in ["log.csv", "summary.json"] {
        let text = std::fs::read_to_string(run.join(file))?;
        println!("  {file}:");
        for line in text.lines().take(12) {
            println!("    {line}");
        }
    }

    println!(
        "\ndemo 5/6: the shipped trained agent ({AGENT}) picks up the training objects on \
         held-out EMG (docs/method.md §6.12)"
    );
    sh::run(
        myogrip()
            .args(["eval", "--participant", "A", "--model", AGENT])
            .args(["--positions", "2"]),
    )?;
    println!(
        "\ndemo 6/6: the closed loop over a real vcan0 inside the SIL VM: the simulated hand and \
         the firmware core as processes, the agent sent with `myogrip flash`, pickups compared \
         with the trainer's episode bit for bit, rejections, faults, latency"
    );
    crate::setup::run()?;
    crate::sil::run(&["sil".to_owned()])?;
    println!("\ndemo: done (outputs in {})", out.display());
    Ok(())
}
