//! `myogrip reproduce`: the paper's results (see [`myogrip_train::reproduce`]).
use std::path::PathBuf;

use clap::{Args, Subcommand};

use myogrip_shared::network::Topology;
use myogrip_train::cluster::Cluster;
use myogrip_train::conventional::classifier::Training;
use myogrip_train::reproduce::all::{self, AllConfig};
use myogrip_train::reproduce::config::{Config, Overrides, StartFile};
use myogrip_train::reproduce::shell_line;
use myogrip_train::reproduce::table3::{self, Ending};
use myogrip_train::reproduce::table4::{self, Table4Config};
use myogrip_train::run::Scale;
use myogrip_train::run::start::StartSpec;
use myogrip_world::emg_data::Participant;

#[derive(Subcommand, Debug)]
pub enum ReproduceCommand {
    /// Paper Table 3 and Fig. 4: participants × datasets agents pick up Cuboid0 and Sphere2.
    Table3(Table3Args),
    /// Paper Table 4: agent C-1 against the conventional 2-DOF hand on the 24 objects.
    Table4(Table4Args),
    /// Table 3 (with Fig. 4 and the Wilcoxon test) and Table 4 (with the grasp taxonomies)
    /// in DIR/table3 and DIR/table4, and one report of both (report.md, report.html).
    All(AllArgs),
}

#[derive(Args, Debug)]
pub struct AllArgs {
    #[command(flatten)]
    pub table3: Table3Args,
    #[command(flatten)]
    pub flight: FlightArgs,
}

/// How agents are trained (every reproduction that trains).
#[derive(Args, Debug)]
pub struct TrainingArgs {
    /// Training budget: quick (minutes per agent, adapting the built-in reference unless
    /// `--start` says otherwise) or paper (λ 50, 250/300 generations from 0); for Table 4
    /// also the positions per object (quick: 20, paper: 100).
    #[arg(long, value_enum)]
    pub scale: Scale,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Training seed (CMA-ES sampling), the same for every agent.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seed of the synthetic participants' EMG.
    #[arg(long, default_value_t = myogrip_world::emg_data::source::DEFAULT_EMG_SEED)]
    pub emg_seed: u64,
    /// Worker threads (0 = one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Override the scale's generations (smoke tests; recorded in the JSON).
    #[arg(long)]
    pub generations: Option<u64>,
    /// Override the scale's population λ (smoke tests; recorded in the JSON).
    #[arg(long)]
    pub population: Option<usize>,
    /// Where every agent's CMA-ES starts, as `myogrip train --start`: `reference` (the
    /// default at the quick scale), `none` (the paper's 0; the default at the paper's
    /// scale) or a trained model file. Recorded in the JSON and every agent's command.
    #[arg(long, value_name = "MODEL|reference|none")]
    pub start: Option<StartSpec>,
}

/// What Table 4 flies.
#[derive(Args, Debug)]
pub struct FlightArgs {
    /// Override the scale's positions per object.
    #[arg(long)]
    pub positions: Option<u32>,
    /// Objects to fly (default: all 24).
    #[arg(long, num_args = 1..)]
    pub object: Vec<String>,
    /// Do not draw the grasp pictures (they need Debian's Chromium).
    #[arg(long)]
    pub no_pictures: bool,
}

#[derive(Args, Debug)]
pub struct Table4Args {
    /// Agent C-1's training (DIR: agents/C-1/, conventional/, grasps/, table4.json, table4.md).
    #[command(flatten)]
    pub training: TrainingArgs,
    /// Fly this trained agent instead of training C-1 (its EMG must be participant C's,
    /// trained on dataset 1).
    #[arg(long, value_name = "MODEL", conflicts_with_all = ["start", "generations", "population"])]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub flight: FlightArgs,
}

#[derive(Args, Debug)]
pub struct Table3Args {
    /// DIR: agents/, table3.json, table3.md, fig4_*.png.
    #[command(flatten)]
    pub training: TrainingArgs,
    /// Participants, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "A,B,C,D,E,F", value_parser = parse_participant)]
    pub participants: Vec<Participant>,
    /// Training datasets, comma separated (each agent is evaluated on the other one).
    #[arg(long, value_delimiter = ',', default_value = "1,2",
          value_parser = clap::value_parser!(u8).range(1..=2))]
    pub datasets: Vec<u8>,
}

