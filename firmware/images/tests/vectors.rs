//! On-target test: the test vectors of `shared/vectors/` (written by the host's
//! reference, `myogrip vectors`) reproduced bit for bit on Cortex-M4F — features,
//! network outputs, joint targets and the joint-target frames — and the firmware's own
//! network kernel equal to shared's portable one on random layers.
#![no_std]
#![no_main]

use embedded_can::{Frame, Id};
use myogrip_firmware::boards::qemu::csv::{Rows, parse_candump};
use myogrip_firmware::boards::qemu::hand::ScriptedHand;
use myogrip_firmware::boards::qemu::{DEVICE, QemuFlash, boot_with, sample_time_us};
use myogrip_firmware::controller::DeviceConfig;
use myogrip_firmware::kernels::{DspLayer, UNROLLED, WordAligned, limit_targets};
use myogrip_shared::emg::{FeatureExtractor, TickSchedule};
use myogrip_shared::fixed::ACT_ONE;
use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};
use myogrip_shared::model::Model;
use myogrip_shared::network::{
    MAX_INPUTS, MAX_WEIGHT_SHIFT, NetworkQ, PACK_LANES, PackedLayer, PortableLayer,
    targets_centideg,
};
use myogrip_shared::protocol::ModelSlot;
use myogrip_shared::protocol::{JointAngles, Message, encode_raw};

const MODEL: &[u8] = include_bytes!("../../../shared/vectors/model.myogrip");
const EMG: &str = include_str!("../../../shared/vectors/emg.csv");
const FEATURES: &str = include_str!("../../../shared/vectors/features.csv");
const TICKS: &str = include_str!("../../../shared/vectors/ticks.csv");
const FRAMES: &str = include_str!("../../../shared/vectors/frames.log");
const MODEL_LAYERED: &[u8] = include_bytes!("../../../shared/vectors/model-layered.myogrip");
const TICKS_LAYERED: &str = include_str!("../../../shared/vectors/ticks-layered.csv");
const FRAMES_LAYERED: &str = include_str!("../../../shared/vectors/frames-layered.log");

/// One network's vectors: its model, ticks and frames (the EMG and features are shared).
#[derive(Clone, Copy)]
struct Vectors {
    model: &'static [u8],
    ticks: &'static str,
    frames: &'static str,
}

const FULL: Vectors = Vectors {
    model: MODEL,
    ticks: TICKS,
    frames: FRAMES,
};
const LAYERED: Vectors = Vectors {
    model: MODEL_LAYERED,
    ticks: TICKS_LAYERED,
    frames: FRAMES_LAYERED,
};

/// Channels of the vectors (emg.csv has three columns).
const CHANNELS: usize = 3;
/// Samples in emg.csv (host/cli/src/vectors.rs: 1.5 s at the paper's rate).
const SAMPLES: usize = 4_002;
/// ticks.csv columns: tick, sample, touch, 16 outputs, 16 targets.
const TICK_FIELDS: usize = 3 + 2 * JOINT_COUNT;
/// features.csv columns: frame, sample, 3 sums, 3 iemg_nm, 3 features.
const FEATURE_FIELDS: usize = 2 + 3 * CHANNELS;

#[defmt_test::tests]
mod tests {
    use super::*;

    #[test]
    fn emg_vector_has_every_sample() {
        let mut rows = Rows::new(EMG);
        let mut n = 0usize;
        while let Some(row) = rows.next_row::<CHANNELS>() {
            let row = defmt::unwrap!(row);
            defmt::assert!(
                row.iter().all(|v| (-8192..=8191).contains(v)),
                "line {=u32}",
                rows.line()
            );
            n += 1;
        }
        defmt::assert_eq!(n, SAMPLES);
    }

