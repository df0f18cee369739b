//! Picks the linker memory map of the board being built: `memory/<board>.x` becomes the
//! `memory.x` that cortex-m-rt's `link.x` includes. Host builds (no board feature) need
//! none and get none; two boards at once is an error rather than a silent pick. The QEMU
//! board also gets its EMG test vector in binary form ([`emg_vector`]).
use std::path::{Path, PathBuf};

use myogrip_shared::text::csv::{CsvError, Fields, Rows};

/// (Cargo feature, memory file) of every board.
const BOARDS: &[(&str, &str)] = &[("board-qemu", "qemu.x"), ("board-stm32", "stm32.x")];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let enabled: Vec<&(&str, &str)> = BOARDS
        .iter()
        .filter(|(feature, _)| std::env::var_os(feature_env(feature)).is_some())
        .collect();
    let (feature, file) = match enabled.as_slice() {
        [] => return,
        [one] => **one,
        _ => panic!("enable one board feature at a time, not {enabled:?}"),
    };
    let source = PathBuf::from("memory").join(file);
    println!("cargo:rerun-if-changed={}", source.display());
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::copy(&source, out.join("memory.x"))
        .unwrap_or_else(|e| panic!("{feature}: copying {}: {e}", source.display()));
    println!("cargo:rustc-link-search={}", out.display());
    default_model();
    if feature == "board-qemu" {
        emg_vector(&out);
    }
}

/// `shared/vectors/emg.csv` (a header line, then rows of decimal ADC counts, one column per
/// channel) as the QEMU board's ADC plays it: `emg.i16` holds every row's counts as `i16`
/// LE, row after row, and `emg_vector.rs` its shape (`EMG_COLUMNS`, `EMG_ROWS`). Parsed
/// here (by shared's `text::csv`), not in the image: a parser in the firmware would cost
/// ≈ 4 KB of flash that no real board has. A malformed file fails the build, naming the
/// line and field.
fn emg_vector(out: &Path) {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let path = manifest.join("../../shared/vectors/emg.csv");
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let fail = |e: CsvError| -> ! { panic!("{}: {e}", path.display()) };
    let mut reader = Rows::new(&text);
    let columns = Fields::new(reader.header().unwrap_or_else(|e| fail(e)), 1).count();
    let mut bytes = Vec::new();
    let mut rows = 0usize;
    while let Some(mut fields) = reader.next_fields() {
        for _ in 0..columns {
            let sample: i16 = fields.next_int().unwrap_or_else(|e| fail(e));
            bytes.extend_from_slice(&sample.to_le_bytes());
        }
        fields.finish().unwrap_or_else(|e| fail(e));
        rows += 1;
    }
    std::fs::write(out.join("emg.i16"), &bytes).expect("writing emg.i16");
    let shape = format!(
        "/// Columns (channels) of the EMG test vector.\n\
         pub const EMG_COLUMNS: usize = {columns};\n\
         /// Rows (samples) of the EMG test vector.\n\
         pub const EMG_ROWS: usize = {rows};\n"
    );
    std::fs::write(out.join("emg_vector.rs"), shape).expect("writing emg_vector.rs");
}

/// The model file an image embeds as its default (`boards::stm32::model`, by
/// `include_bytes!(env!("MYOGRIP_MODEL"))`): `MYOGRIP_MODEL` (absolute, or relative to
/// firmware/, the workspace folder) if set, else the shared test vector.
fn default_model() {
    println!("cargo:rerun-if-env-changed=MYOGRIP_MODEL");
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let workspace = manifest.join("..");
    let path = match std::env::var_os("MYOGRIP_MODEL") {
        Some(path) => workspace.join(path), // an absolute path replaces the base
        None => workspace.join("../shared/vectors/model.myogrip"),
    };
    println!("cargo:rerun-if-changed={}", path.display());
    println!("cargo:rustc-env=MYOGRIP_MODEL={}", path.display());
}

/// `board-qemu` → `CARGO_FEATURE_BOARD_QEMU`.
fn feature_env(feature: &str) -> String {
    format!("CARGO_FEATURE_{}", feature.to_uppercase().replace('-', "_"))
}
