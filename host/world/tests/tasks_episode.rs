//! The episode runner: step order, touch c(t−1), the base trajectory, fixed-point network
//! and CAN-quantised targets, fitness accumulation; the shipped weights; and one real
//! rapier episode per environment.
use std::time::Instant;

use myogrip_shared::emg::{CalibrationStatistic, FeatureParams};
use myogrip_shared::joints::{JOINT_COUNT, JOINTS, TOUCH_COUNT};
use myogrip_shared::model::{Model, TimeBase};
use myogrip_shared::network::{NetworkQ, Topology, targets_centideg};
use myogrip_world::agent::{QuantizedAgent, weights_f32};
use myogrip_world::emg_data::{Dataset, Participant, PreparedEmg, prepare, synthetic};
use myogrip_world::episode::fitness::env2_step;
use myogrip_world::episode::{ResetWorld, TaskError, individual_fitness, run_episode};
use myogrip_world::model_file::{encode_model, random_weights};
use myogrip_world::physics::{self, HandWorld, WorldConfig};
use myogrip_world::schedule::{Env, base_height_m};
use myogrip_world::world::{Sensors, World};

/// A kinematic stand-in for the rapier hand: Eq. 20 by explicit Euler, a fingertip
/// touches when its finger's joints sum past 60°, three touches carry the object with the
/// base. It records what the runner sent.
#[derive(Clone)]
struct MockWorld {
    object: bool,
    angles: [f32; JOINT_COUNT],
    base: f32,
    targets: Vec<[i16; JOINT_COUNT]>,
    bases: Vec<f32>,
}

const REST_M: f32 = 0.03;
/// Joints of each finger in `shared::joints` order: thumb 0–3, then 3 per finger.
const FINGERS: [std::ops::Range<usize>; TOUCH_COUNT] = [0..4, 4..7, 7..10, 10..13, 13..16];

impl MockWorld {
    fn new(object: bool) -> MockWorld {
        MockWorld {
            object,
            angles: [0.0; JOINT_COUNT],
            base: 0.0,
            targets: Vec::new(),
            bases: Vec::new(),
        }
    }
}

impl World for MockWorld {
    fn step(&mut self, targets: &[i16; JOINT_COUNT], base_height_m: f32) -> Sensors {
        self.targets.push(*targets);
        self.bases.push(base_height_m);
        for (angle, &t) in self.angles.iter_mut().zip(targets) {
            *angle += 2.0 * (f32::from(t) / 100.0 - *angle) * 0.01;
        }
        self.base = base_height_m;
        self.sensors()
    }

    fn sensors(&self) -> Sensors {
        let mut touch = [false; TOUCH_COUNT];
        for (t, joints) in touch.iter_mut().zip(FINGERS) {
            *t = self.angles[joints].iter().sum::<f32>() > 60.0;
        }
        let touches = touch.iter().filter(|&&t| t).count();
        let height = REST_M + if touches >= 3 { self.base } else { 0.0 };
        Sensors {
            touch,
            rays: [if self.object { 0.5 } else { 0.0 }; TOUCH_COUNT],
            object_height_m: self.object.then_some(height),
            object_on_floor: self.object && height <= REST_M,
            object_touched: self.object && touches > 0,
            joint_angles_deg: self.angles,
        }
    }
}

impl ResetWorld for MockWorld {
    fn reset_world(&mut self) {
        *self = MockWorld::new(self.object);
    }
}

fn emg(participant: Participant) -> PreparedEmg {
    let rec = synthetic::recording(participant, 11);
    let base = FeatureParams::paper_default(participant.channels());
    prepare(
        &rec,
        &base,
        Dataset::One,
        CalibrationStatistic::Max,
        TimeBase::Realtime,
        10_000,
    )
    .unwrap()
}

fn controller(channels: u8, seed: u64) -> (Topology, Vec<f64>, QuantizedAgent) {
    let topology = Topology::for_channels(channels);
    let weights: Vec<f64> = random_weights(topology, seed)
        .into_iter()
        .map(f64::from)
        .collect();
    let controller = QuantizedAgent::from_weights(topology, &weights).unwrap();
    (topology, weights, controller)
}