    #[test]
    fn features_match_features_csv() {
        let model = defmt::unwrap!(Model::decode(MODEL));
        let mut extractor = defmt::unwrap!(FeatureExtractor::new(&model.features));
        let mut samples = Rows::new(EMG);
        let mut expected = Rows::new(FEATURES);
        let (mut sample_no, mut frame_no) = (0i64, 0i64);
        while let Some(sample) = samples.next_row::<CHANNELS>() {
            let sample = to_i16(&defmt::unwrap!(sample));
            sample_no += 1;
            let Some(frame) = extractor.push(&sample) else {
                continue;
            };
            let frame: [i16; CHANNELS] = defmt::unwrap!(frame.try_into().ok());
            let row: [i64; FEATURE_FIELDS] = defmt::unwrap!(defmt::unwrap!(expected.next_row()));
            let line = expected.line();
            defmt::assert_eq!((line, row[0], row[1]), (line, frame_no, sample_no));
            for ch in 0..CHANNELS {
                let sums = extractor.latest_iemg_sums();
                let nm = extractor.latest_iemg_nm();
                defmt::assert_eq!((line, ch, row[2 + ch]), (line, ch, i64::from(sums[ch])));
                defmt::assert_eq!((line, ch, row[5 + ch]), (line, ch, i64::from(nm[ch])));
                defmt::assert_eq!((line, ch, row[8 + ch]), (line, ch, i64::from(frame[ch])));
            }
            frame_no += 1;
        }
        defmt::assert!(
            expected.next_row::<FEATURE_FIELDS>().is_none(),
            "features.csv has extra rows"
        );
        defmt::assert_eq!(
            frame_no,
            (SAMPLES / usize::from(model.features.temg)) as i64
        );
    }

    #[test]
    fn ticks_match_ticks_csv() {
        ticks_match(FULL)
    }

    #[test]
    fn frames_match_frames_log() {
        frames_match(FULL)
    }

    #[test]
    fn controller_replays_ticks_and_frames() {
        controller_replays(FULL)
    }

    #[test]
    fn layered_ticks_match_ticks_layered_csv() {
        ticks_match(LAYERED)
    }

    #[test]
    fn layered_frames_match_frames_layered_log() {
        frames_match(LAYERED)
    }

    #[test]
    fn controller_replays_layered_ticks_and_frames() {
        controller_replays(LAYERED)
    }

    /// The kernel the controller runs (`DspLayer`: SMLALD blocks + the 32-bit tanh path in
    /// assembly) against shared's `PortableLayer`, bit for bit: every group count 1..=10, every
    /// weight shift 0..=24 (the kernel takes 9..=14 itself), random and extreme weights,
    /// activations and states, fewer outputs than rows, and buffers off a word boundary.
    #[test]
    fn dsp_layer_equals_portable_layer() {
        let mut rng = Xorshift(0x2545_F491);
        let mut layer = Layer {
            rows: [[0; PACK_LANES]; TEST_ROWS * UNROLLED],
            acts: [[0; PACK_LANES]; UNROLLED + 1],
        };
        let (mut cases, mut interpolated, mut saturated) = (0u32, 0u32, 0u32);
        for groups in 1..=UNROLLED {
            for shift in 0..=MAX_WEIGHT_SHIFT {
                for trial in 0..12u32 {
                    // Trials 0 and 1: every weight and activation at an extreme (sums far
                    // outside i32), then all of the other sign; the rest random.
                    let extreme = |t: u32, i: usize| match t {
                        0 => i16::MIN,
                        _ => {
                            if i % 3 == 0 {
                                i16::MIN
                            } else {
                                i16::MAX
                            }
                        }
                    };
                    let drop = trial % 16;
                    for (i, w) in layer.rows.as_flattened_mut().iter_mut().enumerate() {
                        *w = if trial < 2 {
                            extreme(trial, i)
                        } else {
                            rng.value(drop)
                        };
                    }
                    for (i, a) in layer.acts.as_flattened_mut().iter_mut().enumerate() {
                        *a = if trial < 2 {
                            extreme(trial, i)
                        } else {
                            rng.value(drop)
                        };
                    }
                    let mut prev = [0i16; TEST_ROWS];
                    for p in prev.iter_mut() {
                        *p = if trial < 2 { i16::MIN } else { rng.value(drop) };
                    }
                    let rows = &layer.rows[..TEST_ROWS * groups];
                    let acts = &layer.acts[..groups];
                    let n_out = if trial == 3 { TEST_ROWS - 2 } else { TEST_ROWS };
                    let (mut fast, mut portable) = ([7i16; TEST_ROWS], [7i16; TEST_ROWS]);
                    DspLayer.layer(rows, groups, acts, shift, &prev, &mut fast[..n_out]);
                    PortableLayer.layer(rows, groups, acts, shift, &prev, &mut portable[..n_out]);
                    defmt::assert_eq!(
                        (groups, shift, trial, fast),
                        (groups, shift, trial, portable)
                    );
                    if (9..=14).contains(&shift) {
                        interpolated += fast.iter().filter(|y| y.abs() < ACT_ONE).count() as u32;
                        saturated += fast.iter().filter(|y| y.abs() == ACT_ONE).count() as u32;
                    }
                    // The same activations one i16 further on: off a word boundary.
                    let (shifted, _) = layer.acts.as_flattened()[1..].as_chunks::<PACK_LANES>();
                    let acts = &shifted[..groups];
                    DspLayer.layer(rows, groups, acts, shift, &prev, &mut fast);
                    PortableLayer.layer(rows, groups, acts, shift, &prev, &mut portable);
                    defmt::assert_eq!(
                        (groups, shift, trial, fast),
                        (groups, shift, trial, portable)
                    );
                    cases += 2;
                }
            }
        }
        defmt::assert_eq!(
            cases,
            (UNROLLED as u32) * (u32::from(MAX_WEIGHT_SHIFT) + 1) * 24
        );
        // The kernel's shifts saw both of its tanh paths, many times.
        defmt::info!(
            "kernel outputs: {=u32} interpolated, {=u32} saturated",
            interpolated,
            saturated
        );
        defmt::assert!(interpolated > 2000 && saturated > 2000);
    }

