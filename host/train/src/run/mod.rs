//! `myogrip train`: CMA-ES over the fixed-point controller in the rapier hand
//! (docs/method.md §4.5, §6.10).
//!
//! A run is determined by its [`Settings`] (EMG source, dataset, time base, population,
//! generations, seed, CMA variant, σ0): the same settings give the same model bytes with
//! any thread count (see [`pool`]). Per generation the run appends a row to `log.csv`,
//! redraws `fitness.png` and writes `checkpoint.bin` atomically, so Ctrl-C or a crash
//! loses at most the generation in progress and `--resume DIR` continues bit for bit.
//! At the end the agent is the individual of the final population with the best
//! environment-2 fitness on the held-out dataset's sequence 2 (docs/method.md §6.11),
//! written as `model.myogrip`, with `summary.json`.
pub mod encoding;
pub mod outputs;
pub mod pool;
pub mod spread;
pub mod start;
pub mod state;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use myogrip_shared::emg::CalibrationStatistic;
use myogrip_shared::model::TimeBase;
use myogrip_shared::network::{MAX_HIDDEN, Topology, Wiring};
use serde::{Deserialize, Serialize};

use crate::cluster::{self, Cluster, Solo};
use crate::cmaes::{CmaConfig, StopCriteria, Variant};
use myogrip_world::agent::weights_f32;
use myogrip_world::emg_data::source::{self, EmgSource};
use myogrip_world::emg_data::{Dataset, prepare};
use myogrip_world::files;
use myogrip_world::model_file::encode_model_in;
use myogrip_world::physics::WorldConfig;
use myogrip_world::physics::objects;
use myogrip_world::world::CONTROL_STEP_S;
pub use outputs::{LogRow, Summary};
pub use pool::FitnessPool;
use spread::Job;
pub use state::TrainState;

/// The paper's λ (docs/method.md §5).
pub const PAPER_POPULATION: usize = 50;
/// The paper's Ngen for a 3-channel participant (docs/method.md §5).
pub const PAPER_GENERATIONS: u64 = 250;
/// The paper's Ngen for a 2-channel participant (F) (docs/method.md §5).
pub const PAPER_GENERATIONS_2CH: u64 = 300;
/// σ0 (docs/method.md §6.10).
pub const PAPER_SIGMA0: f64 = 0.5;

/// The file names a run writes into its directory.
pub const MODEL_FILE: &str = "model.myogrip";
pub const LOG_FILE: &str = "log.csv";
pub const PLOT_FILE: &str = "fitness.png";
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
pub const SUMMARY_FILE: &str = "summary.json";

/// Everything that determines a run's result (the thread count does not).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub emg: EmgSource,
    /// The training dataset (1 or 2); the other one is held out.
    pub dataset: u8,
    pub time_base: TimeBase,
    pub population: usize,
    pub generations: u64,
    pub seed: u64,
    pub variant: Variant,
    pub sigma0: f64,
    /// Hidden neurons (the paper: 30).
    pub hidden: u8,
    /// The network's wiring (the paper's: layered; docs/method.md §6.5).
    pub wiring: Wiring,
    /// The statistic that calibrates `iemgmax` on the training dataset (docs/method.md §6.4;
    /// the recipe's choice: docs/training.md).
    pub calibration: CalibrationStatistic,
    /// Whether environment 1 (no object) has the floor under the hand, where the
    /// fingertips' touch sensors fire on it.
    pub env1_floor: bool,
    /// Whether the CMA-ES mean competes with the final population for the agent (on the
    /// held-out sequence 2, like every candidate); the paper picks from the population.
    pub mean_candidate: bool,
    /// Whether each generation's pickups place the objects anew (placement
    /// [`TRAINING_PLACEMENTS`] + generation, the same for the whole generation), instead
    /// of at the nominal placement every generation.
    pub vary_placement: bool,
    /// Placements over which the final candidates' held-out environment-2 fitness is
    /// summed to choose the agent: the nominal one, then [`SELECTION_PLACEMENTS`] + 1,
    /// + 2, … (the paper: one). Held out from `eval`'s placements as from training's.
    pub selection_placements: u32,
    /// Placements every training object is tried at by every individual, its fitness the
    /// mean over them: the nominal one (or [`Settings::vary_placement`]'s), then
    /// [`FIXED_TRAINING_PLACEMENTS`] + 1, + 2, … (the paper: one).
    pub train_placements: u32,
    /// The objects every individual picks up in training, by name in the built-in object
    /// file (the paper: Cuboid0 and Sphere2, which Table 3 also evaluates); their
    /// environment-2 fitness terms are summed, and the agent is chosen over them too.
    pub train_objects: Vec<String>,
    /// Joint-target frames lost per thousand in every training pickup (and in choosing the
    /// agent), each pickup with its own fixed pattern: the SIL's frame-loss test in training
    /// (the paper: none; `myogrip_world::target_loss`).
    pub train_target_loss_per_mille: u16,
    /// The scale of the EMG-input weights in CMA-ES's coordinates (1 = the paper's
    /// isotropic start; see [`encoding`]).
    pub emg_weight_scale: f64,
    /// The trained agent CMA-ES starts at (`--start`), or none: the paper's mean 0.
    pub start: Option<start::StartAgent>,
}

