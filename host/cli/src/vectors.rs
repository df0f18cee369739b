//! Test vectors as files (`shared/vectors/`): EMG samples → features → network outputs →
//! joint-target frames, produced here by `myogrip-shared`'s fixed-point chain and replayed
//! by every other implementation that must agree bit for bit (the host tests now, the
//! firmware under QEMU later). `myogrip vectors` ([`run`]) checks them; `--regenerate`
//! rewrites them.
//!
//! Files:
//! - `model.myogrip` — a seeded random model (8-30-16, full wiring: the largest network), its
//!   `iemgmax` calibrated on `emg.csv` so the Eq. 25 scaling is exercised with values other
//!   than 1, signed with the test key (firmware/keys) at counter 1; `model-layered.myogrip`
//!   — the same with the paper's layered wiring;
//! - `emg.csv` — raw 14-bit samples, one column per channel: rest, grasp (flexor channel 0
//!   strong), open (extensor channel 1 strong), with DC offset and samples at both rails;
//! - `features.csv` — every feature frame: index, the 1-based sample it completed on, the
//!   raw window sums (Q4 counts), iemg_nm and the features, Q2.14;
//! - `ticks.csv` — every control tick on the shared schedule: the sample it followed, the
//!   touch mask fed in, the network outputs (Q2.14) and the joint targets (centidegrees);
//! - `frames.log` — the joint-target frames of every tick, candump log format, stamped
//!   with the tick's time;
//! - `ticks-layered.csv`, `frames-layered.log` — the same for `model-layered.myogrip`.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use myogrip_can::candump;
use myogrip_shared::emg::{Calibrator, FeatureExtractor, FeatureParams, TickSchedule};
use myogrip_shared::fixed::ACT_ONE;
use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};
use myogrip_shared::model::Model;
use myogrip_shared::network::{NetworkQ, Topology, Wiring, targets_centideg};
use myogrip_shared::protocol::{JointAngles, Message, encode_raw};
use myogrip_world::model_file;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Seed of the vectors' EMG noise and model weights.
pub const SEED: u64 = 20_261_212;
/// Samples in `emg.csv`: 1.5 s at the paper's rate, 150 ticks.
pub const SAMPLES: usize = 4_002;
const CHANNELS: u8 = 3;
/// The interface name written into `frames.log`.
pub const IFACE: &str = "can0";

/// One vector file: name inside the vectors folder and its exact bytes.
pub struct VectorFile {
    pub name: &'static str,
    pub bytes: Vec<u8>,
}

/// The EMG of `emg.csv`: per sample, `CHANNELS` values in the 14-bit ADC range.
pub fn synthetic_emg() -> Vec<[i16; CHANNELS as usize]> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let noise = Normal::new(0.0f32, 1.0).expect("unit normal");
    // (samples, amplitude per channel in counts): rest, grasp, rest, open, grasp at the rails.
    let phases: [(usize, [f32; 3]); 5] = [
        (700, [30.0, 30.0, 20.0]),
        (1200, [1800.0, 350.0, 900.0]),
        (500, [40.0, 40.0, 30.0]),
        (1100, [300.0, 1600.0, 500.0]),
        (502, [9000.0, 200.0, 100.0]),
    ];
    let dc = [200.0f32, -150.0, 60.0];
    let mut out = Vec::with_capacity(SAMPLES);
    for (len, amp) in phases {
        for _ in 0..len {
            let mut s = [0i16; 3];
            for c in 0..3 {
                let v = dc[c] + amp[c] * noise.sample(&mut rng);
                s[c] = v.round().clamp(-8192.0, 8191.0) as i16;
            }
            out.push(s);
        }
    }
    debug_assert_eq!(out.len(), SAMPLES);
    out
}

