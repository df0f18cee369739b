//! `myogrip reproduce table4`: paper Table 4, the evolved controller (agent C-1) against the
//! conventional method (a grasp/open classifier driving a 2-DOF hand, [`crate::conventional`])
//! on the 24 objects, each at many positions, with the same EMG (participant C's dataset 2,
//! sequence 2: C-1's held-out data) and the same success rule.
//!
//! The agent is an ordinary `myogrip train` run in `DIR/agents/C-1/` (skipped when finished,
//! resumed from its checkpoint otherwise), or a given model file. An object counts as
//! grasped when any of its positions succeeds (the paper's rule); the table also gives the
//! fraction of positions.
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, anyhow, ensure};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use myogrip_shared::model::Model;
use myogrip_world::agent::QuantizedAgent;
use myogrip_world::emg_data::source::EmgSource;
use myogrip_world::emg_data::{Dataset, EmgInputs, Participant, heldout_inputs};
use myogrip_world::episode::Outcome;
use myogrip_world::grasp::{GraspFeatures, GraspReport};
use myogrip_world::physics::WorldConfig;
use myogrip_world::physics::objects::{self, ObjectSpec};

use super::config::{AgentId, Config, StartFile};
use super::table3::Ending;
use super::training::{Trained, train_agent};
use crate::cluster::{self, Cluster};
use crate::conventional::classifier::Training;
use crate::conventional::{self, ClassifierReport};
use crate::evaluate::{
    Judged, MakeController, ObjectResult, Recording, grasp_pickup, recorded_pickup, summarise,
};
use crate::run::outputs::{StartModel, crc32c_text};
use crate::run::{MODEL_FILE, Scale, spread, write_atomic};
use myogrip_replay::{PageData, StillOptions, page, still};

pub const JSON_FILE: &str = "table4.json";
pub const MARKDOWN_FILE: &str = "table4.md";
/// The classifier's weights and its accuracy, beside the agent.
pub const CLASSIFIER_FILE: &str = "conventional/classifier.json";

/// Paper §3.4.2: agent C-1; the classifier is trained on C's dataset 2, and both fly
/// sequence 2 of dataset 2.
pub const AGENT: AgentId = AgentId {
    participant: Participant::C,
    dataset: 1,
};
pub const CLASSIFIER_DATASET: Dataset = Dataset::Two;

/// Positions per object: the paper's 100, and a fifth of it at the quick scale (an object
/// still counts as grasped if any succeeds; the fraction of positions is coarser).
pub fn positions(scale: Scale) -> u32 {
    match scale {
        Scale::Quick => 20,
        Scale::Paper => 100,
    }
}

/// What to reproduce: `agent` trains C-1 (its participants and datasets are ignored) unless
/// `model` names a trained agent.
#[derive(Clone, Debug)]
pub struct Table4Config {
    pub agent: Config,
    pub model: Option<StartFile>,
    /// Positions per object (`None`: [`positions`] of the scale).
    pub positions: Option<u32>,
    /// Objects to try, by name (empty: all of the built-in file).
    pub objects: Vec<String>,
    pub classifier: Training,
    /// Draw one grasp of every taxonomy type the proposed method reached (headless
    /// Chromium; `DIR/grasps/`).
    pub pictures: bool,
}

/// The step whose still shows a grasp: the middle of the hold in the air (551–650).
pub const PICTURE_STEP: u32 = 600;
/// Where the grasp pictures go, in the output directory.
pub const PICTURES_DIR: &str = "grasps";
/// Paper §4.3: the types its agents matched.
pub const PAPER_CUTKOSKY: &str = "8 of 16";
pub const PAPER_KAMAKURA: &str = "4 of 14";

/// `table4.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Table4 {
    pub scale: Scale,
    pub wall_s: f64,
    pub positions: u32,
    /// The agent flown as the proposed method.
    pub agent_model: StartModel,
    /// The trained agent C-1 started at (`--start`), if it was trained here.
    pub start_model: Option<StartModel>,
    pub commands: Vec<String>,
    pub classifier: ClassifierReport,
    pub methods: Methods,
}

