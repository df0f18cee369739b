//! A [`Trace`] as CSV, exact to the bit: the file `myogrip eval --trace` writes from the
//! trainer's episode and `myogrip-hand --trace` writes from the simulated CAN hand, so the
//! two can be compared line by line (`diff` works).
//!
//! # Format
//! A header line, then one row per step; row `step = 0` holds the sensors before step 1
//! ([`Trace::initial`]; its motion is `initial`, its base height, targets and fitness 0).
//!
//! | columns | meaning |
//! | --- | --- |
//! | `step` | 1-based step (0: before step 1) |
//! | `motion` | `grasp` / `open` (ϕ of the step) |
//! | `base_height_m` | base height commanded, m |
//! | `target_0..target_15` | joint targets sent, i16 centidegrees |
//! | `touch_0..touch_4` | touch sensors after the step, 0/1 (thumb..little) |
//! | `angle_0..angle_15` | joint angles after the step, degrees |
//! | `object_height_m` | object centre height, m; empty without an object |
//! | `object_on_floor`, `object_touched` | 0/1 |
//! | `ray_0..ray_4` | fingertip ray readings |
//! | `fitness` | the step's fitness term (f64) |
//!
//! Floats are printed with Rust's `{:?}`, the shortest decimal that parses back to the
//! same bits, so `read(write(trace)) == trace` exactly (a test checks it).
use std::fmt::Write as _;
use std::io::{BufRead, Write};

use anyhow::{Context, bail};
use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};

use super::trace::{StepRecord, Trace};
use crate::emg_data::Motion;
use crate::world::Sensors;

/// The header line (without the newline).
pub fn header() -> String {
    let mut h = String::from("step,motion,base_height_m");
    for i in 0..JOINT_COUNT {
        let _ = write!(h, ",target_{i}");
    }
    for i in 0..TOUCH_COUNT {
        let _ = write!(h, ",touch_{i}");
    }
    for i in 0..JOINT_COUNT {
        let _ = write!(h, ",angle_{i}");
    }
    h.push_str(",object_height_m,object_on_floor,object_touched");
    for i in 0..TOUCH_COUNT {
        let _ = write!(h, ",ray_{i}");
    }
    h.push_str(",fitness");
    h
}

fn motion_name(m: Motion) -> &'static str {
    match m {
        Motion::Grasp => "grasp",
        Motion::Open => "open",
    }
}

/// One row (without the newline).
fn row(
    step: u32,
    motion: &str,
    base: f32,
    targets: &[i16; JOINT_COUNT],
    s: &Sensors,
    fitness: f64,
) -> String {
    let mut r = format!("{step},{motion},{base:?}");
    for t in targets {
        let _ = write!(r, ",{t}");
    }
    for &c in &s.touch {
        let _ = write!(r, ",{}", u8::from(c));
    }
    for a in &s.joint_angles_deg {
        let _ = write!(r, ",{a:?}");
    }
    match s.object_height_m {
        Some(h) => {
            let _ = write!(r, ",{h:?}");
        }
        None => r.push(','),
    }
    let _ = write!(
        r,
        ",{},{}",
        u8::from(s.object_on_floor),
        u8::from(s.object_touched)
    );
    for x in &s.rays {
        let _ = write!(r, ",{x:?}");
    }
    let _ = write!(r, ",{fitness:?}");
    r
}

/// The row of one step (for writers that stream).
pub fn step_row(rec: &StepRecord) -> String {
    row(
        rec.step,
        motion_name(rec.motion),
        rec.base_height_m,
        &rec.targets_centideg,
        &rec.sensors,
        rec.fitness,
    )
}

/// The row of the initial sensors.
pub fn initial_row(initial: &Sensors) -> String {
    row(0, "initial", 0.0, &[0; JOINT_COUNT], initial, 0.0)
}

/// Writes the whole trace.
pub fn write(out: &mut impl Write, trace: &Trace) -> std::io::Result<()> {
    writeln!(out, "{}", header())?;
    writeln!(out, "{}", initial_row(&trace.initial))?;
    for rec in &trace.steps {
        writeln!(out, "{}", step_row(rec))?;
    }
    Ok(())
}

/// Writes the trace to a file.
pub fn write_file(path: &std::path::Path, trace: &Trace) -> anyhow::Result<()> {
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    write(&mut out, trace).with_context(|| format!("writing {}", path.display()))?;
    out.flush()
        .with_context(|| format!("writing {}", path.display()))
}

/// Reads a trace written by [`write()`].
pub fn read(input: impl BufRead) -> anyhow::Result<Trace> {
    let mut lines = input.lines();
    let head = lines.next().context("empty trace file")??;
    if head.trim_end() != header() {
        bail!("not a myogrip trace: the header differs");
    }
    let mut initial = None;
    let mut steps = Vec::new();
    for (n, line) in lines.enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let (rec, motion) = parse_row(&line).with_context(|| format!("trace line {}", n + 2))?;
        match motion {
            None => initial = Some(rec.sensors),
            Some(_) => steps.push(rec),
        }
    }
    Ok(Trace {
        initial: initial.context("trace has no initial row (step 0)")?,
        steps,
    })
}

