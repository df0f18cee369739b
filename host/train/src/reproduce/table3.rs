//! `myogrip reproduce table3`: paper Table 3 (every participant × dataset agent picks up
//! and releases Cuboid0 and Sphere2) with Fig. 4 and its Wilcoxon test.
//!
//! Each agent is an ordinary `myogrip train` run in `DIR/agents/<P>-<D>/`, trained with
//! [`Settings::recipe`](crate::run::Settings::recipe), so a rerun skips finished agents and resumes the others from
//! their checkpoints, and any agent can be inspected with `myogrip eval` alone.
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, anyhow, bail};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::Model;
use myogrip_world::agent::QuantizedAgent;
use myogrip_world::emg_data::Dataset;
use myogrip_world::emg_data::heldout_inputs;
use myogrip_world::emg_data::source::EmgSource;
use myogrip_world::episode::fitness::theta_sum_deg;
use myogrip_world::physics::{WorldConfig, objects};
use myogrip_world::world::Sensors;
use serde::{Deserialize, Serialize};

use super::config::{AgentId, Config, Overrides, POSITIONS};
use super::training::{Trained, train_agent};
use super::{figure, report, wilcoxon};
use crate::cluster::{self, Cluster};
use crate::evaluate::{Pickup, pickups, summarise};
use crate::run::outputs::{StartModel, crc32c_text};
use crate::run::{MODEL_FILE, Scale, spread, write_atomic};

/// An agent succeeds on an object with at least this many positions (our rule).
pub const SUCCESS_MIN_POSITIONS: u32 = 8;
/// The paired steps of the Wilcoxon test: the hand closed (end of grasp) and at the end.
pub const WILCOXON_STEPS: (u32, u32) = (750, 1200);
pub const JSON_FILE: &str = "table3.json";
pub const MARKDOWN_FILE: &str = "table3.md";
/// How an invocation ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Every agent trained and evaluated; the files are written.
    Written,
    /// Ctrl-C during this agent's training: its checkpoint is on disk.
    Interrupted { agent: String },
    /// A rank other than 0 did its share; rank 0 writes the files.
    OtherRank,
}

/// `table3.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Table3 {
    pub scale: Scale,
    pub wall_s: f64,
    pub settings_overrides: Overrides,
    /// The trained agent every agent started at (`--start`), or none (the paper's start).
    pub start_model: Option<StartModel>,
    /// The invocation, then per agent the equivalent `myogrip train` and `myogrip eval`.
    pub commands: Vec<String>,
    pub agents: Vec<AgentResult>,
    pub wilcoxon: BTreeMap<String, WilcoxonRow>,
}