impl Settings {
    /// The paper's defaults for `emg` (generations by channel count).
    pub fn paper(emg: EmgSource, channels: u8) -> Settings {
        Settings {
            emg,
            dataset: 1,
            time_base: TimeBase::Realtime,
            population: PAPER_POPULATION,
            generations: if channels <= 2 {
                PAPER_GENERATIONS_2CH
            } else {
                PAPER_GENERATIONS
            },
            seed: 1,
            // sep-CMA: the full covariance's O(n²) sampling and O(n³) eigendecomposition
            // at n = 1666 cost more than an episode batch (see the closing notes of the
            // trainer issue); `--cma full` selects Hansen's full variant.
            variant: Variant::Separable,
            sigma0: PAPER_SIGMA0,
            hidden: Topology::PAPER.hidden,
            wiring: Topology::PAPER.wiring,
            calibration: CalibrationStatistic::Max,
            env1_floor: true,
            mean_candidate: false,
            vary_placement: false,
            selection_placements: 1,
            train_placements: 1,
            train_objects: objects::TRAINING.map(String::from).to_vec(),
            train_target_loss_per_mille: 0,
            emg_weight_scale: 1.0,
            start: None,
        }
    }
}

/// The first object placement of [`Settings::vary_placement`]'s training generations: far
/// from the placements `myogrip eval --positions N` tries (0..N), so those stay held out.
pub const TRAINING_PLACEMENTS: u32 = 1_000_000;
/// Where [`Settings::train_placements`]' fixed extra placements start (held out from
/// `eval` and from [`TRAINING_PLACEMENTS`]' range alike).
pub const FIXED_TRAINING_PLACEMENTS: u32 = 2_000_000;
/// Where [`Settings::selection_placements`]' jittered placements start (apart from
/// `eval`'s 0..N and both training ranges).
pub const SELECTION_PLACEMENTS: u32 = 3_000_000;

/// How much training a run gets: the paper's budget or a few minutes on two cores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// A short run (a few minutes on 2 cores; by default adapting the built-in reference,
    /// `start::StartSpec::default_for`); docs/training.md says how it was chosen.
    Quick,
    /// The paper's λ 50 and 250 generations (300 for 2 channels).
    Paper,
}

impl Scale {
    pub const fn name(self) -> &'static str {
        match self {
            Scale::Quick => "quick",
            Scale::Paper => "paper",
        }
    }
}

/// The quick scale's budget (docs/training.md, "The recipe"): about Hansen's default λ
/// for the paper network's 720 weights (4 + ⌊3 ln 720⌋ = 23), and as many generations as
/// fit in a few minutes on two cores.
pub const QUICK_POPULATION: usize = 24;
pub const QUICK_GENERATIONS: u64 = 80;

/// The recipe's choices beyond the paper, at both scales (docs/training.md, "The recipe";
/// the runs behind them are in docs/lab-notes/): the 95th percentile of the training
/// dataset's iEMG frames calibrates `iemgmax` instead of the loudest frame;
/// environment 1 has no floor under the hand, so its touch inputs carry no signal that
/// the pickups do not have; and every individual tries each training object at two
/// placements, so that a grasp that holds the object at one spot only does not win.
pub const RECIPE_CALIBRATION: CalibrationStatistic =
    CalibrationStatistic::Percentile { per_mille: 950 };
