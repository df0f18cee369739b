//! Per-step network inputs of a sequence in either time base, and the calibration.
use std::collections::HashMap;
use std::fmt;

use anyhow::{Context, anyhow, bail};
use myogrip_shared::emg::{
    CalibrationStatistic, Calibrator, FeatureExtractor, FeatureParams, MAX_CHANNELS, TickSchedule,
};
use myogrip_shared::model::{Model, TimeBase};

use super::layout::{MotionCursor, dataset_ranges, step_motions};
use super::{Dataset, EmgRecording, Motion, Sequence};

/// What a [`CycleNote`] counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Raw samples (realtime).
    Samples,
    /// iEMG frames (paper).
    Frames,
}

/// A sequence needed more of one motion than its dataset holds, so the motion's blocks
/// were cycled in order (docs/method.md §6.3). `Display` is the message the tools print.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleNote {
    pub source: String,
    pub dataset: Dataset,
    pub sequence: Sequence,
    pub time_base: TimeBase,
    pub motion: Motion,
    pub unit: Unit,
    /// Units the sequence read.
    pub needed: usize,
    /// Units in one pass over the dataset's blocks of this motion.
    pub available: usize,
    /// Blocks (or parts of blocks) in one pass.
    pub blocks: usize,
    /// Seconds per unit, for the message.
    pub unit_s: f64,
}

impl fmt::Display for CycleNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (base, unit) = match (self.time_base, self.unit) {
            (TimeBase::Realtime, Unit::Samples) => ("realtime", "samples"),
            (TimeBase::Paper, Unit::Samples) => ("paper", "samples"),
            (TimeBase::Realtime, Unit::Frames) => ("realtime", "iEMG frames"),
            (TimeBase::Paper, Unit::Frames) => ("paper", "iEMG frames"),
        };
        write!(
            f,
            "{}: dataset {} sequence {} ({base} time base) needs {} {unit} of {} EMG \
             ({:.2} s) but the dataset holds {} ({:.2} s) in {} block(s): they are cycled \
             in order {:.2} times (docs/method.md §6.3)",
            self.source,
            self.dataset.number(),
            self.sequence.number(),
            self.needed,
            self.motion.name(),
            self.needed as f64 * self.unit_s,
            self.available,
            self.available as f64 * self.unit_s,
            self.blocks,
            self.needed as f64 / self.available as f64,
        )
    }
}

/// The network's EMG inputs for every step of one sequence: precomputed once and shared by
/// every individual of a generation.
#[derive(Clone, Debug, PartialEq)]
pub struct EmgInputs {
    channels: usize,
    dataset: Dataset,
    sequence: Sequence,
    time_base: TimeBase,
    /// `steps × channels` Q2.14 features, step-major.
    features: Vec<i16>,
    motions: Vec<Motion>,
    sources: Vec<u32>,
    notes: Vec<CycleNote>,
}

impl EmgInputs {
    /// The inputs of `sequence` arranged from `dataset` of `recording`, with the features of
    /// `params` (its `iemgmax` is used as given: calibrate first) in `time_base`;
    /// `period_us` is the control period (realtime only).
    pub fn build(
        recording: &EmgRecording,
        params: &FeatureParams,
        dataset: Dataset,
        sequence: Sequence,
        time_base: TimeBase,
        period_us: u32,
    ) -> anyhow::Result<EmgInputs> {
        check_compatible(recording, params)?;
        let temg = usize::from(params.temg);
        let motions = step_motions(sequence);
        let unit = match time_base {
            TimeBase::Realtime => 1,
            TimeBase::Paper => temg,
        };
        let mut cursors = Vec::with_capacity(2);
        for motion in Motion::BOTH {
            let ranges = dataset_ranges(recording, temg, dataset, motion);
            let cursor = MotionCursor::new(ranges, unit)
                .ok_or_else(|| too_short(recording, temg, dataset, motion))?;
            cursors.push(cursor);
        }
        let channels = params.used_channels();
        let mut inputs = EmgInputs {
            channels,
            dataset,
            sequence,
            time_base,
            features: Vec::with_capacity(motions.len() * channels),
            motions,
            sources: Vec::new(),
            notes: Vec::new(),
        };
        match time_base {
            TimeBase::Realtime => {
                inputs.play_realtime(recording, params, period_us, &mut cursors)?
            }
            TimeBase::Paper => inputs.consume_frames(recording, params, &mut cursors)?,
        }
        let (unit, unit_s) = match time_base {
            TimeBase::Realtime => (Unit::Samples, recording.seconds(1)),
            TimeBase::Paper => (Unit::Frames, recording.seconds(temg)),
        };
        for (motion, cursor) in Motion::BOTH.into_iter().zip(&cursors) {
            if cursor.taken() > cursor.available() {
                inputs.notes.push(CycleNote {
                    source: recording.source.clone(),
                    dataset,
                    sequence,
                    time_base,
                    motion,
                    unit,
                    needed: cursor.taken(),
                    available: cursor.available(),
                    blocks: cursor.blocks(),
                    unit_s,
                });
            }
        }
        Ok(inputs)
    }

