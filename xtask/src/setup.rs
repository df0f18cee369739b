//! `cargo xtask setup`: install what later steps need, only if missing, saying what it does.
//!
//! Facts behind each step (measured on the build machine; the resulting Cortex-M toolchain
//! is described in firmware/README.md, "Build"):
//! - the Cortex-M build uses rustup's toolchain of firmware/rust-toolchain.toml when it has
//!   the thumb target (nothing to install); where no rustup target can be downloaded (the
//!   build machine), Debian's Rust (`rustc-web`, with the library source for `-Zbuild-std`
//!   and `lld` for linking), see [`crate::toolchain`];
//! - installing Debian's `qemu-system-arm` would remove the machine's `qemu-utils`, so it is
//!   unpacked into the tool cache instead and only its libraries are installed.
//! - the vcan VM of `cargo xtask sil` (x86 QEMU, busybox, Debian's kernel): `sil::vm::ensure`.
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::sh;
use crate::toolchain::Toolchain;

/// Debian's compiler that can build `core` for thumb targets.
pub const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
/// Debian's cargo matching [`DEBIAN_RUSTC`] (build-std reads its library's lock file).
pub const DEBIAN_CARGO: &str = "/usr/bin/cargo";
const RUST_SRC: &str = "/usr/lib/rustlib/src/rust/library/core";
const RUST_LLD: &str = "/usr/bin/rust-lld";
const DEBIAN_RUST_PACKAGES: &[&str] = &[
    "rustc-web",
    "cargo-web",
    "rust-web-src",
    "rust-web-llvm",
    "lld-22",
];

pub fn run() -> Result<()> {
    let mut apt = Apt::default();
    ensure_debian_rust(&mut apt)?;
    ensure_qemu_arm(&mut apt)?;
    ensure_defmt_print()?;
    ensure_cargo_fuzz()?;
    crate::sil::vm::ensure(&mut apt)?;
    println!("setup: done");
    Ok(())
}

/// Where unpacked tools live: `$MYOGRIP_TOOLS`, else `~/.cache/myogrip`. Outside the work
/// tree so that a fresh clone on the same machine reuses it.
pub fn tools_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("MYOGRIP_TOOLS") {
        return PathBuf::from(dir);
    }
    let home = std::env::var_os("HOME").map_or_else(|| PathBuf::from("/root"), PathBuf::from);
    home.join(".cache/myogrip")
}

/// The unpacked `qemu-system-arm`.
pub fn qemu_arm() -> PathBuf {
    tools_dir().join("qemu-arm/usr/bin/qemu-system-arm")
}

/// The defmt decoder `cargo xtask fw test` reads the QEMU logs with; its version must
/// read defmt 1.x frames. Built once (minutes) into the tool cache, keyed by version.
pub const DEFMT_PRINT_VERSION: &str = "1.2.0";

/// The cached `defmt-print`.
pub fn defmt_print() -> PathBuf {
    tools_dir()
        .join(format!("defmt-print-{DEFMT_PRINT_VERSION}"))
        .join("bin/defmt-print")
}

/// The cargo-fuzz of `cargo xtask fuzz`, built once into the tool cache, keyed by version.
pub const CARGO_FUZZ_VERSION: &str = "0.13.2";

/// The cached `cargo-fuzz`.
pub fn cargo_fuzz() -> PathBuf {
    tools_dir()
        .join(format!("cargo-fuzz-{CARGO_FUZZ_VERSION}"))
        .join("bin/cargo-fuzz")
}

/// Installs cargo-fuzz unless the cached one runs (about a minute, once).
pub fn ensure_cargo_fuzz() -> Result<()> {
    if sh::output(Command::new(cargo_fuzz()).args(["fuzz", "--version"])).is_some() {
        println!("setup: cargo-fuzz is at {}", cargo_fuzz().display());
        return Ok(());
    }
    let root = tools_dir().join(format!("cargo-fuzz-{CARGO_FUZZ_VERSION}"));
    println!(
        "setup: building cargo-fuzz {CARGO_FUZZ_VERSION} into {}",
        root.display()
    );
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    sh::run(
        Command::new(cargo)
            .args([
                "install",
                "--locked",
                "--version",
                CARGO_FUZZ_VERSION,
                "--root",
            ])
            .arg(&root)
            .arg("cargo-fuzz")
            .env("CARGO_TARGET_DIR", tools_dir().join("cargo-fuzz-build")),
    )?;
    if sh::output(Command::new(cargo_fuzz()).args(["fuzz", "--version"])).is_none() {
        bail!(
            "{} does not run after `cargo install`",
            cargo_fuzz().display()
        );
    }
    Ok(())
}

fn ensure_defmt_print() -> Result<()> {
    if sh::output(Command::new(defmt_print()).arg("--version")).is_some() {
        println!("setup: defmt-print is at {}", defmt_print().display());
        return Ok(());
    }
    let root = tools_dir().join(format!("defmt-print-{DEFMT_PRINT_VERSION}"));
    println!(
        "setup: building defmt-print {DEFMT_PRINT_VERSION} into {} (takes minutes, once)",
        root.display()
    );
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    sh::run(
        Command::new(cargo)
            .args([
                "install",
                "--locked",
                "--version",
                DEFMT_PRINT_VERSION,
                "--root",
            ])
            .arg(&root)
            .arg("defmt-print")
            // Its own build folder, not the workspace's (CI may set CARGO_TARGET_DIR).
            .env("CARGO_TARGET_DIR", tools_dir().join("defmt-print-build")),
    )?;
    if sh::output(Command::new(defmt_print()).arg("--version")).is_none() {
        bail!(
            "{} does not run after `cargo install`",
            defmt_print().display()
        );
    }
    Ok(())
}

