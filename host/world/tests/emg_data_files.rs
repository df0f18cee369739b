//! Real recordings from `--grasp` / `--open` CSV files: block order, channel selection,
//! validation, other rates, and the too-short rule (cycle with a note, or an error naming
//! the length needed).
use std::path::{Path, PathBuf};

use myogrip_shared::emg::{CalibrationStatistic, FeatureParams, PAPER_EMGMAX, tick_sample_index};
use myogrip_shared::model::TimeBase;
use myogrip_shared::units::MilliHertz;
use myogrip_world::emg_data::files::load_recording;
use myogrip_world::emg_data::{Dataset, EmgInputs, Motion, MotionBlock, Sequence, Unit, prepare};

/// The ramps of [`write_csv`] reach 10 000 counts: a 16-bit ADC's full scale.
const FULL_SCALE: u16 = i16::MAX as u16;

/// A fresh directory per test under the system temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("myogrip-emg-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `rows` samples of `cols` columns with a header; sample `n` of column `c` is
/// `base + 10·n + c`, so provenance can be read back.
fn write_csv(dir: &Path, name: &str, rows: usize, base: i32) -> PathBuf {
    let mut text = String::from("time,flexor,extensor,ref\n");
    for n in 0..rows as i32 {
        let v = base + 10 * n;
        text.push_str(&format!("{n},{},{},{}\n", v, v + 1, v + 2));
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn select(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

#[test]
fn files_alternate_from_grasp_and_channels_are_selected() {
    let dir = scratch("order");
    let g1 = write_csv(&dir, "g1.csv", 50, 0);
    let g2 = write_csv(&dir, "g2.csv", 30, 1000);
    let g3 = write_csv(&dir, "g3.csv", 20, 2000);
    let o1 = write_csv(&dir, "o1.csv", 40, -3000);
    let channels = select(&["extensor", "1"]);
    let rec = load_recording(
        &[g1, g2, g3],
        std::slice::from_ref(&o1),
        1000.0,
        Some(&channels),
        FULL_SCALE,
    )
    .unwrap();
    assert_eq!(rec.channels, 2);
    assert_eq!(rec.rate, MilliHertz::new(1_000_000));
    // G1, O1, G2, G3 (the open list ran out).
    let expected = [
        (Motion::Grasp, 0, 50),
        (Motion::Open, 50, 40),
        (Motion::Grasp, 90, 30),
        (Motion::Grasp, 120, 20),
    ];
    let got: Vec<_> = rec
        .blocks
        .iter()
        .map(|b| (b.motion, b.start, b.len))
        .collect();
    assert_eq!(got, expected);
    // Column "extensor" (value + 1) first, then column 1 = "flexor" (value + 0).
    assert_eq!(&rec.samples[0][..3], &[1, 0, 0]);
    assert_eq!(&rec.samples[51][..2], &[-3000 + 10 + 1, -3000 + 10]);
    assert_eq!(&rec.samples[90][..2], &[1001, 1000]);
    assert!(rec.source.contains("g1.csv") && rec.source.contains("o1.csv"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_files_are_refused_with_where_and_why() {
    let dir = scratch("bad");
    let g = write_csv(&dir, "g.csv", 20, 0);
    let o = write_csv(&dir, "o.csv", 20, 0);
    let frac = dir.join("frac.csv");
    std::fs::write(&frac, "a\n1\n2.5\n").unwrap();
    let err = load_recording(std::slice::from_ref(&g), &[frac], 1000.0, None, FULL_SCALE)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("frac.csv: sample 2 of channel a is 2.5"),
        "{err}"
    );
    let big = dir.join("big.csv");
    std::fs::write(&big, "40000\n").unwrap();
    let err = load_recording(std::slice::from_ref(&g), &[big], 1000.0, None, FULL_SCALE)
        .unwrap_err()
        .to_string();
    assert!(err.contains("is 40000, not an integer ADC count"), "{err}");
    // An 8-bit armband's file read with the 8-bit full scale: 129 cannot be a count.
    let quiet = dir.join("quiet.csv");
    std::fs::write(&quiet, "a\n-128\n127\n128\n").unwrap();
    let loud = dir.join("loud.csv");
    std::fs::write(&loud, "a\n-128\n127\n129\n").unwrap();
    let err = load_recording(
        std::slice::from_ref(&quiet),
        std::slice::from_ref(&loud),
        1000.0,
        None,
        128,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("loud.csv: sample 3 of channel a is 129, beyond the full scale ±128"),
        "{err}"
    );
    // The paper's 14-bit full scale, the default, takes it.
    assert!(load_recording(&[quiet], &[loud], 1000.0, None, PAPER_EMGMAX).is_ok());
    let narrow = dir.join("narrow.csv");
    std::fs::write(&narrow, "5\n6\n").unwrap();
    let err = load_recording(
        std::slice::from_ref(&g),
        &[narrow],
        1000.0,
        None,
        FULL_SCALE,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("1 channels, the first file has 4"), "{err}");
    let err = load_recording(&[], std::slice::from_ref(&o), 1000.0, None, FULL_SCALE)
        .unwrap_err()
        .to_string();
    assert!(err.contains("at least one --grasp file"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn short_recordings_are_cycled_with_a_note_in_both_time_bases() {
    let dir = scratch("short");
    // 1 kHz armband, TEMG 5: grasp 1000 samples (200 windows), open 600 (120 windows).
    let g = write_csv(&dir, "g.csv", 1000, 0);
    let o = write_csv(&dir, "o.csv", 600, 0);
    let channels = select(&["flexor", "extensor"]);
    let rec = load_recording(&[g], &[o], 1000.0, Some(&channels), FULL_SCALE).unwrap();
    assert_eq!(
        rec.blocks,
        [
            MotionBlock {
                motion: Motion::Grasp,
                start: 0,
                len: 1000
            },
            MotionBlock {
                motion: Motion::Open,
                start: 1000,
                len: 600
            },
        ]
    );
    let mut base = FeatureParams::paper_default(2);
    base.rate = MilliHertz::new(1_000_000);
    base.emgmax = rec.full_scale;
    // Paper base: dataset 1 holds 100 grasp and 60 open windows; sequence 2 reads 750 and 450.
    let paper = prepare(
        &rec,
        &base,
        Dataset::One,
        CalibrationStatistic::Max,
        TimeBase::Paper,
        10_000,
    )
    .unwrap();
    let notes: Vec<_> = paper
        .env2
        .notes()
        .iter()
        .map(|n| (n.motion, n.unit, n.needed, n.available))
        .collect();
    assert_eq!(
        notes,
        [
            (Motion::Grasp, Unit::Frames, 750, 100),
            (Motion::Open, Unit::Frames, 450, 60)
        ]
    );
    // Step 101 of grasp wraps to the first grasp window of dataset 1 (sample 0).
    let sources = paper.env2.sources();
    assert_eq!((sources[0], sources[99], sources[100]), (0, 495, 0));
    // Dataset 2 of grasp starts at window 100 = sample 500; open at 1000 + 300.
    let held = paper.heldout_env2.sources();
    assert_eq!((held[0], held[750]), (500, 1300));
    // Realtime at 1 kHz and 10 ms: exactly 10 samples per step.
    assert_eq!(
        tick_sample_index(MilliHertz::new(1_000_000), 10_000, 750),
        7500
    );
    let rt = EmgInputs::build(
        &rec,
        &paper.params,
        Dataset::Two,
        Sequence::Two,
        TimeBase::Realtime,
        10_000,
    )
    .unwrap();
    let notes = rt.notes();
    assert_eq!((notes[0].needed, notes[0].available), (7500, 500));
    assert_eq!((notes[1].needed, notes[1].available), (4500, 300));
    let text = notes[0].to_string();
    assert!(
        text.contains("needs 7500 samples of grasp EMG (7.50 s)"),
        "{text}"
    );
    assert!(
        text.contains("holds 500 (0.50 s) in 1 block(s)") && text.contains("15.00 times"),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_motion_without_two_whole_windows_is_an_error_naming_the_length() {
    let dir = scratch("tiny");
    let g = write_csv(&dir, "g.csv", 9, 0);
    let o = write_csv(&dir, "o.csv", 100, 0);
    let rec = load_recording(&[g], &[o], 2667.683, Some(&select(&["0"])), PAPER_EMGMAX).unwrap();
    let err = prepare(
        &rec,
        &FeatureParams::paper_default(1),
        Dataset::One,
        CalibrationStatistic::Max,
        TimeBase::Realtime,
        10_000,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("the grasp EMG holds 9 samples, too few for dataset 1"),
        "{err}"
    );
    assert!(err.contains("at least 10 samples"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}