#[derive(Clone, Debug, Serialize)]
pub struct Methods {
    pub proposed: MethodResult,
    pub conventional: MethodResult,
}

#[derive(Clone, Debug, Serialize)]
pub struct MethodResult {
    /// Objects with at least one position that succeeded.
    pub grasped: usize,
    /// Median over objects of the fraction of positions that succeeded.
    pub median_position_fraction: f64,
    pub objects: Vec<ObjectRow>,
    /// The taxonomy types of its successful grasps (docs/taxonomy.md).
    pub taxonomy: Taxonomy,
}

/// The types one method's successful grasps reached, per taxonomy, most frequent first.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Taxonomy {
    /// Successful episodes with a classified grasp.
    pub grasps: usize,
    pub cutkosky: Vec<TypeCount>,
    pub kamakura: Vec<TypeCount>,
    pub feix: Vec<TypeCount>,
}

#[derive(Clone, Debug, Serialize)]
pub struct TypeCount {
    /// The type's number (Cutkosky, Feix) or abbreviation (Kamakura).
    pub code: String,
    pub name: String,
    pub grasps: usize,
    /// The first episode of this type, `OBJECT-POSITION`.
    pub example: String,
    /// Its still at [`PICTURE_STEP`], relative to the output directory, when drawn.
    pub picture: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ObjectRow {
    pub name: String,
    pub positions_tried: u32,
    pub positions_succeeded: u32,
    pub positions_succeeded_paper_rule: u32,
    /// Positions where the object was held off the floor through the hold (lifted).
    pub positions_lifted: u32,
    /// Any position succeeded (paper Table 4's ✓).
    pub grasped: bool,
}

/// Trains C-1 if needed, trains the classifier, flies both and writes the table. Under
/// several ranks every rank calls this with the same arguments: C-1's generations and
/// both methods' episodes are spread over them, and rank 0 writes the files (the others
/// return [`Ending::OtherRank`]).
pub fn run(
    config: &Table4Config,
    stop: Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Ending> {
    let wall = Instant::now();
    let scale = config.agent.scale;
    let positions = config.positions.unwrap_or(positions(scale));
    ensure!(positions > 0, "--positions 0: try at least one position");
    let set = objects::builtin();
    let chosen = match config.objects.is_empty() {
        true => set.iter().collect(),
        false => set.select(&config.objects)?,
    };
    let out = &config.agent.out;
    let still_options = StillOptions::default();
    let leader = cluster.rank() == 0;
    if config.pictures && leader {
        // Before any training: a missing browser should not cost a run.
        ensure!(
            still_options.chromium.is_file(),
            "{} not found: the grasp pictures need Debian's Chromium (`apt-get install \
             chromium`, which `cargo xtask setup` does), or pass --no-pictures",
            still_options.chromium.display()
        );
    }
    let (model_name, bytes) = match &config.model {
        Some(file) => (file.name.clone(), file.bytes.clone()),
        None => {
            let trained = match leader {
                true => {
                    let trained = train_c1(config, &stop, cluster);
                    spread::end(cluster)?;
                    Some(trained?)
                }
                false => {
                    spread::serve(cluster, config.agent.threads)?;
                    None
                }
            };
            let Some(agent) = cluster::broadcast(cluster, trained.as_ref())? else {
                return Ok(Ending::Interrupted {
                    agent: AGENT.label(),
                });
            };
            agent
        }
    };
    let model =
        Model::decode(&bytes).map_err(|e| anyhow!("{model_name}: not a valid model file: {e}"))?;
    let rec = EmgSource::synthetic(AGENT.participant, config.agent.emg_seed).load()?;
    let trained_on = Dataset::from_number(AGENT.dataset)?;
    let inputs = heldout_inputs(&model, &rec, trained_on)?;
    let (method, classifier) = conventional::train(
        &rec,
        &model.features,
        CLASSIFIER_DATASET,
        model.time_base,
        model.control_period_us,
        &config.classifier,
    )?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.agent.threads)
        .build()?;
    let cfg = WorldConfig::default();
    let agent = QuantizedAgent::from_model(&model);
    let flight = Flight {
        pool: &pool,
        inputs: &inputs,
        cfg: &cfg,
        objects: &chosen,
        positions,
    };
    let proposed = flight.fly("proposed (agent C-1)", &agent, cluster)?;
    let conventional = flight.fly("conventional (2-DOF hand)", &method, cluster)?;
    let (Some(mut proposed), Some(conventional)) = (proposed, conventional) else {
        return Ok(Ending::OtherRank);
    };
    std::fs::create_dir_all(out.join("conventional"))
        .with_context(|| format!("creating {}", out.display()))?;
    let saved = serde_json::json!({ "report": &classifier, "method": &method });
    write_atomic(
        &out.join(CLASSIFIER_FILE),
        (serde_json::to_string_pretty(&saved)? + "\n").as_bytes(),
    )?;
    eprintln!(
        "conventional: classifier {:.1} % right on dataset {} ({:.1} % on its training data)",
        100.0 * classifier.held_out_accuracy,
        classifier.held_out_dataset,
        100.0 * classifier.training_accuracy
    );
    if config.pictures {
        flight.draw(&agent, &mut proposed.taxonomy, out, &still_options)?;
    }
    let mut table = Table4 {
        scale,
        wall_s: 0.0,
        positions,
        agent_model: StartModel {
            file: model_name,
            crc32c: crc32c_text(&bytes),
        },
        start_model: match &config.model {
            Some(_) => None,
            None => config.agent.start.as_ref().map(|f| StartModel {
                file: f.name.clone(),
                crc32c: crc32c_text(&f.bytes),
            }),
        },
        commands: commands(config),
        classifier,
        methods: Methods {
            proposed,
            conventional,
        },
    };
    table.wall_s = wall.elapsed().as_secs_f64();
    let json = serde_json::to_string_pretty(&table)? + "\n";
    write_atomic(&out.join(JSON_FILE), json.as_bytes())?;
    write_atomic(&out.join(MARKDOWN_FILE), markdown(&table).as_bytes())?;
    Ok(Ending::Written)
}

/// Trains C-1 in `DIR/agents/C-1/` unless finished, its generations spread over
/// `cluster`: the model's name (relative to DIR) and bytes, `None` after Ctrl-C.
fn train_c1(
    config: &Table4Config,
    stop: &Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Option<(String, Vec<u8>)>> {
    let started = Instant::now();
    let Some(how) = train_agent(&config.agent, AGENT, stop, cluster)? else {
        return Ok(None);
    };
    let rel = AGENT.dir().join(MODEL_FILE);
    let path = config.agent.out.join(&rel);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    eprintln!(
        "agent {}: {}",
        AGENT.label(),
        match how {
            Trained::Before => "already trained (skipped)".to_string(),
            _ => format!("trained in {:.0} s", started.elapsed().as_secs_f64()),
        }
    );
    Ok(Some((rel.to_string_lossy().replace('\\', "/"), bytes)))
}

/// The episodes both methods fly: the same EMG, world, objects and positions.
struct Flight<'a> {
    pool: &'a rayon::ThreadPool,
    inputs: &'a EmgInputs,
    cfg: &'a WorldConfig,
    objects: &'a [&'a ObjectSpec],
    positions: u32,
}

