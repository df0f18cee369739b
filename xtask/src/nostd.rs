//! `cargo xtask build-nostd`: the proof that `myogrip-shared` is `no_std` and fits a
//! Cortex-M4F: build it for `thumbv7em-none-eabihf` as the firmware builds it (in
//! `firmware/`, with its config's flags, by [`Toolchain::detect`]'s toolchain), with and
//! without its `defmt` feature.
use anyhow::Result;

use crate::toolchain::{TARGET, Toolchain};
use crate::{sh, size};

fn build(toolchain: &Toolchain, target_dir: &std::path::Path, features: &[&str]) -> Result<()> {
    sh::run(
        toolchain
            .cargo()
            .args(["build", "--release", "--manifest-path"])
            .arg(sh::root().join("shared/Cargo.toml"))
            .args(["-p", "myogrip-shared"])
            .args(toolchain.std_args())
            .args(["--target", TARGET])
            .arg("--target-dir")
            .arg(target_dir)
            .args(features),
    )
}

/// Builds and returns the `.text` size in bytes of the release rlib.
pub fn run() -> Result<u64> {
    let toolchain = Toolchain::detect();
    println!("build-nostd: {}", toolchain.describe());
    let target_dir = sh::root().join("target/nostd");
    build(&toolchain, &target_dir, &["--features", "defmt"])?;
    // Last without defmt, so that the rlib measured is the plain crate.
    build(&toolchain, &target_dir, &[])?;
    let rlib = target_dir
        .join(TARGET)
        .join("release/libmyogrip_shared.rlib");
    let text = size::archive_text_bytes(&rlib)?;
    println!("myogrip-shared for {TARGET}: .text {text} bytes (release rlib, non-generic code)");
    Ok(text)
}