pub const RECIPE_ENV1_FLOOR: bool = false;
pub const RECIPE_TRAIN_PLACEMENTS: u32 = 2;

impl Settings {
    /// The recipe at `scale` for `emg`: what `myogrip train` and `myogrip reproduce` run
    /// without tuning flags. Both scales train the paper's network.
    pub fn recipe(scale: Scale, emg: EmgSource, channels: u8) -> Settings {
        let mut s = Settings::paper(emg, channels);
        s.calibration = RECIPE_CALIBRATION;
        s.env1_floor = RECIPE_ENV1_FLOOR;
        s.train_placements = RECIPE_TRAIN_PLACEMENTS;
        if scale == Scale::Quick {
            s.population = QUICK_POPULATION;
            s.generations = QUICK_GENERATIONS;
        }
        s
    }
}

/// Adapting a trained agent (`--start`, docs/training.md "Adapting a trained agent"):
/// CMA-ES searches closer around it than the paper's σ0 (0.5 would move every weight by
/// about as much as the agent's own), and at the quick scale for fewer generations.
pub const ADAPT_SIGMA0: f64 = 0.2;
pub const ADAPT_QUICK_GENERATIONS: u64 = 30;
/// The adaptation chooses its agent over this many held-out placements: the starting
/// agent competes, and it should lose only to a grasp that holds beyond one spot.
pub const ADAPT_SELECTION_PLACEMENTS: u32 = 4;
/// The adaptation trains on the paper's two objects and one capsule and one cube more:
/// a grasp that must also hold those holds more of Table 4's objects and held E-1's box
/// (the measurements: docs/training.md, "Why four training objects"). The paper's start
/// at 0 keeps the paper's two (not measured with more).
pub const ADAPT_TRAIN_OBJECTS: [&str; 4] = ["Cuboid0", "Sphere2", "Capsule4", "Cube1"];

impl Settings {
    /// Starts CMA-ES at `agent` with the adaptation's σ0 and, at the quick scale, its
    /// generations (flags given explicitly are applied after this).
    pub fn start_at(&mut self, agent: start::StartAgent, scale: Scale) {
        self.start = Some(agent);
        self.sigma0 = ADAPT_SIGMA0;
        self.selection_placements = ADAPT_SELECTION_PLACEMENTS;
        self.train_objects = ADAPT_TRAIN_OBJECTS.map(String::from).to_vec();
        if scale == Scale::Quick {
            self.generations = ADAPT_QUICK_GENERATIONS;
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// All generations done (or CMA-ES's own stop criterion), model written.
    Finished,
    /// Ctrl-C: the checkpoint of the last whole generation is on disk, no model yet.
    Interrupted,
}

/// The run's progress reporting (the CLI draws a bar; tests stay quiet).
pub trait Progress {
    fn start(&mut self, done: u64, total: u64);
    fn generation(&mut self, row: &LogRow);
    fn message(&mut self, text: &str);
    fn finish(&mut self);
}

/// No output.
pub struct Quiet;

impl Progress for Quiet {
    fn start(&mut self, _: u64, _: u64) {}
    fn generation(&mut self, _: &LogRow) {}
    fn message(&mut self, _: &str) {}
    fn finish(&mut self) {}
}

/// A run in a directory.
pub struct Run<'c> {
    pub dir: PathBuf,
    /// Worker threads of this process (0: one per core).
    pub threads: usize,
    /// Set by Ctrl-C: the run stops after the generation in progress.
    pub stop: Arc<AtomicBool>,
    /// The processes the episodes are spread over; this one is rank 0 (the others
    /// [`spread::serve`]).
    pub cluster: &'c dyn Cluster,
}

impl Run<'static> {
    /// A run in `dir` on this process alone.
    pub fn new(dir: PathBuf, threads: usize, stop: Arc<AtomicBool>) -> Run<'static> {
        Run {
            dir,
            threads,
            stop,
            cluster: &Solo,
        }
    }
}