/// The touch mask fed to the network at tick `k` (1-based): none before tick 40, then
/// fingers close onto an object one by one, then a pattern that toggles every bit.
pub fn touch_mask(k: u64) -> u8 {
    match k {
        0..40 => 0,
        40..90 => ((1u16 << ((k - 40) / 10 + 1)) - 1) as u8 & 0x1F,
        _ => ((k * 7) % 32) as u8,
    }
}

fn csv_line(out: &mut String, fields: impl IntoIterator<Item = impl std::fmt::Display>) {
    let mut first = true;
    for f in fields {
        if !first {
            out.push(',');
        }
        first = false;
        write!(out, "{f}").expect("writing to a String cannot fail");
    }
    out.push('\n');
}

/// The anti-rollback counter of the vectors' models.
const VECTOR_COUNTER: u64 = 1;

/// Generates every vector file from the current code.
pub fn generate() -> anyhow::Result<Vec<VectorFile>> {
    let emg = synthetic_emg();
    let defaults = FeatureParams::paper_default(CHANNELS);
    let mut calibrator = Calibrator::new(&defaults).map_err(|e| anyhow!("{e}"))?;
    for s in &emg {
        calibrator.push_sample(s);
    }
    let features = calibrator
        .finish()
        .map_err(|e| anyhow!("calibration: {e:?}"))?;
    let mut model_bytes = model_file::random_model(features, SEED)?;
    let layered = Topology {
        wiring: Wiring::Layered,
        ..Topology::for_channels(CHANNELS)
    };
    let mut layered_bytes = model_file::random_model_of(features, layered, SEED)?;
    // Signed with the test key (Ed25519 signatures are deterministic), counter 1: every
    // device the tests provision with them starts from no model.
    for bytes in [&mut model_bytes, &mut layered_bytes] {
        myogrip_keys::sign(bytes, &myogrip_keys::test_key(), VECTOR_COUNTER)?;
    }
    let (emg_csv, features_csv, ticks_csv, frames_log) = replay(&emg, &model_bytes)?;
    let (_, _, ticks_layered, frames_layered) = replay(&emg, &layered_bytes)?;
    let file = |name, bytes| VectorFile { name, bytes };
    Ok(vec![
        file("model.myogrip", model_bytes),
        file("emg.csv", emg_csv.into_bytes()),
        file("features.csv", features_csv.into_bytes()),
        file("ticks.csv", ticks_csv.into_bytes()),
        file("frames.log", frames_log.into_bytes()),
        file("model-layered.myogrip", layered_bytes),
        file("ticks-layered.csv", ticks_layered.into_bytes()),
        file("frames-layered.log", frames_layered.into_bytes()),
    ])
}

