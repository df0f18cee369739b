//! `cargo xtask fw …`: the firmware for Cortex-M4F — build it per board, run the on-target
//! tests under QEMU `mps2-an386`, count executed instructions.
//!
//! - `fw build [--board qemu|stm32] [--release]`: every binary of the board (the board's
//!   Cargo feature selects them through `required-features`), built in the firmware's own
//!   workspace (`firmware/`: its `.cargo/config.toml` has the target, linker scripts and
//!   flags, its `Cargo.toml` the release profile) with rustup's pinned toolchain if it has
//!   the thumb target, else Debian's Rust and `-Zbuild-std=core` ([`Toolchain`]).
//! - `fw test`: builds the QEMU board in release and runs each test binary under QEMU with
//!   a hard timeout; defmt over semihosting is decoded with `defmt-print`. Each binary
//!   prints `suite NAME: N tests`, a line per test and a closing count; a test without a
//!   line (a crash or a hang) counts as failed. Ends with `N passed, N failed`.
//! - `fw bench`: see [`bench`].
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::toolchain::{TARGET, Toolchain, firmware_dir};
use crate::{setup, sh};

mod bench;

const USAGE: &str = "\
usage: cargo xtask fw <command>

commands:
  build [--board qemu|stm32] [--release]   build the board's firmware (default: qemu)
  test                                     on-target tests under QEMU mps2-an386
  bench [--budget NAME=VALUE]...           instruction counts + flash/RAM, one JSON line;
                                           fails over a budget
";

/// A board: its Cargo feature (which selects its binaries).
pub struct Board {
    pub name: &'static str,
    pub feature: &'static str,
    /// Its build step's name in `cargo xtask ci`.
    pub ci_step: &'static str,
    /// Release opt-level: the QEMU board is measured for speed; the real board must fit
    /// its 64 KiB image budget (≈ 56 KB at "s", ≈ 94 KB at 3).
    pub release_opt_level: &'static str,
}

pub const BOARDS: &[Board] = &[
    Board {
        name: "qemu",
        feature: "board-qemu",
        ci_step: "fw-build-qemu",
        release_opt_level: "3",
    },
    Board {
        name: "stm32",
        feature: "board-stm32",
        ci_step: "fw-build-stm32",
        release_opt_level: "\"s\"",
    },
];

/// The QEMU board's test binaries, each one QEMU run, with extra QEMU arguments: the
/// firmware image keeps time with SysTick, deterministic when virtual time follows
/// executed instructions (`-icount`, 2^4 ns each: a 62.5 MIPS core).
const TEST_BINS: &[(&str, &[&str])] = &[
    ("qemu_vectors", &[]),
    ("qemu_model", &[]),
    ("qemu_transfer", &[]),
    ("qemu", &["-icount", "shift=4"]),
];
/// Wall-clock limit of one QEMU run; the slowest suite takes a few seconds.
const RUN_TIMEOUT: Duration = Duration::from_secs(60);
/// Where `core` is built from source: the compiler's runtime (soft-float f64 for the filter
/// design, memcpy/memset, 64-bit division) is built for size, which on the QEMU image is
/// smaller and makes the tick faster (its small copies take the short path). The rest of
/// a release (fat LTO, one codegen unit) is firmware/Cargo.toml's profile.
const BUILD_STD_RELEASE: &str = "profile.release.package.compiler_builtins.opt-level=\"s\"";
/// The firmware workspace's package of the boards' images (firmware/images).
const IMAGES_PACKAGE: &str = "myogrip-images";

pub fn run(args: &[String]) -> Result<()> {
    match args.first().map(String::as_str) {
        Some("build") => {
            let (board, release) = parse_build_args(&args[1..])?;
            build(board, release).map(|_| ())
        }
        Some("test") => test(),
        Some("bench") => bench::run(&args[1..]),
        Some("-h" | "--help" | "help") => {
            print!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown fw command `{other}`\n\n{USAGE}"),
        None => bail!("no fw command given\n\n{USAGE}"),
    }
}

fn parse_build_args(args: &[String]) -> Result<(&'static Board, bool)> {
    let mut board = board("qemu")?;
    let mut release = false;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--release" => release = true,
            "--board" => {
                let name = it.next().context("--board needs a name (qemu or stm32)")?;
                board = self::board(name)?;
            }
            other => bail!("unknown argument `{other}`\n\n{USAGE}"),
        }
    }
    Ok((board, release))
}

fn board(name: &str) -> Result<&'static Board> {
    BOARDS.iter().find(|b| b.name == name).with_context(|| {
        let names: Vec<&str> = BOARDS.iter().map(|b| b.name).collect();
        format!("unknown board `{name}` (boards: {})", names.join(", "))
    })
}

