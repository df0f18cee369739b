//! Real recordings: `--grasp FILE… --open FILE…` CSV files of raw EMG (read by
//! [`parse_csv`]: one column per channel, one row per sample, optional header; `myogrip
//! features` reads its input with it too).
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
use myogrip_shared::text::csv::{Fields, Lines};
use myogrip_shared::units::MilliHertz;

use super::{EmgRecording, Motion, MotionBlock};

/// Reads the files into one recording at `rate_hz`.
pub fn load_recording(
    grasp: &[PathBuf],
    open: &[PathBuf],
    rate_hz: f64,
    channels: Option<&[String]>,
    full_scale: u16,
) -> anyhow::Result<EmgRecording> {
    if grasp.is_empty() || open.is_empty() {
        bail!("a recording needs at least one --grasp file and one --open file");
    }
    let rate = rate_from_hz(rate_hz)?;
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
        rate,
        channels: 0,
        samples: Vec::new(),
        blocks: Vec::new(),
        source: describe(grasp, open),
        full_scale,
    };
    for (motion, path) in order {
        let rows = read_block(path, channels, full_scale)?;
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

fn read_block(path: &Path, channels: Option<&[String]>, full_scale: u16) -> anyhow::Result<Block> {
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
            if x.abs() > f32::from(full_scale) {
                bail!(
                    "{}: sample {} of channel {} is {x}, beyond the full scale ±{full_scale} \
                     (--full-scale: the ADC's full scale in the file's counts)",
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

/// The selected columns of a CSV recording, as read (file units).
#[derive(Debug, PartialEq)]
pub struct CsvColumns {
    /// Output name per selected column.
    pub names: Vec<String>,
    /// Samples per selected column, all of the same length.
    pub columns: Vec<Vec<f32>>,
}

/// A rate given in Hz as the millihertz that `FeatureParams` stores (the unit of shared's
/// filter design), rounded to the nearest mHz.
pub fn rate_from_hz(hz: f64) -> anyhow::Result<MilliHertz> {
    let mhz = (hz * 1000.0).round();
    if !(1.0..=f64::from(u32::MAX)).contains(&mhz) {
        bail!("--rate {hz} Hz is outside 0.001..=4294967.295 Hz");
    }
    Ok(MilliHertz::new(mhz as u32))
}

/// Parses a recording, keeping the `selection` columns (all when `None`). Errors name
/// `path:line:column`.
pub fn parse_csv(
    text: &str,
    path: &Path,
    selection: Option<&[String]>,
) -> anyhow::Result<CsvColumns> {
    let file = path.display();
    // Blank lines are no rows (a trailing one is common).
    let mut lines = Lines::new(text).filter(|(_, l)| !l.trim_ascii().is_empty());
    let Some((first_no, first)) = lines.next() else {
        bail!("{file}: no samples");
    };
    let first_fields: Vec<&str> = Fields::new(first, first_no).collect();
    let width = first_fields.len();
    let is_header = first_fields
        .iter()
        .all(|field| field.parse::<f64>().is_err());
    let header: Option<Vec<String>> =
        is_header.then(|| first_fields.iter().map(|&f| f.to_owned()).collect());

    let picked: Vec<usize> = match selection {
        None => (0..width).collect(),
        Some(list) => list
            .iter()
            .map(|item| resolve_column(item.trim(), header.as_deref(), width))
            .collect::<anyhow::Result<_>>()?,
    };
    if picked.is_empty() {
        bail!("--channels selects no column");
    }
    let names = picked
        .iter()
        .map(|&col| match &header {
            Some(names) => names[col].clone(),
            None => format!("ch{col}"),
        })
        .collect();
    let mut columns = vec![Vec::new(); picked.len()];
    let data = (!is_header)
        .then_some((first_no, first))
        .into_iter()
        .chain(lines);
    let mut row = Vec::with_capacity(width);
    for (line, text) in data {
        row.clear();
        row.extend(Fields::new(text, line));
        if row.len() != width {
            bail!(
                "{file}:{line}: row has {} fields, the first row has {width}",
                row.len()
            );
        }
        for (column, &col) in columns.iter_mut().zip(&picked) {
            let field = row[col];
            let value = Fields::new(field, line).next_f32().map_err(|_| {
                anyhow::anyhow!("{file}:{line}:{}: {field:?} is not a number", col + 1)
            })?;
            if !value.is_finite() {
                bail!(
                    "{file}:{line}:{}: {field:?} is not a finite number",
                    col + 1
                );
            }
            column.push(value);
        }
    }
    if columns[0].is_empty() {
        bail!("{file}: no samples");
    }
    Ok(CsvColumns { names, columns })
}

/// A `--channels` item: a 0-based column index or a header name.
fn resolve_column(item: &str, header: Option<&[String]>, width: usize) -> anyhow::Result<usize> {
    if let Ok(index) = item.parse::<usize>() {
        if index < width {
            return Ok(index);
        }
        bail!(
            "--channels {item}: the file has {width} columns (0..={})",
            width - 1
        );
    }
    match header {
        Some(names) => names
            .iter()
            .position(|name| name == item)
            .with_context(|| format!("--channels {item}: no such column in the header")),
        None => bail!("--channels {item}: the file has no header row to name columns"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, selection: Option<&[&str]>) -> anyhow::Result<CsvColumns> {
        let owned: Option<Vec<String>> =
            selection.map(|s| s.iter().map(|&item| item.to_owned()).collect());
        parse_csv(text, Path::new("emg.csv"), owned.as_deref())
    }

    #[test]
    fn header_is_detected_and_names_select_columns() {
        let rec = parse("a, b ,c\n1,2,3\n-4,5.5,6\n", Some(&["c", "0"])).unwrap();
        assert_eq!(rec.names, ["c", "a"]);
        assert_eq!(rec.columns, [vec![3.0, 6.0], vec![1.0, -4.0]]);
        let rec = parse("1,2\n3,4\n", None).unwrap();
        assert_eq!(rec.names, ["ch0", "ch1"]);
        assert_eq!(rec.columns, [vec![1.0, 3.0], vec![2.0, 4.0]]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let err = parse("x,y\n1,2\n3,abc\n", None).unwrap_err().to_string();
        assert_eq!(err, "emg.csv:3:2: \"abc\" is not a number");
        let err = parse("1,2\n3\n", None).unwrap_err().to_string();
        assert_eq!(err, "emg.csv:2: row has 1 fields, the first row has 2");
        let err = parse("1,NaN\n", None).unwrap_err().to_string();
        assert_eq!(err, "emg.csv:1:2: \"NaN\" is not a finite number");
        // A first row mixing numbers and text is data, and its text is reported.
        let err = parse("1,x\n", None).unwrap_err().to_string();
        assert_eq!(err, "emg.csv:1:2: \"x\" is not a number");
        assert!(
            parse("", None)
                .unwrap_err()
                .to_string()
                .contains("no samples")
        );
        assert!(
            parse("a,b\n", None)
                .unwrap_err()
                .to_string()
                .contains("no samples")
        );
        let err = parse("1,2\n", Some(&["5"])).unwrap_err().to_string();
        assert!(err.contains("2 columns"), "{err}");
        let err = parse("1,2\n", Some(&["emg"])).unwrap_err().to_string();
        assert!(err.contains("no header"), "{err}");
    }

    #[test]
    fn unselected_columns_may_hold_anything() {
        let rec = parse("t,emg,label\n0,5,rest\n1,-6,grasp\n", Some(&["emg"])).unwrap();
        assert_eq!(rec.columns, [vec![5.0, -6.0]]);
    }

    #[test]
    fn rate_conversion_is_checked() {
        assert_eq!(rate_from_hz(2667.683).unwrap(), MilliHertz::new(2_667_683));
        assert!(rate_from_hz(0.0001).is_err());
        assert!(rate_from_hz(5e6).is_err());
    }
}
