//! `myogrip reproduce`: the paper's results (see [`myogrip_train::reproduce`]).
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};

use myogrip_train::reproduce::config::{Config, Overrides, StartFile};
use myogrip_train::reproduce::shell_line;
use myogrip_train::reproduce::table3::{self, Ending};
use myogrip_train::run::Scale;
use myogrip_world::emg_data::Participant;

#[derive(Subcommand, Debug)]
pub enum ReproduceCommand {
    /// Paper Table 3 and Fig. 4: participants × datasets agents pick up Cuboid0 and Sphere2.
    Table3(Table3Args),
}

#[derive(Args, Debug)]
pub struct Table3Args {
    /// Training budget: quick (minutes per agent) or paper (λ 50, 250/300 generations).
    #[arg(long, value_enum)]
    pub scale: Scale,
    /// Output directory (agents/, table3.json, table3.md, fig4_*.png).
    #[arg(long)]
    pub out: PathBuf,
    /// Participants, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "A,B,C,D,E,F", value_parser = parse_participant)]
    pub participants: Vec<Participant>,
    /// Training datasets, comma separated (each agent is evaluated on the other one).
    #[arg(long, value_delimiter = ',', default_value = "1,2",
          value_parser = clap::value_parser!(u8).range(1..=2))]
    pub datasets: Vec<u8>,
    /// Training seed (CMA-ES sampling), the same for every agent.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seed of the synthetic participants' EMG.
    #[arg(long, default_value_t = myogrip_world::emg_data::source::DEFAULT_EMG_SEED)]
    pub emg_seed: u64,
    /// Worker threads (0 = one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Override the scale's generations (smoke tests; recorded in table3.json).
    #[arg(long)]
    pub generations: Option<u64>,
    /// Override the scale's population λ (smoke tests; recorded in table3.json).
    #[arg(long)]
    pub population: Option<usize>,
    /// Start every agent's CMA-ES at this trained agent instead of at 0 (as `myogrip
    /// train --start`; recorded in table3.json and in every agent's command).
    #[arg(long, value_name = "MODEL")]
    pub start: Option<PathBuf>,
}

fn parse_participant(text: &str) -> Result<Participant, String> {
    Participant::parse(text).map_err(|e| e.to_string())
}

pub fn run(cmd: &ReproduceCommand) -> anyhow::Result<()> {
    match cmd {
        ReproduceCommand::Table3(args) => run_table3(args),
    }
}

fn run_table3(args: &Table3Args) -> anyhow::Result<()> {
    // As `myogrip train`; either way the checkpoints let a rerun continue.
    let stop = crate::train::stop_on_ctrl_c()?;
    let words: Vec<String> = std::env::args().collect();
    let config = Config {
        scale: args.scale,
        out: args.out.clone(),
        participants: args.participants.clone(),
        datasets: args.datasets.clone(),
        seed: args.seed,
        emg_seed: args.emg_seed,
        threads: args.threads,
        overrides: Overrides {
            generations: args.generations,
            population: args.population,
        },
        start: args
            .start
            .as_ref()
            .map(|path| -> anyhow::Result<StartFile> {
                let bytes =
                    std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
                Ok(StartFile {
                    name: path.display().to_string(),
                    bytes,
                })
            })
            .transpose()?,
        command_line: shell_line(&words),
    };
    match table3::run(&config, stop)? {
        Ending::Written => {
            let files = [table3::JSON_FILE, table3::MARKDOWN_FILE];
            eprintln!(
                "wrote {} and Fig. 4 in {}",
                files.join(", "),
                args.out.display()
            );
            Ok(())
        }
        Ending::Interrupted { agent } => {
            eprintln!(
                "stopped while training agent {agent}; run the same command again to continue"
            );
            std::process::exit(130);
        }
    }
}
