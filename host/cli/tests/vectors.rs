//! The test vectors in `shared/vectors/`: they match what the current code generates, and
//! they agree with each other when replayed through independent paths (the CAN decoder,
//! the schedule's closed form, the f32 reference network).
use std::path::{Path, PathBuf};

use myogrip::vectors;
use myogrip::vectors::DEFAULT_DIR;
use myogrip_can::candump;
use myogrip_shared::emg::tick_sample_index;
use myogrip_shared::fixed::{act_from_f32, act_to_f32};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::Model;
use myogrip_shared::network::{NetworkF32, NetworkQ, dequantize};
use myogrip_shared::protocol::{Message, decode};
use myogrip_shared::text::csv::Rows;
use myogrip_shared::text::parse_int;

fn dir() -> PathBuf {
    PathBuf::from(DEFAULT_DIR)
}

fn read_csv(name: &str) -> Vec<Vec<i64>> {
    let text = std::fs::read_to_string(dir().join(name)).unwrap();
    let mut rows = Rows::new(&text);
    std::iter::from_fn(|| rows.next_fields())
        .map(|fields| {
            let line = fields.line();
            fields
                .map(|f| parse_int(f).unwrap_or_else(|| panic!("{name}:{line}: {f:?}")))
                .collect()
        })
        .collect()
}

#[test]
fn files_match_the_current_code() {
    vectors::check(&dir()).unwrap();
}

#[test]
fn a_changed_file_is_reported_with_its_line() {
    let tmp = std::env::temp_dir().join(format!("myogrip-vectors-{}", std::process::id()));
    vectors::regenerate(&tmp).unwrap();
    vectors::check(&tmp).unwrap();
    let path = tmp.join("ticks.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let changed = lines[7].replacen(',', ",1", 1);
    lines[7] = &changed;
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let err = vectors::check(&tmp).unwrap_err().to_string();
    assert!(err.contains("ticks.csv:8:"), "{err}");
    std::fs::remove_dir_all(&tmp).unwrap();
}

#[test]
fn frames_decode_to_the_ticks_targets() {
    let ticks = read_csv("ticks.csv");
    let log = std::fs::read_to_string(dir().join("frames.log")).unwrap();
    let lines = candump::parse_log(&log).unwrap();
    assert_eq!(lines.len(), 4 * ticks.len());
    for (tick, frames) in ticks.iter().zip(lines.chunks(4)) {
        let mut targets = [0i16; JOINT_COUNT];
        for line in frames {
            assert_eq!(line.time_us, tick[0] as u64 * 10_000);
            match decode(&line.frame).unwrap() {
                Message::JointTargets(group) => group.write_into(&mut targets),
                other => panic!("not a joint-target frame: {other:?}"),
            }
        }
        let expected: Vec<i64> = tick[3 + JOINT_COUNT..].to_vec();
        let got: Vec<i64> = targets.iter().map(|&t| i64::from(t)).collect();
        assert_eq!(got, expected, "tick {}", tick[0]);
    }
}

#[test]
fn ticks_follow_the_schedule_closed_form() {
    let model_bytes = std::fs::read(dir().join("model.myogrip")).unwrap();
    let model = Model::decode(&model_bytes).unwrap();
    let ticks = read_csv("ticks.csv");
    assert_eq!(ticks.len(), 150);
    for tick in &ticks {
        let n = tick_sample_index(model.features.rate, model.control_period_us, tick[0] as u64);
        assert_eq!(tick[1] as u64, n);
    }
}

/// Replays the recorded ticks through the f32 reference network, re-synchronised to the
/// fixed-point state before every step: each step's outputs agree within 2^-10.
#[test]
fn outputs_agree_with_the_f32_reference_step_by_step() {
    let model_bytes = std::fs::read(Path::new(&dir()).join("model.myogrip")).unwrap();
    let model = Model::decode(&model_bytes).unwrap();
    let features = read_csv("features.csv");
    let ticks = read_csv("ticks.csv");
    let mut weights = vec![0f32; model.topology.param_count()];
    dequantize(&model.topology, &model.quant_weights(), &mut weights).unwrap();
    let mut fixed = NetworkQ::new(model.topology, model.quant_weights()).unwrap();
    let mut reference = NetworkF32::new(model.topology, &weights).unwrap();
    let mut worst = 0f32;
    for tick in &ticks {
        // The latest complete feature frame at this tick's sample.
        let frame = features.iter().rev().find(|f| f[1] <= tick[1]).unwrap();
        let mut inputs: Vec<i16> = frame[8..11].iter().map(|&x| x as i16).collect();
        inputs.extend((0..5).map(|i| if tick[2] >> i & 1 == 1 { 16384 } else { 0 }));
        let (h, o) = fixed.state();
        let h: Vec<f32> = h.iter().map(|&q| act_to_f32(q)).collect();
        let o: Vec<f32> = o.iter().map(|&q| act_to_f32(q)).collect();
        reference.set_state(&h, &o).unwrap();
        let out_q = fixed.step(&inputs).unwrap().to_vec();
        let inputs_f: Vec<f32> = inputs.iter().map(|&q| act_to_f32(q)).collect();
        let out_f = reference.step(&inputs_f).unwrap();
        for (i, (&q, &f)) in out_q.iter().zip(out_f).enumerate() {
            assert_eq!(i64::from(q), tick[3 + i], "tick {} output {i}", tick[0]);
            let err = (act_to_f32(q) - f).abs();
            worst = worst.max(err);
            assert!(err <= 1.0 / 1024.0, "tick {} output {i}: {err}", tick[0]);
            assert!(act_from_f32(f).abs_diff(q) <= 16);
        }
    }
    println!("worst |fixed - f32| over the vector ticks: {worst:e}");
}
