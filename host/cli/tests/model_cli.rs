//! `myogrip model init` / `inspect`, run as the built binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

use myogrip_shared::text::csv::Rows;

const BIN: &str = env!("CARGO_BIN_EXE_myogrip");

/// A fresh directory for one test under Cargo's per-target scratch space.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("model_cli")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn init(dir: &Path, name: &str, seed: u64, extra: &[&str]) -> PathBuf {
    let path = dir.join(name);
    let seed = seed.to_string();
    let mut args = vec![
        "model",
        "init",
        "--seed",
        &seed,
        "--out",
        path.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert!(out.status.success(), "init failed: {}", stderr(&out));
    path
}

fn inspect(path: &Path, json: bool) -> Output {
    let mut args = vec!["model", "inspect", path.to_str().unwrap()];
    if json {
        args.push("--json");
    }
    run(&args)
}

#[test]
fn init_is_deterministic_in_its_seed() {
    let dir = scratch("deterministic");
    let a = std::fs::read(init(&dir, "a.myogrip", 42, &[])).unwrap();
    let b = std::fs::read(init(&dir, "b.myogrip", 42, &[])).unwrap();
    let c = std::fs::read(init(&dir, "c.myogrip", 43, &[])).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), c.len());
    assert!(a.len() <= 4096, "{} bytes", a.len());
    // Nothing but the three files is left behind (no temporary files).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3);
}

#[test]
fn init_refuses_to_overwrite_unless_forced() {
    let dir = scratch("overwrite");
    let path = init(&dir, "m.myogrip", 1, &[]);
    let before = std::fs::read(&path).unwrap();
    let p = path.to_str().unwrap();
    let out = run(&["model", "init", "--seed", "2", "--out", p]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("exists"), "{}", stderr(&out));
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let out = run(&["model", "init", "--seed", "2", "--out", p, "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(std::fs::read(&path).unwrap(), before);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn inspect_reports_the_fields_and_weight_statistics() {
    let dir = scratch("inspect");
    let path = init(&dir, "m.myogrip", 7, &[]);
    let size = std::fs::metadata(&path).unwrap().len();
    let out = inspect(&path, false);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        format!("size            {size} bytes"),
        "format version  3".to_string(),
        "signature       unsigned".to_string(),
        "8 inputs (3 EMG + 5 touch), 30 hidden, 16 outputs, full wiring".to_string(),
        "parameters      1666".to_string(),
        "rate 2667.683 Hz, TEMG 5, 3 channels, high-pass 50 Hz, emgmax 8192".to_string(),
        "control period  10000 µs".to_string(),
        "time base       realtime".to_string(),
        "(matches shared::joints)".to_string(),
        "index_3".to_string(),
    ] {
        assert!(text.contains(&needle), "missing {needle:?} in\n{text}");
    }

    let out = inspect(&path, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["size"], size);
    assert_eq!(v["param_count"], 1666);
    assert_eq!(v["topology"]["hidden"], 30);
    assert_eq!(v["topology"]["wiring"], "full");
    assert_eq!(v["features"]["iemgmax"].as_array().unwrap().len(), 3);
    assert_eq!(v["joint_table"].as_array().unwrap().len(), 16);
    assert_eq!(v["joint_table"][6]["min_cdeg"], -4500);
    let layers = v["layers"].as_array().unwrap();
    assert_eq!(layers[0]["count"], 30 * (8 + 30 + 1));
    assert_eq!(layers[1]["count"], 16 * (30 + 1));
    for layer in layers {
        // N(0, 0.5²) draws: the sample statistics must look like it.
        let std = layer["std"].as_f64().unwrap();
        let mean = layer["mean"].as_f64().unwrap();
        assert!((0.4..0.6).contains(&std), "{layer}");
        assert!(mean.abs() < 0.1, "{layer}");
        assert_eq!(layer["saturated_fraction"], 0.0);
        // The largest |weight| sets the shift: max |q| is in [2^14, 2^15).
        let shift = layer["shift"].as_i64().unwrap() as i32;
        let extreme = layer["min"]
            .as_f64()
            .unwrap()
            .abs()
            .max(layer["max"].as_f64().unwrap());
        let q = extreme * 2f64.powi(shift);
        assert!((16384.0..=32767.0).contains(&q), "{layer}");
    }
}

#[test]
fn init_honours_channels() {
    let dir = scratch("channels");
    let path = init(&dir, "two.myogrip", 3, &["--channels", "2"]);
    let out = inspect(&path, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["topology"]["inputs"], 7);
    assert_eq!(v["param_count"], 30 * (7 + 30 + 1) + 16 * 31);
    let out = run(&[
        "model",
        "init",
        "--seed",
        "1",
        "--out",
        "x",
        "--channels",
        "9",
    ]);
    assert!(!out.status.success());
    assert!(!dir.join("x").exists());
}

#[test]
fn inspect_names_the_file_when_it_cannot_be_read() {
    let dir = scratch("missing");
    let path = dir.join("nope.myogrip");
    let out = inspect(&path, false);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("error: {}", path.display())),
        "{err}"
    );
}

