//! Real recordings: `--grasp FILE… --open FILE…` CSV files of raw EMG (read by
//! `cli::features::parse_csv`: one column per channel, one row per sample, optional header).
//!
//! - Each file is one measured block of its motion. The blocks are laid out alternately,
//!   grasp first, as the paper measured (G1, O1, G2, O2, …); when one list is longer, its
//!   remaining files follow in order.
//! - Values must be integer ADC counts in the `i16` range (the fixed-point chain's input;
//!   `emgmax`, the full scale of Eq. 23, is a model parameter, 8192 for a 14-bit ADC).
//! - `channels` picks the same columns (0-based index or header name) in every file; all
//!   files must then have the same channel count (1..=8).
//! - Any rate: the model's feature parameters take it (docs/method.md §6.4).
//! - Too short: see [`super::layout::dataset_ranges`] and the crate docs of
//!   [`super`]: a motion is cycled in order; less than two whole iEMG windows of a motion
//!   is an error naming the length needed.
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use myogrip_shared::emg::MAX_CHANNELS;

use super::{EmgRecording, Motion, MotionBlock};
use crate::cli::features::{parse_csv, rate_to_mhz};

/// Reads the files into one recording at `rate_hz`.
pub fn load_recording(
    grasp: &[PathBuf],
    open: &[PathBuf],
    rate_hz: f64,
    channels: Option<&[String]>,
) -> anyhow::Result<EmgRecording> {
    if grasp.is_empty() || open.is_empty() {
        bail!("a recording needs at least one --grasp file and one --open file");
    }
    let rate_mhz = rate_to_mhz(rate_hz)?;
    let mut order = Vec::new();
    for i in 0..grasp.len().max(open.len()) {
        if let Some(path) = grasp.get(i) {
            order.push((Motion::Grasp, path));
        }
        if let Some(path) = open.get(i) {
            order.push((Motion::Open, path));
        }
    }
    let mut recording = EmgRecording {
        rate_mhz,
        channels: 0,
        samples: Vec::new(),
        blocks: Vec::new(),
        source: describe(grasp, open),
    };
    for (motion, path) in order {
        let rows = read_block(path, channels)?;
        let width = rows.width;
        if recording.channels == 0 {
            recording.channels = width;
        } else if width != recording.channels {
            bail!(
                "{}: {width} channels, the first file has {}",
                path.display(),
                recording.channels
            );
        }
        recording.blocks.push(MotionBlock {
            motion,
            start: recording.samples.len(),
            len: rows.samples.len(),
        });
        recording.samples.extend(rows.samples);
    }
    recording.validate()?;
    Ok(recording)
}

struct Block {
    width: u8,
    samples: Vec<[i16; MAX_CHANNELS]>,
}

fn read_block(path: &Path, channels: Option<&[String]>) -> anyhow::Result<Block> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let recording = parse_csv(&text, path, channels)?;
    let width = recording.columns.len();
    if width > MAX_CHANNELS {
        bail!(
            "{}: {width} channels, at most {MAX_CHANNELS} (pick some with --channels)",
            path.display()
        );
    }
    let len = recording.columns.first().map_or(0, Vec::len);
    let mut samples = vec![[0i16; MAX_CHANNELS]; len];
    for (c, column) in recording.columns.iter().enumerate() {
        for (n, &x) in column.iter().enumerate() {
            if x.fract() != 0.0 || !(f32::from(i16::MIN)..=f32::from(i16::MAX)).contains(&x) {
                bail!(
                    "{}: sample {} of channel {} is {x}, not an integer ADC count in the i16 \
                     range",
                    path.display(),
                    n + 1,
                    recording.names[c]
                );
            }
            // Integral and in range: exact.
            samples[n][c] = x as i16;
        }
    }
    Ok(Block {
        // width ≤ MAX_CHANNELS = 8.
        width: width as u8,
        samples,
    })
}

fn describe(grasp: &[PathBuf], open: &[PathBuf]) -> String {
    let names = |files: &[PathBuf]| {
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!("recording (grasp: {}; open: {})", names(grasp), names(open))
}
