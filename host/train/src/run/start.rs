//! `--start MODEL`: CMA-ES starts at a trained agent's weights instead of at 0.
//!
//! A clinic that has a controller which grasps and releases (a reference agent) adapts it
//! to a new user: the new user's calibration and EMG, the same network, CMA-ES searching
//! around the reference instead of from the paper's random start (docs/training.md,
//! "Adapting a trained agent"). The weights are the model's quantised ones, exactly as it
//! runs. A model of another channel count is re-laid: the EMG columns both have are
//! copied, a new channel's start at 0 and a dropped channel's are left out; the touch
//! inputs, the output layer and anything else are copied as they are.
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use myogrip_shared::joints::TOUCH_COUNT;
use myogrip_shared::model::Model;
use myogrip_shared::network::{Topology, dequantize};
use myogrip_shared::protocol::image_crc32;
use serde::{Deserialize, Serialize};

use super::Scale;

/// The built-in reference agent, `tests/data/reference-A-emg2.myogrip`: the recipe at the
/// paper's scale from 0 on a recording no reproduction uses (tests/data/README.md). The
/// quick scale adapts it to each user by default (docs/training.md, "Adapting a trained
/// agent").
pub const REFERENCE_MODEL: &[u8] =
    include_bytes!("../../../../tests/data/reference-A-emg2.myogrip");
/// Where [`REFERENCE_MODEL`] comes from, relative to the repository (reports name it).
pub const REFERENCE_SOURCE: &str = "tests/data/reference-A-emg2.myogrip";

/// What `--start` names: the paper's start at 0 (`none`), the built-in reference
/// (`reference`) or a model file (any other word; `./none` for a file of that name).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StartSpec {
    Zero,
    Reference,
    File(PathBuf),
}

impl std::str::FromStr for StartSpec {
    type Err = std::convert::Infallible;

    fn from_str(word: &str) -> Result<StartSpec, Self::Err> {
        Ok(StartSpec::parse(word))
    }
}

impl StartSpec {
    pub const ZERO_WORD: &'static str = "none";
    pub const REFERENCE_WORD: &'static str = "reference";

    pub fn parse(word: &str) -> StartSpec {
        match word {
            Self::ZERO_WORD => StartSpec::Zero,
            Self::REFERENCE_WORD => StartSpec::Reference,
            path => StartSpec::File(PathBuf::from(path)),
        }
    }

    /// Without `--start`: the quick scale adapts the reference (its budget from 0 makes a
    /// controller that releases for only some users; docs/training.md) when it fits
    /// `topology`'s hidden count and wiring, else starts at 0; the paper's scale starts at
    /// 0 as the paper does.
    pub fn default_for(scale: Scale, topology: Topology) -> StartSpec {
        let reference = Model::decode(REFERENCE_MODEL)
            .expect("the built-in reference decodes (tested)")
            .topology;
        let fits = reference.hidden == topology.hidden && reference.wiring == topology.wiring;
        match scale {
            Scale::Quick if fits => StartSpec::Reference,
            _ => StartSpec::Zero,
        }
    }

    /// The starting model's name (as `--start` takes it back) and bytes; `None` for 0.
    pub fn read(&self) -> anyhow::Result<Option<StartFile>> {
        Ok(match self {
            StartSpec::Zero => None,
            StartSpec::Reference => Some(StartFile {
                name: Self::REFERENCE_WORD.to_string(),
                bytes: REFERENCE_MODEL.to_vec(),
            }),
            StartSpec::File(path) => Some(StartFile::read(path)?),
        })
    }
}

/// A model file read once: its name on the command line and its bytes.
#[derive(Clone, Debug)]
pub struct StartFile {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl StartFile {
    /// The file at `path`, named as given.
    pub fn read(path: &Path) -> anyhow::Result<StartFile> {
        Ok(StartFile {
            name: path.display().to_string(),
            bytes: std::fs::read(path).with_context(|| format!("reading {}", path.display()))?,
        })
    }
}

/// The starting agent of a run: where it came from and its weights in the run's layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartAgent {
    /// The file as the command line named it (for the summary).
    pub file: String,
    /// CRC-32C of that file (the controller's heartbeat value), so the summary identifies
    /// the exact model even if the file is replaced later.
    pub crc32c: u32,
    /// The weights in the run's storage order (`shared::network`).
    pub weights: Vec<f64>,
}

