//! `checkpoint.bin`: everything a run needs to continue bit for bit — its settings, the
//! CMA-ES state before the next `ask`, the log rows so far and the last evaluated
//! population (the candidates for the final agent). postcard, so every f64 round-trips.
use std::path::Path;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use super::{LogRow, Settings, cma_config, write_atomic};
use crate::cmaes::{Cma, CmaCheckpoint};

/// Bumped whenever the layout changes; an older checkpoint is refused by name.
pub const TRAIN_STATE_VERSION: u32 = 7;
const MAGIC: &[u8; 8] = b"MYOGTRN\0";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    pub version: u32,
    pub settings: Settings,
    pub cma: CmaCheckpoint,
    pub rows: Vec<LogRow>,
    pub last_population: Vec<Vec<f64>>,
    /// Wall time spent so far over all sessions of the run.
    pub elapsed_s: f64,
}

impl TrainState {
    /// A new run: CMA-ES at `mean0` (the paper: 0, docs/method.md §6.10).
    pub fn new(settings: Settings, mean0: &[f64]) -> anyhow::Result<TrainState> {
        let cma = Cma::new(mean0, cma_config(&settings))?;
        Ok(TrainState {
            version: TRAIN_STATE_VERSION,
            settings,
            cma: cma.to_checkpoint(),
            rows: Vec::new(),
            last_population: Vec::new(),
            elapsed_s: 0.0,
        })
    }

    pub fn cma(&self) -> anyhow::Result<Cma> {
        Ok(Cma::from_checkpoint(self.cma.clone())?)
    }

    pub fn store(&mut self, cma: &Cma) {
        self.cma = cma.to_checkpoint();
    }

    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(self).context("encoding the checkpoint")?);
        write_atomic(path, &bytes)
    }

    pub fn read(path: &Path) -> anyhow::Result<TrainState> {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let Some(body) = bytes.strip_prefix(MAGIC) else {
            bail!("{}: not a myogrip training checkpoint", path.display());
        };
        // The version is the first field: read it alone, so that an older layout is named
        // rather than misparsed.
        let (version, _) = postcard::take_from_bytes::<u32>(body)
            .with_context(|| format!("{}: corrupt checkpoint", path.display()))?;
        if version != TRAIN_STATE_VERSION {
            bail!(
                "{}: checkpoint version {version}, this myogrip reads {TRAIN_STATE_VERSION} \
                 (version 1 predates the wiring, calibration and environment-1 settings, \
                 version 2 the training placements, version 3 the EMG full scale, version 4 \
                 the training target loss, version 5 the starting agent, version 6 the training objects)",
                path.display(),
            );
        }
        let state: TrainState = postcard::from_bytes(body)
            .with_context(|| format!("{}: corrupt checkpoint", path.display()))?;
        Ok(state)
    }
}