    /// The controller's targets kernel (`limit_targets`: Eq. 19, rate limit and joint clamp
    /// on joint pairs in assembly, in place) against shared's `limits::limited_targets`, bit
    /// for bit: every output value on every joint, previous targets in and far outside the
    /// joints' ranges, steps from 0 to 65535 (the kernel takes up to 32767), and outputs off a
    /// word boundary (shared's code).
    #[test]
    fn dsp_targets_equal_shared_targets() {
        use myogrip_shared::limits::limited_targets as shared_targets;
        let mut rng = Xorshift(0x9E37_79B9);
        let steps = [0u16, 1, 7, 1000, 16384, 32767, 32768, 65535];
        let mut checked = 0u32;
        // Every output value, on all joints at once, from random previous targets.
        for y in i16::MIN..=i16::MAX {
            let outputs = WordAligned([y; JOINT_COUNT]);
            let mut previous = WordAligned([0i16; JOINT_COUNT]);
            for p in previous.0.iter_mut() {
                *p = rng.value(2);
            }
            let step = steps[(y as u16 % steps.len() as u16) as usize];
            let expected = shared_targets(&previous.0, &outputs.0, step);
            limit_targets(&mut previous, &outputs.0, step);
            defmt::assert_eq!((y, step, previous.0), (y, step, expected));
            checked += 1;
        }
        // Random outputs and previous targets, every step, then the outputs shifted by one i16.
        for trial in 0..4000u32 {
            let mut outputs = WordAligned([0i16; JOINT_COUNT + 1]);
            let mut previous = WordAligned([0i16; JOINT_COUNT]);
            for o in outputs.0.iter_mut() {
                *o = rng.value(trial % 4);
            }
            for p in previous.0.iter_mut() {
                *p = if trial % 3 == 0 {
                    rng.value(0)
                } else {
                    rng.value(3)
                };
            }
            let step = steps[trial as usize % steps.len()];
            for offset in [0, 1] {
                let outputs: &[i16; JOINT_COUNT] =
                    defmt::unwrap!(outputs.0[offset..][..JOINT_COUNT].try_into().ok());
                let mut targets = previous;
                let expected = shared_targets(&previous.0, outputs, step);
                limit_targets(&mut targets, outputs, step);
                defmt::assert_eq!((trial, offset, targets.0), (trial, offset, expected));
                checked += 1;
            }
        }
        defmt::assert_eq!(checked, 65536 + 8000);
    }
}