#[derive(Clone, Debug, Serialize)]
pub struct AgentResult {
    pub participant: String,
    pub dataset: u8,
    /// Relative to the output directory.
    pub model: String,
    pub objects: Vec<ObjectRow>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ObjectRow {
    pub name: String,
    pub positions_tried: u32,
    pub positions_succeeded: u32,
    pub positions_succeeded_paper_rule: u32,
    /// At least [`SUCCESS_MIN_POSITIONS`] positions by our rule.
    pub success: bool,
    /// Position 0's joint angles, steps 1.. (for Fig. 4; not in the JSON).
    #[serde(skip)]
    pub angles: Vec<[f32; JOINT_COUNT]>,
    /// Position 0's θsum at [`WILCOXON_STEPS`].
    #[serde(skip)]
    pub theta_sums: (f64, f64),
}

#[derive(Clone, Debug, Serialize)]
pub struct WilcoxonRow {
    pub n: usize,
    pub statistic: f64,
    pub p: f64,
    pub variant: &'static str,
    pub theta_sum_750_mean: f64,
    pub theta_sum_1200_mean: f64,
}

/// Trains what is missing, evaluates every agent and writes the table, report and figures.
/// Under several ranks every rank calls this with the same arguments; rank 0 writes the
/// files, the others return [`Ending::OtherRank`].
pub fn run(
    config: &Config,
    stop: Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Ending> {
    let wall = Instant::now();
    if config.participants.is_empty() || config.datasets.is_empty() {
        bail!("no agents: give at least one participant and one dataset");
    }
    if let Some(d) = config.datasets.iter().find(|d| !(1..=2).contains(*d)) {
        bail!("dataset {d}: the datasets are 1 and 2");
    }
    if config.overrides.population.is_some_and(|p| p < 2) {
        bail!("--population: CMA-ES needs at least 2");
    }
    let agents = config.agents();
    let mine = train_and_evaluate_share(config, &agents, &stop, cluster);
    let shares = cluster::gather(cluster, mine)?;
    if cluster.rank() != 0 {
        return Ok(Ending::OtherRank);
    }
    let mut results: Vec<Option<AgentResult>> = vec![None; agents.len()];
    for share in shares {
        match share {
            Share::Interrupted { agent } => return Ok(Ending::Interrupted { agent }),
            Share::Agents(list) => {
                for (i, wire) in list {
                    results[i] = Some(wire.into());
                }
            }
        }
    }
    let results: Vec<AgentResult> = results
        .into_iter()
        .collect::<Option<_>>()
        .context("internal: an agent was assigned to no rank")?;
    let mut table = Table3 {
        scale: config.scale,
        wall_s: 0.0,
        settings_overrides: config.overrides,
        start_model: config.start.as_ref().map(|f| StartModel {
            file: f.name.clone(),
            crc32c: crc32c_text(&f.bytes),
        }),
        commands: std::iter::once(config.command_line.clone())
            .chain(agents.iter().flat_map(|&id| config.agent_commands(id)))
            .collect(),
        wilcoxon: wilcoxon_rows(&results),
        agents: results,
    };
    write_figures(&config.out, &table.agents)?;
    table.wall_s = wall.elapsed().as_secs_f64();
    let json = serde_json::to_string_pretty(&table)? + "\n";
    write_atomic(&config.out.join(JSON_FILE), json.as_bytes())?;
    write_atomic(
        &config.out.join(MARKDOWN_FILE),
        report::markdown(&table).as_bytes(),
    )?;
    Ok(Ending::Written)
}

/// What one rank of a reproduction returns: its agents' results by agent index, or the
/// agent that Ctrl-C stopped.
#[derive(Debug, Serialize, Deserialize)]
enum Share {
    Agents(Vec<(usize, AgentWire)>),
    Interrupted { agent: String },
}

/// Trains and evaluates this rank's share of the agents (docs/cluster.md): the ranks form
/// G = min(ranks, agents) groups, rank r in group r mod G, and group g takes agents g,
/// g + G, …; its first rank runs each agent's CMA-ES and evaluation, the others of the
/// group compute their share of every generation. With no more ranks than agents every
/// group is one rank with its own threads.
fn train_and_evaluate_share(
    config: &Config,
    agents: &[AgentId],
    stop: &Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Share> {
    let groups = cluster.size().min(agents.len()).max(1);
    let group = cluster.split(cluster.rank() % groups)?;
    if group.rank() != 0 {
        spread::serve(&*group, config.threads)?;
        return Ok(Share::Agents(Vec::new()));
    }
    let share = lead_group(
        config,
        agents,
        stop,
        cluster.rank() % groups,
        groups,
        &*group,
    );
    spread::end(&*group)?;
    share
}

/// The agents of group `g` of `groups`, trained over `group` and evaluated here.
fn lead_group(
    config: &Config,
    agents: &[AgentId],
    stop: &Arc<AtomicBool>,
    g: usize,
    groups: usize,
    group: &dyn Cluster,
) -> anyhow::Result<Share> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()?;
    let mine: Vec<usize> = (g..agents.len()).step_by(groups).collect();
    let mut trained_s = Vec::new();
    let mut results = Vec::new();
    for (k, &i) in mine.iter().enumerate() {
        let id = agents[i];
        let started = Instant::now();
        let Some(how) = train_agent(config, id, stop, group)? else {
            return Ok(Share::Interrupted { agent: id.label() });
        };
        let result = pool.install(|| evaluate(config, id))?;
        if !matches!(how, Trained::Before) {
            trained_s.push(started.elapsed().as_secs_f64());
        }
        let left = mine[k + 1..]
            .iter()
            .filter(|&&j| !config.out.join(agents[j].dir()).join(MODEL_FILE).exists())
            .count();
        let mut progress = format!("agent {} ({}/{})", id.label(), i + 1, agents.len());
        if groups > 1 || group.size() > 1 {
            progress += &format!(" on group {g} of {} rank(s)", group.size());
        }
        eprintln!(
            "{progress}: {}",
            progress_line(&how, &result, &trained_s, left)
        );
        results.push((i, AgentWire::from(result)));
    }
    Ok(Share::Agents(results))
}

/// [`AgentResult`] as it travels between ranks: with what the JSON leaves out.
#[derive(Debug, Serialize, Deserialize)]
struct AgentWire {
    participant: String,
    dataset: u8,
    model: String,
    objects: Vec<ObjectWire>,
}

#[derive(Debug, Serialize, Deserialize)]
struct ObjectWire {
    name: String,
    positions_tried: u32,
    positions_succeeded: u32,
    positions_succeeded_paper_rule: u32,
    success: bool,
    angles: Vec<[f32; JOINT_COUNT]>,
    theta_sums: (f64, f64),
}

impl From<AgentResult> for AgentWire {
    fn from(a: AgentResult) -> AgentWire {
        AgentWire {
            participant: a.participant,
            dataset: a.dataset,
            model: a.model,
            objects: a
                .objects
                .into_iter()
                .map(|o| ObjectWire {
                    name: o.name,
                    positions_tried: o.positions_tried,
                    positions_succeeded: o.positions_succeeded,
                    positions_succeeded_paper_rule: o.positions_succeeded_paper_rule,
                    success: o.success,
                    angles: o.angles,
                    theta_sums: o.theta_sums,
                })
                .collect(),
        }
    }
}

impl From<AgentWire> for AgentResult {
    fn from(a: AgentWire) -> AgentResult {
        AgentResult {
            participant: a.participant,
            dataset: a.dataset,
            model: a.model,
            objects: a
                .objects
                .into_iter()
                .map(|o| ObjectRow {
                    name: o.name,
                    positions_tried: o.positions_tried,
                    positions_succeeded: o.positions_succeeded,
                    positions_succeeded_paper_rule: o.positions_succeeded_paper_rule,
                    success: o.success,
                    angles: o.angles,
                    theta_sums: o.theta_sums,
                })
                .collect(),
        }
    }
}

/// The agent's pickups of the training objects on the other dataset's sequence 2.
fn evaluate(config: &Config, id: AgentId) -> anyhow::Result<AgentResult> {
    let model_rel = id.dir().join(MODEL_FILE);
    let path = config.out.join(&model_rel);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let model = Model::decode(&bytes)
        .map_err(|e| anyhow!("{}: not a valid model file: {e}", path.display()))?;
    let rec = EmgSource::synthetic(id.participant, config.emg_seed).load()?;
    let inputs = heldout_inputs(&model, &rec, Dataset::from_number(id.dataset)?)?;
    let set = objects::builtin();
    let training = set.training()?;
    let controller = QuantizedAgent::from_model(&model);
    let cfg = WorldConfig::default();
    let episodes = pickups(&controller, &inputs, &cfg, &training, POSITIONS)?;
    let objects = summarise(&episodes)
        .into_iter()
        .map(|r| {
            let first = episodes
                .iter()
                .find(|e| e.object == r.name && e.position == 0)
                .context("internal: position 0 was tried")?;
            let theta = |step| sensors_at(first, step).map(theta_sum_deg);
            Ok(ObjectRow {
                success: r.positions_succeeded >= SUCCESS_MIN_POSITIONS,
                positions_tried: r.positions_tried,
                positions_succeeded: r.positions_succeeded,
                positions_succeeded_paper_rule: r.positions_succeeded_paper_rule,
                angles: first
                    .trace
                    .steps
                    .iter()
                    .map(|s| s.sensors.joint_angles_deg)
                    .collect(),
                theta_sums: (theta(WILCOXON_STEPS.0)?, theta(WILCOXON_STEPS.1)?),
                name: r.name,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(AgentResult {
        participant: id.participant.letter().to_string(),
        dataset: id.dataset,
        model: model_rel.to_string_lossy().replace('\\', "/"),
        objects,
    })
}

fn sensors_at(p: &Pickup, step: u32) -> anyhow::Result<&Sensors> {
    p.trace
        .steps
        .iter()
        .find(|r| r.step == step)
        .map(|r| &r.sensors)
        .with_context(|| format!("{}'s episode ends before step {step}", p.object))
}

/// Per object, across agents: θsum at step 750 against step 1200.
fn wilcoxon_rows(agents: &[AgentResult]) -> BTreeMap<String, WilcoxonRow> {
    let mut pairs: BTreeMap<String, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for o in agents.iter().flat_map(|a| &a.objects) {
        let (x, y) = pairs.entry(o.name.clone()).or_default();
        x.push(o.theta_sums.0);
        y.push(o.theta_sums.1);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    pairs
        .into_iter()
        .map(|(name, (x, y))| {
            let w = wilcoxon::signed_rank(&x, &y);
            let row = WilcoxonRow {
                n: w.n,
                statistic: w.statistic,
                p: w.p,
                variant: wilcoxon::VARIANT,
                theta_sum_750_mean: mean(&x),
                theta_sum_1200_mean: mean(&y),
            };
            (name, row)
        })
        .collect()
}

fn write_figures(out: &Path, agents: &[AgentResult]) -> anyhow::Result<()> {
    let names: Vec<&str> = agents
        .first()
        .map(|a| a.objects.iter().map(|o| o.name.as_str()).collect())
        .unwrap_or_default();
    for (k, name) in names.iter().enumerate() {
        let runs: Vec<&[[f32; JOINT_COUNT]]> = agents
            .iter()
            .map(|a| a.objects[k].angles.as_slice())
            .collect();
        figure::joint_angles(&out.join(format!("fig4_{name}.png")), name, &runs)?;
        figure::hold_boxes(&out.join(format!("fig4_hold_{name}.png")), name, &runs)?;
    }
    Ok(())
}

fn progress_line(how: &Trained, result: &AgentResult, trained_s: &[f64], left: usize) -> String {
    let mut line = match how {
        Trained::Before => "already trained (skipped)".to_string(),
        Trained::Fresh { s } => format!("trained in {s:.0} s"),
        Trained::Resumed { generation, s } => {
            format!("resumed at generation {generation}, trained in {s:.0} s")
        }
    };
    for o in &result.objects {
        line += &format!(
            ", {} {}/{}",
            o.name, o.positions_succeeded, o.positions_tried
        );
    }
    if left > 0 && !trained_s.is_empty() {
        let mean = trained_s.iter().sum::<f64>() / trained_s.len() as f64;
        line += &format!("; about {} left", human_duration(mean * left as f64));
    }
    line
}

fn human_duration(s: f64) -> String {
    match s {
        s if s < 90.0 => format!("{s:.0} s"),
        s if s < 90.0 * 60.0 => format!("{:.0} min", s / 60.0),
        s => format!("{:.1} h", s / 3600.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_naturally() {
        assert_eq!(human_duration(42.4), "42 s");
        assert_eq!(human_duration(21.0 * 60.0), "21 min");
        assert_eq!(human_duration(3.0 * 3600.0), "3.0 h");
    }
}