/// Where firmware builds go: one folder for every board and profile, so `core` is built
/// once per profile.
pub fn target_dir() -> PathBuf {
    sh::root().join("target/fw")
}

/// Builds every binary of `board`; returns the folder holding the ELF files.
pub fn build(board: &Board, release: bool) -> Result<PathBuf> {
    let manifest_path = firmware_dir().join("images/Cargo.toml");
    let manifest = std::fs::read_to_string(&manifest_path)
        .with_context(|| format!("reading {}", manifest_path.display()))?;
    if !manifest.contains(&format!("required-features = [\"{}\"]", board.feature)) {
        bail!(
            "board `{}` has no binaries yet: no [[bin]] in firmware/images/Cargo.toml requires `{}`",
            board.name,
            board.feature
        );
    }
    let toolchain = Toolchain::detect();
    println!("fw build: {}", toolchain.describe());
    let mut cmd = toolchain.cargo();
    cmd.args(["build", "-p", IMAGES_PACKAGE, "--bins"])
        .args(toolchain.std_args())
        .args(["--target", TARGET, "--features", board.feature])
        .arg("--target-dir")
        .arg(target_dir())
        .arg("--config")
        .arg(remap_root());
    if release {
        cmd.arg("--release");
        if toolchain.builds_std() {
            cmd.args(["--config", BUILD_STD_RELEASE]);
        }
        cmd.arg("--config").arg(format!(
            "profile.release.opt-level={}",
            board.release_opt_level
        ));
    }
    sh::run(&mut cmd)?;
    let profile = if release { "release" } else { "debug" };
    Ok(target_dir().join(TARGET).join(profile))
}

/// A rustflag (added to firmware/.cargo/config.toml's) that names the files outside
/// `firmware/` (`shared/`) relative to the repository, as cargo names those inside it
/// relative to `firmware/`: the panic locations an image holds then do not depend on where
/// the clone lives (cargo would pass `shared/`'s by absolute path).
fn remap_root() -> String {
    let prefix = format!("--remap-path-prefix={}/=", sh::root().display());
    format!("target.{TARGET}.rustflags=[{prefix:?}]")
}