impl Run<'_> {
    /// The run's worlds, built here and on every other rank.
    fn prepare(&self, settings: &Settings) -> anyhow::Result<Prepared> {
        let prepared = Prepared::new(settings, self.threads)?;
        let cluster = self.cluster;
        if cluster.size() > 1 {
            cluster::broadcast(cluster, Some(&Job::Prepare(Box::new(settings.clone()))))?;
            cluster::gather(cluster, Ok(()))?;
        }
        Ok(prepared)
    }

    /// Starts a new run in `dir` (created; refuses a directory that already holds a run).
    pub fn start(&self, settings: Settings, progress: &mut dyn Progress) -> anyhow::Result<Ending> {
        if self.dir.join(CHECKPOINT_FILE).exists() || self.dir.join(MODEL_FILE).exists() {
            bail!(
                "{} already holds a run; use --resume {0} to continue it or choose another --out",
                self.dir.display()
            );
        }
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("creating {}", self.dir.display()))?;
        let prepared = self.prepare(&settings)?;
        let mean0 = match &settings.start {
            Some(agent) => prepared.encoding.encode(&agent.weights),
            None => vec![0.0; prepared.pool.topology().param_count()],
        };
        let state = TrainState::new(settings, &mean0)?;
        self.go(state, &prepared, progress)
    }

    /// Continues the run in `dir` from its checkpoint with `changes`. A finished run that
    /// gets no more generations only chooses its agent again.
    pub fn resume(&self, changes: Resume, progress: &mut dyn Progress) -> anyhow::Result<Ending> {
        let mut state = TrainState::read(&self.dir.join(CHECKPOINT_FILE))?;
        if let Some(g) = changes.generations {
            state.settings.generations = g;
        }
        if let Some(n) = changes.selection_placements {
            state.settings.selection_placements = n;
        }
        outputs::truncate_log(&self.dir.join(LOG_FILE), state.rows.len())?;
        let prepared = self.prepare(&state.settings)?;
        self.go(state, &prepared, progress)
    }

    /// The run's last evaluated population (the agent's candidates, in population order)
    /// as model files, exactly as [`Run`] would write each one: for studying how the
    /// agent's choice could go (`examples/population.rs`).
    pub fn population_models(&self) -> anyhow::Result<Vec<Vec<u8>>> {
        let state = TrainState::read(&self.dir.join(CHECKPOINT_FILE))?;
        let prepared = Prepared::new(&state.settings, self.threads)?;
        state
            .last_population
            .iter()
            .map(|x| prepared.model_file(x, state.settings.time_base))
            .collect()
    }

    fn go(
        &self,
        mut state: TrainState,
        prepared: &Prepared,
        progress: &mut dyn Progress,
    ) -> anyhow::Result<Ending> {
        let settings = state.settings.clone();
        for note in prepared.pool.emg().notes() {
            progress.message(&note.to_string());
        }
        let mut cma = state.cma()?;
        progress.start(cma.generation(), settings.generations);
        let wall = Instant::now();
        let elapsed_before = state.elapsed_s;
        while cma.generation() < settings.generations && cma.stop().is_none() {
            if self.stop.load(Ordering::SeqCst) {
                progress.finish();
                return Ok(Ending::Interrupted);
            }
            if settings.vary_placement {
                let g = u32::try_from(cma.generation()).unwrap_or(u32::MAX);
                prepared
                    .pool
                    .place_objects_on(self.cluster, TRAINING_PLACEMENTS.saturating_add(g))?;
            }
            let ask = Instant::now();
            let population = cma.ask().to_vec();
            let ask_s = ask.elapsed().as_secs_f64();
            let eval = Instant::now();
            let scored = prepared.pool.training_on(self.cluster, &population)?;
            let eval_s = eval.elapsed().as_secs_f64();
            // CMA-ES minimises; the paper's fitness is maximised.
            let losses: Vec<f64> = scored.iter().map(|s| -s.total).collect();
            let tell = Instant::now();
            cma.tell(&losses)?;
            let cma_s = ask_s + tell.elapsed().as_secs_f64();
            let row = LogRow::new(
                cma.generation(),
                cma.evaluations(),
                &scored,
                cma.sigma(),
                state.rows.last().map(|r| r.best_ever),
                eval_s,
                cma_s,
                elapsed_before + wall.elapsed().as_secs_f64(),
            );
            state.rows.push(row.clone());
            state.elapsed_s = row.elapsed_s;
            state.last_population = population;
            state.store(&cma);
            state.write(&self.dir.join(CHECKPOINT_FILE))?;
            outputs::append_log(
                &self.dir.join(LOG_FILE),
                &row,
                &state.settings.train_objects,
            )?;
            if let Err(e) = outputs::plot(&self.dir.join(PLOT_FILE), &state.rows) {
                progress.message(&format!("fitness.png not drawn: {e:#}"));
            }
            progress.generation(&row);
        }
        progress.finish();
        self.finish(&state, prepared, cma.stop().map(|r| format!("{r:?}")))?;
        Ok(Ending::Finished)
    }

    /// Picks the agent on the held-out sequence 2 and writes the model and the summary.
    fn finish(
        &self,
        state: &TrainState,
        prepared: &Prepared,
        stop_reason: Option<String>,
    ) -> anyhow::Result<()> {
        if state.last_population.is_empty() {
            bail!("the run has no generation to choose an agent from");
        }
        // Candidates: the final population, then (if asked) the CMA-ES mean as index λ,
        // then the starting agent of an adaptation: it is kept where the held-out EMG
        // ranks it above everything the run found.
        let mut candidates = state.last_population.clone();
        if state.settings.mean_candidate {
            candidates.push(state.cma()?.mean().to_vec());
        }
        if let Some(agent) = &state.settings.start {
            candidates.push(prepared.encoding.encode(&agent.weights));
        }
        let mut heldout = vec![0.0; candidates.len()];
        for placement in selection_placements(state.settings.selection_placements) {
            prepared.pool.place_objects_on(self.cluster, placement)?;
            let values = prepared.pool.heldout_on(self.cluster, &candidates)?;
            for (sum, f) in heldout.iter_mut().zip(values) {
                *sum += f;
            }
        }
        // First best wins ties: deterministic.
        let (index, &heldout_fitness) = heldout
            .iter()
            .enumerate()
            .fold(None, |best: Option<(usize, &f64)>, (i, f)| match best {
                Some((_, b)) if *b >= *f => best,
                _ => Some((i, f)),
            })
            .context("empty population")?;
        let bytes = prepared.model_file(&candidates[index], state.settings.time_base)?;
        write_atomic(&self.dir.join(MODEL_FILE), &bytes)?;
        let threads = prepared.pool.threads();
        let summary = Summary::new(state, index, heldout_fitness, &bytes, threads, stop_reason);
        write_atomic(
            &self.dir.join(SUMMARY_FILE),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        Ok(())
    }
}

