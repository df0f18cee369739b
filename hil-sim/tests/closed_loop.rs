//! The SIL closed loop on the in-process bus (no CAN needed): the hand and the firmware
//! core in two threads, lock-step, against the trainer's own episode of the same model and
//! EMG. The same code runs over vcan0 in the VM (tests/src/bin/sil.rs).
use std::time::Duration;

use myogrip_hil_sim::controller::{self, ControllerOptions, Injections};
use myogrip_hil_sim::hand::{self, Hand, HandOptions, Outputs, Pacing, RunLimits};
use myogrip_host::can_link::MemoryBus;
use myogrip_host::emg_data::{Dataset, EmgRecording, Participant, calibrate, synthetic};
use myogrip_host::sim::{HandWorld, WorldConfig, objects};
use myogrip_host::tasks::{Env, Trace, run_episode};
use myogrip_shared::model::Model;

/// Steps compared (the first 300 of the 1200: keeps the debug test short; the VM test
/// compares whole episodes).
const STEPS: u32 = 300;

fn recording() -> EmgRecording {
    synthetic::recording(Participant::A, 1)
}

fn model(rec: &EmgRecording, seed: u64) -> Vec<u8> {
    let base = myogrip_host::train::source::base_params(rec);
    let params = calibrate(rec, &base, Dataset::One).unwrap();
    myogrip_host::models::random_model(params, seed).unwrap()
}

/// The trainer's episode of `image` on the held-out stream.
fn reference(image: &[u8], rec: &EmgRecording, object: &str) -> Trace {
    let model = Model::decode(image).unwrap();
    let emg = myogrip_host::evaluate::heldout_inputs(&model, rec, Dataset::One).unwrap();
    let controller = myogrip_host::tasks::Controller::from_model(&model);
    let mut network = controller.network().unwrap();
    let set = objects::builtin();
    let mut world = HandWorld::new(&WorldConfig::default(), set.get(object), 0);
    run_episode(&mut world, &mut network, &emg, Env::Two, true)
        .unwrap()
        .trace
        .unwrap()
}

/// One SIL episode on a memory bus; `drop_targets` is the hand's frame loss.
fn sil(image: &[u8], rec: &EmgRecording, object: &str) -> Trace {
    let bus = MemoryBus::new();
    let mut hand_link = bus.node();
    let ctrl_link = bus.node();
    let mut hand = Hand::new(HandOptions {
        object: Some(object.to_owned()),
        steps: STEPS,
        ..HandOptions::default()
    })
    .unwrap();
    let hand_thread = std::thread::spawn(move || {
        let limits = RunLimits {
            episodes: Some(1),
            wall: Some(Duration::from_secs(120)),
        };
        let mut outputs = Outputs {
            trace: None,
            log: None,
            json: false,
        };
        hand::run(
            &mut hand_link,
            &mut hand,
            Pacing::Lockstep,
            &limits,
            &mut outputs,
        )
        .unwrap()
    });
    // The hand is listening before the controller boots (its heartbeat 0 starts step 1).
    std::thread::sleep(Duration::from_millis(50));
    let opts = ControllerOptions {
        recording: rec.clone(),
        trained_on: Dataset::One,
        lockstep: true,
        lockstep_timeout: Duration::from_secs(2),
        model: Some(image.to_vec()),
        store: None,
        injections: Injections::default(),
        episode_ticks: u64::from(STEPS),
        exit_after_episode: Some(3),
        max_wall: Some(Duration::from_secs(120)),
        log: None,
        events: None,
    };
    let ctrl_thread = std::thread::spawn(move || controller::run(ctrl_link, opts).unwrap());
    let traces = hand_thread.join().unwrap();
    ctrl_thread.join().unwrap();
    traces
        .into_iter()
        .next()
        .expect("the hand finished an episode")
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