/// apt-get, with `apt-get update` run at most once per setup.
#[derive(Default)]
pub(crate) struct Apt {
    updated: bool,
}

impl Apt {
    pub(crate) fn update_once(&mut self) -> Result<()> {
        if !self.updated {
            sh::run(Command::new("apt-get").args(["update", "-qq"]))?;
            self.updated = true;
        }
        Ok(())
    }

    pub(crate) fn install(&mut self, packages: &[&str]) -> Result<()> {
        self.update_once()?;
        sh::run(
            Command::new("apt-get")
                .env("DEBIAN_FRONTEND", "noninteractive")
                .args(["install", "-y", "-qq", "--no-install-recommends"])
                .args(packages),
        )
    }
}

fn debian_rust_ready() -> bool {
    let targets = sh::output(Command::new(DEBIAN_RUSTC).args(["--print", "target-list"]));
    let has_thumb = targets.is_some_and(|t| t.lines().any(|l| l == "thumbv7em-none-eabihf"));
    // `metadata` follows the symlink: rust-lld dangles until lld is installed.
    has_thumb
        && Path::new(RUST_SRC).is_dir()
        && std::fs::metadata(RUST_LLD).is_ok()
        && Path::new(DEBIAN_CARGO).is_file()
}

fn ensure_debian_rust(apt: &mut Apt) -> Result<()> {
    if let Toolchain::Rustup { channel } = Toolchain::detect() {
        println!(
            "setup: rustup's {channel} has thumbv7em-none-eabihf: Debian's Rust is not needed"
        );
        return Ok(());
    }
    if debian_rust_ready() {
        println!("setup: Debian's Rust for thumbv7em-none-eabihf is present");
        return Ok(());
    }
    println!("setup: installing Debian's Rust (thumb targets, library source, lld)");
    apt.install(DEBIAN_RUST_PACKAGES)?;
    if !debian_rust_ready() {
        bail!("Debian's Rust was installed but {DEBIAN_RUSTC} still cannot target thumbv7em");
    }
    Ok(())
}

fn qemu_arm_ready() -> bool {
    sh::output(Command::new(qemu_arm()).arg("--version")).is_some()
}

fn ensure_qemu_arm(apt: &mut Apt) -> Result<()> {
    if qemu_arm_ready() {
        println!(
            "setup: QEMU for Arm is unpacked at {}",
            qemu_arm().display()
        );
        return Ok(());
    }
    println!(
        "setup: unpacking qemu-system-arm into {} (not installing it)",
        tools_dir().display()
    );
    apt.update_once()?;
    let dest = tools_dir().join("qemu-arm");
    let download = tools_dir().join("debs");
    std::fs::create_dir_all(&download)
        .with_context(|| format!("creating {}", download.display()))?;
    sh::run(
        Command::new("apt-get")
            .arg("download")
            .arg("qemu-system-arm")
            .current_dir(&download),
    )?;
    let deb = newest_deb(&download, "qemu-system-arm_")?;
    sh::run(Command::new("dpkg").arg("-x").arg(&deb).arg(&dest))?;
    let libs = missing_library_dependencies("qemu-system-arm")?;
    if !libs.is_empty() {
        let libs: Vec<&str> = libs.iter().map(String::as_str).collect();
        println!(
            "setup: installing qemu-system-arm's libraries: {}",
            libs.join(" ")
        );
        apt.install(&libs)?;
    }
    if !qemu_arm_ready() {
        bail!("{} does not run after unpacking", qemu_arm().display());
    }
    Ok(())
}

pub(crate) fn newest_deb(dir: &Path, prefix: &str) -> Result<PathBuf> {
    let mut debs: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix) && n.ends_with(".deb"))
        })
        .collect();
    debs.sort();
    debs.pop()
        .with_context(|| format!("no {prefix}*.deb in {}", dir.display()))
}

/// The `lib*` packages `package` depends on that are not installed. Only libraries: the
/// package's `qemu-system-*` siblings would pull in the conflict this unpacking avoids.
pub(crate) fn missing_library_dependencies(package: &str) -> Result<Vec<String>> {
    let depends = sh::output(Command::new("apt-cache").args(["depends", package]))
        .with_context(|| format!("apt-cache depends {package}"))?;
    Ok(depends
        .lines()
        .filter_map(|l| l.trim().strip_prefix("Depends: "))
        .filter(|p| p.starts_with("lib") && !p.contains('<'))
        .filter(|p| !is_installed(p))
        .map(str::to_owned)
        .collect())
}

pub(crate) fn is_installed(package: &str) -> bool {
    sh::output(Command::new("dpkg-query").args(["-W", "-f=${Status}", package]))
        .is_some_and(|s| s.ends_with("installed") && s.starts_with("install"))
}