impl Flight<'_> {
    /// Flies `maker` at every object and position, the episodes spread over `cluster`'s
    /// ranks in contiguous blocks; the result on rank 0, `None` elsewhere.
    fn fly<M: MakeController>(
        &self,
        label: &str,
        maker: &M,
        cluster: &dyn Cluster,
    ) -> anyhow::Result<Option<MethodResult>> {
        let started = Instant::now();
        let per = self.positions as usize;
        let tasks = self.objects.len() * per;
        let mine: Vec<usize> = cluster::block(tasks, cluster.rank(), cluster.size()).collect();
        let flown = self.pool.install(|| {
            mine.par_iter()
                .map(|&t| {
                    let (object, position) = (t / per, (t % per) as u32);
                    let p =
                        grasp_pickup(maker, self.inputs, self.cfg, self.objects[object], position)?;
                    Ok(Flown {
                        object,
                        position,
                        outcome: p.outcome,
                        features: p.grasp.map(|g| g.features),
                    })
                })
                .collect::<anyhow::Result<Vec<Flown>>>()
        });
        let blocks = cluster::gather(cluster, flown)?;
        if cluster.rank() != 0 {
            return Ok(None);
        }
        let episodes: Vec<Verdict> = blocks
            .into_iter()
            .flatten()
            .map(|f| Verdict {
                object: self.objects[f.object].name.clone(),
                position: f.position,
                outcome: f.outcome,
                grasp: f.features.map(GraspReport::of),
            })
            .collect();
        let results = summarise(&episodes);
        let mut result = method_result(&results);
        result.taxonomy = taxonomy(&episodes);
        eprintln!(
            "{label}: {} of {} objects grasped, median {:.0} % of positions, in {:.0} s",
            result.grasped,
            results.len(),
            100.0 * result.median_position_fraction,
            started.elapsed().as_secs_f64()
        );
        Ok(Some(result))
    }

    /// Re-flies the example episode of every Cutkosky and Kamakura type with its poses
    /// (the same episode, bit for bit) and draws it at [`PICTURE_STEP`].
    fn draw<M: MakeController>(
        &self,
        maker: &M,
        taxonomy: &mut Taxonomy,
        out: &Path,
        opts: &StillOptions,
    ) -> anyhow::Result<()> {
        let dir = out.join(PICTURES_DIR);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let started = Instant::now();
        let mut drawn: Vec<String> = Vec::new();
        for t in taxonomy.cutkosky.iter_mut().chain(&mut taxonomy.kamakura) {
            let (name, position) = t
                .example
                .rsplit_once('-')
                .context("internal: an example is OBJECT-POSITION")?;
            let object = self
                .objects
                .iter()
                .find(|o| o.name == name)
                .context("internal: the example's object was flown")?;
            let rel = format!("{PICTURES_DIR}/{}.png", t.example);
            // A Cutkosky and a Kamakura type often share their example episode.
            if !drawn.contains(&t.example) {
                let what = Recording {
                    grasp: false,
                    poses: true,
                };
                let (pickup, poses) = recorded_pickup(
                    maker,
                    self.inputs,
                    self.cfg,
                    object,
                    position.parse()?,
                    what,
                )?;
                let poses = poses.context("internal: poses were asked for")?;
                let page_path = dir.join(format!("{}.html", t.example));
                page::write(
                    &page_path,
                    &PageData::new(&t.example, &pickup.trace, &poses)?,
                )?;
                still(&page_path, PICTURE_STEP, &out.join(&rel), opts)?;
                drawn.push(t.example.clone());
            }
            t.picture = Some(rel);
        }
        eprintln!(
            "grasp pictures: {} drawn in {:.0} s ({})",
            drawn.len(),
            started.elapsed().as_secs_f64(),
            dir.display()
        );
        Ok(())
    }
}

