//! `myogrip eval` end to end on a model file: the documented JSON, a failed grasp is a
//! result (exit 0), and bad input is an error that names it.
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_myogrip");

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("myogrip-eval-{name}-{}", std::process::id()))
}

/// Runs `cmd`, asserts it exited 0 (showing its stderr if not) and returns its stdout.
fn stdout_of_success(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn eval_prints_one_json_object_per_documented_schema() {
    let model = tmp("random.myogrip");
    let _ = std::fs::remove_file(&model);
    stdout_of_success(
        Command::new(BIN)
            .args(["model", "init", "--seed", "3", "--out"])
            .arg(&model),
    );
    let stdout = stdout_of_success(
        Command::new(BIN)
            .args([
                "eval",
                "--participant",
                "A",
                "--json",
                "--object",
                "Cuboid0",
                "--model",
            ])
            .arg(&model),
    );
    let text = String::from_utf8(stdout).unwrap();
    assert!(
        text.starts_with(r#"{"objects":[{"name":"Cuboid0","lifted":"#),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = &v["objects"][0];
    assert_eq!(o["positions_tried"], 1);
    // success ⇔ lifted ∧ released, and a success is counted.
    let (l, r, s) = (
        o["lifted"].as_bool().unwrap(),
        o["released"].as_bool().unwrap(),
        o["success"].as_bool().unwrap(),
    );
    assert_eq!(s, l && r);
    assert_eq!(o["positions_succeeded"].as_u64().unwrap(), u64::from(s));
    assert!(o["max_height_m"].as_f64().unwrap() > 0.0);
    let _ = std::fs::remove_file(&model);
}

#[test]
fn eval_names_a_corrupt_model_and_an_unknown_object() {
    let model = tmp("corrupt.myogrip");
    std::fs::write(&model, b"MYOG not really").unwrap();
    let out = Command::new(BIN)
        .args(["eval", "--participant", "A", "--model"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("corrupt.myogrip") && err.contains("not a valid model file"),
        "{err}"
    );

    let good = tmp("good.myogrip");
    let _ = std::fs::remove_file(&good);
    assert!(
        Command::new(BIN)
            .args(["model", "init", "--seed", "1", "--out"])
            .arg(&good)
            .status()
            .unwrap()
            .success()
    );
    let out = Command::new(BIN)
        .args([
            "eval",
            "--participant",
            "A",
            "--object",
            "Teapot",
            "--model",
        ])
        .arg(&good)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no object Teapot") && err.contains("Cuboid0"),
        "{err}"
    );
    let _ = std::fs::remove_file(&model);
    let _ = std::fs::remove_file(&good);
}

/// The shipped agent (tests/data/README.md: a paper-scale `myogrip train --participant A`
/// run) succeeds on both training objects on held-out EMG, as the SIL pickups expect. A
/// change to the physics, the fitness or the network that breaks it shows here first, and
/// calls for retraining.
#[test]
fn the_shipped_agent_picks_up_and_releases_both_training_objects() {
    let agent = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/agent-A1.myogrip"
    );
    let stdout = stdout_of_success(Command::new(BIN).args([
        "eval",
        "--participant",
        "A",
        "--json",
        "--model",
        agent,
    ]));
    let v: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    let names: Vec<_> = v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Cuboid0", "Sphere2"]);
    for o in v["objects"].as_array().unwrap() {
        assert_eq!(o["success"], true, "{o}");
    }
}

#[test]
fn eval_grasps_adds_the_types_of_each_successful_episode_and_keeps_objects() {
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/agent-A1.myogrip"
    );
    let stdout = stdout_of_success(Command::new(BIN).args([
        "eval",
        "--participant",
        "A",
        "--json",
        "--grasps",
        "--object",
        "Sphere2",
        "--model",
        model,
    ]));
    let text = String::from_utf8(stdout).unwrap();
    assert!(
        text.starts_with(r#"{"objects":[{"name":"Sphere2","lifted":"#),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        v["objects"][0]["success"], true,
        "the shipped agent lifts Sphere2"
    );
    let g = &v["grasps"][0];
    assert_eq!(
        (g["object"].as_str(), g["position"].as_u64()),
        (Some("Sphere2"), Some(0))
    );
    // A ball is never one of Cutkosky's prismatic grasps 1-8, and every label is named.
    let cut = g["classification"]["cutkosky"]["number"].as_u64().unwrap();
    assert!(cut >= 9, "{g}");
    for t in ["feix", "cutkosky", "kamakura"] {
        assert!(g["classification"][t]["name"].is_string(), "{t}: {g}");
    }
    assert_eq!(g["features"]["object"]["shape"], "sphere");
    assert!(g["classification"]["derived"]["vf1"]["digits"].is_array());
    // Without --grasps the report has no grasps field.
    let plain = stdout_of_success(Command::new(BIN).args([
        "eval",
        "--participant",
        "A",
        "--json",
        "--object",
        "Sphere2",
        "--model",
        model,
    ]));
    let v: serde_json::Value = serde_json::from_slice(&plain).unwrap();
    assert!(v.get("grasps").is_none(), "{v}");
}

/// A model in a run directory whose `summary.json` says it was trained on dataset 1: asked
/// to play with `--dataset 2`, eval would fly dataset 1, the training data, and says so.
#[test]
fn eval_warns_when_the_run_directory_says_it_plays_the_training_data() {
    let dir = tmp("run-dir");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("model.myogrip");
    stdout_of_success(
        Command::new(BIN)
            .args(["model", "init", "--seed", "3", "--out"])
            .arg(&model),
    );
    let crc = format!(
        "{:08x}",
        myogrip_shared::protocol::image_crc32(&std::fs::read(&model).unwrap())
    );
    let summary = serde_json::json!({
        "emg": "synthetic participant A (EMG seed 1)",
        "dataset": 1,
        "heldout_dataset": 2,
        "model_crc32c": crc,
    });
    std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
    let eval = |dataset: &str, emg_seed: &str| {
        let out = Command::new(BIN)
            .args(["eval", "--participant", "A", "--object", "Cuboid0"])
            .args(["--emg-seed", emg_seed, "--dataset", dataset, "--model"])
            .arg(&model)
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = eval("2", "1");
    assert!(
        err.contains("trained on dataset 1") && err.contains("give `--dataset 1`"),
        "{err}"
    );
    assert!(!eval("1", "1").contains("warning"));
    // Another recording than the one it was trained on: no claim about held-out data.
    assert!(!eval("2", "2").contains("warning"));
    let _ = std::fs::remove_dir_all(&dir);
}
