//! `cargo xtask fuzz [--run-secs N]`: builds the cargo-fuzz targets of `fuzz/` (stable
//! toolchain, `-s none`: coverage-guided, no sanitizer), replays each target's committed
//! corpus, then fuzzes each for N seconds (default 10) without keeping what it finds.
//! Long runs and corpus minimisation are by hand: fuzz/README.md.
use std::path::PathBuf;
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::{setup, sh};

/// The targets of fuzz/Cargo.toml.
pub const TARGETS: [&str; 3] = ["can_decode", "model_decode", "transfer"];
const DEFAULT_RUN_SECS: u32 = 10;

pub fn run(args: &[String]) -> Result<()> {
    let secs = run_secs(args)?;
    setup::ensure_cargo_fuzz()?;
    let fuzz_dir = sh::root().join("fuzz");
    sh::run(cargo_fuzz(&fuzz_dir).args(["build", "-s", "none"]))?;
    for target in TARGETS {
        let corpus = fuzz_dir.join("corpus").join(target);
        // Replay: every committed input once.
        sh::run(
            cargo_fuzz(&fuzz_dir)
                .args(["run", "-s", "none", target])
                .arg(&corpus)
                .args(["--", "-runs=0"]),
        )
        .with_context(|| format!("replaying the {target} corpus"))?;
        if secs > 0 {
            // Fuzz from the corpus into a scratch folder so the run leaves the tree clean.
            let scratch = scratch_dir(target)?;
            sh::run(
                cargo_fuzz(&fuzz_dir)
                    .args(["run", "-s", "none", target])
                    .arg(&scratch)
                    .arg(&corpus)
                    .arg("--")
                    .arg(format!("-max_total_time={secs}")),
            )
            .with_context(|| format!("fuzzing {target} for {secs} s"))?;
        }
    }
    Ok(())
}

fn run_secs(args: &[String]) -> Result<u32> {
    match args {
        [] => Ok(DEFAULT_RUN_SECS),
        [flag, n] if flag == "--run-secs" => n
            .parse()
            .with_context(|| format!("--run-secs: `{n}` is not a number of seconds")),
        _ => bail!("usage: cargo xtask fuzz [--run-secs N]"),
    }
}

fn cargo_fuzz(fuzz_dir: &std::path::Path) -> Command {
    let mut cmd = Command::new(setup::cargo_fuzz());
    cmd.arg("fuzz").current_dir(fuzz_dir);
    cmd
}

/// An empty folder for a run's new inputs, under the fuzz crate's ignored target folder.
fn scratch_dir(target: &str) -> Result<PathBuf> {
    let dir = sh::root().join("fuzz/target/scratch-corpus").join(target);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("clearing {}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn run_secs_defaults_and_parses() {
        assert_eq!(run_secs(&[]).unwrap(), DEFAULT_RUN_SECS);
        assert_eq!(run_secs(&args(&["--run-secs", "3"])).unwrap(), 3);
        assert!(run_secs(&args(&["--run-secs", "x"])).is_err());
        assert!(run_secs(&args(&["--runs"])).is_err());
    }
}