    /// Realtime: one fresh extractor over the sequence's sample stream, sampled on the
    /// shared tick schedule (push the sample, then tick, as the firmware does).
    fn play_realtime(
        &mut self,
        recording: &EmgRecording,
        params: &FeatureParams,
        period_us: u32,
        cursors: &mut [MotionCursor],
    ) -> anyhow::Result<()> {
        let mut schedule = TickSchedule::new(params.rate, period_us)
            .map_err(|e| anyhow!("control period {period_us} µs: {e}"))?;
        let mut extractor = FeatureExtractor::new(params).map_err(|e| anyhow!("{e}"))?;
        let steps = self.motions.len();
        while self.features.len() < steps * self.channels {
            // Ticks so far < steps: the step in progress.
            let motion = self.motions[schedule.ticks() as usize];
            let index = cursors[motion.index()].next_index();
            self.sources.push(source_index(index)?);
            extractor.push(&recording.samples[index][..self.channels]);
            if schedule.on_sample() {
                self.features.extend_from_slice(extractor.latest_frame());
            }
        }
        Ok(())
    }

    /// Paper: frames computed once over the recording in recorded order, then one frame of
    /// the step's motion per step.
    fn consume_frames(
        &mut self,
        recording: &EmgRecording,
        params: &FeatureParams,
        cursors: &mut [MotionCursor],
    ) -> anyhow::Result<()> {
        let frames = recorded_frames(recording, params)?;
        for step in 0..self.motions.len() {
            let motion = self.motions[step];
            let start = cursors[motion.index()].next_index();
            let frame = frames
                .get(&start)
                .context("internal: a dataset window is not a recorded frame")?;
            self.sources.push(source_index(start)?);
            self.features.extend_from_slice(&frame[..self.channels]);
        }
        Ok(())
    }

    /// Steps (Tgen).
    pub fn steps(&self) -> usize {
        self.motions.len()
    }

    /// EMG channels per step.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The Q2.14 features the network sees at step `index + 1`; empty past the end.
    pub fn features(&self, index: usize) -> &[i16] {
        let start = index.saturating_mul(self.channels);
        self.features
            .get(start..start.saturating_add(self.channels))
            .unwrap_or(&[])
    }

    /// ϕ at step `index + 1`.
    pub fn motion(&self, index: usize) -> Option<Motion> {
        self.motions.get(index).copied()
    }

    /// ϕ of every step.
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }

    /// Provenance, for checks and tools: realtime, the recording's sample index of every
    /// sample of the played stream, in order (tick `k` follows stream position
    /// `tick_sample_index(k)`, 1-based); paper, the first sample of the frame each step used.
    pub fn sources(&self) -> &[u32] {
        &self.sources
    }

    /// Where the dataset was too short and cycled.
    pub fn notes(&self) -> &[CycleNote] {
        &self.notes
    }

    pub fn dataset(&self) -> Dataset {
        self.dataset
    }

    pub fn sequence(&self) -> Sequence {
        self.sequence
    }

    pub fn time_base(&self) -> TimeBase {
        self.time_base
    }
}

fn source_index(index: usize) -> anyhow::Result<u32> {
    u32::try_from(index).context("recordings over 2³² samples are not supported")
}

fn check_compatible(recording: &EmgRecording, params: &FeatureParams) -> anyhow::Result<()> {
    recording.validate()?;
    params
        .validate()
        .map_err(|e| anyhow!("feature parameters: {e}"))?;
    if params.channels != recording.channels {
        bail!(
            "{}: {} channels, the feature parameters have {}",
            recording.source,
            recording.channels,
            params.channels
        );
    }
    if params.emgmax != recording.full_scale {
        bail!(
            "{}: full scale ±{} (--full-scale), the feature parameters are for ±{}",
            recording.source,
            recording.full_scale,
            params.emgmax
        );
    }
    if params.rate != recording.rate {
        bail!(
            "{}: recorded at {} Hz, the feature parameters are for {} Hz",
            recording.source,
            recording.rate.hz(),
            params.rate.hz()
        );
    }
    Ok(())
}

fn too_short(
    recording: &EmgRecording,
    temg: usize,
    dataset: Dataset,
    motion: Motion,
) -> anyhow::Error {
    let have: usize = recording
        .blocks
        .iter()
        .filter(|b| b.motion == motion)
        .map(|b| b.len)
        .sum();
    let per_step = match recording.rate.get() {
        0 => 0.0,
        rate => f64::from(rate) / 100_000.0,
    };
    anyhow!(
        "{}: the {} EMG holds {have} samples, too few for dataset {}: each dataset needs at \
         least one whole iEMG window of {temg} samples of each motion, so the {} EMG needs \
         at least {} samples (2 windows, each within one file); without cycling, the paper's \
         layout holds 8 blocks of 200 windows per motion and realtime sequence 2 reads \
         750 steps × {per_step:.2} samples of grasp",
        recording.source,
        motion.name(),
        dataset.number(),
        motion.name(),
        2 * temg,
    )
}

