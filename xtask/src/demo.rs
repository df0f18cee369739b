//! `cargo xtask demo`: the main job — the product end to end, in minutes.
//!
//! 1. iEMG features of a real EMG recording (shared's fixed-point chain);
//! 2. a controller fitted to the user in the rapier hand (`myogrip train --participant A
//!    --preset quick`: the recipe adapts the built-in reference agent, docs/training.md);
//! 3. its evaluation on held-out EMG at [`POSITIONS`] object placements, each episode also
//!    as a 3D replay page and each successful grasp named in the grasp taxonomies;
//! 4. that freshly trained agent flashed with `myogrip flash` over a real vcan0 inside the
//!    SIL VM, and one closed-loop pickup per training object by the firmware core and the
//!    simulated CAN hand, each compared with the trainer's episode bit for bit;
//! 5. a one-screen summary.
//!
//! Outputs go to `target/demo/`. The full SIL suite (rejections, faults, frame loss,
//! latency) runs in `cargo xtask ci`, not here.
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use serde_json::Value;

use crate::{setup, sh, sil};

const RECORDING: &str = "host/cli/tests/data/emg/biceps_bursts_1khz.csv";
/// The training run's folder, relative to the workspace root (the SIL VM carries the
/// model file at this same relative path).
const TRAIN_DIR: &str = "target/demo/train";
const DEMO_MODEL: &str = "target/demo/train/model.myogrip";
/// The evaluation's replay pages.
const DEMO_REPLAY: &str = "target/demo/replay";
/// Placements in the evaluation: the first is the one training uses, the others are
/// offset (docs/method.md: success over placements).
const POSITIONS: &str = "4";

fn myogrip() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "myogrip",
        "--bin",
        "myogrip",
        "--",
    ])
    .current_dir(sh::root());
    cmd
}