#[test]
fn each_step_feeds_features_and_previous_touch_to_the_fixed_network() {
    let emg = emg(Participant::A);
    let (_, _, controller) = controller(3, 4);
    let mut world = MockWorld::new(true);
    let mut network = controller.network().unwrap();
    let episode = run_episode(&mut world, &mut network, &emg.env2, Env::Two, true).unwrap();
    let trace = episode.trace.expect("recorded");
    assert_eq!(trace.steps.len(), 1200);
    assert_eq!(world.targets.len(), 1200);

    // Replay independently: a fresh network, inputs = features(t) ++ touch after t − 1.
    let mut replay = NetworkQ::new(controller.topology(), controller.quant_weights()).unwrap();
    let mut previous = trace.initial.touch;
    // The firmware's target rate limit, 1000 °/s = 10° per 10 ms step, from the open
    // posture (all 0); written out here rather than calling shared::limits.
    let mut sent = [0i16; JOINT_COUNT];
    let mut limited_steps = 0;
    let mut touched_steps = 0;
    let mut sum = 0.0;
    for (i, record) in trace.steps.iter().enumerate() {
        let step = i + 1;
        assert_eq!(record.step as usize, step);
        assert_eq!(Some(record.motion), emg.env2.motion(i));
        let mut inputs = emg.env2.features(i).to_vec();
        inputs.extend(previous.iter().map(|&t| if t { 16384 } else { 0 }));
        let outputs: [i16; JOINT_COUNT] = replay.step(&inputs).unwrap().try_into().unwrap();
        let wanted = targets_centideg(&outputs);
        for (s, w) in sent.iter_mut().zip(wanted) {
            let moved = (i32::from(w) - i32::from(*s)).clamp(-1000, 1000);
            limited_steps += usize::from(i32::from(w) - i32::from(*s) != moved);
            *s += moved as i16;
        }
        assert_eq!(record.targets_centideg, sent, "step {step}");
        assert_eq!(world.targets[i], record.targets_centideg);
        assert_eq!(world.bases[i], base_height_m(Env::Two, step));
        assert_eq!(record.base_height_m, world.bases[i]);
        assert_eq!(record.fitness, env2_step(record.motion, &record.sensors));
        sum += record.fitness;
        previous = record.sensors.touch;
        touched_steps += usize::from(previous.iter().any(|&t| t));
        // Targets stay within the joint table.
        for (t, j) in record.targets_centideg.iter().zip(&JOINTS) {
            assert!(f32::from(*t) >= j.min_deg * 100.0 && f32::from(*t) <= j.max_deg * 100.0);
        }
    }
    // The touch path is exercised (some steps touch, some do not).
    assert!(touched_steps > 0 && touched_steps < 1200, "{touched_steps}");
    // A random network jumps its targets: the limit is exercised, not idle.
    assert!(limited_steps > 0, "the rate limit never acted");
    assert_eq!(episode.fitness, sum);
    assert!(episode.fitness.is_finite());

    // Without recording the fitness is the same, bit for bit (the network is reset).
    let mut world = MockWorld::new(true);
    let again = run_episode(&mut world, &mut network, &emg.env2, Env::Two, false).unwrap();
    assert_eq!(again.fitness, episode.fitness);
    assert!(again.trace.is_none());
}

#[test]
fn mismatched_parts_are_refused() {
    let emg3 = emg(Participant::A);
    let emg2 = emg(Participant::F);
    let (_, _, three) = controller(3, 1);
    let mut network = three.network().unwrap();
    let err = run_episode(
        &mut MockWorld::new(false),
        &mut network,
        &emg3.env2,
        Env::Two,
        false,
    );
    assert_eq!(err.unwrap_err(), TaskError::NoObject);
    let err = run_episode(
        &mut MockWorld::new(true),
        &mut network,
        &emg2.env1,
        Env::One,
        false,
    );
    assert_eq!(
        err.unwrap_err(),
        TaskError::ChannelMismatch {
            expected: 3,
            actual: 2
        }
    );
    // Participant F's 2 channels run a 7-input network.
    let (_, _, two) = controller(2, 1);
    let mut network = two.network().unwrap();
    let ok = run_episode(
        &mut MockWorld::new(false),
        &mut network,
        &emg2.env1,
        Env::One,
        false,
    );
    assert!(ok.unwrap().fitness.is_finite());
}

