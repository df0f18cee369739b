//! The SIL closed loop on the in-process bus (no CAN needed): the hand and the firmware
//! core in two threads, lock-step, against the trainer's own episode of the same model and
//! EMG. The same code runs over vcan0 in the VM (tests/src/bin/sil.rs).
use std::time::Duration;

use myogrip_hil_sim::hand::HandOptions;
use myogrip_hil_sim::memory_loop;
use myogrip_shared::emg::CalibrationStatistic;
use myogrip_shared::model::Model;
use myogrip_world::emg_data::{Dataset, EmgRecording, Participant, calibrate, synthetic};
use myogrip_world::episode::{Trace, run_episode};
use myogrip_world::physics::{HandWorld, WorldConfig, objects};
use myogrip_world::schedule::Env;

/// Steps compared (the first 300 of the 1200: keeps the debug test short; the VM test
/// compares whole episodes).
const STEPS: u32 = 300;

fn recording() -> EmgRecording {
    synthetic::recording(Participant::A, 1)
}

fn model(rec: &EmgRecording, seed: u64) -> Vec<u8> {
    let base = myogrip_world::emg_data::source::base_params(rec);
    let params = calibrate(rec, &base, Dataset::One, CalibrationStatistic::Max).unwrap();
    let mut file = myogrip_world::model_file::random_model(params, seed).unwrap();
    myogrip_keys::sign(&mut file, &myogrip_keys::test_key(), 1).unwrap();
    file
}

/// The trainer's episode of `image` on the held-out stream.
fn reference(image: &[u8], rec: &EmgRecording, object: &str) -> Trace {
    let model = Model::decode(image).unwrap();
    let emg = myogrip_world::emg_data::heldout_inputs(&model, rec, Dataset::One).unwrap();
    let controller = myogrip_world::agent::QuantizedAgent::from_model(&model);
    let mut network = controller.network().unwrap();
    let set = objects::builtin();
    let mut world = HandWorld::new(&WorldConfig::default(), set.get(object), 0);
    run_episode(&mut world, &mut network, &emg, Env::Two, true)
        .unwrap()
        .trace
        .unwrap()
}

/// One SIL episode on the memory bus.
fn sil(image: &[u8], rec: &EmgRecording, object: &str) -> Trace {
    let hand = HandOptions {
        object: Some(object.to_owned()),
        steps: STEPS,
        ..HandOptions::default()
    };
    memory_loop::episode(image, rec, Dataset::One, hand, Duration::from_secs(120)).unwrap()
}

#[test]
fn the_sil_episode_is_the_trainers_bit_for_bit() {
    let rec = recording();
    let image = model(&rec, 7);
    let want = reference(&image, &rec, "Cuboid0");
    let got = sil(&image, &rec, "Cuboid0");
    assert_eq!(got.steps.len(), STEPS as usize);
    assert_eq!(got.initial, want.initial);
    for (g, w) in got.steps.iter().zip(&want.steps) {
        assert_eq!(
            g.targets_centideg, w.targets_centideg,
            "targets at step {}",
            w.step
        );
        assert_eq!(g.sensors.touch, w.sensors.touch, "touch at step {}", w.step);
        let bits = |a: &[f32; 16]| a.map(f32::to_bits);
        assert_eq!(
            bits(&g.sensors.joint_angles_deg),
            bits(&w.sensors.joint_angles_deg),
            "joint angles at step {}",
            w.step
        );
        assert_eq!(g, w, "step {}", w.step);
    }
    // The model moves the hand at all (a still hand would match trivially).
    assert!(
        want.steps
            .iter()
            .any(|s| s.targets_centideg.iter().any(|&t| t != 0))
    );
}

#[test]
fn a_refused_model_ends_the_episode_at_once_with_the_reason() {
    let rec = recording();
    let base = myogrip_world::emg_data::source::base_params(&rec);
    let params = calibrate(&rec, &base, Dataset::One, CalibrationStatistic::Max).unwrap();
    let unsigned = myogrip_world::model_file::random_model(params, 7).unwrap();
    let hand = HandOptions {
        object: Some("Cuboid0".to_owned()),
        steps: STEPS,
        ..HandOptions::default()
    };
    let t0 = std::time::Instant::now();
    let wall = Duration::from_secs(120);
    let err = memory_loop::episode(&unsigned, &rec, Dataset::One, hand, wall).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("refused"), "{text}");
    assert!(text.contains("Unsigned"), "{text}");
    // It did not wait out the hand's wall time.
    assert!(t0.elapsed() < wall / 2, "took {:?}", t0.elapsed());
}