/// The chain over `emg` with the model `model_bytes`: the texts of `emg.csv`,
/// `features.csv`, the ticks and the frames.
fn replay(
    emg: &[[i16; CHANNELS as usize]],
    model_bytes: &[u8],
) -> anyhow::Result<(String, String, String, String)> {
    let model = Model::decode(model_bytes).map_err(|e| anyhow!("decoding: {e}"))?;
    let mut extractor = FeatureExtractor::new(&model.features).map_err(|e| anyhow!("{e}"))?;
    let mut schedule = TickSchedule::new(model.features.rate, model.control_period_us)
        .map_err(|e| anyhow!("schedule: {e:?}"))?;
    let mut network = NetworkQ::new(model.topology, model.quant_weights())
        .map_err(|e| anyhow!("network: {e:?}"))?;

    let mut emg_csv = String::from("ch0,ch1,ch2\n");
    let mut features_csv =
        String::from("frame,sample,iemg0,iemg1,iemg2,iemg_nm0,iemg_nm1,iemg_nm2,x0,x1,x2\n");
    let mut ticks_csv = String::from("tick,sample,touch");
    for i in 0..JOINT_COUNT {
        write!(ticks_csv, ",y{i}")?;
    }
    for i in 0..JOINT_COUNT {
        write!(ticks_csv, ",target{i}")?;
    }
    ticks_csv.push('\n');
    let mut frames_log = String::new();

    let mut frame_index = 0u32;
    for (n, sample) in emg.iter().enumerate() {
        let sample_no = n + 1;
        csv_line(&mut emg_csv, sample);
        if let Some(frame) = extractor.push(sample) {
            let frame: Vec<i16> = frame.to_vec();
            let mut fields: Vec<String> = vec![frame_index.to_string(), sample_no.to_string()];
            fields.extend(extractor.latest_iemg_sums().iter().map(u32::to_string));
            fields.extend(extractor.latest_iemg_nm().iter().map(i16::to_string));
            fields.extend(frame.iter().map(i16::to_string));
            csv_line(&mut features_csv, fields);
            frame_index += 1;
        }
        if schedule.on_sample() {
            let k = schedule.ticks();
            let mask = touch_mask(k);
            let mut inputs = extractor.latest_frame().to_vec();
            inputs.extend((0..TOUCH_COUNT).map(|i| if mask >> i & 1 == 1 { ACT_ONE } else { 0 }));
            let outputs: [i16; JOINT_COUNT] = network
                .step(&inputs)
                .map_err(|e| anyhow!("network step: {e:?}"))?
                .try_into()
                .context("the network has 16 outputs")?;
            let targets = targets_centideg(&outputs);
            let mut fields = vec![k.to_string(), sample_no.to_string(), mask.to_string()];
            fields.extend(outputs.iter().map(i16::to_string));
            fields.extend(targets.iter().map(i16::to_string));
            csv_line(&mut ticks_csv, fields);
            let time_us = k * u64::from(model.control_period_us);
            for group in JointAngles::split(&targets) {
                let frame = encode_raw(&Message::JointTargets(group));
                frames_log.push_str(&candump::format_line(time_us, IFACE, &frame));
                frames_log.push('\n');
            }
        }
    }
    Ok((emg_csv, features_csv, ticks_csv, frames_log))
}

/// Writes every vector file into `dir`.
pub fn regenerate(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for file in generate()? {
        let path = dir.join(file.name);
        std::fs::write(&path, &file.bytes)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Checks that the files in `dir` are exactly what the current code generates; an error
/// names the first file and line that differ.
pub fn check(dir: &Path) -> anyhow::Result<()> {
    for file in generate()? {
        let path = dir.join(file.name);
        let stored = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        if stored == file.bytes {
            continue;
        }
        let hint = "run `myogrip vectors --regenerate` if the change is deliberate";
        if file.name.ends_with(".myogrip") {
            bail!(
                "{}: bytes differ from the current code ({hint})",
                path.display()
            );
        }
        let line = first_difference(&stored, &file.bytes);
        bail!(
            "{}:{line}: differs from the current code ({hint})",
            path.display()
        );
    }
    Ok(())
}

/// The 1-based number of the first line where two texts differ.
fn first_difference(a: &[u8], b: &[u8]) -> usize {
    let a = String::from_utf8_lossy(a);
    let b = String::from_utf8_lossy(b);
    let mut lines_a = a.lines();
    let mut lines_b = b.lines();
    let mut n = 1;
    loop {
        match (lines_a.next(), lines_b.next()) {
            (Some(x), Some(y)) if x == y => n += 1,
            _ => return n,
        }
    }
}

/// Where the vectors live in this source tree.
pub const DEFAULT_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/vectors");

#[derive(clap::Args, Debug)]
pub struct VectorsArgs {
    /// The vectors folder.
    #[arg(long, default_value = DEFAULT_DIR)]
    pub dir: PathBuf,
    /// Rewrite the files from the current code instead of checking them.
    #[arg(long)]
    pub regenerate: bool,
}

pub fn run(args: &VectorsArgs) -> anyhow::Result<()> {
    if args.regenerate {
        regenerate(&args.dir)?;
        println!("wrote the test vectors into {}", args.dir.display());
    } else {
        check(&args.dir)?;
        println!(
            "test vectors in {} match the current code",
            args.dir.display()
        );
    }
    Ok(())
}
