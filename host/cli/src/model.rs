//! `myogrip model`: create and inspect model files (format: `myogrip_shared::model`).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use myogrip_shared::emg::{Calibrator, FeatureParams, MAX_CHANNELS, PAPER_EMGMAX};
use myogrip_shared::joints::{JOINTS, TOUCH_COUNT};
use myogrip_shared::model::{CRC_LEN, Header, JointTable, Model, TimeBase, WeightFormat};

use myogrip_world::emg_data::files::{parse_csv, rate_from_hz};
use myogrip_world::files;
use myogrip_world::model_file::random_model;

#[derive(clap::Subcommand, Debug)]
pub enum ModelCommand {
    /// Write a model with seeded random weights N(0, 0.5²) and the default parameters.
    Init(InitArgs),
    /// Print a model file's header, fields and per-layer weight statistics.
    Inspect(InspectArgs),
    /// Rewrite a model file of an older format version in the current one (in place,
    /// atomically); a current file is left as it is.
    Upgrade(UpgradeArgs),
}

#[derive(clap::Args, Debug)]
pub struct UpgradeArgs {
    /// The model file.
    pub file: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct InitArgs {
    /// Seed of the weights (ChaCha8): the same seed gives the same file.
    #[arg(long)]
    pub seed: u64,
    /// Output file. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// EMG channels (inputs = channels + 5 touch sensors).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=MAX_CHANNELS as i64))]
    pub channels: u8,
    /// Calibrate each channel's iemgmax (Eq. 25) on this recording: a CSV of integer ADC
    /// counts as `myogrip features` reads it, one column per channel (sets --channels).
    #[arg(long, value_name = "CSV", conflicts_with = "channels")]
    pub calibrate: Option<PathBuf>,
    /// Sampling rate the model runs at (and --calibrate's recording was taken at), Hz.
    #[arg(long, value_name = "HZ", default_value_t = 2667.683)]
    pub rate: f64,
    /// Full-scale |emg| in ADC counts (emgmax of Eq. 23): 8192 for the 14-bit ADC.
    #[arg(long, value_name = "COUNTS", default_value_t = PAPER_EMGMAX)]
    pub emgmax: u16,
    /// Replace an existing file (atomically).
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// The model file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Check the signature against this public key (SPKI PEM); exits non-zero when it
    /// does not verify (unsigned, another signer, or a bad signature).
    #[arg(long, value_name = "PUB")]
    pub verify_key: Option<PathBuf>,
}

pub fn run(cmd: &ModelCommand) -> anyhow::Result<()> {
    match cmd {
        ModelCommand::Init(args) => init(args),
        ModelCommand::Inspect(args) => inspect(args),
        ModelCommand::Upgrade(args) => upgrade(args),
    }
}

fn upgrade(args: &UpgradeArgs) -> anyhow::Result<()> {
    let path = &args.file;
    let bytes = fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let (version, current) = myogrip_world::model_file::in_current_format(&bytes)
        .with_context(|| format!("{} is not a valid model file", path.display()))?;
    if current == bytes {
        println!("{}: already format version {version}", path.display());
        return Ok(());
    }
    write_atomically(path, &current, true)?;
    println!(
        "{}: format version {version} rewritten as version {}",
        path.display(),
        myogrip_shared::model::FORMAT_VERSION
    );
    Ok(())
}

fn init(args: &InitArgs) -> anyhow::Result<()> {
    let mut features = FeatureParams::paper_default(args.channels);
    features.rate = rate_from_hz(args.rate)?;
    features.emgmax = args.emgmax;
    if let Some(path) = &args.calibrate {
        features = calibrate(path, features)?;
        println!(
            "calibrated iemgmax on {}: {:?}",
            path.display(),
            &features.iemgmax[..features.used_channels()]
        );
    }
    let file = random_model(features, args.seed)?;
    write_atomically(&args.out, &file, args.force)
        .with_context(|| format!("{}", args.out.display()))?;
    println!(
        "wrote {} ({} bytes, seed {})",
        args.out.display(),
        file.len(),
        args.seed
    );
    Ok(())
}

/// `features` with one channel per column of the recording at `path` and each channel's
/// iemgmax measured on it (`shared::emg::Calibrator`).
fn calibrate(path: &Path, features: FeatureParams) -> anyhow::Result<FeatureParams> {
    let text = fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let recording = parse_csv(&text, path, None)?;
    let channels = recording.columns.len();
    if channels > MAX_CHANNELS {
        bail!(
            "{}: {channels} columns, at most {MAX_CHANNELS} channels",
            path.display()
        );
    }
    let features = FeatureParams {
        rate: features.rate,
        emgmax: features.emgmax,
        ..FeatureParams::paper_default(channels as u8)
    };
    let mut calibrator =
        Calibrator::new(&features).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut sample = vec![0i16; channels];
    for n in 0..recording.columns[0].len() {
        for (value, column) in sample.iter_mut().zip(&recording.columns) {
            let x = column[n];
            if x.fract() != 0.0 || !(f32::from(i16::MIN)..=f32::from(i16::MAX)).contains(&x) {
                bail!(
                    "{}: sample {} is {x}, not an i16 ADC count",
                    path.display(),
                    n + 1
                );
            }
            *value = x as i16;
        }
        calibrator.push_sample(&sample);
    }
    calibrator
        .finish()
        .map_err(|e| anyhow!("{}: too short to calibrate ({e:?})", path.display()))
}

/// Writes `path` whole or not at all; without `force` an existing `path` is kept.
fn write_atomically(path: &Path, bytes: &[u8], force: bool) -> anyhow::Result<()> {
    let existing = if force {
        files::Existing::Replace
    } else {
        files::Existing::Keep
    };
    files::write_atomic(path, bytes, existing).map_err(|e| {
        let exists = e
            .root_cause()
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::AlreadyExists);
        if exists {
            anyhow!("exists (pass --force to replace it)")
        } else {
            e
        }
    })
}

