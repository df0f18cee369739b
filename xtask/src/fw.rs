//! `cargo xtask fw …`: the firmware for Cortex-M4F — build it per board, run the on-target
//! tests under QEMU `mps2-an386`, count executed instructions.
//!
//! - `fw build [--board qemu|stm32] [--release]`: every binary of the board (the board's
//!   Cargo feature selects them through `required-features`), built in the firmware's own
//!   workspace (`firmware/`: its `.cargo/config.toml` has the target, linker scripts and
//!   flags, its `Cargo.toml` the release profile) with rustup's pinned toolchain if it has
//!   the thumb target, else Debian's Rust and `-Zbuild-std=core` ([`Toolchain`]).
//! - `fw test`: builds the QEMU board's binaries and its test targets
//!   (`firmware/images/tests/*.rs`, defmt-test suites) in release and runs each suite under
//!   QEMU with a hard timeout; defmt over semihosting is decoded with `defmt-print` and read
//!   by [`suite::parse`]. Prints each suite's counts and its failed test with the message,
//!   and ends with `N passed, N failed`.
//! - `fw bench`: see [`bench`].
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::toolchain::{TARGET, Toolchain, firmware_dir};
use crate::{setup, sh, size};

mod bench;
mod suite;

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

/// Extra QEMU arguments of a test suite (by its test target's name; the others need
/// none): the firmware image keeps time with SysTick, deterministic when virtual time
/// follows executed instructions (`-icount`, 2^4 ns each: a 62.5 MIPS core).
const SUITE_QEMU_ARGS: &[(&str, &[&str])] = &[("image", &["-icount", "shift=4"])];
/// The symbol in which defmt-test stores a suite's number of tests.
const TEST_COUNT_SYMBOL: &str = "DEFMT_TEST_COUNT";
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
    sh::run(&mut build_command(board, release)?)?;
    Ok(profile_dir(release))
}

/// Builds every binary and test target of `board` in release; returns the folder of the
/// binaries and each test target's name and ELF, sorted by name.
pub fn build_tests(board: &Board) -> Result<(PathBuf, Vec<(String, PathBuf)>)> {
    let mut cmd = build_command(board, true)?;
    // Cargo names the test ELFs (hashed, in deps/) only in its JSON messages.
    cmd.args(["--tests", "--message-format=json-render-diagnostics"]);
    let messages = sh::stdout_of(&mut cmd)?;
    let mut tests = test_executables(&messages)?;
    tests.sort();
    if tests.is_empty() {
        bail!("board `{}` has no test targets", board.name);
    }
    Ok((profile_dir(true), tests))
}

fn profile_dir(release: bool) -> PathBuf {
    let profile = if release { "release" } else { "debug" };
    target_dir().join(TARGET).join(profile)
}

/// `cargo build` of every binary of `board` (callers add targets and flags).
fn build_command(board: &Board, release: bool) -> Result<Command> {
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
    Ok(cmd)
}

/// The test targets' (name, ELF) in cargo's JSON messages.
fn test_executables(messages: &str) -> Result<Vec<(String, PathBuf)>> {
    let mut tests = Vec::new();
    for line in messages.lines().filter(|l| l.starts_with('{')) {
        let message: serde_json::Value = serde_json::from_str(line)
            .with_context(|| format!("reading cargo's message {line}"))?;
        let is_test = message["reason"] == "compiler-artifact"
            && message["target"]["kind"] == serde_json::json!(["test"]);
        if let (true, Some(name), Some(elf)) = (
            is_test,
            message["target"]["name"].as_str(),
            message["executable"].as_str(),
        ) {
            tests.push((name.to_owned(), PathBuf::from(elf)));
        }
    }
    Ok(tests)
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

fn test() -> Result<()> {
    let started = Instant::now();
    let (_, suites) = build_tests(board("qemu")?)?;
    let (mut passed, mut failed) = (0, 0);
    let mut failures = Vec::new();
    for (name, elf) in &suites {
        let extra = SUITE_QEMU_ARGS
            .iter()
            .find(|(suite, _)| suite == name)
            .map_or(&[][..], |(_, args)| *args);
        let run = run_qemu(elf, extra, RUN_TIMEOUT)?;
        let log = decode_defmt(elf, &run.stream)?;
        let count = size::symbol_u32(elf, TEST_COUNT_SYMBOL)?.map(|n| n as usize);
        let suite = suite::parse(&log, run.code, count);
        println!(
            "--- {name} (exit {}, {:.2} s)",
            run.code.map_or("timeout".to_owned(), |c| c.to_string()),
            run.elapsed.as_secs_f64()
        );
        for line in log.lines() {
            println!("  {}", line.trim_end());
        }
        let not_run = match &suite.failure {
            Some(failure) if failure.test.is_some() && suite.failed() > 1 => {
                format!(" ({} after it did not run)", suite.failed() - 1)
            }
            _ => String::new(),
        };
        println!(
            "suite {name}: {} passed, {} failed{not_run}",
            suite.passed,
            suite.failed()
        );
        if let Some(failure) = &suite.failure {
            // The message's own lines (defmt's diff of the values) indented under it.
            let failure = format!("{name}: {failure}").replace('\n', "\n    ");
            println!("  FAILED {failure}");
            failures.push(failure);
        }
        passed += suite.passed;
        failed += suite.failed();
    }
    println!(
        "fw test: {} suites in {:.1} s",
        suites.len(),
        started.elapsed().as_secs_f64()
    );
    for failure in &failures {
        println!("FAILED {failure}");
    }
    println!("{passed} passed, {failed} failed");
    if failed > 0 {
        bail!("{failed} on-target tests failed");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn test_elfs_are_read_from_cargos_messages() {
        let messages = concat!(
            r#"{"reason":"compiler-artifact","target":{"kind":["bin"],"name":"qemu"},"executable":"/t/qemu"}"#,
            "\n",
            r#"{"reason":"compiler-artifact","target":{"kind":["test"],"name":"model"},"executable":"/t/deps/model-1a2b"}"#,
            "\n",
            r#"{"reason":"compiler-artifact","target":{"kind":["lib"],"name":"defmt"},"executable":null}"#,
            "\n",
            r#"{"reason":"build-finished","success":true}"#,
            "\n",
        );
        let tests = test_executables(messages).unwrap();
        assert_eq!(
            tests,
            [("model".to_owned(), PathBuf::from("/t/deps/model-1a2b"))]
        );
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