#[test]
fn the_trained_weights_are_the_shipped_model_weights() {
    let (topology, weights, controller) = controller(3, 8);
    let features = FeatureParams::paper_default(3);
    let file = encode_model(features, &weights_f32(&weights)).unwrap();
    let model = Model::decode(&file).unwrap();
    assert_eq!(model.topology, topology);
    assert_eq!(model.quant_weights(), controller.quant_weights());
    assert_eq!(QuantizedAgent::from_model(&model), controller);
}

#[test]
fn an_individual_is_one_env1_and_one_env2_episode_per_object() {
    let emg = emg(Participant::B);
    let (_, _, controller) = controller(3, 21);
    let mut env1 = MockWorld::new(false);
    let mut env2 = vec![MockWorld::new(true), MockWorld::new(true)];
    let fitness =
        individual_fitness(&controller, &emg.env1, &emg.env2, &mut env1, &mut env2).unwrap();
    assert_eq!(fitness.env2.len(), 2);
    assert_eq!(
        fitness.total,
        fitness.env1 + fitness.env2[0] + fitness.env2[1]
    );
    // Each part is the plain episode from a fresh world.
    let mut network = controller.network().unwrap();
    let e1 = run_episode(
        &mut MockWorld::new(false),
        &mut network,
        &emg.env1,
        Env::One,
        false,
    );
    let e2 = run_episode(
        &mut MockWorld::new(true),
        &mut network,
        &emg.env2,
        Env::Two,
        false,
    );
    assert_eq!(fitness.env1, e1.unwrap().fitness);
    assert_eq!(fitness.env2[0], e2.unwrap().fitness);
    // Worlds are reset before each episode: a second evaluation is identical.
    let again =
        individual_fitness(&controller, &emg.env1, &emg.env2, &mut env1, &mut env2).unwrap();
    assert_eq!(again, fitness);
    // f1 is in [0, 1] per step for angles in range (the mock stays within the table).
    assert!(
        fitness.env1 > 0.0 && fitness.env1 < 1200.0,
        "{}",
        fitness.env1
    );
}

#[test]
fn real_rapier_episodes_in_both_environments() {
    let emg = emg(Participant::A);
    let (_, _, controller) = controller(3, 5);
    let objects = physics::objects::builtin();
    let cfg = WorldConfig::default();
    let mut env1 = HandWorld::new(&cfg, None, 0);
    let mut env2 = HandWorld::new(&cfg, Some(objects.get("Cuboid0").unwrap()), 0);
    let mut network = controller.network().unwrap();
    let started = Instant::now();
    let one = run_episode(&mut env1, &mut network, &emg.env1, Env::One, true).unwrap();
    let two = run_episode(&mut env2, &mut network, &emg.env2, Env::Two, true).unwrap();
    eprintln!(
        "env 1 fitness {:.1}, env 2 fitness {:.1}, 2400 steps in {:.2?}",
        one.fitness,
        two.fitness,
        started.elapsed()
    );
    for episode in [&one, &two] {
        assert!(episode.fitness.is_finite());
        let trace = episode.trace.as_ref().unwrap();
        assert_eq!(trace.steps.len(), 1200);
        for r in &trace.steps {
            assert!(r.sensors.joint_angles_deg.iter().all(|a| a.is_finite()));
            assert!(r.sensors.rays.iter().all(|&x| (0.0..=1.0).contains(&x)));
        }
    }
    let t1 = one.trace.unwrap();
    assert!(t1.steps.iter().all(|r| r.sensors.object_height_m.is_none()));
    let t2 = two.trace.unwrap();
    // f1 per step lies in about [0, 1]; the object stays in the scene.
    assert!(
        one.fitness > -50.0 && one.fitness < 1250.0,
        "{}",
        one.fitness
    );
    let h0 = t2.initial.object_height_m.unwrap();
    assert!(h0 > 0.0 && h0 < 0.1, "{h0}");
    assert!(
        t2.steps
            .iter()
            .all(|r| r.sensors.object_height_m.is_some_and(f32::is_finite))
    );
    let outcome = t2.outcome();
    assert_eq!(outcome.success, outcome.lifted && outcome.released);
}
