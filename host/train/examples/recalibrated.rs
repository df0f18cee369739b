//! A trained agent's weights with another synthetic participant's calibration, as a model
//! file: how well an agent works for a user it was not trained on, before any adaptation
//! (`myogrip eval` on the result; docs/lab-notes/2026-12-21-adapting-a-trained-agent.md):
//!
//! ```sh
//! cargo run --release -p myogrip-train --example recalibrated -- MODEL P DATASET OUT [STATISTIC]
//! ```
//!
//! `iemgmax` is the recipe's: the 95th percentile of participant P's DATASET frames (EMG
//! seed 1), exactly as `myogrip train --participant P --dataset DATASET` calibrates;
//! STATISTIC (`max`, or a percentile in thousandths such as `990`) calibrates another way.
use anyhow::{anyhow, bail};
use myogrip_shared::emg::CalibrationStatistic;
use myogrip_shared::joints::TOUCH_COUNT;
use myogrip_shared::model::{MAX_MODEL_BYTES, Model};
use myogrip_world::emg_data::source::{DEFAULT_EMG_SEED, EmgSource, base_params};
use myogrip_world::emg_data::{Dataset, Participant, prepare};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (model, participant, dataset, out, statistic) = match args.as_slice() {
        [m, p, d, o] => (m, p, d, o, myogrip_train::run::RECIPE_CALIBRATION),
        [m, p, d, o, s] if s == "max" => (m, p, d, o, CalibrationStatistic::Max),
        [m, p, d, o, s] => {
            let per_mille = s.parse()?;
            (m, p, d, o, CalibrationStatistic::Percentile { per_mille })
        }
        _ => bail!("usage: recalibrated MODEL PARTICIPANT DATASET OUT [max|PER_MILLE]"),
    };
    let bytes = std::fs::read(model)?;
    let mut model = Model::decode(&bytes).map_err(|e| anyhow!("{model}: {e}"))?;
    let rec = EmgSource::synthetic(Participant::parse(participant)?, DEFAULT_EMG_SEED).load()?;
    if usize::from(rec.channels) + TOUCH_COUNT != usize::from(model.topology.inputs) {
        bail!(
            "participant {participant} has {} channels; the model another count",
            rec.channels
        );
    }
    let emg = prepare(
        &rec,
        &base_params(&rec),
        Dataset::from_number(dataset.parse()?)?,
        statistic,
        model.time_base,
        model.control_period_us,
    )?;
    model.features = emg.params;
    let mut file = vec![0u8; MAX_MODEL_BYTES];
    let n = model.encode(&mut file).map_err(|e| anyhow!("{e}"))?;
    std::fs::write(out, &file[..n])?;
    Ok(())
}
