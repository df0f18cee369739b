//! The EMG a command runs on, as one set of flags shared by `myogrip train`, `myogrip eval`
//! and `myogrip-controller`: a built-in synthetic participant or real recordings.
use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use myogrip_shared::emg::PAPER_EMGMAX;

use crate::emg_data::Participant;
use crate::emg_data::files::rate_from_hz;
use crate::emg_data::source::{DEFAULT_EMG_SEED, EmgSource};

#[derive(Args, Debug, Clone)]
pub struct EmgArgs {
    /// Built-in synthetic participant A..F (F has 2 channels).
    #[arg(long, conflicts_with_all = ["grasp", "open"])]
    pub participant: Option<String>,
    /// Real recordings: CSV files of raw EMG while grasping (one measured block each).
    #[arg(long, num_args = 1.., requires = "open")]
    pub grasp: Vec<PathBuf>,
    /// Real recordings while opening the hand.
    #[arg(long, num_args = 1.., requires = "grasp")]
    pub open: Vec<PathBuf>,
    /// Sampling rate of the recordings (Hz); a model runs at the rate it was trained at.
    #[arg(long, default_value_t = 2667.683)]
    pub rate: f64,
    /// Electrodes to use (0-based column or header name), comma separated.
    #[arg(long, value_delimiter = ',')]
    pub channels: Option<Vec<String>>,
    /// Seed of the synthetic participant's EMG (the "recording"; not the training seed).
    #[arg(long, default_value_t = DEFAULT_EMG_SEED)]
    pub emg_seed: u64,
    /// Full scale of the recordings' ADC in their counts (Eq. 23's emgmax; the paper's
    /// 14-bit ADC: 8192, an 8-bit armband: 128); a model keeps it, and the firmware
    /// refuses one that does not match its ADC.
    #[arg(long, default_value_t = PAPER_EMGMAX, value_parser = clap::value_parser!(u16).range(1..))]
    pub full_scale: u16,
}

impl EmgArgs {
    /// The source these flags name.
    pub fn source(&self) -> anyhow::Result<EmgSource> {
        match &self.participant {
            Some(p) => Ok(EmgSource::synthetic(Participant::parse(p)?, self.emg_seed)),
            None if !self.grasp.is_empty() => Ok(EmgSource::Files {
                grasp: self.grasp.clone(),
                open: self.open.clone(),
                rate: rate_from_hz(self.rate)?,
                channels: self.channels.clone(),
                full_scale: self.full_scale,
            }),
            None => bail!("give --participant A..F or --grasp FILE… --open FILE…"),
        }
    }
}
