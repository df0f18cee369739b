//! `myogrip reproduce table3` end to end on a tiny budget: the files and the documented JSON,
//! and a rerun that skips the finished agents and rewrites the same table.
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_myogrip");

const OBJECT_FIELDS: [&str; 5] = [
    "name",
    "positions_tried",
    "positions_succeeded",
    "positions_succeeded_paper_rule",
    "success",
];
const WILCOXON_FIELDS: [&str; 6] = [
    "n",
    "statistic",
    "p",
    "variant",
    "theta_sum_750_mean",
    "theta_sum_1200_mean",
];

/// Runs the command into `out`, asserts success and returns its stderr.
fn reproduce(out: &Path) -> String {
    let output = Command::new(BIN)
        .args([
            "reproduce",
            "table3",
            "--scale",
            "quick",
            "--participants",
            "A,F",
        ])
        .args([
            "--datasets",
            "1",
            "--generations",
            "2",
            "--population",
            "4",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{stderr}");
    stderr
}

fn json(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("table3.json")).unwrap()).unwrap()
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}",
        path.display()
    );
    assert!(
        bytes.len() > 5000,
        "{}: {} bytes",
        path.display(),
        bytes.len()
    );
}

#[test]
fn table3_writes_its_files_and_a_rerun_skips_finished_agents() {
    let out = std::env::temp_dir().join(format!("myogrip-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let first = reproduce(&out);
    assert!(first.contains("agent A-1 (1/2): trained in"), "{first}");
    assert!(first.contains("agent F-1 (2/2): trained in"), "{first}");

    let md = std::fs::read_to_string(out.join("table3.md")).unwrap();
    assert!(md.contains("| A-1 |") && md.contains("| F-1 |"), "{md}");
    assert!(md.contains("0.0011") && md.contains("12/12"), "{md}");
    assert!(md.contains("reproduce table3 --scale quick"), "{md}");
    for object in ["Cuboid0", "Sphere2"] {
        assert_png(&out.join(format!("fig4_{object}.png")));
        assert_png(&out.join(format!("fig4_hold_{object}.png")));
    }

    let v = json(&out);
    assert_eq!(v["scale"], "quick");
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["settings_overrides"]["generations"], 2);
    assert_eq!(v["settings_overrides"]["population"], 4);
    // The quick scale adapts the built-in reference unless told `--start none`.
    assert_eq!(v["start_model"]["file"], "reference");
    assert_eq!(v["start_model"]["crc32c"], "df5320e4");
    assert!(md.contains("adapted from a trained agent"), "{md}");
    assert!(
        v["commands"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c.as_str().unwrap().contains("--start reference")),
        "{v}"
    );
    let commands = v["commands"].as_array().unwrap();
    assert!(commands[0].as_str().unwrap().contains("reproduce table3"));
    let agents = v["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 2);
    for (agent, participant) in agents.iter().zip(["A", "F"]) {
        assert_eq!(agent["participant"], participant);
        assert_eq!(agent["dataset"], 1);
        let model = agent["model"].as_str().unwrap();
        assert_eq!(model, format!("agents/{participant}-1/model.myogrip"));
        assert!(out.join(model).exists());
        let objects = agent["objects"].as_array().unwrap();
        let names: Vec<&str> = objects
            .iter()
            .map(|o| o["name"].as_str().unwrap())
            .collect();
        assert_eq!(names, ["Cuboid0", "Sphere2"]);
        for o in objects {
            for field in OBJECT_FIELDS {
                assert!(!o[field].is_null(), "{field} in {o}");
            }
            assert_eq!(o["positions_tried"], 10);
            let ours = o["positions_succeeded"].as_u64().unwrap();
            // Our rule is the paper's and one more condition.
            assert!(ours <= o["positions_succeeded_paper_rule"].as_u64().unwrap());
            assert_eq!(o["success"].as_bool().unwrap(), ours >= 8);
        }
    }
    for object in ["Cuboid0", "Sphere2"] {
        let w = &v["wilcoxon"][object];
        for field in WILCOXON_FIELDS {
            assert!(w.get(field).is_some(), "{field} in {w}");
        }
        assert!(w["n"].as_u64().unwrap() <= 2);
    }

    let second = reproduce(&out);
    assert!(
        second.contains("agent A-1 (1/2): already trained (skipped)"),
        "{second}"
    );
    assert!(
        second.contains("agent F-1 (2/2): already trained (skipped)"),
        "{second}"
    );
    let mut again = json(&out);
    let mut before = v;
    before["wall_s"] = 0.into();
    again["wall_s"] = 0.into();
    assert_eq!(before, again);
    let _ = std::fs::remove_dir_all(&out);
}

/// `reproduce table4` on a tiny budget: C-1 trained for 2 generations, three objects at two
/// positions; then the same flight with `--model` of that agent.
#[test]
fn table4_writes_its_files_and_flies_both_methods_on_the_same_episodes() {
    let out = std::env::temp_dir().join(format!("myogrip-table4-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let objects = ["Cuboid0", "Sphere0", "Capsule3"];
    let run = |out: &Path, extra: &[&str]| {
        let output = Command::new(BIN)
            .args([
                "reproduce",
                "table4",
                "--scale",
                "quick",
                "--positions",
                "2",
            ])
            .args(["--object"])
            .args(objects)
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(output.status.success(), "{stderr}");
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("table4.json")).unwrap()).unwrap();
        (stderr, json)
    };
    let (stderr, v) = run(&out, &["--generations", "2", "--population", "4"]);
    assert!(stderr.contains("agent C-1: trained in"), "{stderr}");
    assert!(stderr.contains("conventional (2-DOF hand): "), "{stderr}");
    assert_eq!(v["scale"], "quick");
    assert_eq!(v["positions"], 2);
    assert_eq!(v["agent_model"]["file"], "agents/C-1/model.myogrip");
    let classifier = &v["classifier"];
    assert_eq!(classifier["trained_on_dataset"], 2);
    assert_eq!(classifier["held_out_dataset"], 1);
    // Participant C's grasp and open differ on every channel: the classifier must tell
    // them apart on the dataset it never saw far better than by always saying grasp
    // (sequence 2 is 62.5 % grasp).
    let accuracy = classifier["held_out_accuracy"].as_f64().unwrap();
    assert!(accuracy > 0.75, "held-out accuracy {accuracy}");
    for method in ["proposed", "conventional"] {
        let m = &v["methods"][method];
        let rows = m["objects"].as_array().unwrap();
        let names: Vec<&str> = rows.iter().map(|o| o["name"].as_str().unwrap()).collect();
        assert_eq!(names, objects, "{method}");
        let mut grasped = 0;
        for o in rows {
            assert_eq!(o["positions_tried"], 2);
            let ok = o["positions_succeeded"].as_u64().unwrap();
            assert!(ok <= o["positions_succeeded_paper_rule"].as_u64().unwrap());
            assert!(ok <= o["positions_lifted"].as_u64().unwrap());
            assert_eq!(o["grasped"].as_bool().unwrap(), ok > 0);
            grasped += usize::from(ok > 0);
        }
        assert_eq!(m["grasped"].as_u64().unwrap() as usize, grasped);
        assert!(m["median_position_fraction"].as_f64().unwrap() <= 1.0);
        let succeeded: u64 = rows
            .iter()
            .map(|o| o["positions_succeeded"].as_u64().unwrap())
            .sum();
        let t = &m["taxonomy"];
        let classified = t["grasps"].as_u64().unwrap();
        assert!(classified <= succeeded, "{method}: {t}");
        // Every classified grasp has a Kamakura and a Feix type.
        for taxonomy in ["kamakura", "feix"] {
            let total: u64 = t[taxonomy]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c["grasps"].as_u64().unwrap())
                .sum();
            assert_eq!(total, classified, "{method} {taxonomy}: {t}");
        }
        for c in t["cutkosky"]
            .as_array()
            .unwrap()
            .iter()
            .chain(t["kamakura"].as_array().unwrap())
        {
            match (method, c["picture"].as_str()) {
                ("proposed", Some(png)) => assert_png(&out.join(png)),
                ("conventional", None) => {}
                (_, picture) => panic!("{method}: picture {picture:?} in {c}"),
            }
        }
    }
    let md = std::fs::read_to_string(out.join("table4.md")).unwrap();
    assert!(md.contains("| Sphere0 |") && md.contains("13/24"), "{md}");
    assert!(out.join("conventional/classifier.json").exists());

    let flown = out.join("flown");
    let model = out.join("agents/C-1/model.myogrip");
    let (_, w) = run(&flown, &["--model", model.to_str().unwrap()]);
    assert_eq!(
        w["methods"], v["methods"],
        "same agent, same classifier, same episodes"
    );
    assert_eq!(w["classifier"], v["classifier"]);
    let _ = std::fs::remove_dir_all(&out);
}

/// `reproduce all` on a tiny budget: Table 3 trains C-1 alone, Table 4 flies that agent, and
/// the report holds both with its pictures.
#[test]
fn all_writes_one_report_of_both_tables_and_trains_c1_once() {
    let out = std::env::temp_dir().join(format!("myogrip-all-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(BIN)
        .args([
            "reproduce",
            "all",
            "--scale",
            "quick",
            "--participants",
            "C",
        ])
        .args(["--datasets", "1", "--generations", "2", "--population", "4"])
        .args([
            "--positions",
            "2",
            "--object",
            "Cuboid0",
            "Sphere2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("agent C-1 (1/1): trained in"), "{stderr}");
    assert!(
        !stderr.contains("agent C-1: trained in"),
        "Table 4 trains nothing: {stderr}"
    );
    assert!(!out.join("table4/agents").exists());
    let t4: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("table4/table4.json")).unwrap()).unwrap();
    assert_eq!(t4["agent_model"]["file"], "table3/agents/C-1/model.myogrip");
    assert!(out.join("table3/table3.json").exists());

    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "# myogrip: the paper's results reproduced (quick scale)",
        "## Table 3 reproduced (quick scale)",
        "## Table 4 reproduced (quick scale)",
        "| Table 3, Fig. 4, Wilcoxon |",
        "(table3/fig4_Cuboid0.png)",
        "Kamakura (14)",
        "reproduce all --scale quick",
        "each agent trains with λ 4 for 2 generations",
    ] {
        assert!(md.contains(needle), "{needle} in {md}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<table>"), "{html}");
    let inlined = html.matches("src=\"data:image/png;base64,").count();
    let pictures = md.matches(".png)").count();
    assert!(pictures >= 4, "Fig. 4's two per object at least: {md}");
    assert_eq!(inlined, pictures, "every picture inside the page");
    let _ = std::fs::remove_dir_all(&out);
}
