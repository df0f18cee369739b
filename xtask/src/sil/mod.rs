//! `cargo xtask sil [--release] [NAME…]`: software-in-the-loop tests over a real `vcan0`,
//! each test binary in its own boot of the vcan VM ([`vm`]).
//!
//! # Registering a test binary
//!
//! Add a [`SilBinary`] to [`SIL_BINARIES`]: the package and `[[bin]]` that hold the tests,
//! other executables they start (found in the guest's `PATH`, e.g. the simulated hand),
//! data files (paths relative to the workspace root, e.g. a model file), arguments,
//! environment, Cargo features (`extra_features` as `package/feature` for the extra
//! executables), a host-side `prepare` step (e.g. make the model file), whether to build in
//! release, and a wall-clock limit for the whole boot. Everything is built for the host
//! (x86-64, glibc) with one `cargo build` per test binary (its extra executables included), in the workspace's target folder;
//! the runner copies each executable (debug info stripped) and every library `ldd` names,
//! at the same paths, into the initramfs. `cargo xtask sil NAME` runs one binary.
//!
//! # The guest
//!
//! Debian's kernel, busybox, `can`, `can-raw`, `can-dev` and `vcan` loaded, `vcan0` up
//! (created by the init; a test may create more, e.g. with `CanInterface::create_vcan`,
//! it runs as root). Executables are in `/sil/bin` (`$MYOGRIP_SIL_BIN`, first in `PATH`);
//! data files at their workspace-relative paths below `/sil/root` (`$MYOGRIP_SIL_ROOT`),
//! which is the working folder. stdout and stderr go to the serial console, streamed to
//! the host as the test runs. `RUST_BACKTRACE=1`. No network, one CPU, 1 GiB, software
//! emulation (several times slower than the host: budget timeouts for that).
//!
//! # The contract of a test binary
//!
//! libtest's output (the SIL binaries use libtest-mimic, `tests/src/lib.rs`), one test at
//! a time:
//! - one `test NAME ... RESULT` per test, RESULT `ok` or `FAILED`; what the test prints
//!   comes between ` ... ` and RESULT, so RESULT may stand alone on a later line;
//! - then `test result: ok|FAILED. P passed; F failed; …` matching those results;
//! - exit status 0 if and only if nothing failed.
//!
//! The runner counts the results. Anything else is a failure of that binary, counted as
//! one failed test on top of what its lines say: no closing line or one that disagrees
//! with the lines (a crash midway), a test left without a result, an ignored test, no test
//! at all, an exit status that contradicts the counts, no exit status (the guest died), or
//! the timeout. It ends with the sum over all binaries, `N passed, N failed`, and fails if
//! anything failed.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::setup::Apt;
use crate::sh;

pub mod vm;

/// One SIL test binary and what its boot needs.
#[derive(Clone, Copy)]
pub struct SilBinary {
    /// The Cargo package that holds the binary.
    pub package: &'static str,
    /// Its `[[bin]]` name; this is what runs in the guest.
    pub bin: &'static str,
    /// Cargo features of `package` the build enables.
    pub features: &'static [&'static str],
    /// Other executables the tests start, as (package, bin).
    pub extra_bins: &'static [(&'static str, &'static str)],
    /// Features of the extra executables' packages, as `package/feature` (e.g. a board
    /// feature a `required-features` bin needs).
    pub extra_features: &'static [&'static str],
    /// Runs on the host before the build, e.g. to make a model file listed in `files`.
    pub prepare: Option<fn() -> Result<()>>,
    /// Build in release (the guest's CPU is emulated: physics in debug may be too slow);
    /// `cargo xtask sil --release` builds every binary in release.
    pub release: bool,
    /// Data files, relative to the workspace root; found at the same relative path in the
    /// guest's working folder.
    pub files: &'static [&'static str],
    pub args: &'static [&'static str],
    pub env: &'static [(&'static str, &'static str)],
    /// Limit for the whole boot, kernel start-up (≈ 3–4 s) included.
    pub timeout: Duration,
}

/// The closed-loop binary (docs/sil.md), as CI runs it.
pub fn closed_loop() -> &'static SilBinary {
    SIL_BINARIES
        .iter()
        .find(|b| b.bin == "sil")
        .expect("SIL_BINARIES registers `sil`")
}

