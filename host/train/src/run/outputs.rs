//! What a run writes for people: `log.csv` (one row per generation), `fitness.png` (best
//! and mean fitness per generation) and `summary.json`.
use std::io::Write;
use std::path::Path;

use anyhow::Context;
use myogrip_shared::emg::CalibrationStatistic;
use myogrip_shared::protocol::image_crc32;
use serde::{Deserialize, Serialize};

use super::TrainState;
use super::pool::Scored;

/// One generation. Fitness is the paper's (higher is better).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    pub generation: u64,
    pub evaluations: u64,
    pub best: f64,
    pub mean: f64,
    pub worst: f64,
    /// The best individual's parts: environment 1 and each training object.
    pub best_env1: f64,
    pub best_env2: Vec<f64>,
    pub best_ever: f64,
    pub sigma: f64,
    /// Wall time of the generation's episodes and of CMA-ES itself (ask + tell).
    pub eval_s: f64,
    pub cma_s: f64,
    /// Wall time of the run so far.
    pub elapsed_s: f64,
}

impl LogRow {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        generation: u64,
        evaluations: u64,
        scored: &[Scored],
        sigma: f64,
        best_before: Option<f64>,
        eval_s: f64,
        cma_s: f64,
        elapsed_s: f64,
    ) -> LogRow {
        let best = scored
            .iter()
            .fold(None, |b: Option<&Scored>, s| match b {
                Some(b) if b.total >= s.total => Some(b),
                _ => Some(s),
            })
            .expect("a generation has individuals");
        let n = scored.len() as f64;
        let mean = scored.iter().map(|s| s.total).sum::<f64>() / n;
        let worst = scored.iter().map(|s| s.total).fold(f64::INFINITY, f64::min);
        LogRow {
            generation,
            evaluations,
            best: best.total,
            mean,
            worst,
            best_env1: best.env1,
            best_env2: best.env2.clone(),
            best_ever: best_before.map_or(best.total, |b| b.max(best.total)),
            sigma,
            eval_s,
            cma_s,
            elapsed_s,
        }
    }
}

/// The header for a run that trains on `objects`: one `best_env2_NAME` column per object,
/// in training order.
fn header(objects: &[String]) -> String {
    let env2: String = objects
        .iter()
        .map(|o| format!("best_env2_{},", o.to_lowercase()))
        .collect();
    format!(
        "generation,evaluations,best,mean,worst,best_env1,{env2}best_ever,sigma,eval_s,cma_s,elapsed_s"
    )
}

fn csv_line(r: &LogRow) -> String {
    let env2: String = r.best_env2.iter().map(|f| format!("{f:.4},")).collect();
    format!(
        "{},{},{:.4},{:.4},{:.4},{:.4},{env2}{:.4},{:.6},{:.3},{:.4},{:.1}",
        r.generation,
        r.evaluations,
        r.best,
        r.mean,
        r.worst,
        r.best_env1,
        r.best_ever,
        r.sigma,
        r.eval_s,
        r.cma_s,
        r.elapsed_s
    )
}

/// Appends one row (and the header naming the training `objects` to a new file).
pub fn append_log(path: &Path, row: &LogRow, objects: &[String]) -> anyhow::Result<()> {
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    if new {
        writeln!(f, "{}", header(objects))?;
    }
    writeln!(f, "{}", csv_line(row)).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Keeps the header and the first `rows` rows (a resumed run drops rows written after its
/// checkpoint, e.g. by a generation killed mid-write).
pub fn truncate_log(path: &Path, rows: usize) -> anyhow::Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let kept: Vec<&str> = text.lines().take(rows + 1).collect();
    super::write_atomic(path, (kept.join("\n") + "\n").as_bytes())
}

/// `--calibration`'s spelling of `c`: `max`, or `pN` with N in percent (`p95`, `p99.5`).
pub fn calibration_name(c: CalibrationStatistic) -> String {
    match c {
        CalibrationStatistic::Max => "max".to_string(),
        CalibrationStatistic::Percentile { per_mille } if per_mille % 10 == 0 => {
            format!("p{}", per_mille / 10)
        }
        CalibrationStatistic::Percentile { per_mille } => {
            format!("p{}.{}", per_mille / 10, per_mille % 10)
        }
    }
}

/// Reads [`calibration_name`]'s spelling (`--calibration max|pN`, N a percentage with at
/// most one decimal, 0.1..=100).
pub fn parse_calibration(text: &str) -> Result<CalibrationStatistic, String> {
    if text == "max" {
        return Ok(CalibrationStatistic::Max);
    }
    let bad = || format!("calibration {text:?}: `max` or a percentile `p0.1`..`p100`");
    let percent: f64 = text
        .strip_prefix('p')
        .and_then(|p| p.parse().ok())
        .ok_or_else(bad)?;
    let per_mille = (percent * 10.0).round();
    if (per_mille - percent * 10.0).abs() > 1e-9 || !(1.0..=1000.0).contains(&per_mille) {
        return Err(bad());
    }
    Ok(CalibrationStatistic::Percentile {
        per_mille: per_mille as u16,
    })
}

/// [`Summary::start_model`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartModel {
    pub file: String,
    pub crc32c: String,
}

