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
    warn_if_disk_is_short();
    step("setup", &mut setup::run)?;
    step("fmt", &mut || {
        sh::run(cargo().args(["fmt", "--all", "--check"]))?;
        // The firmware's own workspace (its images; the core is checked above).
        let firmware = ["--manifest-path", "firmware/Cargo.toml"];
        sh::run(cargo().args(["fmt", "--all", "--check"]).args(firmware))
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

/// What a clean clone's CI run leaves in its `target/`: 9.8-11 GiB over six runs on this
/// machine kind, plus the tool cache (under 0.5 GiB) on a first run. A full disk otherwise
/// surfaces minutes later as a linker's "No space left on device" in whichever step is
/// building.
const DISK_NEEDED_GIB: f64 = 12.0;

/// Prints the free space under the workspace and warns when a run may not fit.
fn warn_if_disk_is_short() {
    let root = sh::root();
    let Some(free_gib) = free_gib(&root) else {
        println!(
            "ci: cannot read the free space under {} (df failed)",
            root.display()
        );
        return;
    };
    println!("ci: {free_gib:.1} GiB free under {}", root.display());
    if free_gib < DISK_NEEDED_GIB {
        println!(
            "ci: WARNING: a clean run needs about {DISK_NEEDED_GIB:.0} GiB; \
             free space (old clones' target/ folders) or the build may fail with \
             \"No space left on device\""
        );
    }
}

/// Free space of the filesystem holding `dir`, from POSIX `df -Pk` (1024-byte blocks).
fn free_gib(dir: &std::path::Path) -> Option<f64> {
    let out = sh::output(Command::new("df").arg("-Pk").arg(dir))?;
    let kib: f64 = out
        .lines()
        .nth(1)?
        .split_whitespace()
        .nth(3)?
        .parse()
        .ok()?;
    Some(kib / (1024.0 * 1024.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_space_is_read_from_df() {
        let gib = free_gib(&sh::root()).expect("df -Pk reads the workspace's filesystem");
        assert!(gib > 0.0 && gib < 1.0e6, "{gib} GiB");
    }
}
