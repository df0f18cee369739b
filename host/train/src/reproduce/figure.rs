//! Paper Fig. 4 as PNGs: every joint's angle over the episode (mean across agents) and
//! box plots of each agent's mean angle while holding the object.
//!
//! Drawn with the same plotters features as `fitness.png` (no `boxplot` feature, so the
//! boxes are rectangles and lines).
use std::ops::RangeInclusive;
use std::path::Path;

use anyhow::{Context, anyhow};
use myogrip_shared::joints::{JOINT_COUNT, JOINTS};
use plotters::prelude::*;

/// Fig. 4's hold window (steps, inclusive).
pub const HOLD_STEPS: RangeInclusive<usize> = 551..=651;
/// The step after which the user opens the hand.
const OPEN_STEP: usize = 750;
/// The y range of both plots (the joints' limits are −45°..100°).
const ANGLE_RANGE: std::ops::Range<f64> = -50.0..110.0;
const SIZE: (u32, u32) = (1200, 640);
const LEGEND_W: u32 = 150;

/// A joint's colour: one hue per finger, darker for proximal joints.
fn colour(joint: usize) -> HSLColor {
    let name = JOINTS[joint].name;
    let (finger, _) = name.split_once('_').unwrap_or((name, ""));
    let first = JOINTS
        .iter()
        .position(|j| j.name.starts_with(finger))
        .unwrap_or(0);
    let hue = match finger {
        "thumb" => 0.0,
        "index" => 0.12,
        "middle" => 0.33,
        "ring" => 0.58,
        _ => 0.78,
    };
    HSLColor(hue, 0.8, 0.25 + 0.15 * (joint - first) as f64)
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("{e}")
}

/// `path`: the angle of every joint per step, averaged over `runs` (one per agent, each
/// step 1..); steps beyond the shortest run are left out.
pub fn joint_angles(
    path: &Path,
    object: &str,
    runs: &[&[[f32; JOINT_COUNT]]],
) -> anyhow::Result<()> {
    let steps = runs.iter().map(|r| r.len()).min().unwrap_or(0);
    let mean = |step: usize, j: usize| {
        runs.iter().map(|r| f64::from(r[step][j])).sum::<f64>() / runs.len() as f64
    };
    draw(path, |root, text| {
        let (plot, legend) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let mut builder = ChartBuilder::on(&plot);
        builder
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(60);
        if text {
            let title = format!(
                "{object}: joint angles, mean of {} (position 0)",
                agents(runs.len())
            );
            builder.caption(title, ("sans-serif", 22));
        }
        let mut chart = builder
            .build_cartesian_2d(0.0..steps.max(1) as f64, ANGLE_RANGE)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("step")
                .y_desc("joint angle (°)")
                .x_label_formatter(&|x| format!("{x:.0}"))
                .y_label_formatter(&|y| format!("{y:.0}"));
        } else {
            mesh.disable_x_axis().disable_y_axis();
        }
        mesh.draw().map_err(err)?;
        let (h0, h1) = (*HOLD_STEPS.start() as f64, *HOLD_STEPS.end() as f64);
        let band = Rectangle::new(
            [(h0, ANGLE_RANGE.start), (h1, ANGLE_RANGE.end)],
            RGBColor(235, 235, 235).filled(),
        );
        chart.draw_series(std::iter::once(band)).map_err(err)?;
        let open = OPEN_STEP as f64;
        let line = PathElement::new(
            vec![(open, ANGLE_RANGE.start), (open, ANGLE_RANGE.end)],
            RGBColor(150, 150, 150),
        );
        chart.draw_series(std::iter::once(line)).map_err(err)?;
        for j in 0..JOINT_COUNT {
            let points = (0..steps).map(|s| ((s + 1) as f64, mean(s, j)));
            chart
                .draw_series(LineSeries::new(points, colour(j).stroke_width(2)))
                .map_err(err)?;
        }
        legend_pane(&legend, text)
    })
}