/// What each stage found, for the summary.
#[derive(Default)]
struct Summary {
    stages: Vec<(&'static str, f64)>,
    windows: usize,
    train: Option<Value>,
    eval: Option<Value>,
    pickups: Vec<Value>,
}

pub fn run() -> Result<()> {
    let started = Instant::now();
    let root = sh::root();
    let out = root.join("target/demo");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut summary = Summary::default();

    let t = Instant::now();
    println!("demo 1/4: iEMG features of a real biceps recording (1 kHz, 16-bit counts)");
    let features = out.join("features.csv");
    sh::run(
        myogrip()
            .args(["features", "--input", RECORDING, "--rate", "1000"])
            .args(["--normalise", "--full-scale", "32768", "--out"])
            .arg(&features),
    )?;
    let text = std::fs::read_to_string(&features)?;
    let rows: Vec<&str> = text.lines().collect();
    summary.windows = rows.len().saturating_sub(1);
    println!(
        "  {} windows of 5 samples written to {}; every 200th:",
        summary.windows,
        features.display()
    );
    for row in rows.iter().step_by(200).take(6) {
        println!("  {row}");
    }
    summary.stages.push(("features", t.elapsed().as_secs_f64()));

    let t = Instant::now();
    println!(
        "\ndemo 2/4: a controller fitted to the user in the rapier hand (participant A, \
         `--preset quick`: CMA-ES adapts the built-in reference agent, the paper's 30-neuron \
         network, to this user's EMG in 24 x 30 evaluations, each object at two placements, \
         about 2 minutes on 2 cores; `--start none` would evolve it from 0)"
    );
    let run = root.join(TRAIN_DIR);
    if run.exists() {
        std::fs::remove_dir_all(&run).with_context(|| format!("removing {}", run.display()))?;
    }
    sh::run(
        myogrip()
            .args(["train", "--participant", "A", "--preset", "quick", "--out"])
            .arg(&run)
            // The firmware core of the VM trusts the test key (firmware/keys).
            .arg("--sign-key")
            .arg(root.join("firmware/keys/test-clinic.key")),
    )?;
    summary.train = Some(read_json(&run.join("summary.json"))?);
    summary.stages.push(("training", t.elapsed().as_secs_f64()));

    let t = Instant::now();
    println!(
        "\ndemo 3/4: the new controller on held-out EMG (dataset 2, sequence 2) at {POSITIONS} \
         placements of each object"
    );
    let eval = sh::stdout_of(
        myogrip()
            .args(["eval", "--participant", "A", "--model", DEMO_MODEL])
            .args(["--positions", POSITIONS, "--json", "--grasps"])
            .args(["--replay", DEMO_REPLAY]),
    )?;
    let eval: Value = serde_json::from_str(eval.trim()).context("reading `myogrip eval --json`")?;
    for object in objects(&eval) {
        println!("  {}", eval_line(object));
    }
    println!(
        "  every episode in 3D: open {DEMO_REPLAY}/<object>-<placement>.html in a browser \
         (docs/replay.md); {} successful grasps named in the taxonomies (docs/taxonomy.md)",
        eval["grasps"].as_array().map_or(0, Vec::len)
    );
    summary.eval = Some(eval);
    summary
        .stages
        .push(("evaluation", t.elapsed().as_secs_f64()));

    let t = Instant::now();
    println!(
        "\ndemo 4/4: the closed loop over a real vcan0 inside the SIL VM: the new model sent \
         with `myogrip flash` to the firmware core, one pickup per object with the simulated \
         CAN hand, each compared with the trainer's episode bit for bit"
    );
    setup::run()?;
    let pickups = sil::SilBinary {
        files: &[DEMO_MODEL],
        args: &["--model", DEMO_MODEL, "pickup"],
        timeout: Duration::from_secs(900),
        ..*sil::closed_loop()
    };
    let runs = sil::boot_each(&[&pickups], false)?;
    let boot = runs.first().context("the SIL VM ran nothing")?;
    summary.pickups = pickup_lines(&boot.console);
    summary
        .stages
        .push(("SIL pickups", t.elapsed().as_secs_f64()));

    print_summary(&summary, started.elapsed().as_secs_f64());
    println!("\ndemo: outputs in {}", out.display());
    if boot.counts.failed > 0 || boot.counts.passed == 0 {
        bail!(
            "the SIL pickups: {} passed, {} failed{}",
            boot.counts.passed,
            boot.counts.failed,
            boot.counts
                .problem
                .as_deref()
                .map(|p| format!(" ({p})"))
                .unwrap_or_default()
        );
    }
    Ok(())
}

fn read_json(path: &Path) -> Result<Value> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

fn objects(eval: &Value) -> &[Value] {
    eval["objects"].as_array().map_or(&[], Vec::as_slice)
}

fn eval_line(object: &Value) -> String {
    format!(
        "{:<8} succeeded at {} of {} placements (the paper's rule: {})",
        object["name"].as_str().unwrap_or("?"),
        object["positions_succeeded"],
        object["positions_tried"],
        object["positions_succeeded_paper_rule"],
    )
}

/// The `{"sil_pickup": …}` JSON lines of the SIL console (each under the VM's prefix).
fn pickup_lines(console: &str) -> Vec<Value> {
    console
        .lines()
        .filter_map(|line| {
            let json = &line[line.find('{')?..];
            let value: Value = serde_json::from_str(json).ok()?;
            value.get("sil_pickup").is_some().then_some(value)
        })
        .collect()
}

fn print_summary(s: &Summary, total_s: f64) {
    println!("\n================ myogrip demo: summary ================");
    println!(
        "features   {} iEMG windows of the real recording ({RECORDING})",
        s.windows
    );
    if let Some(t) = &s.train {
        let start = match t["start_model"]["file"].as_str() {
            Some(file) => format!("adapted from {file}"),
            None => "from 0".to_string(),
        };
        println!(
            "training   {} evaluations ({} x {}) {start}, {} hidden neurons ({} wiring), \
             {:.0} s; model {} B, CRC {}",
            t["evaluations"],
            t["population"],
            t["generations"],
            t["hidden"],
            t["wiring"].as_str().unwrap_or("?"),
            t["wall_s"].as_f64().unwrap_or(f64::NAN),
            t["model_bytes"],
            t["model_crc32c"].as_str().unwrap_or("?"),
        );
    }
    if let Some(e) = &s.eval {
        for object in objects(e) {
            println!("held-out   {}", eval_line(object));
        }
    }
    if s.pickups.is_empty() {
        println!("SIL        no pickup reported (see the VM's console above)");
    }
    for p in &s.pickups {
        let yes = |key: &str| {
            if p[key].as_bool() == Some(true) {
                "yes"
            } else {
                "NO"
            }
        };
        println!(
            "SIL        {:<8} lifted {} (to {:.3} m), released {}, success {}, bit-exact with \
             the trainer {}, {:.1} s",
            p["sil_pickup"].as_str().unwrap_or("?"),
            yes("lifted"),
            p["max_height_m"].as_f64().unwrap_or(f64::NAN),
            yes("released"),
            yes("success"),
            yes("bit_exact"),
            p["wall_s"].as_f64().unwrap_or(f64::NAN),
        );
    }
    let stages: Vec<String> = s
        .stages
        .iter()
        .map(|(name, secs)| format!("{name} {secs:.0} s"))
        .collect();
    println!("time       {total_s:.0} s in all: {}", stages.join(", "));
    println!("=======================================================");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pickup_lines_are_found_under_the_vm_prefix() {
        let console = "  [vm] noise {not json\n  [vm] {\"bit_exact\":true,\"sil_pickup\":\"Cuboid0\"}\n\
                       {\"other\":1}\n[vm] {\"sil_pickup\":\"Sphere2\",\"success\":false}\n";
        let lines = pickup_lines(console);
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0]["sil_pickup"], "Cuboid0");
        assert_eq!(lines[1]["success"], false);
    }

    #[test]
    fn an_eval_line_names_the_object_and_both_rules() {
        let object: Value = serde_json::from_str(
            r#"{"name":"Cuboid0","positions_tried":4,"positions_succeeded":1,
                "positions_succeeded_paper_rule":2}"#,
        )
        .unwrap();
        assert_eq!(
            eval_line(&object),
            "Cuboid0  succeeded at 1 of 4 placements (the paper's rule: 2)"
        );
    }
}
