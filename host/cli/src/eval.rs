//! `myogrip eval`: the evaluation of a model file (docs/method.md §6.12; see
//! [`myogrip_train::evaluate`]).
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::Args;
use myogrip_shared::model::Model;

use myogrip_replay::{PageData, page};
use myogrip_train::evaluate::{ObjectResult, Pickup, Recording, recorded_pickups, summarise};
use myogrip_train::run::SUMMARY_FILE;
use myogrip_train::run::outputs::crc32c_text;
use myogrip_world::agent::QuantizedAgent;
use myogrip_world::emg_data::Dataset;
use myogrip_world::emg_data::args::EmgArgs;
use myogrip_world::emg_data::heldout_inputs;
use myogrip_world::emg_data::source::EmgSource;
use myogrip_world::episode::trace_csv;
use myogrip_world::grasp::GraspReport;
use myogrip_world::physics::WorldConfig;
use myogrip_world::physics::objects::{self, ObjectSet, ObjectSpec};
use myogrip_world::physics::poses::Poses;

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The model file to evaluate.
    #[arg(long)]
    pub model: PathBuf,
    #[command(flatten)]
    pub emg: EmgArgs,
    /// The dataset the model was trained on; sequence 2 of the other one is played.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub dataset: u8,
    /// Object file (default: the built-in 24 objects).
    #[arg(long)]
    pub objects: Option<PathBuf>,
    /// Objects to try (default: the training objects Cuboid0 and Sphere2).
    #[arg(long, num_args = 1..)]
    pub object: Vec<String>,
    /// Every object of the object file.
    #[arg(long, conflicts_with = "object")]
    pub all_objects: bool,
    /// Positions per object (0 = nominal, then jittered; see objects.toml).
    #[arg(long, default_value_t = 1)]
    pub positions: u32,
    /// Write every episode's trace as `DIR/OBJECT-POSITION.csv` (episode::trace_csv: exact
    /// to the bit, the format the simulated CAN hand writes).
    #[arg(long, value_name = "DIR")]
    pub trace: Option<PathBuf>,
    /// Classify the grasp of every successful episode in Feix et al.'s, Cutkosky's and
    /// Kamakura et al.'s taxonomies, with the features behind it (docs/taxonomy.md); in
    /// `--json`, the `grasps` array.
    #[arg(long)]
    pub grasps: bool,
    /// Write every episode's replay as `DIR/OBJECT-POSITION.html`: the hand, the object and
    /// the floor in 3D, one self-contained page each (docs/replay.md).
    #[arg(long, value_name = "DIR")]
    pub replay: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    if args.positions == 0 {
        bail!("--positions 0: try at least one position");
    }
    let bytes =
        std::fs::read(&args.model).with_context(|| format!("reading {}", args.model.display()))?;
    let model = Model::decode(&bytes)
        .map_err(|e| anyhow::anyhow!("{}: not a valid model file: {e}", args.model.display()))?;
    let source = args.emg.source()?;
    if let Some(trained_on) = run_training_dataset(&args.model, &bytes, &source)
        && trained_on != args.dataset
    {
        eprintln!(
            "warning: {} says this model was trained on dataset {trained_on} of {}: \
             `--dataset {}` plays dataset {trained_on}'s sequence 2, its own training data, \
             not held-out EMG (`--dataset` names the training dataset; give `--dataset \
             {trained_on}` to play the held-out one)",
            args.model.with_file_name(SUMMARY_FILE).display(),
            source.describe(),
            args.dataset,
        );
    }
    let rec = source.load()?;
    let inputs = heldout_inputs(&model, &rec, Dataset::from_number(args.dataset)?)?;
    let set = match &args.objects {
        Some(path) => objects::load(path)?,
        None => objects::builtin(),
    };
    let chosen = choose(&set, args)?;
    let controller = QuantizedAgent::from_model(&model);
    // Poses are recorded only for a replay: the plain evaluation reads none.
    let what = Recording {
        grasp: args.grasps,
        poses: args.replay.is_some(),
    };
    let cfg = WorldConfig::default();
    let (episodes, poses): (Vec<Pickup>, Vec<Option<Poses>>) =
        recorded_pickups(&controller, &inputs, &cfg, &chosen, args.positions, what)?
            .into_iter()
            .unzip();
    if let Some(dir) = &args.trace {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for e in &episodes {
            let path = dir.join(format!("{}-{}.csv", e.object, e.position));
            trace_csv::write_file(&path, &e.trace)?;
        }
    }
    if let Some(dir) = &args.replay {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (e, p) in episodes.iter().zip(&poses) {
            let p = p
                .as_ref()
                .context("internal: a replay's episode has poses")?;
            let title = format!("{}-{}", e.object, e.position);
            let data = PageData::new(&title, &e.trace, p)?;
            page::write(&dir.join(format!("{title}.html")), &data)?;
        }
    }
    let results = summarise(&episodes);
    let grasps = args.grasps.then(|| successful_grasps(&episodes));
    if args.json {
        // A struct, not `json!`, so the fields keep the documented order.
        #[derive(serde::Serialize)]
        struct Report<'a> {
            objects: &'a [ObjectResult],
            #[serde(skip_serializing_if = "Option::is_none")]
            grasps: Option<&'a [GraspEntry<'a>]>,
        }
        let report = Report {
            objects: &results,
            grasps: grasps.as_deref(),
        };
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&results);
        if let Some(grasps) = &grasps {
            print_grasps(grasps);
        }
    }
    Ok(())
}

