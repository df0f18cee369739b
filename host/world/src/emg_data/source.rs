//! Where a run's EMG comes from: a built-in synthetic participant or real recordings. One
//! place that turns the command line's choice into a recording and the model's base
//! feature parameters, for `train`, `eval` and the simulated controller alike.
use std::path::PathBuf;

use anyhow::Context;
use myogrip_shared::emg::FeatureParams;
use myogrip_shared::units::MilliHertz;
use serde::{Deserialize, Serialize};

use crate::emg_data::files::load_recording;
use crate::emg_data::synthetic::recording;
use crate::emg_data::{EmgRecording, Participant};

/// The seed of the synthetic participants' EMG noise unless a run names another: the
/// recording is the user's data, so it stays the same whatever the training seed.
pub const DEFAULT_EMG_SEED: u64 = 1;

/// The EMG of a run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EmgSource {
    /// A built-in synthetic participant, its recording generated from `seed`.
    Synthetic { participant: char, seed: u64 },
    /// Real CSV recordings (see [`crate::emg_data::files`]).
    Files {
        grasp: Vec<PathBuf>,
        open: Vec<PathBuf>,
        /// Sampling rate (exact, as the model stores it).
        #[serde(rename = "rate_mhz")]
        rate: MilliHertz,
        channels: Option<Vec<String>>,
        /// The ADC's full scale in the files' counts ([`EmgRecording::full_scale`]).
        full_scale: u16,
    },
}

impl EmgSource {
    pub fn synthetic(participant: Participant, seed: u64) -> EmgSource {
        EmgSource::Synthetic {
            participant: participant.letter(),
            seed,
        }
    }

    /// The recording, validated.
    pub fn load(&self) -> anyhow::Result<EmgRecording> {
        let rec = match self {
            EmgSource::Synthetic { participant, seed } => {
                let p = Participant::parse(&participant.to_string())?;
                recording(p, *seed)
            }
            EmgSource::Files {
                grasp,
                open,
                rate,
                channels,
                full_scale,
            } => load_recording(grasp, open, rate.hz(), channels.as_deref(), *full_scale)
                .context("loading the --grasp/--open recordings")?,
        };
        rec.validate()?;
        Ok(rec)
    }

    /// For messages and summaries.
    pub fn describe(&self) -> String {
        match self {
            EmgSource::Synthetic { participant, seed } => {
                format!("synthetic participant {participant} (EMG seed {seed})")
            }
            EmgSource::Files { grasp, open, .. } => {
                format!("{} grasp + {} open recordings", grasp.len(), open.len())
            }
        }
    }
}

/// The paper's feature parameters at the recording's rate and channel count, `iemgmax` not
/// yet calibrated.
pub fn base_params(rec: &EmgRecording) -> FeatureParams {
    FeatureParams {
        rate: rec.rate,
        emgmax: rec.full_scale,
        ..FeatureParams::paper_default(rec.channels)
    }
}
