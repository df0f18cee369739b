//! The controller against the test vectors (`shared/vectors/`, written by the host's
//! reference chain) and its tick schedule over simulated minutes.
mod support;

use myogrip_firmware::controller::DeviceConfig;
use myogrip_firmware::controller::safety::MAX_TARGET_RATE_CDEG_PER_S;
use myogrip_shared::emg::tick_sample_index;
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::network::JOINT_RANGES_CENTIDEG;
use myogrip_shared::protocol::{
    HandHeartbeat, JointAngles, Message, NodeState, PROTOCOL_VERSION, Touch, TouchMask,
};
use support::*;

/// One tick as the controller ran it: the sample it followed, outputs, targets.
type Tick = (u64, [i16; 16], [i16; 16]);

/// Feeds the vectors' EMG and, before each tick, its touch mask (plus joint states and a
/// heartbeat so that no hand fault interferes); returns per tick (sample, outputs,
/// targets) and the joint-target frames sent, in order.
fn replay(config: DeviceConfig) -> (Vec<Tick>, Vec<(u16, Vec<u8>)>) {
    let mut dev = boot_with(Flash::new(), config, 0);
    dev.provision(&vector_model())
        .expect("the vector model installs");
    let emg = vector_emg();
    let ticks = vector_ticks();
    let mut next_tick = ticks.iter().peekable();
    let mut out = Vec::new();
    let mut frames = Vec::new();
    let mut heartbeat_at = 0;
    for (i, sample) in emg.iter().enumerate() {
        let n = i as u64 + 1;
        let now = sample_time_us(n);
        if let Some(row) = next_tick.peek()
            && row.sample == n
        {
            let touch = Touch {
                touched: TouchMask::from_bits(row.touch).unwrap(),
                faulty: TouchMask::EMPTY,
                counter: row.tick as u8,
            };
            push(&mut dev, Message::Touch(touch));
            for group in JointAngles::split(dev.targets()) {
                push(&mut dev, Message::JointStates(group));
            }
        }
        if now >= heartbeat_at {
            heartbeat_at = now + 100_000;
            push(
                &mut dev,
                Message::HandHeartbeat(HandHeartbeat {
                    state: NodeState::Operational,
                    // Rolling, as the protocol asks (a repeat is stale).
                    counter: (heartbeat_at / 100_000) as u8,
                    protocol_version: PROTOCOL_VERSION,
                }),
            );
        }
        dev.poll(now);
        let ticked = dev.on_sample(sample, now);
        let expected = next_tick.peek().is_some_and(|row| row.sample == n);
        assert_eq!(ticked, expected, "tick at sample {n}");
        if ticked {
            next_tick.next();
            out.push((n, dev.outputs(), *dev.targets()));
            assert!(
                dev.faults().is_empty(),
                "fault at sample {n}: {:?}",
                dev.faults()
            );
        }
        for frame in std::iter::from_fn(|| dev.bus_mut().pop_sent()) {
            let id = frame.raw_id() as u16;
            if (0x100..=0x103).contains(&id) {
                frames.push((id, embedded_can::Frame::data(&frame).to_vec()));
            }
        }
    }
    assert_eq!(out.len(), ticks.len());
    (out, frames)
}

#[test]
fn vectors_are_reproduced_bit_exactly_frames_included() {
    let unlimited = DeviceConfig {
        max_target_rate_cdeg_per_s: u32::MAX,
        ..DeviceConfig::PAPER
    };
    let (ticks, frames) = replay(unlimited);
    let expected = vector_ticks();
    for ((sample, outputs, targets), row) in ticks.iter().zip(&expected) {
        assert_eq!(*sample, row.sample);
        assert_eq!(*outputs, row.outputs, "network outputs, tick {}", row.tick);
        assert_eq!(*targets, row.targets, "targets, tick {}", row.tick);
    }
    let log = vector_frames();
    assert_eq!(frames.len(), log.len());
    assert_eq!(frames.len(), 4 * expected.len());
    for (i, ((id, data), (_, log_id, log_data))) in frames.iter().zip(&log).enumerate() {
        assert_eq!((id, data), (log_id, log_data), "frame {i} of frames.log");
    }
}

#[test]
fn rate_limit_changes_targets_only_as_documented() {
    let (ticks, _) = replay(DeviceConfig::PAPER);
    let expected = vector_ticks();
    // The oracle: from the open posture, each target moves toward Eq. 19's value by at
    // most rate · period, inside the joint's range.
    let step = i32::try_from(u64::from(MAX_TARGET_RATE_CDEG_PER_S) * 10_000 / 1_000_000).unwrap();
    assert_eq!(step, 1000);
    let mut prev = [0i32; JOINT_COUNT];
    let mut limited = 0;
    for ((_, outputs, targets), row) in ticks.iter().zip(&expected) {
        // The limiter does not feed back into the network.
        assert_eq!(*outputs, row.outputs, "tick {}", row.tick);
        for j in 0..JOINT_COUNT {
            let want = i32::from(row.targets[j]);
            let r = JOINT_RANGES_CENTIDEG[j];
            let next = (prev[j] + (want - prev[j]).clamp(-step, step))
                .clamp(i32::from(r.min), i32::from(r.max));
            assert_eq!(i32::from(targets[j]), next, "tick {} joint {j}", row.tick);
            limited += usize::from(next != want);
            prev[j] = next;
        }
    }
    assert!(
        limited > 100,
        "the vectors exercise the limiter ({limited})"
    );
}

#[test]
fn ticks_fall_on_the_shared_schedule_for_two_minutes_without_drift() {
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&vector_model()).unwrap();
    let period = dev.control_period_us();
    assert_eq!(period, 10_000);
    // 2 minutes at 2667.683 Hz.
    let samples: u64 = 120 * 2_667_683 / 1000;
    let sample = [100i16, -50, 30];
    let mut k = 0u64;
    let mut heartbeats = 0u64;
    for n in 1..=samples {
        let now = sample_time_us(n);
        if dev.on_sample(&sample, now) {
            k += 1;
            assert_eq!(n, tick_sample_index(RATE, period, k), "tick {k}");
            // One feature frame every TEMG = 5 samples.
            assert_eq!(dev.counters().feature_frames, n / 5);
        }
        if n % 8 == 0 {
            dev.poll(now);
            for frame in std::iter::from_fn(|| dev.bus_mut().pop_sent()) {
                heartbeats += u64::from(frame.raw_id() == 0x020);
            }
        }
    }
    let expected_ticks = samples * 1_000_000_000 / (u64::from(period) * u64::from(RATE.get()));
    assert_eq!(k, expected_ticks);
    // 320 121 samples end 0.36 ms before the 12 000th tick's time.
    assert_eq!((samples, k), (320_121, 11_999));
    assert_eq!(dev.counters().ticks, k);
    // A heartbeat every 100 ms from t = 0 (polled every 3 ms: none lost, none extra).
    let end = sample_time_us(samples - samples % 8);
    assert_eq!(heartbeats, end / 100_000 + 1);
}
