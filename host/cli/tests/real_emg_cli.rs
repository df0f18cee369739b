//! `myogrip train` and `myogrip eval` on a real user's EMG (tests/data/emg/libemg-myo: an
//! 8-electrode, 200 Hz, 8-bit armband, hand close and open): the model keeps the
//! recording's rate, channels and full scale, and is evaluated on a repetition it never saw.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_myogrip");

fn data(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/emg/libemg-myo")
        .join(file)
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(BIN).args(args).output().expect("run myogrip")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// `--grasp close-R… --open open-R… --rate 200` for repetitions `reps`.
fn recording(reps: &[u8]) -> Vec<std::ffi::OsString> {
    let mut args = vec!["--grasp".into()];
    args.extend(reps.iter().map(|r| data(&format!("close-{r}.csv")).into()));
    args.push("--open".into());
    args.extend(reps.iter().map(|r| data(&format!("open-{r}.csv")).into()));
    args.extend(["--rate".into(), "200".into()]);
    args
}

fn os(args: &[std::ffi::OsString]) -> Vec<&std::ffi::OsStr> {
    args.iter().map(|a| a.as_os_str()).collect()
}

#[test]
fn a_model_trained_on_an_armband_keeps_its_rate_channels_and_full_scale() {
    let dir = std::env::temp_dir().join(format!("myogrip-real-emg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut train: Vec<std::ffi::OsString> = vec!["train".into()];
    train.extend(recording(&[0, 1]));
    for a in [
        "--full-scale",
        "128",
        "--population",
        "4",
        "--generations",
        "2",
        "--quiet",
        "--out",
    ] {
        train.push(a.into());
    }
    train.push(dir.clone().into());
    ok(&run(&os(&train)));
    let model = dir.join("model.myogrip");

    let inspect = ok(&run(&os(&[
        "model".into(),
        "inspect".into(),
        model.clone().into(),
        "--json".into(),
    ])));
    let v: serde_json::Value = serde_json::from_str(&inspect).unwrap();
    assert_eq!(v["features"]["channels"], 8);
    assert_eq!(v["features"]["rate_mhz"], 200_000);
    assert_eq!(v["features"]["emgmax"], 128);
    assert_eq!(v["topology"]["inputs"], 8 + 5);

    // Repetition 2, never seen in training: the pickups run and report both objects.
    let mut eval: Vec<std::ffi::OsString> = vec!["eval".into(), "--model".into(), model.into()];
    eval.extend(recording(&[2]));
    let mut with_scale = eval.clone();
    with_scale.extend(["--full-scale".into(), "128".into(), "--json".into()]);
    let report: serde_json::Value = serde_json::from_str(&ok(&run(&os(&with_scale)))).unwrap();
    let names: Vec<&str> = report["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Cuboid0", "Sphere2"]);

    // The same files read as 14-bit counts do not fit the model: refused, naming both.
    let out = run(&os(&eval));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("full scale ±8192 (--full-scale), the feature parameters are for ±128"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// tests/data/agent-myo.myogrip: the recipe's quick agent for the LibEMG user, trained on
/// repetitions 0–1 (tests/data/README.md). On repetition 2, which neither its training nor
/// its choice saw, it picks up and releases both objects at ≥ 8 of 10 placements.
#[test]
fn the_shipped_armband_agent_succeeds_on_a_repetition_it_never_saw() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/agent-myo.myogrip");
    let mut eval: Vec<std::ffi::OsString> = vec!["eval".into(), "--model".into(), model.into()];
    eval.extend(recording(&[2]));
    for a in ["--full-scale", "128", "--positions", "10", "--json"] {
        eval.push(a.into());
    }
    let report: serde_json::Value = serde_json::from_str(&ok(&run(&os(&eval)))).unwrap();
    for o in report["objects"].as_array().unwrap() {
        let succeeded = o["positions_succeeded"].as_u64().unwrap();
        assert!(succeeded >= 8, "{}: {succeeded} of 10", o["name"]);
    }
}