/// The dataset that `model`'s run directory says it was trained on, when its
/// `summary.json` is this model's (same CRC-32C) and names the same synthetic recording as
/// `source`. `--dataset` is easy to give as the held-out dataset instead, which plays the
/// training data and looks like a success. A file recording is named in a summary only by
/// its file counts, so it is not matched.
fn run_training_dataset(model: &Path, bytes: &[u8], source: &EmgSource) -> Option<u8> {
    if !matches!(source, EmgSource::Synthetic { .. }) {
        return None;
    }
    let text = std::fs::read_to_string(model.with_file_name(SUMMARY_FILE)).ok()?;
    let summary: serde_json::Value = serde_json::from_str(&text).ok()?;
    trained_on(&summary, &crc32c_text(bytes), &source.describe())
}

/// The `dataset` of a `summary.json` whose `model_crc32c` and `emg` are these.
fn trained_on(summary: &serde_json::Value, crc32c: &str, emg: &str) -> Option<u8> {
    (summary["model_crc32c"].as_str()? == crc32c && summary["emg"].as_str()? == emg)
        .then(|| u8::try_from(summary["dataset"].as_u64()?).ok())
        .flatten()
}

/// One successful episode's grasp (the `grasps` entries of `--json`).
#[derive(serde::Serialize)]
struct GraspEntry<'a> {
    object: &'a str,
    position: u32,
    #[serde(flatten)]
    report: &'a GraspReport,
}

fn successful_grasps(episodes: &[Pickup]) -> Vec<GraspEntry<'_>> {
    episodes
        .iter()
        .filter(|e| e.outcome.success)
        .filter_map(|e| {
            e.grasp.as_ref().map(|report| GraspEntry {
                object: &e.object,
                position: e.position,
                report,
            })
        })
        .collect()
}