/// A model file's CRC-32C as summaries and reports write it (8 lower-case hex digits,
/// the value the controller's heartbeat carries).
pub fn crc32c_text(model: &[u8]) -> String {
    format!("{:08x}", image_crc32(model))
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub emg: String,
    pub dataset: u8,
    pub heldout_dataset: u8,
    pub time_base: String,
    pub population: usize,
    pub generations: u64,
    pub seed: u64,
    pub variant: String,
    pub sigma0: f64,
    /// The network and the recipe's choices, so a model file's provenance is on record
    /// beside it (the model stores the calibrated `iemgmax`, not how it was chosen).
    pub hidden: u8,
    pub wiring: String,
    pub emg_weight_scale: f64,
    /// `max` or `pN` (`--calibration`).
    pub calibration: String,
    pub env1_floor: bool,
    pub vary_placement: bool,
    pub selection_placements: u32,
    pub train_placements: u32,
    pub train_objects: Vec<String>,
    pub train_target_loss_per_mille: u16,
    pub mean_candidate: bool,
    /// The trained agent CMA-ES started at (`--start`): its file and CRC-32C; none for the
    /// paper's start at 0.
    pub start_model: Option<StartModel>,
    pub threads: usize,
    pub evaluations: u64,
    pub final_best_fitness: f64,
    pub final_mean_fitness: f64,
    pub best_ever_fitness: f64,
    /// The agent: its index in the final population (then, where they compete, the CMA-ES
    /// mean and the starting agent, in that order) and its held-out
    /// environment-2 fitness (Σ over the training objects).
    pub agent_index: usize,
    pub agent_heldout_env2_fitness: f64,
    pub model_bytes: usize,
    /// CRC-32C of the model file, as the controller's heartbeat reports it.
    pub model_crc32c: String,
    pub wall_s: f64,
    pub eval_s: f64,
    pub cma_s: f64,
    /// CMA-ES time / generation time, summed over the run.
    pub cma_overhead: f64,
    pub stop_reason: Option<String>,
}

impl Summary {
    pub fn new(
        state: &TrainState,
        agent_index: usize,
        agent_heldout: f64,
        model: &[u8],
        threads: usize,
        stop_reason: Option<String>,
    ) -> Summary {
        let s = &state.settings;
        let last = state.rows.last();
        let eval_s: f64 = state.rows.iter().map(|r| r.eval_s).sum();
        let cma_s: f64 = state.rows.iter().map(|r| r.cma_s).sum();
        Summary {
            emg: s.emg.describe(),
            dataset: s.dataset,
            heldout_dataset: 3 - s.dataset,
            time_base: format!("{:?}", s.time_base).to_lowercase(),
            population: s.population,
            generations: last.map_or(0, |r| r.generation),
            seed: s.seed,
            variant: format!("{:?}", s.variant).to_lowercase(),
            sigma0: s.sigma0,
            hidden: s.hidden,
            wiring: s.wiring.name().to_string(),
            emg_weight_scale: s.emg_weight_scale,
            calibration: calibration_name(s.calibration),
            env1_floor: s.env1_floor,
            vary_placement: s.vary_placement,
            selection_placements: s.selection_placements,
            train_placements: s.train_placements,
            train_objects: s.train_objects.clone(),
            train_target_loss_per_mille: s.train_target_loss_per_mille,
            mean_candidate: s.mean_candidate,
            start_model: s.start.as_ref().map(|a| StartModel {
                file: a.file.clone(),
                crc32c: format!("{:08x}", a.crc32c),
            }),
            threads,
            evaluations: last.map_or(0, |r| r.evaluations),
            final_best_fitness: last.map_or(f64::NAN, |r| r.best),
            final_mean_fitness: last.map_or(f64::NAN, |r| r.mean),
            best_ever_fitness: last.map_or(f64::NAN, |r| r.best_ever),
            agent_index,
            agent_heldout_env2_fitness: agent_heldout,
            model_bytes: model.len(),
            model_crc32c: crc32c_text(model),
            wall_s: state.elapsed_s,
            eval_s,
            cma_s,
            cma_overhead: cma_s / (eval_s + cma_s).max(f64::MIN_POSITIVE),
            stop_reason,
        }
    }
}