fn parse_participant(text: &str) -> Result<Participant, String> {
    Participant::parse(text).map_err(|e| e.to_string())
}

/// Every rank runs the same command: Table 3 spreads its agents over the ranks, Table 4
/// C-1's generations and both methods' episodes (docs/cluster.md).
pub fn run(cmd: &ReproduceCommand, cluster: &dyn Cluster) -> anyhow::Result<()> {
    match cmd {
        ReproduceCommand::Table3(args) => run_table3(args, cluster),
        ReproduceCommand::Table4(args) => run_table4(args, cluster),
        ReproduceCommand::All(args) => run_all(args, cluster),
    }
}

/// The reproduction of `participants` × `datasets` with `t`'s training.
fn config(
    t: &TrainingArgs,
    participants: Vec<Participant>,
    datasets: Vec<u8>,
) -> anyhow::Result<Config> {
    let words: Vec<String> = std::env::args().collect();
    Ok(Config {
        scale: t.scale,
        out: t.out.clone(),
        participants,
        datasets,
        seed: t.seed,
        emg_seed: t.emg_seed,
        threads: t.threads,
        overrides: Overrides {
            generations: t.generations,
            population: t.population,
        },
        // A reproduction trains the paper's network for every participant.
        start: t
            .start
            .clone()
            .unwrap_or_else(|| StartSpec::default_for(t.scale, Topology::PAPER))
            .read()?,
        command_line: shell_line(&words),
    })
}

/// Table 4 of `agent` (C-1's training, its participants and datasets replaced).
fn table4_config(agent: Config, model: Option<StartFile>, f: &FlightArgs) -> Table4Config {
    Table4Config {
        agent: Config {
            participants: vec![table4::AGENT.participant],
            datasets: vec![table4::AGENT.dataset],
            ..agent
        },
        model,
        positions: f.positions,
        objects: f.object.clone(),
        classifier: Training::default(),
        pictures: !f.no_pictures,
    }
}

/// Reports how a reproduction ended; Ctrl-C during training exits 130.
fn finish(ending: Ending, files: &[&str], out: &std::path::Path) -> anyhow::Result<()> {
    match ending {
        Ending::Written => {
            eprintln!("wrote {} in {}", files.join(", "), out.display());
            Ok(())
        }
        Ending::OtherRank => Ok(()),
        Ending::Interrupted { agent } => {
            eprintln!(
                "stopped while training agent {agent}; run the same command again to continue"
            );
            std::process::exit(130);
        }
    }
}

fn run_table3(args: &Table3Args, cluster: &dyn Cluster) -> anyhow::Result<()> {
    // As `myogrip train`; either way the checkpoints let a rerun continue.
    let stop = crate::train::stop_on_ctrl_c()?;
    let config = config(
        &args.training,
        args.participants.clone(),
        args.datasets.clone(),
    )?;
    let files = [table3::JSON_FILE, table3::MARKDOWN_FILE, "Fig. 4"];
    finish(
        table3::run(&config, stop, cluster)?,
        &files,
        &args.training.out,
    )
}

fn run_table4(args: &Table4Args, cluster: &dyn Cluster) -> anyhow::Result<()> {
    let stop = crate::train::stop_on_ctrl_c()?;
    let agent = config(&args.training, Vec::new(), Vec::new())?;
    let model = args.model.as_deref().map(StartFile::read).transpose()?;
    let config = table4_config(agent, model, &args.flight);
    let files = [table4::JSON_FILE, table4::MARKDOWN_FILE];
    finish(
        table4::run(&config, stop, cluster)?,
        &files,
        &args.training.out,
    )
}

fn run_all(args: &AllArgs, cluster: &dyn Cluster) -> anyhow::Result<()> {
    let stop = crate::train::stop_on_ctrl_c()?;
    let t = &args.table3;
    let table3 = config(&t.training, t.participants.clone(), t.datasets.clone())?;
    let table4 = table4_config(table3.clone(), None, &args.flight);
    let config = AllConfig { table3, table4 };
    let files = [all::MARKDOWN_FILE, all::HTML_FILE];
    finish(all::run(&config, stop, cluster)?, &files, &t.training.out)
}
