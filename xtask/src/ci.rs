//! `cargo xtask ci`: everything CI checks, in order, each step timed.
use std::process::Command;
use std::time::Instant;

use anyhow::Result;

use crate::{fw, nostd, setup, sh, sil};

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(sh::root());
    cmd
}

/// One step's outcome: its name, how long it took, and its error if it failed.
struct StepResult {
    name: &'static str,
    secs: f64,
    error: Option<String>,
}

/// Runs every step, even after one fails (a clippy warning should not hide a failing
/// test), then reports all failures together and fails if there was any.
pub fn run() -> Result<()> {
    let started = Instant::now();
    let mut results: Vec<StepResult> = Vec::new();
    let mut step = |name: &'static str, f: &mut dyn FnMut() -> Result<()>| {
        println!("\n=== ci: {name} ===");
        let t = Instant::now();
        let error = f().err().map(|err| format!("{err:#}"));
        if let Some(err) = &error {
            println!("=== ci: {name} FAILED: {err} ===");
        }
        results.push(StepResult {
            name,
            secs: t.elapsed().as_secs_f64(),
            error,
        });
    };
    warn_if_disk_is_short();
    step("setup", &mut setup::run);
    step("fmt", &mut || {
        sh::run(cargo().args(["fmt", "--all", "--check"]))?;
        // The firmware's own workspace (its images; the core is checked above).
        let firmware = ["--manifest-path", "firmware/Cargo.toml"];
        sh::run(cargo().args(["fmt", "--all", "--check"]).args(firmware))
    });
    step("clippy", &mut || {
        // With the `mpi` feature, so its code is linted too (it needs the system's MPI,
        // which setup installs).
        sh::run(cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--features",
            "myogrip/mpi",
            "--",
            "-D",
            "warnings",
        ]))
    });
    step("test", &mut || {
        // myogrip-mpi has no tests of its own: the `mpi` step runs it under mpirun.
        sh::run(cargo().args(["test", "--workspace", "--exclude", "myogrip-mpi"]))
    });
    // A brief random sample of power cuts and bad writes over model transfers (the 10^6 run
    // is in docs/lab-notes/2026-12-21-signing.md).
    step("power-cuts", &mut || {
        sh::run(cargo().args([
            "run",
            "--release",
            "-p",
            "myogrip-firmware",
            "--example",
            "power_cuts",
            "--",
            "--samples",
            "20000",
        ]))
    });
    step("mpi", &mut || crate::mpi::run(&["check".to_owned()]));
    step("build-nostd", &mut || nostd::run().map(|_| ()));
    for board in fw::BOARDS {
        step(board.ci_step, &mut || fw::build(board, true).map(|_| ()));
    }
    step("fw-test", &mut || fw::run(&["test".to_owned()]));
    step("fw-bench", &mut || fw::run(&["bench".to_owned()]));
    step("fuzz", &mut || crate::fuzz::run(&[]));
    step("soup", &mut || crate::soup::run(&["--check".to_owned()]));
    step("sil", &mut || sil::run(&[]));
    report(&results, started.elapsed().as_secs_f64())
}

/// The timing table, then every failed step with its error.
fn report(results: &[StepResult], total_secs: f64) -> Result<()> {
    let failed: Vec<&StepResult> = results.iter().filter(|r| r.error.is_some()).collect();
    if failed.is_empty() {
        println!(
            "\n=== ci: all {} steps passed in {total_secs:.0} s ===",
            results.len()
        );
    } else {
        println!(
            "\n=== ci: {} of {} steps failed ({total_secs:.0} s) ===",
            failed.len(),
            results.len()
        );
    }
    for r in results {
        let mark = if r.error.is_some() { "FAILED" } else { "ok" };
        println!("  {:<12} {:>6.1} s  {mark}", r.name, r.secs);
    }
    if failed.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = failed
        .iter()
        .map(|r| format!("- {}: {}", r.name, r.error.as_deref().unwrap_or_default()))
        .collect();
    anyhow::bail!("{} ci step(s) failed:\n{}", failed.len(), list.join("\n"))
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

    fn result(name: &'static str, error: Option<&str>) -> StepResult {
        StepResult {
            name,
            secs: 1.0,
            error: error.map(str::to_owned),
        }
    }

    #[test]
    fn every_failed_step_is_reported_together() {
        let results = [
            result("fmt", None),
            result("clippy", Some("1 warning")),
            result("test", None),
            result("fw-bench", Some("tick_instructions 4100 > budget 4000")),
        ];
        let err = report(&results, 4.0).unwrap_err().to_string();
        assert!(err.starts_with("2 ci step(s) failed"), "{err}");
        assert!(err.contains("- clippy: 1 warning"), "{err}");
        assert!(err.contains("- fw-bench: tick_instructions 4100"), "{err}");
        assert!(!err.contains("- test"), "{err}");
    }

    #[test]
    fn a_run_without_failures_passes() {
        report(&[result("fmt", None), result("test", None)], 2.0).unwrap();
    }

    #[test]
    fn free_space_is_read_from_df() {
        let gib = free_gib(&sh::root()).expect("df -Pk reads the workspace's filesystem");
        assert!(gib > 0.0 && gib < 1.0e6, "{gib} GiB");
    }
}
