//! `cargo xtask ci`: everything CI checks, in order, each step timed.
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::{fw, nostd, setup, sh, sil};

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(sh::root());
    cmd
}

pub fn run() -> Result<()> {
    let started = Instant::now();
    let mut timings = Vec::new();
    let mut step = |name: &'static str, f: &mut dyn FnMut() -> Result<()>| -> Result<()> {
        println!("\n=== ci: {name} ===");
        let t = Instant::now();
        f().with_context(|| format!("ci step `{name}` failed"))?;
        timings.push((name, t.elapsed().as_secs_f64()));
        Ok(())
    };
    step("setup", &mut setup::run)?;
    step("fmt", &mut || {
        sh::run(cargo().args(["fmt", "--all", "--check"]))
    })?;
    step("clippy", &mut || {
        sh::run(cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]))
    })?;
    step("test", &mut || {
        sh::run(cargo().args(["test", "--workspace"]))
    })?;
    step("build-nostd", &mut || nostd::run().map(|_| ()))?;
    for board in fw::BOARDS {
        step(board.ci_step, &mut || fw::build(board, true).map(|_| ()))?;
    }
    step("fw-test", &mut || fw::run(&["test".to_owned()]))?;
    step("sil", &mut || sil::run(&[]))?;
    println!(
        "\n=== ci: all steps passed in {:.0} s ===",
        started.elapsed().as_secs_f64()
    );
    for (name, secs) in &timings {
        println!("  {name:<12} {secs:>6.1} s");
    }
    Ok(())
}