/// One pickup as it comes back from the rank that flew it: its verdict and the hold's
/// features (rank 0 classifies them: the rules are pure functions of the features).
#[derive(Serialize, Deserialize)]
struct Flown {
    /// Index into the flight's objects.
    object: usize,
    position: u32,
    outcome: Outcome,
    features: Option<GraspFeatures>,
}

/// A flown pickup on rank 0.
struct Verdict {
    object: String,
    position: u32,
    outcome: Outcome,
    grasp: Option<GraspReport>,
}

impl Judged for Verdict {
    fn object(&self) -> &str {
        &self.object
    }
    fn position(&self) -> u32 {
        self.position
    }
    fn outcome(&self) -> &Outcome {
        &self.outcome
    }
    fn grasp(&self) -> Option<&GraspReport> {
        self.grasp.as_ref()
    }
}

/// Counts the classified grasps of the successful episodes, per taxonomy.
fn taxonomy<E: Judged>(episodes: &[E]) -> Taxonomy {
    let mut t = Taxonomy::default();
    let add = |list: &mut Vec<TypeCount>, code: String, name: &str, example: &str| match list
        .iter_mut()
        .find(|c| c.code == code)
    {
        Some(c) => c.grasps += 1,
        None => list.push(TypeCount {
            code,
            name: name.to_string(),
            grasps: 1,
            example: example.to_string(),
            picture: None,
        }),
    };
    for e in episodes.iter().filter(|e| e.outcome().success) {
        let Some(c) = e.grasp().and_then(|g| g.classification.as_ref()) else {
            continue;
        };
        let example = format!("{}-{}", e.object(), e.position());
        t.grasps += 1;
        if let Some(l) = &c.cutkosky {
            add(&mut t.cutkosky, l.code.clone(), l.name, &example);
        }
        add(
            &mut t.kamakura,
            c.kamakura.code.clone(),
            c.kamakura.name,
            &example,
        );
        add(&mut t.feix, c.feix.code.clone(), c.feix.name, &example);
    }
    for list in [&mut t.cutkosky, &mut t.kamakura, &mut t.feix] {
        // Most frequent first; the stable sort keeps first-seen order among equals.
        list.sort_by_key(|c| std::cmp::Reverse(c.grasps));
    }
    t
}