/// Reads a trace file.
pub fn read_file(path: &std::path::Path) -> anyhow::Result<Trace> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    read(std::io::BufReader::new(file)).with_context(|| format!("reading {}", path.display()))
}

fn parse_row(line: &str) -> anyhow::Result<(StepRecord, Option<Motion>)> {
    let f: Vec<&str> = line.trim_end().split(',').collect();
    let expected = 3 + JOINT_COUNT + TOUCH_COUNT + JOINT_COUNT + 3 + TOUCH_COUNT + 1;
    if f.len() != expected {
        bail!("{} fields, expected {expected}", f.len());
    }
    let num = |i: usize| -> anyhow::Result<f32> {
        f[i].parse::<f32>()
            .with_context(|| format!("field {i} `{}`", f[i]))
    };
    let bit = |i: usize| -> anyhow::Result<bool> {
        match f[i] {
            "0" => Ok(false),
            "1" => Ok(true),
            other => bail!("field {i} `{other}` is not 0 or 1"),
        }
    };
    let step: u32 = f[0].parse().context("step")?;
    let motion = match f[1] {
        "initial" => None,
        "grasp" => Some(Motion::Grasp),
        "open" => Some(Motion::Open),
        other => bail!("motion `{other}`"),
    };
    let base = num(2)?;
    let mut targets = [0i16; JOINT_COUNT];
    for (i, t) in targets.iter_mut().enumerate() {
        *t = f[3 + i].parse().with_context(|| format!("target_{i}"))?;
    }
    let c0 = 3 + JOINT_COUNT;
    let mut touch = [false; TOUCH_COUNT];
    for (i, c) in touch.iter_mut().enumerate() {
        *c = bit(c0 + i)?;
    }
    let a0 = c0 + TOUCH_COUNT;
    let mut angles = [0f32; JOINT_COUNT];
    for (i, a) in angles.iter_mut().enumerate() {
        *a = num(a0 + i)?;
    }
    let o = a0 + JOINT_COUNT;
    let object_height_m = if f[o].is_empty() { None } else { Some(num(o)?) };
    let (on_floor, touched) = (bit(o + 1)?, bit(o + 2)?);
    let r0 = o + 3;
    let mut rays = [0f32; TOUCH_COUNT];
    for (i, r) in rays.iter_mut().enumerate() {
        *r = num(r0 + i)?;
    }
    let fitness: f64 = f[r0 + TOUCH_COUNT].parse().context("fitness")?;
    let sensors = Sensors {
        touch,
        rays,
        object_height_m,
        object_on_floor: on_floor,
        object_touched: touched,
        joint_angles_deg: angles,
    };
    Ok((
        StepRecord {
            step,
            motion: motion.unwrap_or(Motion::Grasp),
            base_height_m: base,
            targets_centideg: targets,
            sensors,
            fitness,
        },
        motion,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensors(k: f32, object: bool) -> Sensors {
        Sensors {
            touch: [k > 0.5, false, true, false, k > 0.2],
            rays: [0.1 * k, 0.0, 1.0 / 3.0, f32::MIN_POSITIVE, 0.7],
            object_height_m: object.then_some(0.03 + k / 7.0),
            object_on_floor: k < 0.5,
            object_touched: k > 0.25,
            joint_angles_deg: std::array::from_fn(|i| (i as f32 - 5.0) * k / 3.0 + 1e-7),
        }
    }

    #[test]
    fn a_trace_round_trips_bit_for_bit() {
        for object in [true, false] {
            let trace = Trace {
                initial: sensors(0.0, object),
                steps: (1..=4)
                    .map(|s| StepRecord {
                        step: s,
                        motion: if s < 3 { Motion::Grasp } else { Motion::Open },
                        base_height_m: 0.1 * s as f32 / 3.0,
                        targets_centideg: std::array::from_fn(|i| (i as i16 - 8) * 997 * s as i16),
                        sensors: sensors(s as f32 / 4.0, object),
                        fitness: std::f64::consts::PI * f64::from(s),
                    })
                    .collect(),
            };
            let mut bytes = Vec::new();
            write(&mut bytes, &trace).unwrap();
            let back = read(bytes.as_slice()).unwrap();
            assert_eq!(back, trace);
            // Bitwise, not just ==: -0.0 vs 0.0 and the like.
            for (a, b) in back.steps.iter().zip(&trace.steps) {
                for (x, y) in a
                    .sensors
                    .joint_angles_deg
                    .iter()
                    .zip(&b.sensors.joint_angles_deg)
                {
                    assert_eq!(x.to_bits(), y.to_bits());
                }
            }
        }
    }

    #[test]
    fn rejects_foreign_files_and_bad_rows() {
        assert!(read("a,b\n".as_bytes()).is_err());
        let text = format!("{}\n0,initial,0.0\n", header());
        assert!(read(text.as_bytes()).is_err());
    }
}