/// Every SIL test binary, each run in its own boot.
pub const SIL_BINARIES: &[SilBinary] = &[
    SilBinary {
        package: "myogrip-tests",
        bin: "sil_smoke",
        features: &[],
        extra_bins: &[],
        extra_features: &[],
        prepare: None,
        // In release like `sil`: the two share that build's dependencies.
        release: true,
        // The smoke test checks that these arrive as documented.
        files: &["tests/Cargo.toml"],
        args: &["--quoted", "it's a test"],
        env: &[("MYOGRIP_SIL_SMOKE", "from the runner")],
        timeout: Duration::from_secs(120),
    },
    // The closed loop (docs/sil.md): hand, controller and `myogrip flash` as processes.
    SilBinary {
        package: "myogrip-tests",
        bin: "sil",
        features: &[],
        extra_bins: &[
            ("myogrip-hil-sim", "myogrip-hand"),
            ("myogrip-hil-sim", "myogrip-controller"),
            ("myogrip", "myogrip"),
        ],
        extra_features: &[],
        prepare: None,
        // Physics and the firmware core under an emulated CPU: debug is too slow.
        release: true,
        files: &["tests/data/agent-A1.myogrip"],
        args: &[],
        env: &[],
        timeout: Duration::from_secs(1800),
    },
];

const USAGE: &str = "\
usage: cargo xtask sil [--release] [NAME...]

Builds the SIL test binaries and runs each in its own boot of the vcan VM (NAME selects
binaries by bin name; default: all). MYOGRIP_VM_ACCEL=kvm uses KVM instead of TCG.
";

pub fn run(args: &[String]) -> Result<()> {
    let mut release = false;
    let mut names = Vec::new();
    for arg in args {
        match arg.as_str() {
            "--release" => release = true,
            "-h" | "--help" => {
                print!("{USAGE}");
                return Ok(());
            }
            name if !name.starts_with('-') => names.push(name.to_owned()),
            other => bail!("unknown argument `{other}`\n\n{USAGE}"),
        }
    }
    let selected: Vec<&SilBinary> = SIL_BINARIES
        .iter()
        .filter(|b| names.is_empty() || names.iter().any(|n| n == b.bin))
        .collect();
    if let Some(unknown) = names
        .iter()
        .find(|n| !SIL_BINARIES.iter().any(|b| b.bin == *n))
    {
        bail!("no SIL binary `{unknown}` in sil::SIL_BINARIES");
    }
    let runs = boot_each(&selected, release)?;
    let (passed, failed) = runs.iter().fold((0, 0), |(p, f), r| {
        (p + r.counts.passed, f + r.counts.failed)
    });
    println!("{passed} passed, {failed} failed");
    if failed > 0 {
        bail!("{failed} SIL tests failed");
    }
    Ok(())
}

/// One binary's boot: what its lines counted and its whole console.
pub struct BinaryRun {
    pub counts: Counts,
    pub console: String,
}

/// Builds each binary and runs it in its own boot of the vcan VM, streaming its console;
/// `release` builds every binary in release.
pub fn boot_each(selected: &[&SilBinary], release: bool) -> Result<Vec<BinaryRun>> {
    let started = Instant::now();
    let assets = match vm::Assets::find() {
        Some(assets) => assets,
        None => vm::ensure(&mut Apt::default())?,
    };
    let work = target_dir().join("sil");
    std::fs::create_dir_all(&work)?;
    let mut runs = Vec::new();
    let mut boots = Vec::new();
    for binary in selected {
        if let Some(prepare) = binary.prepare {
            prepare().with_context(|| format!("preparing {}", binary.bin))?;
        }
        let guest = build(binary, release || binary.release)?;
        let initramfs = work.join(format!("{}.cpio", binary.bin));
        vm::write_initramfs(&assets, &guest, &initramfs)?;
        let size_mb = std::fs::metadata(&initramfs).map_or(0, |m| m.len()) as f64 / 1e6;
        println!(
            "--- {} in the vcan VM ({size_mb:.1} MB initramfs)",
            binary.bin
        );
        let boot = vm::boot(&assets, &initramfs, binary.timeout, "  [vm] ")?;
        let counts = count(&boot.console, boot.status, boot.timed_out);
        println!(
            "--- {}: exit {}, boot {} (vcan0 up {}), {:.1} s in all",
            binary.bin,
            boot.status.map_or("none".to_owned(), |s| s.to_string()),
            secs(boot.to_init),
            secs(boot.to_ready),
            boot.elapsed.as_secs_f64()
        );
        if let Some(problem) = &counts.problem {
            println!("  {}: {problem}", binary.bin);
        }
        boots.push(boot.to_init);
        runs.push(BinaryRun {
            counts,
            console: boot.console,
        });
    }
    println!(
        "sil: {} boots in {:.1} s (boot times: {})",
        boots.len(),
        started.elapsed().as_secs_f64(),
        boots
            .iter()
            .map(|b| secs(*b))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(runs)
}

fn secs(d: Option<Duration>) -> String {
    d.map_or("-".to_owned(), |d| format!("{:.2} s", d.as_secs_f64()))
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(sh::root());
    cmd
}

/// The workspace's target folder (the one `cargo test` uses, so builds are shared).
fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => sh::root().join(dir),
        None => sh::root().join("target"),
    }
}

