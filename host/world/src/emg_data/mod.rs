//! EMG data for the paper's tasks (docs/method.md §6.3, §6.4): recordings (the built-in synthetic
//! participants A–F or real CSV files), their split into datasets 1 and 2, the arrangement
//! into sequence 1 (environment 1) and sequence 2 (environment 2), the calibration of
//! `iemgmax`, and the per-step network inputs in both EMG time bases.
//!
//! # Pipeline
//! 1. An [`EmgRecording`]: raw `i16` ADC samples in recorded order, cut into motion blocks
//!    (grasp / open), as measured. [`synthetic::recording`] generates the paper's layout
//!    (16 alternating blocks of 200 iEMG frames, grasp first, 3200 frames per channel);
//!    [`files::load_recording`] reads `--grasp` / `--open` CSV files.
//! 2. [`layout::dataset_ranges`]: per motion, the first half of its iEMG frames (in
//!    recorded order) is dataset 1, the rest dataset 2. For the paper's alternating layout
//!    this is exactly the paper's in-order split of the 3200 frames into 1600 + 1600.
//! 3. [`calibrate`]: `iemgmax` per channel by `shared`'s [`Calibrator`] over the training
//!    dataset's samples in recorded order.
//! 4. [`EmgInputs::build`]: per control step the network's EMG inputs (Q2.14 features from
//!    `shared`'s fixed-point [`FeatureExtractor`]) and the step's motion label, computed
//!    once per (recording, dataset, sequence, time base) and shared by every individual.
//!
//! # Time bases (docs/method.md §6.2; `shared::model::TimeBase`)
//! - **paper**: the recording's iEMG frames are computed once in recorded order (as the
//!   paper measured them), then step `t` consumes the next frame of its motion, in order.
//! - **realtime** (what ships): the sequence is played as a raw sample stream: step `k`
//!   takes the samples of `shared`'s [`TickSchedule`] tick `k` from its motion's stream, a
//!   fresh [`FeatureExtractor`] runs over the stream exactly as the firmware would, and step
//!   `k` sees the latest complete frame after sample `tick_sample_index(k)`.
//!
//! **Too short** (docs/method.md §6.3): when a sequence needs more of a motion than the
//! dataset holds (always in realtime: sequence 2 needs 750 steps × 26.68 = 20008 grasp
//! samples, the paper's dataset holds 800 frames = 4000), the motion's blocks are cycled in
//! order; every such case is reported as a [`CycleNote`] that the tools print. A motion
//! with not one whole iEMG window in a dataset is an error naming the length needed.
//!
//! Where a run's EMG comes from (a synthetic participant or files, and the model's base
//! feature parameters) is [`source`]; with the `clap` feature, `args::EmgArgs` is the set of
//! flags that names it for `myogrip train`, `myogrip eval` and `myogrip-controller`.
//!
//! [`Calibrator`]: myogrip_shared::emg::Calibrator
//! [`FeatureExtractor`]: myogrip_shared::emg::FeatureExtractor
//! [`TickSchedule`]: myogrip_shared::emg::TickSchedule

#[cfg(feature = "clap")]
pub mod args;
pub mod files;
mod inputs;
pub mod layout;
pub mod source;
pub mod synthetic;

pub use inputs::{CycleNote, EmgInputs, PreparedEmg, Unit, calibrate, heldout_inputs, prepare};
pub use layout::{SEQUENCE_STEPS, Segment, segments, step_motions};
pub use synthetic::Participant;

use anyhow::bail;
use myogrip_shared::emg::MAX_CHANNELS;
use myogrip_shared::units::MilliHertz;

/// The motion the user performs while the EMG is measured: ϕ(t) of the fitness.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Motion {
    /// Fist clenching (flexor contraction).
    Grasp,
    /// Hand opening (extensor contraction).
    Open,
}

impl Motion {
    pub const BOTH: [Motion; 2] = [Motion::Grasp, Motion::Open];

