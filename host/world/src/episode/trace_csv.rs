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
use myogrip_shared::text::csv::Fields;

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
    for (line, n) in lines.zip(2..) {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let (rec, motion) = parse_row(&line, n)?;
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

/// One row of the trace, line `line` of the file, with shared's CSV reader.
fn parse_row(text: &str, line: u32) -> anyhow::Result<(StepRecord, Option<Motion>)> {
    let mut f = Fields::new(text, line);
    let step: u32 = f.next_int()?;
    let motion = match f.next_str()? {
        "initial" => None,
        "grasp" => Some(Motion::Grasp),
        "open" => Some(Motion::Open),
        other => bail!("line {line}: motion `{other}`"),
    };
    let base_height_m = f.next_f32()?;
    let targets: [i16; JOINT_COUNT] = f.next_ints()?;
    let mut touch = [false; TOUCH_COUNT];
    for c in &mut touch {
        *c = bit(&mut f)?;
    }
    let mut angles = [0f32; JOINT_COUNT];
    for a in &mut angles {
        *a = f.next_f32()?;
    }
    let object_height_m = match f.clone().next_str()? {
        "" => {
            f.next_str()?;
            None
        }
        _ => Some(f.next_f32()?),
    };
    let (on_floor, touched) = (bit(&mut f)?, bit(&mut f)?);
    let mut rays = [0f32; TOUCH_COUNT];
    for r in &mut rays {
        *r = f.next_f32()?;
    }
    let fitness = f.next_f64()?;
    f.finish()?;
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
            base_height_m,
            targets_centideg: targets,
            sensors,
            fitness,
        },
        motion,
    ))
}

/// A 0/1 field.
fn bit(f: &mut Fields<'_>) -> anyhow::Result<bool> {
    match f.next_str()? {
        "0" => Ok(false),
        "1" => Ok(true),
        other => bail!(
            "line {}, field {}: `{other}` is not 0 or 1",
            f.line(),
            f.taken()
        ),
    }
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
        let err = read(text.as_bytes()).unwrap_err();
        assert_eq!(err.to_string(), "line 2: only 3 fields");
        let mut out = Vec::new();
        write(
            &mut out,
            &Trace {
                initial: sensors(0.0, true),
                steps: Vec::new(),
            },
        )
        .unwrap();
        let good = String::from_utf8(out).unwrap();
        let bad = format!("{good}1,grasp,0.5,x{}\n", ",0".repeat(50));
        let err = read(bad.as_bytes()).unwrap_err();
        assert_eq!(err.to_string(), "line 3, field 4: not a number");
    }
}