/// What resuming a run may change; the rest of its settings are the checkpoint's.
#[derive(Clone, Copy, Debug, Default)]
pub struct Resume {
    /// A new total (only more than done so far trains more).
    pub generations: Option<u64>,
    /// [`Settings::selection_placements`] for the agent's choice at the end.
    pub selection_placements: Option<u32>,
}

impl Resume {
    pub fn generations(generations: u64) -> Resume {
        Resume {
            generations: Some(generations),
            ..Resume::default()
        }
    }
}

/// What a run builds once from its settings.
pub(crate) struct Prepared {
    pub(crate) pool: FitnessPool,
    encoding: encoding::Encoding,
}

impl Prepared {
    /// The model file of the individual `x` (CMA-ES coordinates), quantised as evaluated.
    fn model_file(&self, x: &[f64], time_base: TimeBase) -> anyhow::Result<Vec<u8>> {
        let weights = weights_f32(&self.encoding.decode(x));
        encode_model_in(
            self.pool.emg().params,
            self.pool.topology(),
            &weights,
            time_base,
        )
    }

    pub(crate) fn new(settings: &Settings, threads: usize) -> anyhow::Result<Prepared> {
        let rec = settings.emg.load()?;
        let base = source::base_params(&rec);
        let dataset = Dataset::from_number(settings.dataset)?;
        let emg = prepare(
            &rec,
            &base,
            dataset,
            settings.calibration,
            settings.time_base,
            control_period_us(),
        )?;
        let objects = objects::builtin();
        if settings.train_objects.is_empty() {
            bail!("training needs at least one object to pick up");
        }
        let training: Vec<_> = objects
            .select(&settings.train_objects)?
            .into_iter()
            .cloned()
            .collect();
        let topology = Topology {
            hidden: settings.hidden,
            wiring: settings.wiring,
            ..Topology::for_channels(rec.channels)
        };
        if !(1..=MAX_HIDDEN).contains(&usize::from(settings.hidden)) {
            bail!(
                "--hidden {}: the network takes 1..={MAX_HIDDEN}",
                settings.hidden
            );
        }
        let encoding = encoding::Encoding::new(topology, rec.channels, settings.emg_weight_scale)?;
        let cfg = WorldConfig::default();
        let env1 = WorldConfig {
            floor: settings.env1_floor,
            ..cfg
        };
        let pool = FitnessPool::new(
            topology,
            encoding.clone(),
            emg,
            (&cfg, &env1),
            (
                &training,
                &training_placements(settings.train_placements),
                settings.train_target_loss_per_mille,
            ),
            threads,
        )?;
        Ok(Prepared { pool, encoding })
    }
}

