//! Which Rust builds for the Cortex-M4F target, and how: every thumb build (`fw build`,
//! `fw test`, `fw bench`, `build-nostd`) runs cargo in `firmware/`, so that the firmware
//! workspace's `.cargo/config.toml` (target, linker scripts, target-cpu, runner,
//! `DEFMT_LOG`) applies, with one of two toolchains:
//!
//! - **rustup**, when the toolchain `firmware/rust-toolchain.toml` pins has the thumb
//!   target installed (`rustup target list --installed`): its prebuilt `core`, stable
//!   cargo, nothing else;
//! - else **Debian's Rust** (what `cargo xtask setup` installs where no rustup target can
//!   be downloaded): `/usr/bin/cargo` with `/usr/bin/rustc` pinned, and `core` built from
//!   Debian's library source with `-Zbuild-std=core` (unstable, allowed on Debian's
//!   stable compiler by `RUSTC_BOOTSTRAP=1`).
use std::path::PathBuf;
use std::process::Command;

use crate::{setup, sh};

/// The MCU's target triple.
pub const TARGET: &str = "thumbv7em-none-eabihf";

/// The firmware workspace (its config and toolchain file apply to cargo run here).
pub fn firmware_dir() -> PathBuf {
    sh::root().join("firmware")
}

/// The toolchain of the thumb builds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Toolchain {
    /// rustup's toolchain of this channel, which has [`TARGET`].
    Rustup { channel: String },
    /// Debian's Rust with `-Zbuild-std=core`.
    Debian,
}

impl Toolchain {
    /// rustup's pinned toolchain if it has the thumb target, else Debian's.
    pub fn detect() -> Toolchain {
        match pinned_channel() {
            Some(channel) if rustup_has_target(&channel) => Toolchain::Rustup { channel },
            _ => Toolchain::Debian,
        }
    }

    /// A cargo invocation in `firmware/` with this toolchain.
    pub fn cargo(&self) -> Command {
        let mut cmd = match self {
            Toolchain::Rustup { channel } => {
                let mut cmd = Command::new("rustup");
                cmd.args(["run", channel, "cargo"]);
                // The outer cargo's compiler (running xtask) must not leak in.
                cmd.env_remove("RUSTC").env_remove("RUSTUP_TOOLCHAIN");
                cmd
            }
            Toolchain::Debian => {
                let mut cmd = Command::new(setup::DEBIAN_CARGO);
                // rustup's `rustc` comes first in PATH and cannot compile Debian's `core`:
                // pin it.
                cmd.env("RUSTC", setup::DEBIAN_RUSTC)
                    // build-std is unstable; Debian's stable compiler allows it with this.
                    .env("RUSTC_BOOTSTRAP", "1")
                    .env_remove("RUSTUP_TOOLCHAIN");
                cmd
            }
        };
        // The defmt level comes from firmware/.cargo/config.toml, not from the caller.
        cmd.env_remove("DEFMT_LOG").current_dir(firmware_dir());
        cmd
    }

    /// Whether `core` is built from source (`-Zbuild-std=core`, see [`Self::std_args`]).
    pub fn builds_std(&self) -> bool {
        *self == Toolchain::Debian
    }

    /// Arguments of `cargo build` that build `core` where the toolchain has none prebuilt.
    pub fn std_args(&self) -> &'static [&'static str] {
        if self.builds_std() {
            &["-Zbuild-std=core"]
        } else {
            &[]
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Toolchain::Rustup { channel } => format!("rustup's {channel} (prebuilt core)"),
            Toolchain::Debian => format!("Debian's {} with -Zbuild-std=core", setup::DEBIAN_RUSTC),
        }
    }
}

/// `channel` of firmware/rust-toolchain.toml.
pub fn pinned_channel() -> Option<String> {
    let text = std::fs::read_to_string(firmware_dir().join("rust-toolchain.toml")).ok()?;
    channel_of(&text)
}

/// The `channel = "…"` line of a toolchain file (its only key that xtask reads).
fn channel_of(text: &str) -> Option<String> {
    text.lines().find_map(|line| {
        let value = line
            .trim()
            .strip_prefix("channel")?
            .trim_start()
            .strip_prefix('=')?;
        let value = value.trim().strip_prefix('"')?;
        Some(value.split('"').next()?.to_owned())
    })
}

/// Whether rustup has `channel` installed with [`TARGET`] (never installs anything).
fn rustup_has_target(channel: &str) -> bool {
    let installed = sh::output(
        Command::new("rustup")
            .args(["target", "list", "--installed", "--toolchain", channel])
            .env("RUSTUP_AUTO_INSTALL", "0"),
    );
    installed.is_some_and(|list| list.lines().any(|l| l.trim() == TARGET))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pinned_channel_is_read_from_the_toolchain_file() {
        let channel = pinned_channel().expect("firmware/rust-toolchain.toml names a channel");
        assert!(!channel.is_empty());
        let text = std::fs::read_to_string(firmware_dir().join("rust-toolchain.toml")).unwrap();
        assert!(text.contains(TARGET), "the toolchain file names {TARGET}");
    }

    #[test]
    fn a_channel_line_is_parsed() {
        let file = "# pin\n[toolchain]\nchannel = \"1.95.0\" # stable\ntargets = [\"x\"]\n";
        assert_eq!(channel_of(file).as_deref(), Some("1.95.0"));
        assert_eq!(channel_of("[toolchain]\n"), None);
    }

    #[test]
    fn only_debian_builds_core() {
        assert_eq!(Toolchain::Debian.std_args(), ["-Zbuild-std=core"]);
        let rustup = Toolchain::Rustup {
            channel: "1.95.0".to_owned(),
        };
        assert!(rustup.std_args().is_empty());
        let cmd = rustup.cargo();
        assert_eq!(cmd.get_program(), "rustup");
        assert_eq!(cmd.get_current_dir(), Some(firmware_dir().as_path()));
    }
}