fn method_result(results: &[ObjectResult]) -> MethodResult {
    let objects: Vec<ObjectRow> = results
        .iter()
        .map(|r| ObjectRow {
            name: r.name.clone(),
            positions_tried: r.positions_tried,
            positions_succeeded: r.positions_succeeded,
            positions_succeeded_paper_rule: r.positions_succeeded_paper_rule,
            positions_lifted: r.positions_lifted,
            grasped: r.success,
        })
        .collect();
    let fractions: Vec<f64> = objects
        .iter()
        .map(|o| f64::from(o.positions_succeeded) / f64::from(o.positions_tried.max(1)))
        .collect();
    MethodResult {
        grasped: objects.iter().filter(|o| o.grasped).count(),
        median_position_fraction: median(&fractions),
        objects,
        taxonomy: Taxonomy::default(),
    }
}

/// The median (the mean of the middle two for an even count; 0 for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The invocation, then the `myogrip train` that builds C-1 alone (when trained here).
fn commands(config: &Table4Config) -> Vec<String> {
    let mut commands = vec![config.agent.command_line.clone()];
    if config.model.is_none() {
        commands.push(config.agent.agent_commands(AGENT)[0].clone());
    }
    commands
}

/// Paper Table 4 by object group: (group, objects, proposed, conventional).
const PAPER_GROUPS: [(&str, &str, u32, u32); 3] = [
    ("cuboids and cubes", "Cub", 13, 11),
    ("spheres", "Sphere", 3, 0),
    ("capsules", "Capsule", 8, 2),
];