/// The placements of [`Settings::selection_placements`]: nominal, then its held-out range.
pub fn selection_placements(count: u32) -> Vec<u32> {
    nominal_then(SELECTION_PLACEMENTS, count)
}

/// The placements of [`Settings::train_placements`]: nominal, then the fixed extras.
pub fn training_placements(count: u32) -> Vec<u32> {
    nominal_then(FIXED_TRAINING_PLACEMENTS, count)
}

/// `count` placements (at least one): the nominal one, then `base` + 1, + 2, …
fn nominal_then(base: u32, count: u32) -> Vec<u32> {
    std::iter::once(0)
        .chain((1..count.max(1)).map(|k| base + k))
        .collect()
}

/// The control step in µs (docs/method.md §6.1) (the period a model stores).
pub fn control_period_us() -> u32 {
    (f64::from(CONTROL_STEP_S) * 1e6).round() as u32
}

/// The CMA-ES configuration of `settings`. Stop criteria are off except numerical
/// failure: a run lasts its generations.
pub fn cma_config(settings: &Settings) -> CmaConfig {
    CmaConfig {
        variant: settings.variant,
        lambda: Some(settings.population),
        sigma0: settings.sigma0,
        seed: settings.seed,
        active: true,
        eigen_gap: None,
        stop: StopCriteria {
            target_fitness: None,
            max_evaluations: None,
            tol_fun: None,
            tol_x: None,
            max_condition: None,
        },
    }
}

/// Writes `path` whole or not at all, replacing it (world's [`files::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    files::write_atomic(path, bytes, files::Existing::Replace)
}

#[cfg(test)]
mod tests {
    use super::*;
    use myogrip_world::emg_data::Participant;

    /// With two training placements an object's fitness is the mean of its fitness at
    /// each placement alone, and the total adds environment 1 once.
    #[test]
    fn an_objects_fitness_over_training_placements_is_its_mean() {
        let mut settings = Settings::paper(EmgSource::synthetic(Participant::A, 1), 3);
        settings.hidden = 4;
        let one = Prepared::new(&settings, 1).unwrap();
        settings.train_placements = 2;
        let two = Prepared::new(&settings, 1).unwrap();
        let dims = one.pool.topology().param_count();
        let x: Vec<f64> = (0..dims).map(|i| (i as f64 * 0.37).sin() * 0.5).collect();
        let individual = std::slice::from_ref(&x);

        let nominal = one.pool.training(individual).unwrap().remove(0);
        one.pool.place_objects(FIXED_TRAINING_PLACEMENTS + 1);
        let extra = one.pool.training(individual).unwrap().remove(0);
        let both = two.pool.training(individual).unwrap().remove(0);

        assert_eq!(both.env2.len(), 2, "one value per object");
        for (i, mean) in both.env2.iter().enumerate() {
            assert_ne!(nominal.env2[i], extra.env2[i], "the placements differ");
            assert_eq!(*mean, (nominal.env2[i] + extra.env2[i]) / 2.0);
        }
        assert_eq!(both.env1, nominal.env1);
        assert_eq!(both.total, both.env1 + both.env2.iter().sum::<f64>());
        assert_eq!(training_placements(3), [0, 2_000_001, 2_000_002]);
    }