    pub fn name(self) -> &'static str {
        match self {
            Motion::Grasp => "grasp",
            Motion::Open => "open",
        }
    }

    /// Index into per-motion arrays: grasp 0, open 1.
    pub fn index(self) -> usize {
        match self {
            Motion::Grasp => 0,
            Motion::Open => 1,
        }
    }
}

/// Dataset 1 (first half of the recording) or 2 (second half), docs/method.md §6.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dataset {
    One,
    Two,
}

impl Dataset {
    /// The held-out dataset of an agent trained on `self` (paper Fig. 2c).
    pub fn other(self) -> Dataset {
        match self {
            Dataset::One => Dataset::Two,
            Dataset::Two => Dataset::One,
        }
    }

    pub fn number(self) -> u8 {
        match self {
            Dataset::One => 1,
            Dataset::Two => 2,
        }
    }

    /// `1` or `2`.
    pub fn from_number(n: u8) -> anyhow::Result<Dataset> {
        match n {
            1 => Ok(Dataset::One),
            2 => Ok(Dataset::Two),
            _ => bail!("dataset {n}: the datasets are 1 and 2"),
        }
    }
}

/// Sequence 1 (environment 1, open/close learning) or 2 (environment 2, pickup).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sequence {
    One,
    Two,
}

impl Sequence {
    pub fn number(self) -> u8 {
        match self {
            Sequence::One => 1,
            Sequence::Two => 2,
        }
    }
}

/// One measurement of one motion: `len` samples from `start` of the recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotionBlock {
    pub motion: Motion,
    pub start: usize,
    pub len: usize,
}

/// Raw EMG in recorded order, cut into motion blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct EmgRecording {
    /// Sampling rate (as `FeatureParams::rate`).
    pub rate: MilliHertz,
    /// Channels in use, 1..=MAX_CHANNELS.
    pub channels: u8,
    /// One row per sample, ADC counts; entries past `channels` are 0.
    pub samples: Vec<[i16; MAX_CHANNELS]>,
    /// Contiguous, in recorded order, covering `samples` exactly.
    pub blocks: Vec<MotionBlock>,
    /// Where the data came from, for messages ("synthetic participant A, seed 1").
    pub source: String,
    /// The ADC's full scale, |count|: Eq. 23's `emgmax` for a model trained on it (8192
    /// for the paper's 14-bit ADC, 128 for an 8-bit armband).
    pub full_scale: u16,
}

impl EmgRecording {
    /// Checks the invariants documented on the fields.
    pub fn validate(&self) -> anyhow::Result<()> {
        if self.channels == 0 || usize::from(self.channels) > MAX_CHANNELS {
            bail!(
                "{}: {} channels, expected 1..={MAX_CHANNELS}",
                self.source,
                self.channels
            );
        }
        if self.rate.get() == 0 {
            bail!("{}: sampling rate 0", self.source);
        }
        let mut next = 0;
        for (i, block) in self.blocks.iter().enumerate() {
            if block.start != next || block.len == 0 {
                bail!(
                    "{}: block {i} starts at {} with {} samples; expected a non-empty block \
                     at {next}",
                    self.source,
                    block.start,
                    block.len
                );
            }
            next = block.start + block.len;
        }
        if next != self.samples.len() {
            bail!(
                "{}: blocks cover {next} of {} samples",
                self.source,
                self.samples.len()
            );
        }
        let used = usize::from(self.channels);
        if let Some(n) = self
            .samples
            .iter()
            .position(|s| s[used..].iter().any(|&v| v != 0))
        {
            bail!(
                "{}: sample {n} has data past channel {}",
                self.source,
                used - 1
            );
        }
        Ok(())
    }

    /// Samples of one motion in total.
    pub fn motion_samples(&self, motion: Motion) -> usize {
        self.blocks
            .iter()
            .filter(|b| b.motion == motion)
            .map(|b| b.len)
            .sum()
    }

    /// Duration of `samples` samples at this recording's rate, seconds.
    pub fn seconds(&self, samples: usize) -> f64 {
        samples as f64 / self.rate.hz()
    }
}
