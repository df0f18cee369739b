//! `myogrip features`: the iEMG of a raw EMG recording (CSV), window by window, through
//! shared's feature chain (its f32 high-pass, its window sum, its Eq. 23). Nothing here
//! re-implements a formula: this file reads, selects, slices and prints.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use myogrip_shared::emg::{
    HighpassCoeffsF32, HighpassF32, PAPER_HIGHPASS_HZ, PAPER_TEMG, iemg_sum_f32, normalise_f32,
};
use myogrip_world::emg_data::files::{parse_csv, rate_from_hz};

const AFTER_HELP: &str = "\
Input: a CSV file, one column per channel, one row per sample. A first row in which no field \
is a number is a header (its names label the output columns and can be used in --channels). \
Every row must have as many fields as the first.

Units: the output is in the file's units. A raw sum (the default) is the sum of |sample| over \
the window, in whatever the file holds (ADC counts, V, mV). --normalise prints Eq. 23, \
2*iemg/(full_scale*window) - 1, where --full-scale is the full-scale |emg| in the same units \
(default 8192: counts of the paper's 14-bit ADC; e.g. 2.5 for a file in volts of its \
-2.5..2.5 V input).

High-pass: by default the paper's 50 Hz software high-pass (2nd-order Butterworth, as in \
the firmware and the trainer) runs before the sum, so the numbers are the features a model \
sees, and DC offsets or motion artefacts in the recording do not swamp them. --highpass HZ \
sets another cut-off (between rate/1000 and rate/4); --no-highpass sums the samples as they \
are.

Windows: --window samples starting every --step samples (default: the window, i.e. \
non-overlapping as in the paper); a trailing partial window is dropped. Output: a header row \
start_sample,time_s,<channel names> (the header's names, or ch<column index>), then one row \
per window; start_sample is 0-based and time_s = start_sample / rate.";

/// Arguments of `myogrip features`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct FeaturesArgs {
    /// CSV of raw EMG (one column per channel, one row per sample, optional header row).
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Write the output CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Sampling rate of the recording in Hz.
    #[arg(long, value_name = "HZ", default_value_t = 2667.683)]
    pub rate: f64,
    /// Samples per window (TEMG).
    #[arg(long, value_name = "N", default_value_t = usize::from(PAPER_TEMG))]
    pub window: usize,
    /// Samples from one window's start to the next [default: the window].
    #[arg(long, value_name = "M")]
    pub step: Option<usize>,
    /// Columns to use, comma-separated, by 0-based index or header name [default: all].
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub channels: Option<Vec<String>>,
    /// High-pass cut-off in Hz, applied before the sum.
    #[arg(long, value_name = "HZ", default_value_t = PAPER_HIGHPASS_HZ)]
    pub highpass: u16,
    /// Do not high-pass: sum |sample| as recorded.
    #[arg(long)]
    pub no_highpass: bool,
    /// Print iemg_nm (Eq. 23) instead of the raw sum; needs --full-scale in file units.
    #[arg(long)]
    pub normalise: bool,
    /// Full-scale |emg| in file units, for --normalise.
    #[arg(long, value_name = "X", default_value_t = 8192.0)]
    pub full_scale: f32,
}

pub fn run(args: &FeaturesArgs) -> anyhow::Result<()> {
    let window = args.window;
    let step = args.step.unwrap_or(window);
    if window == 0 || step == 0 {
        bail!("--window and --step must be at least 1");
    }
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, not {}", args.rate);
    }
    if args.normalise && !(args.full_scale.is_finite() && args.full_scale > 0.0) {
        bail!("--full-scale must be positive, not {}", args.full_scale);
    }
    let cutoff = if args.no_highpass { 0 } else { args.highpass };
    let rate = rate_from_hz(args.rate)?;
    let coeffs = HighpassCoeffsF32::design(rate, cutoff)
        .with_context(|| format!("--highpass {cutoff} at --rate {}", args.rate))?;

    let text = std::fs::read_to_string(&args.input)
        .with_context(|| format!("reading {}", args.input.display()))?;
    let recording = parse_csv(&text, &args.input, args.channels.as_deref())?;
    let filtered: Vec<Vec<f32>> = recording
        .columns
        .iter()
        .map(|column| {
            let mut filter = HighpassF32::new(coeffs);
            column.iter().map(|&x| filter.process(x)).collect()
        })
        .collect();

    let written = match &args.out {
        Some(path) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("creating {}", path.display()))?;
            write_windows(
                std::io::BufWriter::new(file),
                args,
                &recording.names,
                &filtered,
            )
        }
        None => write_windows(std::io::stdout().lock(), args, &recording.names, &filtered),
    };
    match written {
        // A reader that stops early (`| head`) is not an error of ours.
        Err(err) if err.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other.context("writing the output"),
    }
}

/// The output CSV: header, then one row per complete window.
fn write_windows(
    mut out: impl Write,
    args: &FeaturesArgs,
    names: &[String],
    filtered: &[Vec<f32>],
) -> std::io::Result<()> {
    let window = args.window;
    let step = args.step.unwrap_or(window);
    write!(out, "start_sample,time_s")?;
    for name in names {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    let samples = filtered.first().map_or(0, Vec::len);
    let mut start: usize = 0;
    while let Some(end) = start.checked_add(window).filter(|&end| end <= samples) {
        write!(out, "{start},{:.6}", start as f64 / args.rate)?;
        for column in filtered {
            let sum = iemg_sum_f32(&column[start..end]);
            let value = if args.normalise {
                normalise_f32(sum, args.full_scale, window as f32)
            } else {
                sum
            };
            write!(out, ",{value}")?;
        }
        writeln!(out)?;
        let Some(next) = start.checked_add(step) else {
            break;
        };
        start = next;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use myogrip_shared::emg::{FeatureExtractorF32, FeatureParams};

    #[test]
    fn non_overlapping_windows_equal_the_streaming_reference_chain() {
        // Same filter, same sum, same order: the CLI's slices equal FeatureExtractorF32.
        let params = FeatureParams::paper_default(1);
        let mut chain = FeatureExtractorF32::new(&params).unwrap();
        let coeffs = HighpassCoeffsF32::design(params.rate, params.highpass_hz).unwrap();
        let mut filter = HighpassF32::new(coeffs);
        let samples: Vec<f32> = (0..500)
            .map(|n| ((n * 7919) % 2001 - 1000) as f32)
            .collect();
        let filtered: Vec<f32> = samples.iter().map(|&x| filter.process(x)).collect();
        let mut frame = 0;
        for &x in &samples {
            if chain.push(&[x]).is_some() {
                let start = frame * 5;
                assert_eq!(
                    chain.latest_iemg_sums()[0],
                    iemg_sum_f32(&filtered[start..start + 5])
                );
                frame += 1;
            }
        }
        assert_eq!(frame, 100);
    }
}