/// The error inspect must report for a damaged copy (the library tests check the same
/// for every truncation and every corruption; here the binary, on a spread of them).
fn expect_rejected(path: &Path, bytes: &[u8], expected: &str, what: &str) {
    std::fs::write(path, bytes).unwrap();
    let out = inspect(path, false);
    let err = stderr(&out);
    assert!(!out.status.success(), "{what}: accepted");
    assert!(out.stdout.is_empty(), "{what}: printed a report");
    assert!(!err.contains("panicked"), "{what}: {err}");
    let prefix = format!("error: {}: ", path.display());
    assert!(
        err.starts_with(&prefix) && err.contains(expected),
        "{what}: {err}"
    );
}

#[test]
fn inspect_rejects_truncated_and_corrupted_files() {
    let dir = scratch("damaged");
    let original = std::fs::read(init(&dir, "m.myogrip", 9, &[])).unwrap();
    let n = original.len();
    let started = Instant::now();
    let mut runs = 0;

    // Truncations: every length through the header and its neighbourhood, a stride
    // through the body, every length in the last 20 bytes.
    let lengths = (0..=20).chain((21..n - 20).step_by(97)).chain(n - 20..n);
    for len in lengths {
        let path = dir.join(format!("cut{len}.myogrip"));
        expect_rejected(
            &path,
            &original[..len],
            "truncated",
            &format!("cut at {len}"),
        );
        runs += 1;
    }

    // Corruptions: every header and CRC byte with every bit flip, a stride through the
    // body with one bit flip each (the signature block after the CRC is the signature
    // check's: keys_cli.rs).
    let crc_at = n - 4 - 80;
    let mut cases: Vec<(usize, u8)> = Vec::new();
    for pos in (0..12).chain(crc_at..crc_at + 4) {
        cases.extend((0..8).map(|bit| (pos, 1u8 << bit)));
    }
    cases.extend((12..crc_at).step_by(23).map(|pos| (pos, 1u8 << (pos % 8))));
    for (pos, mask) in cases {
        let mut bytes = original.clone();
        bytes[pos] ^= mask;
        let expected = match pos {
            0..4 => "not a model file",
            // Version 3 read as 2 or 1: no signature block, so 80 bytes too many.
            4 if matches!(bytes[4], 1 | 2) => "trailing bytes",
            4..6 => "unsupported format version",
            6..8 => "unsupported header flags",
            // A changed body length shows as a length error of some kind.
            8..12 => "",
            _ => "CRC mismatch: stored 0x",
        };
        let path = dir.join(format!("flip{pos}_{mask}.myogrip"));
        expect_rejected(
            &path,
            &bytes,
            expected,
            &format!("byte {pos} ^ {mask:#04x}"),
        );
        runs += 1;
    }
    let elapsed = started.elapsed();
    println!("{runs} rejected files via the binary in {elapsed:.2?}");
    assert!(runs > 300);
}

/// `--calibrate` takes iemgmax from a real recording: the maximum iemg_nm of its windows,
/// which the test recomputes from the f32 chain it reads back through `myogrip features`.
#[test]
fn init_calibrates_iemgmax_on_a_recording() {
    let dir = scratch("calibrate");
    let rec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/emg/biceps_bursts_1khz.csv"
    );
    let path = init(
        &dir,
        "cal.myogrip",
        3,
        &["--calibrate", rec, "--rate", "1000", "--emgmax", "32768"],
    );
    let out = inspect(&path, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let features = &json["features"];
    assert_eq!(features["channels"], 1);
    assert_eq!(features["rate_mhz"], 1_000_000);
    assert_eq!(features["emgmax"], 32768);
    let iemgmax = features["iemgmax"][0].as_f64().unwrap();

    let feats = run(&[
        "features",
        "--input",
        rec,
        "--rate",
        "1000",
        "--normalise",
        "--full-scale",
        "32768",
    ]);
    assert!(feats.status.success(), "{}", stderr(&feats));
    let text = String::from_utf8(feats.stdout).unwrap();
    let mut rows = Rows::new(&text);
    let max_nm = std::iter::from_fn(|| rows.next_fields())
        .map(|f| f.last().unwrap().parse::<f64>().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (iemgmax - max_nm).abs() < 1e-4,
        "iemgmax {iemgmax} vs max iemg_nm {max_nm}"
    );
    assert!(iemgmax > -1.0 && iemgmax < 1.0);

    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "emg\n1\n2.5\n3\n").unwrap();
    let out = run(&[
        "model",
        "init",
        "--seed",
        "1",
        "--out",
        dir.join("x.myogrip").to_str().unwrap(),
        "--calibrate",
        bad.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("sample 2 is 2.5, not an i16 ADC count"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("x.myogrip").exists());
}