/// Every whole-window frame of the recording, computed in recorded order by the fixed
/// chain, keyed by its first sample.
fn recorded_frames(
    recording: &EmgRecording,
    params: &FeatureParams,
) -> anyhow::Result<HashMap<usize, [i16; MAX_CHANNELS]>> {
    let mut extractor = FeatureExtractor::new(params).map_err(|e| anyhow!("{e}"))?;
    let temg = usize::from(params.temg);
    let channels = params.used_channels();
    let mut frames = HashMap::new();
    for block in &recording.blocks {
        let usable = block.len / temg * temg;
        for index in block.start..block.start + usable {
            if let Some(frame) = extractor.push(&recording.samples[index][..channels]) {
                let mut row = [0; MAX_CHANNELS];
                row[..channels].copy_from_slice(frame);
                frames.insert(index + 1 - temg, row);
            }
        }
    }
    Ok(frames)
}

/// `base` with `iemgmax` per channel calibrated by `shared`'s [`Calibrator`] (computing
/// `statistic`) over the samples of `dataset` (both motions, whole windows, in recorded
/// order).
pub fn calibrate(
    recording: &EmgRecording,
    base: &FeatureParams,
    dataset: Dataset,
    statistic: CalibrationStatistic,
) -> anyhow::Result<FeatureParams> {
    check_compatible(recording, base)?;
    let temg = usize::from(base.temg);
    let mut ranges: Vec<_> = Motion::BOTH
        .into_iter()
        .flat_map(|m| dataset_ranges(recording, temg, dataset, m))
        .collect();
    ranges.sort_by_key(|r| r.start);
    let mut calibrator = Calibrator::with_statistic(base, statistic).map_err(|e| anyhow!("{e}"))?;
    let channels = base.used_channels();
    for range in ranges {
        for sample in &recording.samples[range] {
            calibrator.push_sample(&sample[..channels]);
        }
    }
    calibrator.finish().map_err(|e| {
        anyhow!(
            "{}: calibrating on dataset {}: {e}",
            recording.source,
            dataset.number()
        )
    })
}

/// Everything training on one dataset needs: the calibrated parameters and the inputs of
/// sequence 1 and 2 of the training dataset and of sequence 2 of the held-out one.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedEmg {
    /// `base` with `iemgmax` calibrated on the training dataset: the model's parameters.
    pub params: FeatureParams,
    pub dataset: Dataset,
    pub time_base: TimeBase,
    pub period_us: u32,
    /// Training dataset, sequence 1 (environment 1).
    pub env1: EmgInputs,
    /// Training dataset, sequence 2 (environment 2).
    pub env2: EmgInputs,
    /// The other dataset, sequence 2: selection of the final agent and evaluation.
    pub heldout_env2: EmgInputs,
}

impl PreparedEmg {
    /// Every cycling note of the three sequences.
    pub fn notes(&self) -> impl Iterator<Item = &CycleNote> {
        [&self.env1, &self.env2, &self.heldout_env2]
            .into_iter()
            .flat_map(EmgInputs::notes)
    }
}

/// Calibrates on `dataset` and builds its sequences 1 and 2 and the held-out sequence 2.
pub fn prepare(
    recording: &EmgRecording,
    base: &FeatureParams,
    dataset: Dataset,
    statistic: CalibrationStatistic,
    time_base: TimeBase,
    period_us: u32,
) -> anyhow::Result<PreparedEmg> {
    let params = calibrate(recording, base, dataset, statistic)?;
    let build = |d, s| EmgInputs::build(recording, &params, d, s, time_base, period_us);
    Ok(PreparedEmg {
        env1: build(dataset, Sequence::One)?,
        env2: build(dataset, Sequence::Two)?,
        heldout_env2: build(dataset.other(), Sequence::Two)?,
        params,
        dataset,
        time_base,
        period_us,
    })
}

/// The held-out sequence-2 inputs of `model` on `rec`: trained on `dataset`, evaluated on
/// the other one, with the model's own feature parameters, time base and control period.
pub fn heldout_inputs(
    model: &Model<'_>,
    rec: &EmgRecording,
    trained_on: Dataset,
) -> anyhow::Result<EmgInputs> {
    EmgInputs::build(
        rec,
        &model.features,
        trained_on.other(),
        Sequence::Two,
        model.time_base,
        model.control_period_us,
    )
    .context("the model's feature parameters do not fit the EMG recording")
}
