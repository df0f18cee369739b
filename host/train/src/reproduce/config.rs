//! What a reproduction runs: the agents (participant × training dataset), their training
//! settings and the `myogrip train` / `myogrip eval` commands that rebuild each one alone.
use std::path::{Path, PathBuf};

use myogrip_world::emg_data::Participant;
use myogrip_world::emg_data::source::EmgSource;
use serde::Serialize;

use myogrip_shared::network::Topology;

use super::shell_word;
pub use crate::run::start::StartFile;
use crate::run::start::{StartAgent, StartSpec};
use crate::run::{MODEL_FILE, Scale, Settings};

/// Object positions per agent and object (0 nominal, then jittered).
pub const POSITIONS: u32 = 10;
/// The trainer's messages, per agent directory.
pub const NOTES_FILE: &str = "notes.txt";

/// What to reproduce and where.
#[derive(Clone, Debug)]
pub struct Config {
    pub scale: Scale,
    pub out: PathBuf,
    pub participants: Vec<Participant>,
    pub datasets: Vec<u8>,
    pub seed: u64,
    pub emg_seed: u64,
    /// 0 = one per core; does not change the result.
    pub threads: usize,
    pub overrides: Overrides,
    /// The trained agent every agent's CMA-ES starts at (`--start`; the CLI's default at
    /// the quick scale is the built-in reference), or none: the paper's start at 0.
    pub start: Option<StartFile>,
    /// The invocation, shell-quoted (the report names it).
    pub command_line: String,
}

/// Budget overrides of the scale (for smoke tests); `None` = the scale's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Overrides {
    pub generations: Option<u64>,
    pub population: Option<usize>,
}

/// One agent: a participant and its training dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AgentId {
    pub participant: Participant,
    pub dataset: u8,
}

impl AgentId {
    pub fn label(self) -> String {
        format!("{}-{}", self.participant.letter(), self.dataset)
    }

    /// Relative to the output directory.
    pub fn dir(self) -> PathBuf {
        Path::new("agents").join(self.label())
    }
}

impl Config {
    /// Participants × datasets in the order given, repeats dropped.
    pub fn agents(&self) -> Vec<AgentId> {
        let mut agents = Vec::new();
        for &participant in &self.participants {
            for &dataset in &self.datasets {
                let id = AgentId {
                    participant,
                    dataset,
                };
                if !agents.contains(&id) {
                    agents.push(id);
                }
            }
        }
        agents
    }

    /// The library recipe for `id` at this scale, with the overrides and the start.
    pub fn settings(&self, id: AgentId) -> anyhow::Result<Settings> {
        let emg = EmgSource::synthetic(id.participant, self.emg_seed);
        let mut s = Settings::recipe(self.scale, emg, id.participant.channels());
        s.dataset = id.dataset;
        s.seed = self.seed;
        if let Some(start) = &self.start {
            let topology = Topology {
                hidden: s.hidden,
                wiring: s.wiring,
                ..Topology::for_channels(id.participant.channels())
            };
            let agent = StartAgent::from_model(&start.name, &start.bytes, topology)?;
            s.start_at(agent, self.scale);
        }
        if let Some(g) = self.overrides.generations {
            s.generations = g;
        }
        if let Some(p) = self.overrides.population {
            s.population = p;
        }
        Ok(s)
    }

    /// `myogrip train` and `myogrip eval` commands that build and judge `id` alone.
    pub fn agent_commands(&self, id: AgentId) -> [String; 2] {
        let p = id.participant.letter();
        let (e, d) = (self.emg_seed, id.dataset);
        let dir = self.out.join(id.dir());
        let mut train = format!("myogrip train --participant {p} --emg-seed {e} --dataset {d}");
        train += &format!(" --seed {}", self.seed);
        if self.scale == Scale::Quick {
            train += " --preset quick";
        }
        if let Some(g) = self.overrides.generations {
            train += &format!(" --generations {g}");
        }
        if let Some(n) = self.overrides.population {
            train += &format!(" --population {n}");
        }
        // Quick's default is the reference: a run from 0 must say so to be rebuilt.
        match (&self.start, self.scale) {
            (Some(start), _) => train += &format!(" --start {}", shell_word(&start.name)),
            (None, Scale::Quick) => train += &format!(" --start {}", StartSpec::ZERO_WORD),
            (None, Scale::Paper) => {}
        }
        train += &format!(" --out {}", shell_word(&dir.display().to_string()));
        let model = shell_word(&dir.join(MODEL_FILE).display().to_string());
        let eval = format!(
            "myogrip eval --model {model} --participant {p} --emg-seed {e} --dataset {d} \
             --positions {POSITIONS} --json"
        );
        [train, eval]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn agents_are_participants_by_datasets_without_repeats() {
        let labels: Vec<String> = config(Scale::Quick, Overrides::default())
            .agents()
            .into_iter()
            .map(AgentId::label)
            .collect();
        assert_eq!(labels, ["A-2", "A-1", "F-2", "F-1"]);
    }
}