    /// Every training object adds its own environment-2 term, in the order named; an
    /// object the file lacks, or none at all, is refused before anything runs.
    #[test]
    fn training_objects_are_the_named_ones_in_order() {
        let mut settings = Settings::paper(EmgSource::synthetic(Participant::A, 1), 3);
        settings.hidden = 4;
        let paper = Prepared::new(&settings, 1).unwrap();
        settings.train_objects = ["Sphere2", "Capsule4", "Cuboid0"]
            .map(String::from)
            .to_vec();
        let three = Prepared::new(&settings, 1).unwrap();
        let dims = paper.pool.topology().param_count();
        let x: Vec<f64> = (0..dims).map(|i| (i as f64 * 0.37).sin() * 0.5).collect();
        let individual = std::slice::from_ref(&x);
        let p = paper.pool.training(individual).unwrap().remove(0);
        let t = three.pool.training(individual).unwrap().remove(0);
        assert_eq!(p.env2.len(), 2);
        assert_eq!(t.env2.len(), 3);
        assert_eq!(
            (t.env2[0], t.env2[2]),
            (p.env2[1], p.env2[0]),
            "Sphere2, …, Cuboid0"
        );
        assert_ne!(t.env2[1], t.env2[0]);
        assert_eq!(t.total, t.env1 + t.env2.iter().sum::<f64>());

        settings.train_objects = vec!["Teapot".into()];
        let err = Prepared::new(&settings, 1).err().unwrap().to_string();
        assert!(
            err.contains("no object Teapot") && err.contains("Capsule7"),
            "{err}"
        );
        settings.train_objects.clear();
        assert!(Prepared::new(&settings, 1).is_err());
    }

    /// Target loss changes what the pickups score, not environment 1, and an individual's
    /// score with it is the same on one thread or two (each pickup's pattern is its own).
    #[test]
    fn target_loss_moves_the_pickups_and_keeps_the_score_a_function_of_the_weights() {
        let mut settings = Settings::paper(EmgSource::synthetic(Participant::A, 1), 3);
        settings.hidden = 4;
        settings.train_placements = 2;
        let clean = Prepared::new(&settings, 1).unwrap();
        settings.train_target_loss_per_mille = 200;
        let lossy = Prepared::new(&settings, 1).unwrap();
        let lossy2 = Prepared::new(&settings, 2).unwrap();
        let dims = clean.pool.topology().param_count();
        let population: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                (0..dims)
                    .map(|i| ((i + 7 * k) as f64 * 0.37).sin())
                    .collect()
            })
            .collect();

        let a = clean.pool.training(&population).unwrap();
        let b = lossy.pool.training(&population).unwrap();
        assert_eq!(b, lossy2.pool.training(&population).unwrap());
        assert_eq!(b, lossy.pool.training(&population).unwrap(), "a replay");
        for (a, b) in a.iter().zip(&b) {
            assert_eq!(a.env1, b.env1, "environment 1 loses nothing");
        }
        assert!(
            a.iter().zip(&b).any(|(a, b)| a.env2 != b.env2),
            "20 % of the frames lost changes some pickup"
        );
    }

    #[test]
    fn selection_placements_are_held_out_from_eval_and_training() {
        assert_eq!(selection_placements(1), [0]);
        let chosen = selection_placements(4);
        assert_eq!(chosen, [0, 3_000_001, 3_000_002, 3_000_003]);
        let training = training_placements(4);
        // Beyond the nominal one, none is an `eval --positions 1000` placement, a fixed
        // training one or one of the first million varied ones.
        for p in &chosen[1..] {
            assert!(*p >= 1000 && !training.contains(p));
            assert!(!(TRAINING_PLACEMENTS..TRAINING_PLACEMENTS + 1_000_000).contains(p));
        }
    }
}