/// Builds `binary` and its extra executables in one `cargo build` (one feature
/// resolution, so the packages share every dependency build); returns what its boot
/// carries.
fn build(binary: &SilBinary, release: bool) -> Result<vm::Guest> {
    let profile = if release { "release" } else { "debug" };
    let bins: Vec<(&str, &str)> = std::iter::once((binary.package, binary.bin))
        .chain(binary.extra_bins.iter().copied())
        .collect();
    let mut cmd = cargo();
    cmd.arg("build");
    let mut packages: Vec<&str> = bins.iter().map(|(package, _)| *package).collect();
    packages.sort_unstable();
    packages.dedup();
    for package in packages {
        cmd.args(["-p", package]);
    }
    for (_, bin) in &bins {
        cmd.args(["--bin", bin]);
    }
    let features: Vec<String> = binary
        .features
        .iter()
        .map(|f| format!("{}/{f}", binary.package))
        .chain(binary.extra_features.iter().map(|f| (*f).to_owned()))
        .collect();
    if !features.is_empty() {
        cmd.args(["--features", &features.join(",")]);
    }
    if release {
        cmd.arg("--release");
    }
    sh::run(&mut cmd)?;
    let mut guest = vm::Guest::default();
    for (_, bin) in &bins {
        let exe = target_dir().join(profile).join(bin);
        if !exe.is_file() {
            bail!("`cargo build` made no {}", exe.display());
        }
        guest.binaries.push(exe);
    }
    for file in binary.files {
        let host = sh::root().join(file);
        if !host.is_file() {
            bail!("{}: data file {file} does not exist", binary.bin);
        }
        guest.files.push((host, Path::new(file).to_path_buf()));
    }
    guest.args = binary.args.iter().map(|a| (*a).to_owned()).collect();
    guest.env = binary
        .env
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    Ok(guest)
}

/// What one binary reported.
#[derive(Debug, PartialEq, Eq)]
pub struct Counts {
    pub passed: usize,
    pub failed: usize,
    /// Why the runner added a failure (see the module docs).
    pub problem: Option<String>,
}

/// Counts a binary's console by the contract in the module docs.
pub fn count(console: &str, status: Option<i32>, timed_out: bool) -> Counts {
    let (mut passed, mut failed, mut ignored) = (0usize, 0usize, 0usize);
    // A `test NAME ... ` line whose result has not come yet.
    let mut pending = false;
    let mut closing = None;
    for line in console.lines().map(without_ansi_colors) {
        let line = line.trim();
        let result = if let Some((_, rest)) = line
            .strip_prefix("test ")
            .and_then(|rest| rest.split_once(" ..."))
        {
            pending = true;
            rest.trim()
        } else if let Some(counts) = parse_result_line(line) {
            closing = Some(counts);
            continue;
        } else if pending {
            line
        } else {
            continue;
        };
        match result {
            "ok" => passed += 1,
            "FAILED" => failed += 1,
            "ignored" => ignored += 1,
            _ => continue,
        }
        pending = false;
    }
    let problem = if timed_out {
        Some("killed by the timeout".to_owned())
    } else if let Some(status) = status.filter(|&s| s == vm::SETUP_FAILED) {
        Some(format!("the VM could not be set up (status {status})"))
    } else if status.is_none() {
        Some("no exit status from the guest (kernel panic or QEMU failure)".to_owned())
    } else if passed + failed == 0 {
        Some("ran no test".to_owned())
    } else if pending {
        Some("a test has no result (a crash midway?)".to_owned())
    } else if ignored > 0 {
        Some(format!("{ignored} test(s) ignored"))
    } else if closing.is_none() {
        Some("no closing `test result:` line (a crash midway?)".to_owned())
    } else if closing != Some((passed, failed)) {
        Some("the closing count does not match the test lines".to_owned())
    } else if (status == Some(0)) != (failed == 0) {
        Some(format!(
            "exit status {} contradicts {failed} failed",
            status.unwrap_or(-1)
        ))
    } else {
        None
    };
    if problem.is_some() {
        failed += 1;
    }
    Counts {
        passed,
        failed,
        problem,
    }
}