/// One tick as the trainer computes it: the tick number, the sample it followed, the
/// touch mask, the outputs and the targets.
struct Tick {
    k: u64,
    sample: u64,
    touch: u8,
    outputs: [i16; JOINT_COUNT],
    targets: [i16; JOINT_COUNT],
    period_us: u32,
}

/// Runs the chain over emg.csv with `v`'s model, calling `check` on every tick; touch masks
/// come from `v`'s ticks (they are inputs, not results).
fn run_chain(v: Vectors, mut check: impl FnMut(&Tick)) -> u64 {
    let model = defmt::unwrap!(Model::decode(v.model));
    let mut extractor = defmt::unwrap!(FeatureExtractor::new(&model.features));
    let mut schedule = defmt::unwrap!(TickSchedule::new(
        model.features.rate,
        model.control_period_us
    ));
    let mut network = defmt::unwrap!(NetworkQ::new(model.topology, model.quant_weights()));
    let mut touches = Rows::new(v.ticks);
    let mut samples = Rows::new(EMG);
    let mut sample_no = 0u64;
    while let Some(sample) = samples.next_row::<CHANNELS>() {
        let sample = to_i16(&defmt::unwrap!(sample));
        sample_no += 1;
        extractor.push(&sample);
        if !schedule.on_sample() {
            continue;
        }
        let row: [i64; TICK_FIELDS] = defmt::unwrap!(defmt::unwrap!(touches.next_row()));
        let touch = defmt::unwrap!(u8::try_from(row[2]).ok());
        let mut inputs = [0i16; MAX_INPUTS];
        let features = extractor.latest_frame();
        inputs[..CHANNELS].copy_from_slice(features);
        for i in 0..TOUCH_COUNT {
            inputs[CHANNELS + i] = if touch >> i & 1 == 1 { ACT_ONE } else { 0 };
        }
        let outputs = defmt::unwrap!(network.step(&inputs[..CHANNELS + TOUCH_COUNT]));
        let outputs: [i16; JOINT_COUNT] = defmt::unwrap!(outputs.try_into().ok());
        check(&Tick {
            k: schedule.ticks(),
            sample: sample_no,
            touch,
            outputs,
            targets: targets_centideg(&outputs),
            period_us: model.control_period_us,
        });
    }
    schedule.ticks()
}

fn ticks_match(v: Vectors) {
    let mut expected = Rows::new(v.ticks);
    let ticks = run_chain(v, |tick| {
        let row: [i64; TICK_FIELDS] = defmt::unwrap!(defmt::unwrap!(expected.next_row()));
        let line = expected.line();
        defmt::assert_eq!(
            (line, row[0], row[1]),
            (line, tick.k as i64, tick.sample as i64)
        );
        defmt::assert_eq!(row[2], i64::from(tick.touch));
        for j in 0..JOINT_COUNT {
            defmt::assert_eq!((line, j, row[3 + j]), (line, j, i64::from(tick.outputs[j])));
            let target = row[3 + JOINT_COUNT + j];
            defmt::assert_eq!((line, j, target), (line, j, i64::from(tick.targets[j])));
        }
    });
    defmt::assert!(
        expected.next_row::<TICK_FIELDS>().is_none(),
        "ticks.csv has extra rows"
    );
    // 4002 samples at 2667.683 Hz and 10 ms: 150 ticks.
    defmt::assert_eq!(ticks, 150);
}

fn frames_match(v: Vectors) {
    let mut lines = v.frames.lines();
    let mut count = 0u32;
    run_chain(v, |tick| {
        for group in JointAngles::split(&tick.targets) {
            let frame = encode_raw(&Message::JointTargets(group));
            let line = defmt::unwrap!(lines.next());
            let logged = defmt::unwrap!(parse_candump(line));
            let id = match frame.id() {
                Id::Standard(id) => id.as_raw(),
                Id::Extended(_) => 0xFFFF,
            };
            defmt::assert_eq!(logged.interface, "can0");
            defmt::assert_eq!(
                (count, logged.time_us),
                (count, tick.k * u64::from(tick.period_us))
            );
            defmt::assert_eq!((count, logged.id), (count, id));
            defmt::assert_eq!((count, &logged.data[..logged.len]), (count, frame.data()));
            count += 1;
        }
    });
    defmt::assert!(lines.next().is_none(), "frames.log has extra lines");
    defmt::assert_eq!(count, 150 * 4);
}

