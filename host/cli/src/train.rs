//! `myogrip train`: evolve a controller (see [`myogrip_train::run`]).
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::bail;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use myogrip_shared::emg::CalibrationStatistic;
use myogrip_shared::model::TimeBase;
use myogrip_shared::network::{Topology, Wiring};

use myogrip_train::cluster::{Cluster, Traffic};
use myogrip_train::cmaes::Variant;
use myogrip_train::run::outputs::parse_calibration;
use myogrip_train::run::spread;
use myogrip_train::run::start::{StartAgent, StartSpec};
use myogrip_train::run::{
    Ending, LogRow, MODEL_FILE, Progress, Resume, Run, SUMMARY_FILE, Scale, Settings,
};
use myogrip_world::emg_data::args::EmgArgs;

#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    pub emg: EmgArgs,
    /// Training dataset; the other one is held out for choosing the agent.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub dataset: u8,
    /// EMG time base: realtime (what the firmware runs) or paper (one frame per step).
    #[arg(long, value_enum, default_value_t = TimeBaseArg::Realtime)]
    pub timebase: TimeBaseArg,
    /// Generations (paper: 250, 300 for a 2-channel participant).
    #[arg(long)]
    pub generations: Option<u64>,
    /// Population λ (paper: 50).
    #[arg(long)]
    pub population: Option<usize>,
    /// Training seed (CMA-ES sampling).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// CMA-ES covariance model.
    #[arg(long, value_enum, default_value_t = CmaArg::Sep)]
    pub cma: CmaArg,
    /// Initial step size σ0 (the paper: 0.5).
    #[arg(long)]
    pub sigma0: Option<f64>,
    /// Hidden neurons (the paper: 30).
    #[arg(long)]
    pub hidden: Option<u8>,
    /// Network wiring: layered (the paper's: each neuron's own state is its only
    /// recurrence), layered-bias, or full (a hidden-to-hidden recurrence and biases).
    #[arg(long, value_parser = parse_wiring)]
    pub wiring: Option<Wiring>,
    /// The statistic of the training dataset's iEMG frames that calibrates `iemgmax`:
    /// `max` (the loudest frame, Eq. 25 literally) or a percentile such as `p95` (the
    /// recipe's default, docs/training.md).
    #[arg(long, value_parser = parse_calibration)]
    pub calibration: Option<CalibrationStatistic>,
    /// Environment 1 (open/close, no object) with or without the floor under the hand (the
    /// recipe's default: off).
    #[arg(long, value_enum)]
    pub env1_floor: Option<OnOff>,
    /// Let the CMA-ES mean compete with the final population for the agent (`on` when
    /// given without a value).
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "on")]
    pub mean_candidate: Option<OnOff>,
    /// Place the objects anew every generation (one placement per generation, shared by
    /// all its individuals) instead of at the nominal placement (`on` when given without
    /// a value).
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "on")]
    pub vary_placement: Option<OnOff>,
    /// Choose the agent by its held-out fitness summed over this many placements (the
    /// nominal one, then jittered ones neither training nor `eval` uses; default 1). With
    /// --resume on a finished run: choose its agent again this way.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub selection_placements: Option<u32>,
    /// Try every training object at this many placements per individual (nominal, then
    /// fixed jittered ones; its fitness the mean; the recipe's default 2, the paper 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub train_placements: Option<u32>,
    /// The objects to pick up in training, comma-separated names from the built-in object
    /// file (`myogrip eval --all-objects` lists them; default: the paper's Cuboid0,Sphere2).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub train_objects: Option<Vec<String>>,
    /// Lose this percentage of the joint-target frames in every training pickup (in 0.1 %
    /// steps; each pickup its own fixed pattern), as the SIL's frame-loss test does on the
    /// bus (the paper: 0).
    #[arg(long, value_name = "PERCENT", value_parser = parse_loss_per_mille)]
    pub train_target_loss: Option<u16>,
    /// Scale of the EMG-input weights in CMA-ES's coordinates (docs/training.md).
    #[arg(long)]
    pub emg_weight_scale: Option<f64>,
    /// Where CMA-ES starts: `reference` (the built-in reference agent, adapted to this
    /// user; the default with `--preset quick`), `none` (the paper's start at 0; the
    /// default at the paper's scale) or a trained model file (docs/training.md). The
    /// starting agent's hidden count and wiring must be the run's; another channel count
    /// is re-laid by channel index.
    #[arg(long, value_name = "MODEL|reference|none")]
    pub start: Option<StartSpec>,
    /// `quick`: λ 24, adapting the built-in reference for 30 generations (80 from 0 with
    /// `--start none`), a few minutes on 2 cores.
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Output directory (model.myogrip, log.csv, fitness.png, checkpoint.bin, summary.json).
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in DIR from its checkpoint (its settings; --generations may raise
    /// the total, --selection-placements changes how the agent is chosen).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// No progress bar (one line per generation instead).
    #[arg(long)]
    pub quiet: bool,
    /// Sign the trained model with this private key (PKCS#8 PEM), counter the time in
    /// seconds (as `myogrip sign`); read before training starts, so a bad key fails at once.
    #[arg(long, value_name = "KEY")]
    pub sign_key: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TimeBaseArg {
    Realtime,
    Paper,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CmaArg {
    /// Separable (diagonal) CMA-ES: O(n) per sample.
    Sep,
    /// Full-covariance CMA-ES with Hansen's defaults.
    Full,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

impl OnOff {
    pub fn is_on(self) -> bool {
        matches!(self, OnOff::On)
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Preset {
    Quick,
}

/// The run's settings from the arguments (paper defaults, then the preset, then flags).
pub fn settings(args: &TrainArgs) -> anyhow::Result<Settings> {
    let emg = args.emg.source()?;
    // The recording is made (or read) again by the run; this only learns its channels.
    let channels = emg.load()?.channels;
    let scale = match args.preset {
        Some(Preset::Quick) => Scale::Quick,
        None => Scale::Paper,
    };
    let mut s = Settings::recipe(scale, emg, channels);
    s.dataset = args.dataset;
    s.time_base = match args.timebase {
        TimeBaseArg::Realtime => TimeBase::Realtime,
        TimeBaseArg::Paper => TimeBase::Paper,
    };
    s.seed = args.seed;
    s.variant = match args.cma {
        CmaArg::Sep => Variant::Separable,
        CmaArg::Full => Variant::Full,
    };
    if let Some(h) = args.hidden {
        s.hidden = h;
    }
    if let Some(w) = args.wiring {
        s.wiring = w;
    }
    // The adaptation's own budget first; the flags below still win over it.
    let topology = Topology {
        hidden: s.hidden,
        wiring: s.wiring,
        ..Topology::for_channels(channels)
    };
    let spec = match &args.start {
        Some(spec) => spec.clone(),
        None => {
            let spec = StartSpec::default_for(scale, topology);
            if spec == StartSpec::Reference {
                eprintln!(
                    "--preset quick adapts the built-in reference agent (docs/training.md); \
                     `--start none` starts at 0 as the paper does"
                );
            } else if scale == Scale::Quick {
                eprintln!(
                    "--hidden/--wiring: a network the built-in reference does not fit; \
                     starting at 0"
                );
            }
            spec
        }
    };
    if let Some(file) = spec.read()? {
        s.start_at(
            StartAgent::from_model(&file.name, &file.bytes, topology)?,
            scale,
        );
    }
    if let Some(p) = args.population {
        s.population = p;
    }
    if let Some(g) = args.generations {
        s.generations = g;
    }
    if let Some(c) = args.calibration {
        s.calibration = c;
    }
    if let Some(m) = args.mean_candidate {
        s.mean_candidate = m.is_on();
    }
    if let Some(v) = args.vary_placement {
        s.vary_placement = v.is_on();
    }
    if let Some(n) = args.selection_placements {
        s.selection_placements = n;
    }
    if let Some(n) = args.train_placements {
        s.train_placements = n;
    }
    if let Some(names) = &args.train_objects {
        s.train_objects = names.clone();
    }
    if let Some(l) = args.train_target_loss {
        s.train_target_loss_per_mille = l;
    }
    if let Some(f) = args.env1_floor {
        s.env1_floor = f.is_on();
    }
    if let Some(k) = args.emg_weight_scale {
        s.emg_weight_scale = k;
    }
    if let Some(sigma) = args.sigma0 {
        s.sigma0 = sigma;
    }
    if s.population < 2 {
        bail!("--population {}: CMA-ES needs at least 2", s.population);
    }
    Ok(s)
}

/// `--train-target-loss PERCENT`: per mille, refusing what 0.1 % steps cannot say.
fn parse_loss_per_mille(text: &str) -> Result<u16, String> {
    let percent: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a percentage"))?;
    let per_mille = percent * 10.0;
    if !(0.0..1000.0).contains(&per_mille) || (per_mille - per_mille.round()).abs() > 1e-9 {
        return Err(format!(
            "{text} %: give a loss in [0, 100) in steps of 0.1 %"
        ));
    }
    Ok(per_mille.round() as u16)
}

/// `--wiring NAME`.
pub fn parse_wiring(name: &str) -> Result<Wiring, String> {
    Wiring::from_name(name).ok_or_else(|| {
        let names: Vec<_> = Wiring::ALL.iter().map(|w| w.name()).collect();
        format!("unknown wiring {name:?}; one of {}", names.join(", "))
    })
}

/// The flag a training loop polls: the first Ctrl-C sets it (finish the generation in
/// progress, its checkpoint, and stop); the second exits now, the previous generation's
/// checkpoint intact (atomic writes). `myogrip train` and `myogrip reproduce` share it.
pub(crate) fn stop_on_ctrl_c() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted again: exiting without waiting");
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: stopping after this generation (Ctrl-C again to quit now)");
    })?;
    Ok(stop)
}

/// On rank 0 (or alone) the run; on any other rank of an MPI job its share of every
/// generation's episodes (docs/cluster.md).
pub fn run(args: &TrainArgs, cluster: Rc<dyn Cluster>) -> anyhow::Result<()> {
    if cluster.rank() != 0 {
        return spread::serve(&*cluster, args.threads);
    }
    let trained = (|| {
        // A bad key fails before the training, not after it.
        let sign_key = args
            .sign_key
            .as_deref()
            .map(myogrip_keys::read_signing_key)
            .transpose()?;
        anyhow::Ok((sign_key, train(args, &cluster)?))
    })();
    // The other ranks wait for rank 0's next job, whether the run finished or failed.
    let ended = spread::end(&*cluster);
    let (sign_key, (dir, ending, spread)) = trained?;
    ended?;
    if cfg!(feature = "mpi") {
        println!("{}", spread.json(&*cluster, args.threads));
    }
    match ending {
        Ending::Finished => {
            eprintln!(
                "wrote {} and {} in {}",
                MODEL_FILE,
                SUMMARY_FILE,
                dir.display()
            );
            if let Some(key) = &sign_key {
                let path = dir.join(MODEL_FILE);
                let block = crate::keys::sign_in_place(&path, key, myogrip_keys::counter_now())?;
                eprintln!(
                    "signed {}: key id {}, counter {}",
                    path.display(),
                    crate::keys::hex(&block.key_id),
                    block.counter
                );
            }
            Ok(())
        }
        Ending::Interrupted => {
            eprintln!(
                "stopped; continue with: myogrip train --resume {}",
                dir.display()
            );
            std::process::exit(130);
        }
    }
}

/// The run in `args`' directory, with its episodes spread over `cluster`.
fn train(args: &TrainArgs, cluster: &Rc<dyn Cluster>) -> anyhow::Result<(PathBuf, Ending, Spread)> {
    let stop = stop_on_ctrl_c()?;
    let mut progress = Spread::new(Bar::new(args.quiet), cluster.clone());
    let (dir, ending) = if let Some(dir) = &args.resume {
        let run = Run {
            cluster: &**cluster,
            ..Run::new(dir.clone(), args.threads, stop.clone())
        };
        let changes = Resume {
            generations: args.generations,
            selection_placements: args.selection_placements,
        };
        (dir.clone(), run.resume(changes, &mut progress)?)
    } else {
        let dir = args
            .out
            .clone()
            .expect("clap requires --out without --resume");
        let settings = settings(args)?;
        eprintln!(
            "training on {}, dataset {} (held out: {}), {:?} time base, λ = {}, {} generations, \
             seed {}, {:?} CMA-ES",
            settings.emg.describe(),
            settings.dataset,
            3 - settings.dataset,
            settings.time_base,
            settings.population,
            settings.generations,
            settings.seed,
            settings.variant
        );
        let run = Run {
            cluster: &**cluster,
            ..Run::new(dir.clone(), args.threads, stop.clone())
        };
        (dir.clone(), run.start(settings, &mut progress)?)
    };
    Ok((dir, ending, progress))
}

/// The run's progress, and under several ranks what each generation moved between them.
struct Spread {
    bar: Bar,
    cluster: Rc<dyn Cluster>,
    last: Traffic,
    /// Per generation of this invocation: rank 0's evaluation time and traffic.
    generations: Vec<(f64, Traffic)>,
}

impl Spread {
    fn new(bar: Bar, cluster: Rc<dyn Cluster>) -> Spread {
        let last = cluster.traffic();
        Spread {
            bar,
            cluster,
            last,
            generations: Vec::new(),
        }
    }

    /// One JSON line: the means over this invocation's generations after its first (which
    /// also carries building the worlds on every rank), or over its only one.
    fn json(&self, cluster: &dyn Cluster, threads: usize) -> serde_json::Value {
        let steady = match self.generations.as_slice() {
            [only] => std::slice::from_ref(only),
            all => all.get(1..).unwrap_or_default(),
        };
        // None (null) for a run that trained no generation.
        let mean = |f: fn(&(f64, Traffic)) -> f64| {
            (!steady.is_empty()).then(|| steady.iter().map(f).sum::<f64>() / steady.len() as f64)
        };
        serde_json::json!({
            "cluster": {
                "ranks": cluster.size(),
                "threads_per_rank": threads,
                "generations": self.generations.len(),
                "eval_s_per_generation": mean(|g| g.0),
                "comm_s_per_generation": mean(|g| g.1.comm_s),
                "bytes_per_generation": mean(|g| (g.1.bytes_sent + g.1.bytes_received) as f64),
            }
        })
    }
}

impl Progress for Spread {
    fn start(&mut self, done: u64, total: u64) {
        self.bar.start(done, total);
    }
    fn generation(&mut self, row: &LogRow) {
        let now = self.cluster.traffic();
        self.generations.push((row.eval_s, now.since(self.last)));
        self.last = now;
        self.bar.generation(row);
    }
    fn message(&mut self, text: &str) {
        self.bar.message(text);
    }
    fn finish(&mut self) {
        self.bar.finish();
    }
}

/// indicatif on a terminal, one line per generation otherwise.
struct Bar {
    bar: Option<ProgressBar>,
    quiet: bool,
}

impl Bar {
    fn new(quiet: bool) -> Bar {
        Bar { bar: None, quiet }
    }

    fn line(row: &LogRow) -> String {
        format!(
            "best {:.1}  mean {:.1}  best ever {:.1}  σ {:.3}",
            row.best, row.mean, row.best_ever, row.sigma
        )
    }
}

impl Progress for Bar {
    fn start(&mut self, done: u64, total: u64) {
        let target = ProgressDrawTarget::stderr();
        if self.quiet || target.is_hidden() {
            return;
        }
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template(
                "gen {pos}/{len} [{bar:30}] {msg}  {elapsed_precise} ETA {eta_precise}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        bar.set_position(done);
        bar.enable_steady_tick(Duration::from_millis(500));
        self.bar = Some(bar);
    }

    fn generation(&mut self, row: &LogRow) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(row.generation);
                bar.set_message(Self::line(row));
            }
            None => eprintln!(
                "gen {} ({:.0} s): {}",
                row.generation,
                row.elapsed_s,
                Self::line(row)
            ),
        }
    }

    fn message(&mut self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use clap::Parser;
    use myogrip_train::reproduce::config::{AgentId, Config, Overrides, StartFile};
    use myogrip_train::run::Scale;
    use myogrip_world::emg_data::Participant;

    use super::*;

    #[derive(Parser)]
    struct Train {
        #[command(flatten)]
        args: TrainArgs,
    }

    fn config(scale: Scale, overrides: Overrides) -> Config {
        Config {
            scale,
            out: PathBuf::from("/tmp/t3"),
            participants: vec![Participant::A, Participant::F, Participant::A],
            datasets: vec![2, 1],
            seed: 5,
            emg_seed: 3,
            threads: 0,
            overrides,
            start: None,
            command_line: String::new(),
        }
    }

    /// The recorded `myogrip train` command builds the very settings the agent got.
    #[test]
    fn the_recorded_train_command_has_the_agents_settings() {
        let overrides = Overrides {
            generations: Some(2),
            population: Some(4),
        };
        for (scale, overrides) in [
            (Scale::Quick, overrides),
            (Scale::Paper, Overrides::default()),
        ] {
            let c = config(scale, overrides);
            for id in c.agents() {
                let [train, eval] = c.agent_commands(id);
                assert!(eval.contains("--positions 10"), "{eval}");
                let words = train.split_whitespace().skip(1);
                let args = Train::try_parse_from(words).unwrap().args;
                let settings = settings(&args).unwrap();
                assert_eq!(settings, c.settings(id).unwrap(), "{train}");
            }
        }
        // With a starting agent, for 3 and 2 channels alike.
        let name = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/data/agent-A1.myogrip"
        );
        let mut c = config(Scale::Quick, Overrides::default());
        c.start = Some(StartFile {
            name: name.to_string(),
            bytes: std::fs::read(name).unwrap(),
        });
        for id in c.agents() {
            let [train, _] = c.agent_commands(id);
            assert!(train.contains(&format!("--start {name}")), "{train}");
            let args = Train::try_parse_from(train.split_whitespace().skip(1))
                .unwrap()
                .args;
            let settings = settings(&args).unwrap();
            assert!(settings.start.is_some());
            assert_eq!((settings.sigma0, settings.generations), (0.2, 30));
            assert_eq!(settings.selection_placements, 4);
            assert_eq!(settings.train_objects.len(), 4);
            assert_eq!(settings, c.settings(id).unwrap(), "{train}");
        }
        // The built-in reference, as the quick scale's default names it.
        c.start = StartSpec::Reference.read().unwrap();
        for id in c.agents() {
            let [train, _] = c.agent_commands(id);
            assert!(train.contains("--start reference"), "{train}");
            let args = Train::try_parse_from(train.split_whitespace().skip(1))
                .unwrap()
                .args;
            assert_eq!(settings(&args).unwrap(), c.settings(id).unwrap(), "{train}");
        }
        // Without --start, quick adapts the reference and the paper's scale starts at 0;
        // a network the reference does not fit starts at 0 too.
        let parse = |extra: &[&str]| {
            let words = ["train", "--participant", "B", "--out", "x"];
            settings(
                &Train::try_parse_from(words.iter().chain(extra))
                    .unwrap()
                    .args,
            )
            .unwrap()
        };
        let quick = parse(&["--preset", "quick"]);
        let reference = quick.start.as_ref().expect("quick adapts by default");
        assert_eq!(reference.file, "reference");
        assert_eq!(
            reference.crc32c,
            myogrip_shared::protocol::image_crc32(myogrip_train::run::start::REFERENCE_MODEL)
        );
        assert_eq!((quick.sigma0, quick.generations), (0.2, 30));
        assert!(parse(&[]).start.is_none());
        assert!(
            parse(&["--preset", "quick", "--start", "none"])
                .start
                .is_none()
        );
        let small = parse(&["--preset", "quick", "--hidden", "4"]);
        assert!(small.start.is_none());
        assert_eq!(small.generations, 80);
        // Flags given explicitly win over the adaptation's budget.
        let words = [
            "train",
            "--participant",
            "A",
            "--preset",
            "quick",
            "--start",
            name,
        ];
        let more = [
            "--sigma0",
            "0.3",
            "--generations",
            "5",
            "--selection-placements",
            "1",
        ];
        let args = Train::try_parse_from(words.iter().chain(&more).chain(&["--out", "x"]))
            .unwrap()
            .args;
        let s = settings(&args).unwrap();
        assert_eq!(
            (s.sigma0, s.generations, s.selection_placements),
            (0.3, 5, 1)
        );
        // F at paper scale: 300 generations (2 channels), A: 250.
        let c = config(Scale::Paper, Overrides::default());
        let f = AgentId {
            participant: Participant::F,
            dataset: 1,
        };
        assert_eq!(c.settings(f).unwrap().generations, 300);
        let a = AgentId {
            participant: Participant::A,
            ..f
        };
        assert_eq!(c.settings(a).unwrap().generations, 250);
    }
    #[test]
    fn training_objects_are_a_comma_separated_list_defaulting_to_the_papers() {
        let parse = |extra: &[&str]| {
            let words = ["train", "--participant", "A", "--out", "x"];
            let t = Train::try_parse_from(words.iter().chain(extra)).unwrap();
            settings(&t.args).unwrap().train_objects
        };
        assert_eq!(parse(&[]), ["Cuboid0", "Sphere2"]);
        assert_eq!(
            parse(&["--preset", "quick", "--start", "none"]),
            ["Cuboid0", "Sphere2"]
        );
        // Adapting (quick's default) trains on four; the flag still wins.
        assert_eq!(
            parse(&["--preset", "quick"]),
            myogrip_train::run::ADAPT_TRAIN_OBJECTS
        );
        assert_eq!(
            parse(&["--preset", "quick", "--train-objects", "Capsule4,Cuboid0"]),
            ["Capsule4", "Cuboid0"]
        );
    }

    #[test]
    fn the_training_target_loss_is_a_percentage_in_tenths() {
        let parse = |v: &str| {
            let flag = format!("--train-target-loss={v}");
            Train::try_parse_from(["train", "--participant", "A", "--out", "x", &flag])
                .map(|t| settings(&t.args).unwrap().train_target_loss_per_mille)
        };
        assert_eq!(parse("5").unwrap(), 50);
        assert_eq!(parse("0.1").unwrap(), 1);
        assert_eq!(parse("0").unwrap(), 0);
        for bad in ["5.05", "100", "-1", "five"] {
            let err = parse(bad).unwrap_err().to_string();
            assert!(err.contains("--train-target-loss"), "{bad}: {err}");
        }
        let plain = Train::try_parse_from(["train", "--participant", "A", "--out", "x"]).unwrap();
        assert_eq!(
            settings(&plain.args).unwrap().train_target_loss_per_mille,
            0
        );
    }
}