/// Fonts tried for the plots' text (`fitness.png`, `myogrip reproduce`'s figures), in
/// order (Debian's fonts-dejavu-core first). Without any, plots are drawn without text.
const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers the first font of [`FONT_PATHS`] found, once per process; whether one was.
pub fn register_font() -> bool {
    use std::sync::OnceLock;
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        FONT_PATHS.iter().any(|p| {
            std::fs::read(p).ok().is_some_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font(
                    "sans-serif",
                    plotters::style::FontStyle::Normal,
                    bytes,
                )
                .is_ok()
            })
        })
    })
}

/// A plotted line: its legend, colour and value per row.
type Series = (&'static str, plotters::style::RGBColor, fn(&LogRow) -> f64);

/// `fitness.png`: best, mean and best-ever fitness per generation.
pub fn plot(path: &Path, rows: &[LogRow]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    if rows.is_empty() {
        return Ok(());
    }
    let text = register_font();
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (900, 540)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        let g_max = rows.last().map_or(1, |r| r.generation).max(1);
        let lo = rows
            .iter()
            .map(|r| r.mean.min(r.best))
            .fold(f64::INFINITY, f64::min);
        let hi = rows
            .iter()
            .map(|r| r.best_ever)
            .fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo).abs() * 0.05).max(1.0);
        let mut builder = ChartBuilder::on(&root);
        builder
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(70);
        if text {
            builder.caption("fitness per generation", ("sans-serif", 22));
        }
        let mut chart = builder
            .build_cartesian_2d(0u64..g_max, (lo - pad)..(hi + pad))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("generation").y_desc("fitness (Σ f1 + Σ f2)");
        } else {
            mesh.disable_x_axis().disable_y_axis();
        }
        mesh.draw().map_err(|e| anyhow::anyhow!("{e}"))?;
        let series: [Series; 3] = [
            ("best", RGBColor(200, 30, 30), |r| r.best),
            ("mean", RGBColor(30, 80, 200), |r| r.mean),
            ("best ever", RGBColor(120, 120, 120), |r| r.best_ever),
        ];
        for (name, color, value) in series {
            let drawn = chart
                .draw_series(LineSeries::new(
                    rows.iter().map(|r| (r.generation, value(r))),
                    color.stroke_width(2),
                ))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if text {
                drawn.label(name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .draw()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// log.csv has one column per training object, named after it, and every row as
    /// many fields as the header.
    #[test]
    fn the_log_names_every_training_object() {
        let objects = ["Cuboid0", "Sphere2", "Capsule4"].map(String::from);
        let head = header(&objects);
        assert!(
            head.contains(
                ",best_env1,best_env2_cuboid0,best_env2_sphere2,best_env2_capsule4,best_ever,"
            ),
            "{head}"
        );
        let row = LogRow {
            generation: 3,
            evaluations: 72,
            best: 10.0,
            mean: 5.0,
            worst: 1.0,
            best_env1: 4.0,
            best_env2: vec![1.0, 2.0, 3.0],
            best_ever: 10.0,
            sigma: 0.2,
            eval_s: 1.0,
            cma_s: 0.001,
            elapsed_s: 3.0,
        };
        let line = csv_line(&row);
        assert_eq!(line.split(',').count(), head.split(',').count(), "{line}");
        assert!(
            line.contains(",4.0000,1.0000,2.0000,3.0000,10.0000,"),
            "{line}"
        );
    }

    #[test]
    fn calibration_spellings_round_trip() {
        for text in ["max", "p95", "p99.5", "p0.1", "p100"] {
            let c = parse_calibration(text).unwrap();
            assert_eq!(calibration_name(c), text);
        }
        assert_eq!(
            parse_calibration("p95").unwrap(),
            CalibrationStatistic::Percentile { per_mille: 950 }
        );
        for bad in ["p0", "p100.1", "p95.55", "95", "pmax", ""] {
            assert!(parse_calibration(bad).is_err(), "{bad:?} accepted");
        }
    }
}
