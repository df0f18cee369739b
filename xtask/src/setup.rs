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
//! - Debian's Open MPI (`openmpi-bin`, `libopenmpi-dev`) and `libclang-dev` (rsmpi's
//!   bindgen), for `myogrip`'s `mpi` feature and `cargo xtask mpi` (docs/cluster.md);
//! - Debian's `chromium`, for the replay stills and their browser test
//!   (`host/cli/tests/replay_cli.rs`); WebGL comes from the SwiftShader it ships.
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
    ensure_chromium(&mut apt)?;
    ensure_mpi(&mut apt)?;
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

/// A tool `cargo install`ed once into the tool cache, keyed by its version.
struct CachedTool {
    /// The crate, which is also the binary's name.
    name: &'static str,
    version: &'static str,
    /// Arguments that make it print its version (to check that it runs).
    version_args: &'static [&'static str],
}

const DEFMT_PRINT: CachedTool = CachedTool {
    name: "defmt-print",
    version: DEFMT_PRINT_VERSION,
    version_args: &["--version"],
};

/// The cargo-fuzz of `cargo xtask fuzz`, built once into the tool cache, keyed by version.
pub const CARGO_FUZZ_VERSION: &str = "0.13.2";

const CARGO_FUZZ: CachedTool = CachedTool {
    name: "cargo-fuzz",
    version: CARGO_FUZZ_VERSION,
    version_args: &["fuzz", "--version"],
};

impl CachedTool {
    fn root(&self) -> PathBuf {
        tools_dir().join(format!("{}-{}", self.name, self.version))
    }

    fn binary(&self) -> PathBuf {
        self.root().join("bin").join(self.name)
    }

    fn runs(&self) -> bool {
        sh::output(Command::new(self.binary()).args(self.version_args)).is_some()
    }

    /// Installs it unless the cached one runs (minutes, once).
    fn ensure(&self) -> Result<()> {
        if self.runs() {
            println!("setup: {} is at {}", self.name, self.binary().display());
            return Ok(());
        }
        let (name, version, root) = (self.name, self.version, self.root());
        println!(
            "setup: building {name} {version} into {} (once)",
            root.display()
        );
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        sh::run(
            Command::new(cargo)
                .args(["install", "--locked", "--version", version, "--root"])
                .arg(&root)
                .arg(name)
                // Its own build folder, not the workspace's (CI may set CARGO_TARGET_DIR).
                .env(
                    "CARGO_TARGET_DIR",
                    tools_dir().join(format!("{name}-build")),
                ),
        )?;
        if !self.runs() {
            bail!(
                "{} does not run after `cargo install`",
                self.binary().display()
            );
        }
        Ok(())
    }
}

/// The cached `defmt-print`.
pub fn defmt_print() -> PathBuf {
    DEFMT_PRINT.binary()
}

/// The cached `cargo-fuzz`.
pub fn cargo_fuzz() -> PathBuf {
    CARGO_FUZZ.binary()
}

/// Installs cargo-fuzz unless the cached one runs (about a minute, once).
pub fn ensure_cargo_fuzz() -> Result<()> {
    CARGO_FUZZ.ensure()
}

fn ensure_defmt_print() -> Result<()> {
    DEFMT_PRINT.ensure()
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

/// Where the replay stills expect the browser (`myogrip_replay::still::CHROMIUM`).
const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium_ready() -> bool {
    sh::output(Command::new(CHROMIUM).arg("--version")).is_some()
}

fn ensure_chromium(apt: &mut Apt) -> Result<()> {
    if chromium_ready() {
        println!("setup: Chromium is installed at {CHROMIUM}");
        return Ok(());
    }
    println!("setup: installing Debian's chromium (the replay stills' headless browser)");
    apt.install(&["chromium"])?;
    if !chromium_ready() {
        bail!("chromium was installed but {CHROMIUM} --version does not run");
    }
    Ok(())
}

/// What the `mpi` feature builds against and `mpirun` runs with.
const MPI_PACKAGES: &[&str] = &["openmpi-bin", "libopenmpi-dev", "libclang-dev"];

fn mpi_ready() -> bool {
    let launcher = sh::output(Command::new("mpirun").arg("--version")).is_some();
    let headers = sh::output(Command::new("mpicc").arg("--showme:incdirs")).is_some();
    let libclang = sh::output(Command::new("ldconfig").arg("-p"))
        .is_some_and(|libs| libs.contains("libclang"));
    launcher && headers && libclang
}

fn ensure_mpi(apt: &mut Apt) -> Result<()> {
    if mpi_ready() {
        println!("setup: Open MPI and libclang are installed");
        return Ok(());
    }
    println!("setup: installing Debian's Open MPI and libclang (the `mpi` feature)");
    apt.install(MPI_PACKAGES)?;
    if !mpi_ready() {
        bail!(
            "{} were installed but mpirun, mpicc or libclang is missing",
            MPI_PACKAGES.join(", ")
        );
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