/// `path`: per joint, a box plot over agents of each agent's mean angle in [`HOLD_STEPS`].
pub fn hold_boxes(path: &Path, object: &str, runs: &[&[[f32; JOINT_COUNT]]]) -> anyhow::Result<()> {
    let per_agent: Vec<[f64; JOINT_COUNT]> = runs
        .iter()
        .map(|r| {
            let window = r
                .get(HOLD_STEPS.start() - 1..(*HOLD_STEPS.end()).min(r.len()))
                .unwrap_or(&[]);
            std::array::from_fn(|j| {
                window.iter().map(|a| f64::from(a[j])).sum::<f64>() / window.len().max(1) as f64
            })
        })
        .collect();
    draw(path, |root, text| {
        let mut builder = ChartBuilder::on(root);
        builder
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(60);
        if text {
            let (a, b) = (HOLD_STEPS.start(), HOLD_STEPS.end());
            let title = format!(
                "{object}: mean joint angle in steps {a}–{b}, {}",
                agents(runs.len())
            );
            builder.caption(title, ("sans-serif", 22));
        }
        let mut chart = builder
            .build_cartesian_2d(-0.5..JOINT_COUNT as f64 - 0.5, ANGLE_RANGE)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_labels(JOINT_COUNT)
                .disable_x_mesh()
                .x_label_formatter(&|x| joint_label(*x))
                .y_label_formatter(&|y| format!("{y:.0}"))
                .y_desc("joint angle (°)");
        } else {
            mesh.disable_x_axis().disable_y_axis();
        }
        mesh.draw().map_err(err)?;
        for j in 0..JOINT_COUNT {
            let mut values: Vec<f64> = per_agent.iter().map(|a| a[j]).collect();
            values.sort_by(f64::total_cmp);
            let Some(b) = Box5::of(&values) else { continue };
            let (x, w) = (j as f64, 0.3);
            let c = colour(j);
            let segment = |x0: f64, y0: f64, x1: f64, y1: f64| {
                PathElement::new(vec![(x0, y0), (x1, y1)], c.stroke_width(2))
            };
            chart
                .draw_series([Rectangle::new(
                    [(x - w, b.q1), (x + w, b.q3)],
                    c.mix(0.25).filled(),
                )])
                .map_err(err)?;
            chart
                .draw_series([Rectangle::new(
                    [(x - w, b.q1), (x + w, b.q3)],
                    c.stroke_width(2),
                )])
                .map_err(err)?;
            chart
                .draw_series([
                    segment(x - w, b.median, x + w, b.median),
                    segment(x, b.q3, x, b.high),
                    segment(x, b.q1, x, b.low),
                    segment(x - w / 2.0, b.high, x + w / 2.0, b.high),
                    segment(x - w / 2.0, b.low, x + w / 2.0, b.low),
                ])
                .map_err(err)?;
            let outliers = values.iter().filter(|&&v| v < b.low || v > b.high);
            chart
                .draw_series(outliers.map(|&v| Circle::new((x, v), 3, c.stroke_width(1))))
                .map_err(err)?;
        }
        Ok(())
    })
}

fn agents(n: usize) -> String {
    if n == 1 {
        "1 agent".into()
    } else {
        format!("{n} agents")
    }
}

fn joint_label(x: f64) -> String {
    let j = x.round();
    if (x - j).abs() > 1e-6 || j < 0.0 {
        return String::new();
    }
    JOINTS
        .get(j as usize)
        .map_or_else(String::new, |joint| joint.name.to_string())
}

/// Quartiles (linear interpolation, as numpy's default) and Tukey's whiskers.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Box5 {
    low: f64,
    q1: f64,
    median: f64,
    q3: f64,
    high: f64,
}

impl Box5 {
    /// `sorted` ascending; `None` when empty.
    fn of(sorted: &[f64]) -> Option<Box5> {
        let last = sorted.len().checked_sub(1)?;
        let quantile = |q: f64| {
            let at = q * last as f64;
            let (i, f) = (at.floor() as usize, at.fract());
            sorted[i] + f * (sorted[(i + 1).min(last)] - sorted[i])
        };
        let (q1, median, q3) = (quantile(0.25), quantile(0.5), quantile(0.75));
        let reach = 1.5 * (q3 - q1);
        let low = sorted
            .iter()
            .copied()
            .find(|&v| v >= q1 - reach)
            .unwrap_or(q1);
        let high = sorted
            .iter()
            .rev()
            .copied()
            .find(|&v| v <= q3 + reach)
            .unwrap_or(q3);
        Some(Box5 {
            low,
            q1,
            median,
            q3,
            high,
        })
    }
}

/// The joints' names beside their colours.
fn legend_pane(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    text: bool,
) -> anyhow::Result<()> {
    if !text {
        return Ok(());
    }
    for (j, joint) in JOINTS.iter().enumerate() {
        let y = 60 + 24 * j as i32;
        let c = colour(j);
        area.draw(&PathElement::new(vec![(8, y), (36, y)], c.stroke_width(3)))
            .map_err(err)?;
        area.draw(&Text::new(joint.name, (44, y - 8), ("sans-serif", 15)))
            .map_err(err)?;
    }
    let y = 60 + 24 * JOINT_COUNT as i32 + 16;
    let (a, b) = (HOLD_STEPS.start(), HOLD_STEPS.end());
    for (k, line) in [
        format!("grey: hold {a}–{b}"),
        format!("line: open at {OPEN_STEP}"),
    ]
    .iter()
    .enumerate()
    {
        let at = (8, y + 20 * k as i32);
        area.draw(&Text::new(line.as_str(), at, ("sans-serif", 13)))
            .map_err(err)?;
    }
    Ok(())
}

/// Draws into a temporary file and renames it over `path`.
fn draw(
    path: &Path,
    f: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>, bool) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let text = crate::run::outputs::register_font();
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        f(&root, text)?;
        root.present().map_err(err)?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_interpolate_and_whiskers_stop_at_the_fences() {
        let b = Box5::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (1.75, 2.5, 3.25));
        assert_eq!((b.low, b.high), (1.0, 4.0));
        let b = Box5::of(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3, b.high), (2.0, 3.0, 4.0, 4.0));
        assert_eq!(Box5::of(&[7.0]).unwrap().low, 7.0);
        assert!(Box5::of(&[]).is_none());
    }

    #[test]
    fn every_joint_has_its_own_colour() {
        let colours: Vec<_> = (0..JOINT_COUNT)
            .map(|j| format!("{:?}", colour(j)))
            .collect();
        for (i, c) in colours.iter().enumerate() {
            assert!(!colours[..i].contains(c), "joint {i}");
        }
    }
}