fn print_grasps(grasps: &[GraspEntry<'_>]) {
    println!();
    println!(
        "{:<10} {:>3}  {:<26} {:<30} {:<5} {:<12} {:<6} {:<8} {:<9} {:<9}  contacts (proximal-middle-distal)",
        "object", "pos", "Feix", "Cutkosky", "Kam.", "class", "opp.", "thumb", "VF1", "VF2"
    );
    let mut cutkosky: Vec<(String, usize)> = Vec::new();
    let mut kamakura: Vec<(String, usize)> = Vec::new();
    let count = |list: &mut Vec<(String, usize)>, key: String| match list
        .iter_mut()
        .find(|(k, _)| *k == key)
    {
        Some((_, n)) => *n += 1,
        None => list.push((key, 1)),
    };
    for g in grasps {
        let f = &g.report.features;
        let Some(c) = &g.report.classification else {
            println!(
                "{:<10} {:>3}  nothing touches through most of the hold",
                g.object, g.position
            );
            continue;
        };
        let cut = c
            .cutkosky
            .as_ref()
            .map_or("none".to_string(), |l| format!("{} {}", l.number, l.name));
        count(&mut cutkosky, cut.clone());
        count(&mut kamakura, c.kamakura.code.clone());
        let d = &c.derived;
        println!(
            "{:<10} {:>3}  {:<26} {:<30} {:<5} {:<12} {:<6} {:<8} {:<9} {:<9}  {}",
            g.object,
            g.position,
            format!("{} {}", c.feix.number, c.feix.name),
            cut,
            c.kamakura.code,
            format!("{:?}", d.class).to_lowercase(),
            format!("{:?}", d.opposition).to_lowercase(),
            format!("{:?} {:.0}°", d.thumb, f.thumb_opposition_deg).to_lowercase(),
            d.vf1.to_string(),
            d.vf2.to_string(),
            contacts_summary(f),
        );
    }
    let list = |l: &[(String, usize)]| {
        l.iter()
            .map(|(k, n)| format!("{k}: {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("Cutkosky types reached: {}", list(&cutkosky));
    println!("Kamakura types reached: {}", list(&kamakura));
}

/// "palm thumb s-p index --t …": each digit's phalanges, p pad, t tip, s side, b back.
fn contacts_summary(f: &myogrip_taxonomy::GraspFeatures) -> String {
    use myogrip_taxonomy::features::{Digit, Region};
    let mut out = vec![if f.palm { "palm" } else { "no-palm" }.to_string()];
    for d in Digit::ALL {
        let marks: String = f.phalanges[d.index()]
            .iter()
            .map(|r| match r {
                None => '-',
                Some(Region::Pad) => 'p',
                Some(Region::Tip) => 't',
                Some(Region::Side) => 's',
                Some(Region::Back) => 'b',
            })
            .collect();
        out.push(format!("{}:{marks}", d.number()));
    }
    out.join(" ")
}

fn choose<'a>(set: &'a ObjectSet, args: &EvalArgs) -> anyhow::Result<Vec<&'a ObjectSpec>> {
    if args.all_objects {
        return Ok(set.iter().collect());
    }
    if args.object.is_empty() {
        return Ok(set.training()?.to_vec());
    }
    set.select(&args.object)
}

fn print_table(results: &[ObjectResult]) {
    println!(
        "{:<10} {:>7} {:>9} {:>8} {:>13} {:>10}",
        "object", "lifted", "released", "success", "max height m", "positions"
    );
    for r in results {
        println!(
            "{:<10} {:>7} {:>9} {:>8} {:>13.3} {:>6}/{:<3}",
            r.name,
            r.lifted,
            r.released,
            r.success,
            r.max_height_m,
            r.positions_succeeded,
            r.positions_tried
        );
    }
    let ok = results.iter().filter(|r| r.success).count();
    println!("{ok} of {} objects picked up and released", results.len());
}

#[cfg(test)]
mod tests {
    use super::trained_on;
    use serde_json::json;

    #[test]
    fn a_summary_names_the_training_dataset_only_for_its_own_model_and_recording() {
        let emg = "synthetic participant E (EMG seed 1)";
        let summary = json!({"emg": emg, "dataset": 1, "model_crc32c": "2bedb7a5"});
        assert_eq!(trained_on(&summary, "2bedb7a5", emg), Some(1));
        // Another model in the same directory, another recording: no claim.
        assert_eq!(trained_on(&summary, "3c0802ea", emg), None);
        let other = "synthetic participant E (EMG seed 2)";
        assert_eq!(trained_on(&summary, "2bedb7a5", other), None);
        // Not a summary of ours.
        assert_eq!(trained_on(&json!({"emg": emg}), "2bedb7a5", emg), None);
        let bad = json!({"emg": emg, "dataset": 300, "model_crc32c": "2bedb7a5"});
        assert_eq!(trained_on(&bad, "2bedb7a5", emg), None);
    }
}
