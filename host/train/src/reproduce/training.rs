//! Training one agent of a reproduction: start, resume or skip its `myogrip train` run,
//! and refuse a directory whose run was made with other settings.
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, bail};

use super::config::{AgentId, Config, NOTES_FILE};
use crate::cluster::Cluster;
use crate::run::{
    CHECKPOINT_FILE, Ending as RunEnding, LogRow, MODEL_FILE, Progress, Resume, Run, Settings,
    TrainState,
};

/// How an agent's model came to be.
pub(super) enum Trained {
    Before,
    Fresh { s: f64 },
    Resumed { generation: u64, s: f64 },
}

/// Trains `id` unless finished, its episodes spread over `cluster` (this process is its
/// rank 0; the others [`crate::run::spread::serve`]); `None` when Ctrl-C stopped the run.
pub(super) fn train_agent(
    config: &Config,
    id: AgentId,
    stop: &Arc<AtomicBool>,
    cluster: &dyn Cluster,
) -> anyhow::Result<Option<Trained>> {
    let dir = config.out.join(id.dir());
    let settings = config.settings(id)?;
    let finished = dir.join(MODEL_FILE).exists();
    let checkpoint = dir.join(CHECKPOINT_FILE);
    let state = checkpoint
        .exists()
        .then(|| TrainState::read(&checkpoint))
        .transpose()?;
    if let Some(state) = &state {
        same_settings(&state.settings, &settings, finished, &dir)?;
    }
    if finished {
        return Ok(Some(Trained::Before));
    }
    let run = Run {
        cluster,
        ..Run::new(dir.clone(), config.threads, stop.clone())
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut notes = Notes(dir.join(NOTES_FILE));
    let started = Instant::now();
    let (ending, generation) = match state {
        Some(state) => {
            let done = state.rows.len() as u64;
            let resume = Resume::generations(settings.generations);
            (run.resume(resume, &mut notes)?, Some(done))
        }
        None => (run.start(settings, &mut notes)?, None),
    };
    let s = started.elapsed().as_secs_f64();
    Ok(match (ending, generation) {
        (RunEnding::Interrupted, _) => None,
        (RunEnding::Finished, Some(generation)) => Some(Trained::Resumed { generation, s }),
        (RunEnding::Finished, None) => Some(Trained::Fresh { s }),
    })
}

/// Refuses a directory whose run was made with other settings (an unfinished one may
/// still get another generation count: resuming raises it).
fn same_settings(
    had: &Settings,
    want: &Settings,
    finished: bool,
    dir: &Path,
) -> anyhow::Result<()> {
    let mut had = had.clone();
    if !finished {
        had.generations = want.generations;
    }
    if had == *want {
        return Ok(());
    }
    bail!(
        "{} holds a run with other settings (λ {}, {} generations, {} hidden, seed {}, start \
         {}) than this command's (λ {}, {}, {}, {}, {}); remove it or choose another --out",
        dir.display(),
        had.population,
        had.generations,
        had.hidden,
        had.seed,
        start_name(&had),
        want.population,
        want.generations,
        want.hidden,
        want.seed,
        start_name(want)
    )
}

/// For messages: the starting agent's file, or the paper's start at 0.
fn start_name(s: &Settings) -> &str {
    s.start.as_ref().map_or("0", |a| a.file.as_str())
}

/// The run's messages go to the agent's `notes.txt` (a synthetic participant's EMG is
/// always cycled, so every agent has the same few notes) and generations stay quiet: stderr
/// keeps one line per agent.
struct Notes(PathBuf);

impl Progress for Notes {
    fn start(&mut self, _: u64, _: u64) {}
    fn generation(&mut self, _: &LogRow) {}
    fn message(&mut self, text: &str) {
        let append = || -> std::io::Result<()> {
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&self.0)?;
            writeln!(f, "{text}")
        };
        if let Err(e) = append() {
            eprintln!("{}: {e}; the note was: {text}", self.0.display());
        }
    }
    fn finish(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::config::Overrides;
    use crate::run::Scale;
    use myogrip_world::emg_data::Participant;

    fn config() -> Config {
        Config {
            scale: Scale::Quick,
            out: PathBuf::from("/tmp/t3"),
            participants: vec![Participant::A],
            datasets: vec![1],
            seed: 1,
            emg_seed: 1,
            threads: 0,
            overrides: Overrides::default(),
            start: None,
            command_line: String::new(),
        }
    }

    #[test]
    fn a_finished_run_with_another_budget_is_refused() {
        let c = config();
        let id = c.agents()[0];
        let want = c.settings(id).unwrap();
        let mut had = want.clone();
        had.generations = 2;
        let dir = Path::new("/x");
        assert!(same_settings(&had, &want, false, dir).is_ok());
        let err = same_settings(&had, &want, true, dir)
            .unwrap_err()
            .to_string();
        assert!(err.contains("2 generations") && err.contains("/x"), "{err}");
        had.population = 6;
        assert!(same_settings(&had, &want, false, dir).is_err());
    }
}