impl StartAgent {
    /// The agent of model file `bytes` (named `file`) laid out for `topology`.
    pub fn from_model(file: &str, bytes: &[u8], topology: Topology) -> anyhow::Result<StartAgent> {
        let model = Model::decode(bytes)
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("{file} is not a valid model file"))?;
        let from = model.topology;
        if from.hidden != topology.hidden || from.wiring != topology.wiring {
            bail!(
                "{file}: a {}-hidden {} network; this run trains {}-hidden {} \
                 (--hidden and --wiring must match the starting agent)",
                from.hidden,
                from.wiring.name(),
                topology.hidden,
                topology.wiring.name()
            );
        }
        let mut source = vec![0f32; from.param_count()];
        dequantize(&from, &model.quant_weights(), &mut source)
            .map_err(|e| anyhow!("{file}: {e:?}"))?;
        Ok(StartAgent {
            file: file.to_string(),
            crc32c: image_crc32(bytes),
            weights: relay(&source, from, topology),
        })
    }
}

/// `weights` of `from` in the layout of `to` (same hidden count and wiring): the EMG
/// columns of each hidden row matched by channel index, everything else copied.
fn relay(weights: &[f32], from: Topology, to: Topology) -> Vec<f64> {
    let channels = |t: Topology| usize::from(t.inputs) - TOUCH_COUNT;
    let (from_ch, to_ch) = (channels(from), channels(to));
    let (from_row, to_row) = (from.hidden_row_len(), to.hidden_row_len());
    let mut out = Vec::with_capacity(to.param_count());
    for h in 0..usize::from(to.hidden) {
        let row = &weights[h * from_row..(h + 1) * from_row];
        out.extend((0..to_ch).map(|c| if c < from_ch { f64::from(row[c]) } else { 0.0 }));
        out.extend(row[from_ch..].iter().map(|&w| f64::from(w)));
    }
    let outputs = &weights[usize::from(from.hidden) * from_row..];
    out.extend(outputs.iter().map(|&w| f64::from(w)));
    debug_assert_eq!(out.len(), to.param_count());
    debug_assert_eq!(to_row, to_ch + from_row - from_ch);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use myogrip_shared::emg::FeatureParams;
    use myogrip_shared::model::TimeBase;
    use myogrip_shared::network::Wiring;
    use myogrip_world::model_file::{encode_model_in, random_weights};

    /// The paper's layered network for `channels`.
    fn paper(channels: u8) -> Topology {
        Topology {
            wiring: Wiring::Layered,
            ..Topology::for_channels(channels)
        }
    }

    fn model(channels: u8, seed: u64) -> (Topology, Vec<u8>) {
        let t = paper(channels);
        let w = random_weights(t, seed);
        let bytes = encode_model_in(
            FeatureParams::paper_default(channels),
            t,
            &w,
            TimeBase::Realtime,
        )
        .unwrap();
        (t, bytes)
    }

    #[test]
    fn the_same_topology_starts_at_the_models_quantised_weights() {
        let (t, bytes) = model(3, 7);
        let start = StartAgent::from_model("m", &bytes, t).unwrap();
        let m = Model::decode(&bytes).unwrap();
        let mut w = vec![0f32; t.param_count()];
        dequantize(&t, &m.quant_weights(), &mut w).unwrap();
        let expected: Vec<f64> = w.iter().map(|&v| f64::from(v)).collect();
        assert_eq!(start.weights, expected);
        assert_eq!(start.crc32c, image_crc32(&bytes));
    }

    #[test]
    fn fewer_channels_drop_the_missing_emg_columns_and_keep_the_rest() {
        let (from, bytes) = model(3, 7);
        let to = paper(2);
        let start = StartAgent::from_model("m", &bytes, to).unwrap();
        let all = StartAgent::from_model("m", &bytes, from).unwrap().weights;
        assert_eq!(start.weights.len(), to.param_count());
        let (fr, tr) = (from.hidden_row_len(), to.hidden_row_len());
        for h in 0..usize::from(to.hidden) {
            let src = &all[h * fr..(h + 1) * fr];
            let dst = &start.weights[h * tr..(h + 1) * tr];
            assert_eq!(&dst[..2], &src[..2], "EMG channels 0 and 1");
            assert_eq!(&dst[2..], &src[3..], "touch inputs");
        }
        let outputs = usize::from(to.hidden) * tr;
        assert_eq!(
            &start.weights[outputs..],
            &all[usize::from(from.hidden) * fr..]
        );
    }

    #[test]
    fn more_channels_start_the_new_ones_at_zero() {
        let (from, bytes) = model(2, 3);
        let to = paper(3);
        let start = StartAgent::from_model("m", &bytes, to).unwrap();
        let all = StartAgent::from_model("m", &bytes, from).unwrap().weights;
        let (fr, tr) = (from.hidden_row_len(), to.hidden_row_len());
        for h in 0..usize::from(to.hidden) {
            let dst = &start.weights[h * tr..(h + 1) * tr];
            assert_eq!(&dst[..2], &all[h * fr..h * fr + 2]);
            assert_eq!(dst[2], 0.0);
            assert_eq!(&dst[3..], &all[h * fr + 2..(h + 1) * fr]);
        }
    }

    #[test]
    fn the_reference_source_names_the_compiled_in_file() {
        let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        assert_eq!(
            std::fs::read(repo.join(REFERENCE_SOURCE)).unwrap(),
            REFERENCE_MODEL
        );
    }

    #[test]
    fn the_words_name_zero_the_reference_and_files_and_quick_adapts_by_default() {
        assert_eq!(StartSpec::parse("none"), StartSpec::Zero);
        assert_eq!(StartSpec::parse("reference"), StartSpec::Reference);
        assert_eq!(
            StartSpec::parse("./none"),
            StartSpec::File(PathBuf::from("./none"))
        );
        assert_eq!(
            StartSpec::default_for(Scale::Quick, paper(2)),
            StartSpec::Reference
        );
        assert_eq!(
            StartSpec::default_for(Scale::Paper, paper(3)),
            StartSpec::Zero
        );
        let small = Topology {
            hidden: 4,
            ..paper(3)
        };
        assert_eq!(StartSpec::default_for(Scale::Quick, small), StartSpec::Zero);
        assert!(StartSpec::Zero.read().unwrap().is_none());
        let reference = StartSpec::Reference.read().unwrap().unwrap();
        assert_eq!(reference.name, "reference");
        // The paper's network for 3 channels, as the quick recipe trains it.
        let m = Model::decode(&reference.bytes).unwrap();
        assert_eq!(m.topology, paper(3));
        let e = StartSpec::parse("/nonexistent/m.myogrip")
            .read()
            .unwrap_err();
        assert!(
            format!("{e:#}").contains("reading /nonexistent/m.myogrip"),
            "{e:#}"
        );
    }

    #[test]
    fn another_network_shape_is_refused_by_name() {
        let (_, bytes) = model(3, 1);
        let other = Topology {
            hidden: 12,
            ..paper(3)
        };
        let e = StartAgent::from_model("ref.myogrip", &bytes, other).unwrap_err();
        assert!(
            format!("{e:#}").contains("ref.myogrip: a 30-hidden layered network"),
            "{e:#}"
        );
        let e = StartAgent::from_model("junk", b"not a model", paper(3)).unwrap_err();
        assert!(
            format!("{e:#}").contains("junk is not a valid model file"),
            "{e:#}"
        );
    }
}