/// `line` without ANSI colour sequences (`ESC [ … m`), which libtest prints on a terminal.
fn without_ansi_colors(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            for c in chars.by_ref() {
                if c.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// libtest's closing line `test result: ok. P passed; F failed; …` → (P, F).
fn parse_result_line(line: &str) -> Option<(usize, usize)> {
    let rest = line.strip_prefix("test result: ")?;
    let (_, counts) = rest.split_once(". ")?;
    let mut fields = counts.split("; ");
    let p = fields.next()?.strip_suffix(" passed")?.parse().ok()?;
    let f = fields.next()?.strip_suffix(" failed")?.parse().ok()?;
    Some((p, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "MYOGRIP-VM: init\n\nrunning 2 tests\ntest a ... ok\nnoise\n\
        test b ... {\"x\":1}\n  (3.2 s)\nok\n\n\
        test result: ok. 2 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out; finished in 3.21s\n";

    #[test]
    fn a_clean_binary_counts_its_results_also_after_its_output() {
        assert_eq!(
            count(GOOD, Some(0), false),
            Counts {
                passed: 2,
                failed: 0,
                problem: None
            }
        );
    }

    #[test]
    fn padded_and_coloured_results_count() {
        let log = "test a_long_name ... \u{1b}[32mok\u{1b}[0m\ntest b           ... \u{1b}[31mFAILED\u{1b}[0m\n\
                   test result: \u{1b}[31mFAILED\u{1b}[0m. 1 passed; 1 failed; 0 ignored\n";
        let c = count(log, Some(101), false);
        assert_eq!((c.passed, c.failed, c.problem), (1, 1, None));
    }

    #[test]
    fn a_failed_test_counts_once_when_the_binary_says_so() {
        let log = "test a ... reason follows\nFAILED\ntest b ... ok\n\nfailures:\n\n\
                   ---- a ----\nx\n\nfailures:\n    a\n\n\
                   test result: FAILED. 1 passed; 1 failed; 0 ignored; 0 measured; 0 filtered out\n";
        let c = count(log, Some(101), false);
        assert_eq!((c.passed, c.failed, c.problem), (1, 1, None));
    }

    #[test]
    fn a_crash_midway_adds_a_failure() {
        let c = count(
            "test a ... ok\ntest b ... partial output\n",
            Some(134),
            false,
        );
        assert_eq!((c.passed, c.failed), (1, 1));
        assert!(c.problem.unwrap().contains("no result"));
        let c = count("test a ... ok\n", Some(0), false);
        assert!(c.problem.unwrap().contains("closing"));
    }

    #[test]
    fn a_timeout_or_a_dead_guest_fails_even_with_every_line_printed() {
        assert_eq!(count(GOOD, None, true).failed, 1);
        assert_eq!(count(GOOD, None, false).failed, 1);
        assert_eq!(count(GOOD, Some(vm::SETUP_FAILED), false).failed, 1);
    }

    #[test]
    fn contradictions_ignored_tests_and_silence_are_failures() {
        assert_eq!(count(GOOD, Some(1), false).failed, 1);
        let wrong_sum = "test a ... ok\ntest result: ok. 3 passed; 0 failed; 0 ignored\n";
        assert_eq!(count(wrong_sum, Some(0), false).failed, 1);
        let ignored =
            "test a ... ok\ntest b ... ignored\ntest result: ok. 1 passed; 0 failed; 1 ignored\n";
        assert!(
            count(ignored, Some(0), false)
                .problem
                .unwrap()
                .contains("ignored")
        );
        let none = "test result: ok. 0 passed; 0 failed; 0 ignored\n";
        assert_eq!(count(none, Some(0), false).failed, 1);
    }

    #[test]
    fn every_registered_binary_is_unique_and_bounded() {
        for (i, b) in SIL_BINARIES.iter().enumerate() {
            assert!(
                SIL_BINARIES[..i].iter().all(|o| o.bin != b.bin),
                "{}",
                b.bin
            );
            assert!(b.timeout > Duration::from_secs(10), "{}", b.bin);
            for feature in b.extra_features {
                let (package, _) = feature.split_once('/').expect("package/feature");
                assert!(
                    b.extra_bins.iter().any(|(p, _)| *p == package),
                    "{}: {feature} names no extra bin's package",
                    b.bin
                );
            }
        }
    }
}