/// `table4.md`: the table for people, beside the paper's counts.
pub fn markdown(t: &Table4) -> String {
    use std::fmt::Write as _;
    let mut md = String::new();
    let (p, c) = (&t.methods.proposed, &t.methods.conventional);
    let _ = writeln!(md, "# Table 4 reproduced ({} scale)\n", t.scale.name());
    let _ = writeln!(
        md,
        "Positions picked up and released of {} per object (an object is grasped, ✓, when any \
         succeeds), on participant C's dataset 2, sequence 2. Proposed: agent `{}` (CRC-32C \
         {}). Conventional: a 2-DOF hand with a fixed finger shape driven by a grasp/open \
         classifier trained on dataset {} ({:.1} % right on dataset {}).\n",
        t.positions,
        t.agent_model.file,
        t.agent_model.crc32c,
        t.classifier.trained_on_dataset,
        100.0 * t.classifier.held_out_accuracy,
        t.classifier.held_out_dataset,
    );
    let _ = writeln!(
        md,
        "| object | proposed | proposed lifted | conventional | conventional lifted |\n\
         | --- | --- | --- | --- | --- |"
    );
    for (a, b) in p.objects.iter().zip(&c.objects) {
        let cell = |o: &ObjectRow| {
            let tick = if o.grasped { " ✓" } else { "" };
            format!("{}/{}{tick}", o.positions_succeeded, o.positions_tried)
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            a.name,
            cell(a),
            a.positions_lifted,
            cell(b),
            b.positions_lifted
        );
    }
    let n = p.objects.len();
    let _ = writeln!(
        md,
        "\n| | proposed | conventional |\n| --- | --- | --- |\n\
         | objects grasped | {}/{n} | {}/{n} |\n\
         | median fraction of positions | {:.0} % | {:.0} % |\n\
         | paper, objects grasped | 24/24 | 13/24 |\n",
        p.grasped,
        c.grasped,
        100.0 * p.median_position_fraction,
        100.0 * c.median_position_fraction
    );
    let _ = writeln!(
        md,
        "By group (ours / the paper's):\n\n| group | proposed | conventional |\n| --- | --- | --- |"
    );
    for (group, prefix, paper_p, paper_c) in PAPER_GROUPS {
        let count = |m: &MethodResult| {
            let mine: Vec<&ObjectRow> = m
                .objects
                .iter()
                .filter(|o| o.name.starts_with(prefix))
                .collect();
            let ok = mine.iter().filter(|o| o.grasped).count();
            (ok, mine.len())
        };
        let ((po, pn), (co, cn)) = (count(p), count(c));
        if pn > 0 {
            let _ = writeln!(
                md,
                "| {group} | {po}/{pn} / {paper_p} | {co}/{cn} / {paper_c} |"
            );
        }
    }
    let _ = writeln!(
        md,
        "\nGrasp taxonomies (docs/taxonomy.md) of the successful episodes: types reached, \
         proposed / conventional (the paper's agent: Cutkosky {PAPER_CUTKOSKY}, Kamakura \
         {PAPER_KAMAKURA}).\n\n| taxonomy | proposed | conventional | paper |\n| --- | --- | --- | --- |\n\
         | Cutkosky (16) | {} | {} | {PAPER_CUTKOSKY} |\n| Kamakura (14) | {} | {} | {PAPER_KAMAKURA} |\n\
         | Feix (33) | {} | {} | — |\n",
        p.taxonomy.cutkosky.len(),
        c.taxonomy.cutkosky.len(),
        p.taxonomy.kamakura.len(),
        c.taxonomy.kamakura.len(),
        p.taxonomy.feix.len(),
        c.taxonomy.feix.len(),
    );
    for (label, proposed, conventional) in [
        ("Cutkosky", &p.taxonomy.cutkosky, &c.taxonomy.cutkosky),
        ("Kamakura", &p.taxonomy.kamakura, &c.taxonomy.kamakura),
    ] {
        let _ = writeln!(
            md,
            "| {label} type | proposed grasps | conventional grasps | example (proposed) |\n\
             | --- | --- | --- | --- |"
        );
        let mut codes: Vec<(&str, &str)> = Vec::new();
        for t in proposed.iter().chain(conventional) {
            if !codes.iter().any(|(c, _)| *c == t.code) {
                codes.push((&t.code, &t.name));
            }
        }
        for (code, name) in codes {
            let count = |l: &[TypeCount]| l.iter().find(|t| t.code == code).map_or(0, |t| t.grasps);
            let example = proposed
                .iter()
                .find(|t| t.code == code)
                .map_or(String::new(), |t| match &t.picture {
                    Some(png) => format!("![{}]({png}) {}", t.example, t.example),
                    None => t.example.clone(),
                });
            let _ = writeln!(
                md,
                "| {code} {name} | {} | {} | {example} |",
                count(proposed),
                count(conventional)
            );
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "Produced ({MARKDOWN_FILE}, {JSON_FILE}) by:\n\n```sh\n{}\n```",
        t.commands.join("\n")
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_takes_the_middle() {
        assert_eq!(median(&[]), 0.0);
        assert_eq!(median(&[0.3, 0.1, 0.2]), 0.2);
        assert_eq!(median(&[0.4, 0.1, 0.2, 1.0]), 0.30000000000000004);
    }

    #[test]
    fn the_paper_groups_cover_the_24_objects() {
        let set = objects::builtin();
        let covered: usize = PAPER_GROUPS
            .iter()
            .map(|(_, prefix, ..)| set.iter().filter(|o| o.name.starts_with(prefix)).count())
            .sum();
        assert_eq!(covered, 24);
        let total: u32 = PAPER_GROUPS.iter().map(|g| g.3).sum();
        assert_eq!(total, 13, "the paper's conventional count");
    }
}