/// Runs `elf` under QEMU with semihosting; returns the raw defmt stream, the exit code
/// (None if killed by the timeout) and the wall time.
pub fn run_qemu(elf: &Path, extra: &[&str], timeout: Duration) -> Result<QemuRun> {
    let out_path = elf.with_extension("defmt");
    // stdout to a file: QEMU blocks on semihosting writes if its stdout is not drained.
    let out = std::fs::File::create(&out_path)
        .with_context(|| format!("creating {}", out_path.display()))?;
    let mut cmd = Command::new(setup::qemu_arm());
    cmd.args(["-cpu", "cortex-m4", "-M", "mps2-an386", "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(extra)
        .arg("-kernel")
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(out);
    let started = Instant::now();
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {}", setup::qemu_arm().display()))?;
    let code = loop {
        if let Some(status) = child.try_wait()? {
            break status.code();
        }
        if started.elapsed() > timeout {
            child.kill().ok();
            child.wait().ok();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stream = std::fs::read(&out_path)?;
    Ok(QemuRun {
        stream,
        code,
        elapsed: started.elapsed(),
    })
}

pub struct QemuRun {
    pub stream: Vec<u8>,
    /// QEMU's exit code: the firmware's semihosting exit code; None after a timeout.
    pub code: Option<i32>,
    pub elapsed: Duration,
}

/// Decodes a defmt stream against `elf` into text lines (message only, with the level).
pub fn decode_defmt(elf: &Path, stream: &[u8]) -> Result<String> {
    use std::io::Write as _;
    let mut child = Command::new(setup::defmt_print())
        .arg("-e")
        .arg(elf)
        .args(["--log-format", "{L} {s}"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {}", setup::defmt_print().display()))?;
    child
        .stdin
        .take()
        .context("defmt-print stdin")?
        .write_all(stream)?;
    let out = child.wait_with_output()?;
    let mut text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.push_str(&String::from_utf8_lossy(&out.stderr));
    Ok(text)
}

/// What one test binary reported.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct SuiteResult {
    pub passed: usize,
    pub failed: usize,
    /// Why the count was completed by the runner (crash, timeout, missing lines).
    pub problem: Option<String>,
}

/// Counts a suite's lines (see the module docs); `code` is QEMU's exit code.
pub fn count_suite(log: &str, code: Option<i32>) -> SuiteResult {
    let mut announced = None;
    let (mut passed, mut failed) = (0usize, 0usize);
    let mut closed = None;
    for line in log.lines().map(str::trim) {
        if let Some(rest) = line.strip_prefix("suite ") {
            if let Some(n) = rest
                .strip_suffix(" tests")
                .and_then(|r| r.rsplit(' ').next())
            {
                announced = n.parse::<usize>().ok();
            } else if let Some((_, counts)) = rest.split_once(": ") {
                closed = parse_counts(counts);
            }
        } else if line.starts_with("test ") && line.ends_with(" ... ok") {
            passed += 1;
        } else if line.starts_with("test ") && line.contains(" ... FAILED") {
            failed += 1;
        }
    }
    let reported = passed + failed;
    let problem = match (announced, code) {
        (None, _) => Some("no `suite` line: the binary never started its tests".to_owned()),
        (_, None) => Some("killed by the timeout".to_owned()),
        (Some(n), Some(c)) if reported != n => Some(format!(
            "exit code {c} after {reported} of {n} tests reported (crash or panic)"
        )),
        (Some(_), Some(c)) if closed != Some((passed, failed)) => Some(format!(
            "exit code {c}: the closing count does not match the test lines"
        )),
        (Some(_), Some(c)) if (c == 0) != (failed == 0) => {
            Some(format!("exit code {c} contradicts {failed} failed"))
        }
        _ => None,
    };
    if problem.is_some() {
        // Every test without a line failed; a binary that reported nothing counts once.
        let missing = announced.map_or(1, |n| n.saturating_sub(reported).max(1));
        failed += missing;
    }
    SuiteResult {
        passed,
        failed,
        problem,
    }
}

/// `P passed, F failed` → (P, F).
fn parse_counts(text: &str) -> Option<(usize, usize)> {
    let (p, f) = text.split_once(" passed, ")?;
    let f = f.strip_suffix(" failed")?;
    Some((p.trim().parse().ok()?, f.trim().parse().ok()?))
}

fn test() -> Result<()> {
    let started = Instant::now();
    let dir = build(board("qemu")?, true)?;
    let (mut passed, mut failed) = (0, 0);
    for (bin, extra) in TEST_BINS {
        let elf = dir.join(bin);
        let run = run_qemu(&elf, extra, RUN_TIMEOUT)?;
        let log = decode_defmt(&elf, &run.stream)?;
        println!(
            "--- {bin} (exit {}, {:.2} s)",
            run.code.map_or("timeout".to_owned(), |c| c.to_string()),
            run.elapsed.as_secs_f64()
        );
        for line in log.lines() {
            println!("  {}", line.trim_end());
        }
        let result = count_suite(&log, run.code);
        if let Some(problem) = &result.problem {
            println!("  {bin}: {problem}");
        }
        passed += result.passed;
        failed += result.failed;
    }
    println!(
        "fw test: {} binaries in {:.1} s",
        TEST_BINS.len(),
        started.elapsed().as_secs_f64()
    );
    println!("{passed} passed, {failed} failed");
    if failed > 0 {
        bail!("{failed} on-target tests failed");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str =
        "suite s: 2 tests\ntest a ... ok\n ERROR x\ntest b ... ok\nsuite s: 2 passed, 0 failed\n";

    #[test]
    fn a_clean_suite_counts_its_lines() {
        let r = count_suite(GOOD, Some(0));
        assert_eq!((r.passed, r.failed, r.problem), (2, 0, None));
    }

    #[test]
    fn a_failed_test_counts_once() {
        let log = "suite s: 2 tests\ntest a ... FAILED (x.rs:1)\ntest b ... ok\nsuite s: 1 passed, 1 failed\n";
        let r = count_suite(log, Some(1));
        assert_eq!((r.passed, r.failed, r.problem), (1, 1, None));
    }

    #[test]
    fn a_crash_fails_every_unreported_test() {
        let log = "suite s: 3 tests\ntest a ... ok\n ERROR panic: boom\n";
        let r = count_suite(log, Some(0x7E));
        assert_eq!((r.passed, r.failed), (1, 2));
        assert!(r.problem.is_some());
    }

    #[test]
    fn a_timeout_fails_even_when_every_line_was_printed() {
        let r = count_suite(GOOD, None);
        assert_eq!((r.passed, r.failed), (2, 1));
        assert!(r.problem.unwrap().contains("timeout"));
    }

    #[test]
    fn a_silent_binary_counts_as_one_failure() {
        let r = count_suite("garbage\n", Some(0));
        assert_eq!((r.passed, r.failed), (0, 1));
    }

    #[test]
    fn an_exit_code_contradicting_the_lines_is_a_failure() {
        let r = count_suite(GOOD, Some(1));
        assert_eq!(r.failed, 1);
    }

    #[test]
    fn boards_are_found_by_name() {
        assert_eq!(board("stm32").unwrap().feature, "board-stm32");
        assert!(board("nrf").is_err());
        let args: Vec<String> = ["--board", "stm32", "--release"].map(String::from).to_vec();
        let (b, release) = parse_build_args(&args).unwrap();
        assert_eq!((b.name, release), ("stm32", true));
    }
}