fn inspect(args: &InspectArgs) -> anyhow::Result<()> {
    let path = args.file.display();
    let bytes = fs::read(&args.file).with_context(|| format!("{path}"))?;
    let (header, model) = Model::decode_with_header(&bytes).map_err(|e| anyhow!("{path}: {e}"))?;
    let key = args
        .verify_key
        .as_deref()
        .map(myogrip_keys::read_public_key)
        .transpose()?;
    let signature = Signature::of(&bytes, key.as_ref());
    let report = Report::new(&bytes, header, &model);
    if args.json {
        let mut json = report.json(&model);
        json["signature"] = signature.json();
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        report.print(&model);
        signature.print();
    }
    if key.is_some() && signature.verified != Some(true) {
        bail!("{path}: the signature does not verify with the given key");
    }
    Ok(())
}

/// The signature block as `inspect` shows it.
struct Signature {
    /// `None` for a format version without a signature block.
    block: Option<myogrip_shared::model::SignatureBlock>,
    /// Against the `--verify-key` (`None` without one).
    verified: Option<bool>,
}

impl Signature {
    fn of(bytes: &[u8], key: Option<&ed25519_dalek::VerifyingKey>) -> Signature {
        let block = myogrip_shared::model::SignatureBlock::of(bytes);
        let verified = key.map(|k| myogrip_keys::check(bytes, k).is_some_and(|c| c.verified));
        Signature { block, verified }
    }

    fn key_id(&self) -> Option<String> {
        self.block
            .filter(|b| !b.is_unsigned())
            .map(|b| crate::keys::hex(&b.key_id))
    }

    fn print(&self) {
        let signer = match (self.block, self.key_id()) {
            (None, _) => "none (a format version without signatures)".to_owned(),
            (Some(_), None) => "unsigned".to_owned(),
            (Some(_), Some(id)) => format!("key id {id}"),
        };
        println!("signature       {signer}");
        if let Some(b) = self.block {
            println!("counter         {}", b.counter);
        }
        match self.verified {
            Some(true) => println!("verified        yes"),
            Some(false) => println!("verified        NO"),
            None => println!("verified        (no --verify-key)"),
        }
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "key_id": self.key_id(),
            "counter": self.block.map(|b| b.counter),
            "verified": self.verified,
        })
    }
}

/// Statistics of one layer's quantised weights.
struct LayerStats {
    name: &'static str,
    count: usize,
    shift: u8,
    min: f64,
    max: f64,
    mean: f64,
    std: f64,
    saturated: f64,
}

impl LayerStats {
    fn new(name: &'static str, bytes: &[u8], shift: u8) -> LayerStats {
        let q: Vec<i16> = bytes
            .chunks_exact(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]))
            .collect();
        let scale = 2f64.powi(-i32::from(shift));
        let values: Vec<f64> = q.iter().map(|&v| f64::from(v) * scale).collect();
        let count = values.len();
        let n = count.max(1) as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let saturated = q.iter().filter(|&&v| v.unsigned_abs() >= 32767).count() as f64 / n;
        LayerStats {
            name,
            count,
            shift,
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean,
            std: var.sqrt(),
            saturated,
        }
    }
}

struct Report {
    size: usize,
    header: Header,
    crc: u32,
    layers: [LayerStats; 2],
}

impl Report {
    fn new(bytes: &[u8], header: Header, model: &Model<'_>) -> Report {
        // Decoding succeeded, so the CRC is where the header says.
        let mut crc = [0u8; CRC_LEN];
        crc.copy_from_slice(&bytes[header.crc_end() - CRC_LEN..header.crc_end()]);
        let q = model.quant_weights();
        let (hidden, output) = q.bytes.split_at(2 * model.topology.hidden_weight_count());
        Report {
            size: bytes.len(),
            header,
            crc: u32::from_le_bytes(crc),
            layers: [
                LayerStats::new("hidden", hidden, q.hidden_shift),
                LayerStats::new("output", output, q.output_shift),
            ],
        }
    }