fn to_i16(row: &[i64; CHANNELS]) -> [i16; CHANNELS] {
    row.map(|v| v.clamp(i64::from(i16::MIN), i64::from(i16::MAX)) as i16)
}

/// The controller itself (the board's, with the rate limit off so that targets are the
/// plain Eq. 19 values) over the vectors, with a scripted hand feeding ticks.csv's touch
/// masks: it ticks on the same samples and sends the same outputs, targets and frames.
fn controller_replays(v: Vectors) {
    let config = DeviceConfig {
        max_target_rate_cdeg_per_s: u32::MAX,
        ..DEVICE
    };
    let mut dev = boot_with(QemuFlash::new(), config, 0);
    defmt::assert_eq!(defmt::unwrap!(dev.provision(v.model)), ModelSlot::A);
    let mut hand = ScriptedHand::default();
    let mut samples = Rows::new(EMG);
    let mut ticks = Rows::new(v.ticks);
    let mut frames = v.frames.lines();
    let mut next: Option<[i64; TICK_FIELDS]> = ticks.next_row().transpose().ok().flatten();
    let (mut n, mut ticked_count, mut frame_count) = (0u64, 0u32, 0u32);
    while let Some(sample) = samples.next_row::<CHANNELS>() {
        let sample = to_i16(&defmt::unwrap!(sample));
        n += 1;
        let now = sample_time_us(n);
        let due = next.filter(|row| row[1] == n as i64);
        if let Some(row) = due {
            hand.cycle(&mut dev, row[2] as u8);
        }
        hand.heartbeat(&mut dev, now);
        dev.poll(now);
        let ticked = dev.on_sample(&sample, now);
        defmt::assert_eq!((n, ticked), (n, due.is_some()));
        if let Some(row) = due {
            defmt::assert!(
                dev.faults().is_empty(),
                "fault at sample {=u64}: {}",
                n,
                dev.faults()
            );
            let outputs = dev.outputs();
            for j in 0..JOINT_COUNT {
                defmt::assert_eq!((n, j, i64::from(outputs[j])), (n, j, row[3 + j]));
                let target = i64::from(dev.targets()[j]);
                defmt::assert_eq!((n, j, target), (n, j, row[3 + JOINT_COUNT + j]));
            }
            ticked_count += 1;
            next = ticks.next_row().transpose().ok().flatten();
        }
        while let Some(frame) = dev.bus_mut().pop_sent() {
            let id = frame.raw_id();
            if !(0x100..=0x103).contains(&id) {
                continue; // heartbeats and the like: not in frames.log
            }
            let logged = defmt::unwrap!(parse_candump(defmt::unwrap!(frames.next())));
            defmt::assert_eq!((frame_count, u32::from(logged.id)), (frame_count, id));
            defmt::assert_eq!(
                (frame_count, &logged.data[..logged.len]),
                (frame_count, frame.data())
            );
            frame_count += 1;
        }
    }
    defmt::assert_eq!(hand.dropped, 0);
    defmt::assert_eq!(ticked_count, 150);
    defmt::assert_eq!(frame_count, 600);
    defmt::assert!(
        frames.next().is_none(),
        "frames.log has frames the controller did not send"
    );
}

/// Rows per random layer in [`dsp_layer_equals_portable_layer`].
const TEST_ROWS: usize = 9;

/// Word-aligned test buffers, as the controller's are (the kernel's fast path needs it).
#[repr(C, align(4))]
struct Layer {
    rows: [[i16; PACK_LANES]; TEST_ROWS * UNROLLED],
    acts: [[i16; PACK_LANES]; UNROLLED + 1],
}

/// xorshift32: reproducible test data without a dependency.
struct Xorshift(u32);

impl Xorshift {
    fn next(&mut self) -> u32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        x
    }

    /// A random i16 shrunk by a random 0..=15 bits, so that sums land anywhere from deep
    /// saturation to the middle of the tanh table.
    fn value(&mut self, max_drop: u32) -> i16 {
        let v = self.next();
        ((v as i16) >> ((v >> 16) % (max_drop + 1))) as i16
    }
}
