//! `myogrip features` on a real recording (tests/data/emg/README.md): its raw sums equal a
//! plain sum of |x| per window computed here, independently of shared's chain, and errors
//! in a corrupted copy name their line and column.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use myogrip_shared::text::csv::Rows;

const RECORDING: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/emg/biceps_bursts_1khz.csv"
);

fn myogrip(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myogrip"))
        .args(args)
        .output()
        .expect("run myogrip")
}

/// The recording's samples, parsed here as integers (the file holds signed ADC counts).
fn samples() -> Vec<i64> {
    let text = std::fs::read_to_string(RECORDING).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("biceps_brachii"));
    lines.map(|line| line.trim().parse().unwrap()).collect()
}

/// Output rows as (start_sample, time_s, value).
fn rows(output: &Output) -> Vec<(usize, f64, f64)> {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    let mut rows = Rows::new(&text);
    assert_eq!(rows.header(), Ok("start_sample,time_s,biceps_brachii"));
    std::iter::from_fn(|| rows.next_fields())
        .map(|mut f| {
            let row = (
                f.next_int().unwrap(),
                f.next_f64().unwrap(),
                f.next_f64().unwrap(),
            );
            f.finish().unwrap();
            row
        })
        .collect()
}

/// A fresh directory per test (tests run in parallel).
fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("myogrip-features-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn raw_sums_equal_a_plain_sum_of_abs_per_window() {
    let x = samples();
    assert_eq!(x.len(), 8000);
    let out = rows(&myogrip(&[
        "features",
        "--input",
        RECORDING,
        "--rate",
        "1000",
        "--no-highpass",
    ]));
    assert_eq!(out.len(), 1600);
    for (i, &(start, time, value)) in out.iter().enumerate() {
        assert_eq!(start, i * 5);
        assert!((time - start as f64 / 1000.0).abs() < 1e-9);
        let expected: i64 = x[start..start + 5].iter().map(|v| v.abs()).sum();
        // Integers below 2²⁴: f32 sums them exactly, so equality is exact.
        assert_eq!(value, expected as f64, "window at {start}");
    }
    // The excerpt holds real bursts: the loudest window is far above the quietest.
    let max = out.iter().map(|r| r.2).fold(0.0, f64::max);
    let min = out.iter().map(|r| r.2).fold(f64::INFINITY, f64::min);
    assert!(max > 50.0 * min.max(1.0), "{min}..{max}");
}

#[test]
fn overlapping_normalised_windows_follow_eq_23() {
    let x = samples();
    let out = rows(&myogrip(&[
        "features",
        "--input",
        RECORDING,
        "--rate",
        "1000",
        "--no-highpass",
        "--window",
        "100",
        "--step",
        "30",
        "--normalise",
        "--full-scale",
        "32768",
        "--channels",
        "biceps_brachii",
    ]));
    // Starts 0, 30, …, up to the last full window: (8000 - 100) / 30 + 1.
    assert_eq!(out.len(), 7900 / 30 + 1);
    for &(start, _, value) in &out {
        let sum: i64 = x[start..start + 100].iter().map(|v| v.abs()).sum();
        let expected = 2.0 * sum as f64 / (32768.0 * 100.0) - 1.0;
        assert!(
            (value - expected).abs() < 1e-6,
            "at {start}: {value} vs {expected}"
        );
    }
}

#[test]
fn default_high_pass_removes_offsets_from_the_recording() {
    // The same recording shifted by +1000 counts: the raw sums move by about 5000 per
    // window, the default (50 Hz high-pass) sums agree again once the filter has settled.
    let dir = scratch_dir("offset");
    let shifted = corrupt(&dir, "shifted.csv", |lines| {
        for line in lines.iter_mut().skip(1) {
            *line = (line.parse::<i64>().unwrap() + 1000).to_string();
        }
    });
    let shifted = shifted.to_str().unwrap();
    let raw = rows(&myogrip(&[
        "features",
        "--input",
        RECORDING,
        "--rate",
        "1000",
        "--no-highpass",
    ]));
    let raw_shifted = rows(&myogrip(&[
        "features",
        "--input",
        shifted,
        "--rate",
        "1000",
        "--no-highpass",
    ]));
    let filtered = rows(&myogrip(&[
        "features", "--input", RECORDING, "--rate", "1000",
    ]));
    let filtered_shifted = rows(&myogrip(&[
        "features", "--input", shifted, "--rate", "1000",
    ]));
    // Raw: the plain sums of the shifted samples.
    let x = samples();
    for (i, row) in raw_shifted.iter().enumerate() {
        let expected: i64 = x[i * 5..i * 5 + 5].iter().map(|v| (v + 1000).abs()).sum();
        assert_eq!(row.2, expected as f64, "window {i}");
    }
    let raw_growth: f64 = raw_shifted.iter().zip(&raw).map(|(a, b)| a.2 - b.2).sum();
    assert!(raw_growth > 1000.0 * 1600.0, "{raw_growth}");
    // After 0.2 s the filter's step response is below e⁻²⁰ of 1000 counts.
    for i in 40..filtered.len() {
        let diff = (filtered_shifted[i].2 - filtered[i].2).abs();
        assert!(diff < 0.5, "window {i}: {diff}");
    }
    assert_ne!(filtered[100].2, raw[100].2, "the default must filter");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn corrupt(dir: &Path, name: &str, edit: impl Fn(&mut Vec<String>)) -> PathBuf {
    let text = std::fs::read_to_string(RECORDING).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    edit(&mut lines);
    let path = dir.join(name);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

#[test]
fn corrupted_copies_name_line_and_column() {
    let dir = scratch_dir("corrupt");
    // Line 17 (header is line 1) becomes text.
    let bad = corrupt(&dir, "bad_number.csv", |lines| lines[16] = "abc".to_owned());
    let out = myogrip(&[
        "features",
        "--input",
        bad.to_str().unwrap(),
        "--rate",
        "1000",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("{}:17:1: \"abc\" is not a number", bad.display())),
        "{stderr}"
    );

    // Line 4001 gets a second field.
    let ragged = corrupt(&dir, "ragged.csv", |lines| lines[4000].push_str(",12"));
    let out = myogrip(&[
        "features",
        "--input",
        ragged.to_str().unwrap(),
        "--rate",
        "1000",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("{}:4001: row has 2 fields", ragged.display())),
        "{stderr}"
    );

    // --out writes the same CSV as stdout.
    let file = dir.join("out.csv");
    let to_file = myogrip(&[
        "features",
        "--input",
        RECORDING,
        "--rate",
        "1000",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(to_file.status.success());
    let to_stdout = myogrip(&["features", "--input", RECORDING, "--rate", "1000"]);
    assert_eq!(std::fs::read(&file).unwrap(), to_stdout.stdout);
    std::fs::remove_dir_all(&dir).unwrap();
}