    fn print(&self, m: &Model<'_>) {
        let t = m.topology;
        let f = &m.features;
        let channels = usize::from(f.channels);
        println!("size            {} bytes", self.size);
        println!("format version  {}", self.header.version);
        println!("flags           0x{:04x}", self.header.flags);
        println!("body length     {} bytes", self.header.body_len);
        println!("crc32           0x{:08x}", self.crc);
        println!(
            "topology        {} inputs ({channels} EMG + {TOUCH_COUNT} touch), {} hidden, {} outputs, {} wiring",
            t.inputs,
            t.hidden,
            t.outputs,
            t.wiring.name()
        );
        println!("parameters      {}", t.param_count());
        println!(
            "features        rate {}, TEMG {}, {} channels, high-pass {} Hz, emgmax {}",
            f.rate, f.temg, f.channels, f.highpass_hz, f.emgmax
        );
        println!(
            "iemgmax         {:?}",
            &f.iemgmax[..channels.min(f.iemgmax.len())]
        );
        println!(
            "control period  {} µs ({:.3} Hz)",
            m.control_period_us,
            1e6 / f64::from(m.control_period_us)
        );
        println!("time base       {}", time_base_name(m.time_base));
        let default = if m.joints == JointTable::DEFAULT {
            "matches"
        } else {
            "DIFFERS FROM"
        };
        println!("joint table     ({default} shared::joints)");
        for (joint, range) in JOINTS.iter().zip(m.joints.0.iter()) {
            println!(
                "  {:<10} {:>8.2} .. {:>7.2} deg",
                joint.name,
                f64::from(range.min) / 100.0,
                f64::from(range.max) / 100.0
            );
        }
        println!("weight format   {}", weight_format_name(m.weight_format));
        println!(
            "{:<8} {:>6} {:>5} {:>10} {:>10} {:>10} {:>10} {:>9}",
            "layer", "count", "shift", "min", "max", "mean", "std", "saturated"
        );
        for l in &self.layers {
            println!(
                "{:<8} {:>6} {:>5} {:>10.5} {:>10.5} {:>10.5} {:>10.5} {:>9.4}",
                l.name, l.count, l.shift, l.min, l.max, l.mean, l.std, l.saturated
            );
        }
    }

    fn json(&self, m: &Model<'_>) -> serde_json::Value {
        let f = &m.features;
        let channels = usize::from(f.channels).min(f.iemgmax.len());
        let joints: Vec<_> = JOINTS
            .iter()
            .zip(m.joints.0.iter())
            .map(|(j, r)| serde_json::json!({"name": j.name, "min_cdeg": r.min, "max_cdeg": r.max}))
            .collect();
        let WeightFormat::I16Pow2 {
            hidden_shift,
            output_shift,
        } = m.weight_format;
        let layers: Vec<_> = self
            .layers
            .iter()
            .map(|l| {
                serde_json::json!({
                    "layer": l.name, "count": l.count, "shift": l.shift, "min": l.min,
                    "max": l.max, "mean": l.mean, "std": l.std, "saturated_fraction": l.saturated,
                })
            })
            .collect();
        serde_json::json!({
            "size": self.size,
            "format_version": self.header.version,
            "flags": self.header.flags,
            "body_len": self.header.body_len,
            "crc32": format!("0x{:08x}", self.crc),
            "topology": {
                "inputs": m.topology.inputs,
                "hidden": m.topology.hidden,
                "outputs": m.topology.outputs,
                "wiring": m.topology.wiring.name(),
            },
            "param_count": m.topology.param_count(),
            "features": {
                "rate_mhz": f.rate.get(),
                "temg": f.temg,
                "channels": f.channels,
                "highpass_hz": f.highpass_hz,
                "emgmax": f.emgmax,
                "iemgmax": &f.iemgmax[..channels],
            },
            "control_period_us": m.control_period_us,
            "time_base": time_base_name(m.time_base),
            "joint_table": joints,
            "joint_table_is_default": m.joints == JointTable::DEFAULT,
            "weight_format": {
                "kind": "i16_pow2",
                "hidden_shift": hidden_shift,
                "output_shift": output_shift,
            },
            "layers": layers,
        })
    }
}

fn time_base_name(t: TimeBase) -> &'static str {
    match t {
        TimeBase::Realtime => "realtime",
        TimeBase::Paper => "paper",
    }
}

fn weight_format_name(w: WeightFormat) -> String {
    match w {
        WeightFormat::I16Pow2 {
            hidden_shift,
            output_shift,
        } => format!(
            "i16, per-layer power-of-two shift (hidden 2^-{hidden_shift}, output 2^-{output_shift})"
        ),
    }
}
