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
    clinic_key();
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
        test_models(&out);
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

/// Seeds of the on-target transfer tests' models (firmware/images/tests/transfer.rs).
const TEST_MODEL_SEEDS: u64 = 11;
/// The seed whose model is trained in the paper's time base (no device runs it).
const PAPER_SEED: u64 = 6;
/// Each test model's place in `test_models.bin`.
const TEST_MODEL_SLOT: usize = 4096;

/// The QEMU board's test models, signed with the test key (firmware/keys), which no
/// image can do for itself: `test_models.bin`, seeds 1..=11 in slots of
/// [`TEST_MODEL_SLOT`] bytes, and `test_models.rs` with their lengths. Each is the default
/// topology with SplitMix64 weights in ±2048 at shift 12 and counter 100 + seed (above
/// the vectors' model, which the tests run first).
fn test_models(out: &Path) {
    use myogrip_shared::model::{MAX_MODEL_BYTES, Model, TimeBase};
    use myogrip_shared::network::{QuantWeights, Topology};
    let key = myogrip_keys::test_key();
    let mut bin = Vec::new();
    let mut lens = Vec::new();
    for seed in 1..=TEST_MODEL_SEEDS {
        let mut state = seed;
        let weights: Vec<u8> = (0..Topology::DEFAULT.param_count())
            .flat_map(|_| ((splitmix(&mut state) >> 52) as i16 - 2048).to_le_bytes())
            .collect();
        let quant = QuantWeights {
            hidden_shift: 12,
            output_shift: 12,
            bytes: &weights,
        };
        let mut model = Model::with_defaults(3, quant);
        if seed == PAPER_SEED {
            model.time_base = TimeBase::Paper;
        }
        let mut file = vec![0u8; MAX_MODEL_BYTES];
        let n = model.encode(&mut file).expect("a valid test model");
        file.truncate(n);
        myogrip_keys::sign(&mut file, &key, 100 + seed).expect("signing a test model");
        assert!(n <= TEST_MODEL_SLOT);
        lens.push(n);
        file.resize(TEST_MODEL_SLOT, 0);
        bin.extend_from_slice(&file);
    }
    std::fs::write(out.join("test_models.bin"), &bin).expect("writing test_models.bin");
    let code = format!(
        "/// Lengths of the test models in `test_models.bin` (build.rs, `test_models`).\n\
         pub const TEST_MODEL_LENS: [usize; {}] = {lens:?};\n\
         /// Bytes per test model in `test_models.bin`.\n\
         pub const TEST_MODEL_SLOT: usize = {TEST_MODEL_SLOT};\n",
        lens.len()
    );
    std::fs::write(out.join("test_models.rs"), code).expect("writing test_models.rs");
}

/// SplitMix64, as the tests' model builders use it.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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

/// The public key models must be signed with, from the SPKI PEM file `MYOGRIP_CLINIC_KEY`
/// names (absolute, or relative to firmware/), else the checked-in test key
/// `firmware/keys/test-clinic.pub`: written as `clinic_key.rs` (`CLINIC_KEY`, the 32 key
/// bytes) for `controller::signing`. Every build, host ones included (the host tests and
/// hil-sim run the same check). A file that is not an Ed25519 public key, or a key that no
/// signature should verify under, fails the build.
fn clinic_key() {
    println!("cargo:rerun-if-env-changed=MYOGRIP_CLINIC_KEY");
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let workspace = manifest.join("..");
    let path = match std::env::var_os("MYOGRIP_CLINIC_KEY") {
        Some(path) => workspace.join(path),
        None => workspace.join("keys/test-clinic.pub"),
    };
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("MYOGRIP_CLINIC_KEY: reading {}: {e}", path.display()));
    let key = spki_ed25519(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if myogrip_shared::model::verify::TrustedKey::new(&key).is_none() {
        panic!(
            "{}: not a usable Ed25519 public key (no curve point, or of small order)",
            path.display()
        );
    }
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let code = format!(
        "/// The clinic's Ed25519 public key, from `{}` (firmware/core/build.rs).\n\
         pub const CLINIC_KEY: [u8; 32] = {key:?};\n",
        path.display()
    );
    std::fs::write(out.join("clinic_key.rs"), code).expect("writing clinic_key.rs");
}

/// The 32 key bytes of an Ed25519 `PUBLIC KEY` PEM (RFC 8410: the DER is a fixed 12-byte
/// prefix, then the key).
fn spki_ed25519(pem: &str) -> Result<[u8; 32], String> {
    const PREFIX: [u8; 12] = [
        0x30, 0x2a, 0x30, 0x05, 0x06, 0x03, 0x2b, 0x65, 0x70, 0x03, 0x21, 0x00,
    ];
    let body: String = pem
        .lines()
        .map(str::trim)
        .skip_while(|l| *l != "-----BEGIN PUBLIC KEY-----")
        .skip(1)
        .take_while(|l| *l != "-----END PUBLIC KEY-----")
        .collect();
    if body.is_empty() {
        return Err("no `-----BEGIN PUBLIC KEY-----` block (an SPKI PEM public key)".into());
    }
    let der = base64(&body)?;
    match der.strip_prefix(&PREFIX[..]) {
        Some(key) if key.len() == 32 => Ok(key.try_into().expect("32 bytes")),
        _ => Err("not an Ed25519 public key (RFC 8410 SubjectPublicKeyInfo)".into()),
    }
}

/// Standard base64 with `=` padding.
fn base64(text: &str) -> Result<Vec<u8>, String> {
    let value = |c: u8| -> Result<u32, String> {
        Ok(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return Err(format!("not base64: {:?}", c as char)),
        }
        .into())
    };
    let data = text.trim_end_matches('=').as_bytes();
    let mut out = Vec::new();
    for chunk in data.chunks(4) {
        let mut acc = 0u32;
        for &c in chunk {
            acc = (acc << 6) | value(c)?;
        }
        let bits = 6 * chunk.len();
        acc <<= 24 - bits;
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..1 + bits / 8]);
    }
    Ok(out)
}

/// `board-qemu` → `CARGO_FEATURE_BOARD_QEMU`.
fn feature_env(feature: &str) -> String {
    format!("CARGO_FEATURE_{}", feature.to_uppercase().replace('-', "_"))
}
