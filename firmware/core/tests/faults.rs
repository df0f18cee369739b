//! Fault timers and recovery: EMG flat and saturated, the hand going silent, no model,
//! bus-off, receive overruns and the watchdog.
mod support;

use embedded_can::ErrorKind;
use myogrip_firmware::controller::safety::{
    EMG_FLAT_MS, EMG_RECOVERY_MS, EMG_SATURATED_MS, HAND_HEARTBEAT_TIMEOUT_MS, OPEN_POSTURE_CDEG,
    PEER_TIMEOUT_MIN_MS, WATCHDOG_MAX_TICK_GAP_TICKS,
};
use myogrip_firmware::controller::{ActiveFault, SlotStatus};
use myogrip_shared::protocol::{
    Fault, FaultReason, HandHeartbeat, JointAngles, Message, ModelSlot, Node, NodeState,
    PROTOCOL_VERSION, Touch, TouchMask,
};
use support::*;

/// Ticks ≈ every 10 ms; samples per second at the paper rate.
const SAMPLES_PER_S: u64 = 2_668;

fn operational() -> (Device, Hand, u64) {
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&vector_model()).unwrap();
    let mut hand = Hand::default();
    // One second of healthy EMG: every fault timer settles.
    let mut emg = noise(1, 600);
    let log = run(&mut dev, &mut hand, 1, SAMPLES_PER_S, &mut emg);
    assert_eq!(dev.state(), NodeState::Operational, "{:?}", dev.faults());
    assert!(faults_in(&log).is_empty(), "{:?}", faults_in(&log));
    (dev, hand, SAMPLES_PER_S + 1)
}

fn faults_in(log: &[(u64, Message)]) -> Vec<(u64, Fault)> {
    log.iter()
        .filter_map(|(t, m)| match m {
            Message::ControllerFault(f) => Some((*t, *f)),
            _ => None,
        })
        .collect()
}

fn first(log: &[(u64, Message)], reason: FaultReason) -> Option<(u64, Fault)> {
    faults_in(log).into_iter().find(|(_, f)| f.reason == reason)
}

#[test]
fn flat_channel_holds_posture_then_recovers() {
    let (mut dev, mut hand, start) = operational();
    let t0 = sample_time_us(start);
    let mut healthy = noise(2, 600);
    // Channel 1 goes flat (an electrode off: a constant, removed by the high-pass).
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 2, |n| {
        let mut s = healthy(n);
        s[1] = 37;
        s
    });
    let (t, fault) = first(&log, FaultReason::EmgFlat).expect("an EmgFlat frame");
    assert_eq!((fault.detail, fault.state), (1, NodeState::SafeHold));
    let latency_ms = (t - t0) / 1000;
    // The high-pass needs a few ms to settle, then EMG_FLAT_MS of flat ticks; the safe
    // state must be reached within 50 ms of the lead going quiet.
    assert!(latency_ms >= u64::from(EMG_FLAT_MS), "{latency_ms} ms");
    assert!(latency_ms <= 50, "{latency_ms} ms");
    assert!(u64::from(fault.value) >= u64::from(EMG_FLAT_MS));
    assert!(first(&log, FaultReason::EmgSaturated).is_none());
    // Held: every target frame after the fault repeats the same posture.
    let held = *dev.targets();
    let after: Vec<_> = log
        .iter()
        .filter(|(tt, m)| *tt > t + 20_000 && matches!(m, Message::JointTargets(_)))
        .collect();
    assert!(after.len() > 40);
    for (_, m) in &after {
        let Message::JointTargets(a) = m else {
            unreachable!()
        };
        let g = a.group.joints();
        assert_eq!(&a.centideg()[..], &held[g]);
    }
    // Back: cleared after EMG_RECOVERY_MS of good signal.
    let t1 = sample_time_us(start + SAMPLES_PER_S / 2);
    let log = run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S / 2,
        SAMPLES_PER_S,
        &mut healthy,
    );
    let (t, cleared) = first(&log, FaultReason::Cleared).expect("Cleared");
    assert_eq!(cleared.state, NodeState::Operational);
    let ms = (t - t1) / 1000;
    // The first good tick may fall right after t1: one tick (10 ms) of slack below.
    assert!(
        ms + 10 >= u64::from(EMG_RECOVERY_MS) && ms <= u64::from(EMG_RECOVERY_MS) + 30,
        "{ms}"
    );
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn saturated_channel_holds_posture_then_recovers() {
    let (mut dev, mut hand, start) = operational();
    let t0 = sample_time_us(start);
    let mut healthy = noise(3, 600);
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 2, |n| {
        let mut s = healthy(n);
        s[0] = 8191;
        s
    });
    let (t, fault) = first(&log, FaultReason::EmgSaturated).expect("an EmgSaturated frame");
    assert_eq!((fault.detail, fault.state), (0, NodeState::SafeHold));
    let ms = (t - t0) / 1000;
    assert!(
        ms + 10 >= u64::from(EMG_SATURATED_MS) && ms <= u64::from(EMG_SATURATED_MS) + 20,
        "{ms}"
    );
    // Stuck at the rail is saturation, not flatness.
    assert!(first(&log, FaultReason::EmgFlat).is_none());
    assert!(dev.faults().contains(ActiveFault::EmgSaturated(0)));
    let log = run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S / 2,
        SAMPLES_PER_S,
        &mut healthy,
    );
    assert!(first(&log, FaultReason::Cleared).is_some());
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn clipping_but_alive_emg_is_not_a_fault() {
    let (mut dev, mut hand, start) = operational();
    // Full-scale noise hits the rails often, but not at every tick for 200 ms.
    let log = run(
        &mut dev,
        &mut hand,
        start,
        3 * SAMPLES_PER_S,
        noise(4, 12_000),
    );
    assert!(faults_in(&log).is_empty(), "{:?}", faults_in(&log));
}

#[test]
fn joint_state_silence_stops_motion_at_the_measured_posture() {
    let (mut dev, mut hand, start) = operational();
    let t0 = sample_time_us(start);
    let measured = *dev.measured();
    hand.joint_states = false;
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 2, noise(5, 600));
    let timeouts: Vec<_> = faults_in(&log)
        .into_iter()
        .filter(|(_, f)| f.reason == FaultReason::JointStateTimeout)
        .collect();
    assert_eq!(timeouts.len(), 4, "one per joint group");
    for (g, (t, f)) in timeouts.iter().enumerate() {
        assert_eq!(f.detail, g as u8);
        assert_eq!(f.state, NodeState::SafeHold);
        let ms = (t - t0) / 1000;
        assert!(
            ms >= u64::from(PEER_TIMEOUT_MIN_MS) - 10 && ms <= u64::from(PEER_TIMEOUT_MIN_MS) + 5,
            "{ms}"
        );
        assert!(f.value >= 50);
    }
    // Every target after the fault is the last measured posture.
    let t_fault = timeouts[0].0;
    for (t, m) in &log {
        if let Message::JointTargets(a) = m
            && *t > t_fault
        {
            assert_eq!(&a.centideg()[..], &measured[a.group.joints()]);
        }
    }
    hand.joint_states = true;
    let log = run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S / 2,
        SAMPLES_PER_S / 4,
        noise(6, 600),
    );
    assert!(first(&log, FaultReason::Cleared).is_some());
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn hand_heartbeat_loss_stops_motion_then_recovers() {
    let (mut dev, mut hand, start) = operational();
    hand.heartbeat = false;
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S, noise(7, 600));
    let (t, f) = first(&log, FaultReason::HeartbeatLost).expect("HeartbeatLost");
    assert_eq!(f.detail, Node::Hand.to_u8());
    assert_eq!(f.state, NodeState::SafeHold);
    // The last heartbeat was sent at most 100 ms before `start`.
    let since_start = (t - sample_time_us(start)) / 1000;
    let timeout = u64::from(HAND_HEARTBEAT_TIMEOUT_MS);
    assert!(
        since_start + 100 >= timeout && since_start <= timeout + 5,
        "{since_start}"
    );
    assert!(u64::from(f.value) > timeout);
    assert!(first(&log, FaultReason::JointStateTimeout).is_none());
    hand.heartbeat = true;
    let log = run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S,
        SAMPLES_PER_S / 4,
        noise(8, 600),
    );
    assert!(first(&log, FaultReason::Cleared).is_some());
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn touch_silence_is_a_fault_too() {
    let (mut dev, mut hand, start) = operational();
    hand.touch = false;
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 4, noise(9, 600));
    let (_, f) = first(&log, FaultReason::TouchTimeout).expect("TouchTimeout");
    assert_eq!(f.state, NodeState::SafeHold);
}

#[test]
fn without_a_model_the_hand_is_opened_and_the_fault_reported() {
    let mut dev = boot(Flash::new(), 0);
    let mut hand = Hand::default();
    assert_eq!(dev.state(), NodeState::Fault);
    assert_eq!(dev.active_slot(), ModelSlot::None);
    let log = run(&mut dev, &mut hand, 1, SAMPLES_PER_S / 2, noise(10, 600));
    let faults = faults_in(&log);
    assert_eq!(faults[0].1.reason, FaultReason::NoModel);
    assert_eq!(faults[0].1.state, NodeState::Fault);
    let hb = log
        .iter()
        .find_map(|(_, m)| match m {
            Message::ControllerHeartbeat(h) => Some(*h),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        (hb.state, hb.active_slot, hb.model_crc32),
        (NodeState::Fault, ModelSlot::None, 0)
    );
    // Targets every 10 ms, all at the open posture.
    let targets = log
        .iter()
        .filter(|(_, m)| matches!(m, Message::JointTargets(_)))
        .count();
    // 1334 samples hold 50 ticks of 26.68 samples.
    assert_eq!(targets, 4 * 50);
    assert_eq!(*dev.targets(), OPEN_POSTURE_CDEG);
    // A model arrives: NoModel clears.
    dev.provision(&vector_model()).unwrap();
    let log = run(
        &mut dev,
        &mut hand,
        SAMPLES_PER_S / 2 + 1,
        SAMPLES_PER_S / 4,
        noise(11, 600),
    );
    assert!(
        first(&log, FaultReason::Cleared).is_some(),
        "{:?}",
        faults_in(&log)
    );
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn a_paper_time_base_model_is_refused_at_boot_with_that_reason() {
    // provision refuses such a model, so the slot is written by hand.
    let mut flash = Flash::new();
    let image = paper_model(42);
    write_slot_raw(&mut flash, 0, 1, &image);
    let mut dev = boot(flash, 0);
    assert_eq!(dev.active_slot(), ModelSlot::None);
    assert_eq!(
        dev.boot_report().a,
        SlotStatus::Incompatible(myogrip_firmware::controller::Incompatibility::PaperTimeBase)
    );
    dev.poll(1_000);
    let fault = sent(&mut dev)
        .into_iter()
        .find_map(|m| match m {
            Message::ControllerFault(f) => Some(f),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        (fault.reason, fault.detail),
        (FaultReason::ModelIncompatible, 1)
    );
    // And provisioning it is refused with the same sub-code.
    let err = dev.provision(&image).unwrap_err();
    assert_eq!(err.detail, 1);
}

#[test]
fn hand_written_slot_of_a_good_model_boots() {
    let image = vector_model();
    let mut flash = Flash::new();
    write_slot_raw(&mut flash, 8192, 7, &image);
    let dev = boot(flash, 0);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert_eq!(dev.active_seq(), 7);
    assert_eq!(
        dev.active_model_crc(),
        myogrip_shared::protocol::image_crc32(&image)
    );
}

#[test]
fn bus_off_is_counted_recovered_and_reported() {
    let (mut dev, mut hand, start) = operational();
    dev.bus_mut().bus_off = true;
    dev.poll(sample_time_us(start));
    dev.poll(sample_time_us(start) + 1000);
    assert_eq!(dev.counters().bus_off, 1);
    assert_eq!(dev.bus().recoveries, 1);
    dev.bus_mut().bus_off = false;
    let log = run(&mut dev, &mut hand, start + 8, 100, noise(12, 600));
    let (_, f) = first(&log, FaultReason::BusOffRecovered).expect("BusOffRecovered");
    assert_eq!(f.value, 1);
}

#[test]
fn receive_overruns_are_counted_and_reported_once_per_heartbeat() {
    let (mut dev, mut hand, start) = operational();
    for _ in 0..3 {
        dev.bus_mut()
            .rx_errors
            .push_back(ErrorKind::Overrun)
            .unwrap();
    }
    dev.bus_mut().rx_errors.push_back(ErrorKind::Crc).unwrap();
    let log = run(
        &mut dev,
        &mut hand,
        start,
        SAMPLES_PER_S / 2,
        noise(13, 600),
    );
    assert_eq!(dev.counters().bus_errors.overrun, 3);
    assert_eq!(dev.counters().bus_errors.crc, 1);
    let overruns: Vec<_> = faults_in(&log)
        .into_iter()
        .filter(|(_, f)| f.reason == FaultReason::RxOverrun)
        .collect();
    assert_eq!(overruns.len(), 1);
    assert_eq!(overruns[0].1.value, 3);
}

#[test]
fn watchdog_is_fed_only_while_the_control_loop_ticks() {
    let (mut dev, _hand, start) = operational();
    let fed = dev.watchdog().feeds;
    assert!(fed > 600, "{fed}");
    // The sample path stops (ADC dead); poll keeps running.
    let t = sample_time_us(start);
    let gap_us = u64::from(WATCHDOG_MAX_TICK_GAP_TICKS) * 10_000;
    for i in 0..100 {
        dev.poll(t + i * 1_000);
    }
    let fed_after = dev.watchdog().feeds - fed;
    // Fed only within the allowed tick gap after the last tick.
    assert!(u64::from(fed_after) <= gap_us / 1000 + 1, "{fed_after}");
    let before = dev.watchdog().feeds;
    dev.poll(t + 200_000);
    assert_eq!(dev.watchdog().feeds, before);
}

#[test]
fn a_hand_that_is_not_operational_holds_the_controller() {
    let (mut dev, mut hand, start) = operational();
    let mut emg = noise(8, 700);
    // The hand's heartbeat says SafeHold (e.g. it lost our targets).
    hand.state = NodeState::SafeHold;
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 2, &mut emg);
    let (_, fault) = first(&log, FaultReason::HandNotOperational).expect("a fault frame");
    assert_eq!(
        (fault.detail, fault.state),
        (NodeState::SafeHold.to_u8(), NodeState::SafeHold)
    );
    assert_eq!(dev.state(), NodeState::SafeHold);
    let held = *dev.targets();
    run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S / 2,
        SAMPLES_PER_S / 4,
        &mut emg,
    );
    assert_eq!(*dev.targets(), held, "targets held while the hand is down");
    hand.state = NodeState::Operational;
    let log = run(
        &mut dev,
        &mut hand,
        start + 3 * SAMPLES_PER_S / 4,
        SAMPLES_PER_S / 2,
        &mut emg,
    );
    assert!(first(&log, FaultReason::Cleared).is_some());
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn a_hand_fault_frame_holds_until_the_hand_clears_it() {
    let (mut dev, mut hand, start) = operational();
    let mut emg = noise(9, 700);
    let fault = |reason| {
        Message::HandFault(Fault {
            reason,
            detail: 3,
            state: NodeState::Operational,
            counter: 0,
            value: 0,
        })
    };
    push(&mut dev, fault(FaultReason::MotorFault));
    let log = run(&mut dev, &mut hand, start, SAMPLES_PER_S / 4, &mut emg);
    let (_, f) = first(&log, FaultReason::HandNotOperational).expect("a fault frame");
    assert_eq!(f.detail, 0xFF);
    assert_eq!(dev.state(), NodeState::SafeHold);
    push(&mut dev, fault(FaultReason::Cleared));
    let log = run(
        &mut dev,
        &mut hand,
        start + SAMPLES_PER_S / 4,
        SAMPLES_PER_S / 4,
        &mut emg,
    );
    assert!(first(&log, FaultReason::Cleared).is_some());
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn stale_repeats_do_not_keep_a_silent_hand_alive() {
    let (mut dev, _hand, start) = operational();
    let mut emg = noise(10, 700);
    // The hand is gone; a node keeps replaying its last touch frame and heartbeat (the
    // same rolling counters), and the joint states still arrive.
    let touch = Message::Touch(Touch {
        touched: TouchMask::EMPTY,
        faulty: TouchMask::EMPTY,
        counter: 200,
    });
    let heartbeat = Message::HandHeartbeat(HandHeartbeat {
        state: NodeState::Operational,
        counter: 100,
        protocol_version: PROTOCOL_VERSION,
    });
    let mut log = Vec::new();
    for n in start..start + SAMPLES_PER_S / 2 {
        let now = sample_time_us(n);
        if dev.on_sample(&emg(n), now) {
            for group in JointAngles::split(dev.targets()) {
                push(&mut dev, Message::JointStates(group));
            }
            push(&mut dev, touch);
            push(&mut dev, heartbeat);
        }
        if n % 4 == 0 {
            dev.poll(now);
            log.extend(sent(&mut dev).into_iter().map(|m| (now, m)));
        }
    }
    assert!(first(&log, FaultReason::TouchTimeout).is_some());
    assert!(first(&log, FaultReason::HeartbeatLost).is_some());
    assert_eq!(dev.state(), NodeState::SafeHold);
    assert!(
        dev.counters().stale_frames > 40,
        "{}",
        dev.counters().stale_frames
    );
}

#[test]
fn a_gap_in_the_ticks_is_reported_once_as_a_tick_overrun() {
    let (mut dev, mut hand, start) = operational();
    let t0 = sample_time_us(start);
    // No samples for 100 ms (the ADC stopped, or a flash stall), polls every millisecond.
    let mut log = Vec::new();
    for ms in 1..=100u64 {
        dev.poll(t0 + ms * 1000);
        log.extend(sent(&mut dev).into_iter().map(|m| (t0 + ms * 1000, m)));
    }
    let overruns: Vec<_> = faults_in(&log)
        .into_iter()
        .filter(|(_, f)| f.reason == FaultReason::TickOverrun)
        .collect();
    assert_eq!(overruns.len(), 1, "{overruns:?}");
    let (t, f) = overruns[0];
    // Reported just past three periods (30 ms) without a tick, with the time since.
    assert!((30_000..=32_000).contains(&(t - t0)), "{}", t - t0);
    assert!(u64::from(f.value) >= 30_000);
    // Ticks resume; a later gap is reported again.
    let resume = start + 267;
    run(
        &mut dev,
        &mut hand,
        resume,
        SAMPLES_PER_S / 4,
        noise(11, 700),
    );
    let t1 = sample_time_us(resume + SAMPLES_PER_S / 4);
    let mut again = 0;
    for ms in 1..=50u64 {
        dev.poll(t1 + ms * 1000);
        again += faults_in(
            &sent(&mut dev)
                .into_iter()
                .map(|m| (0, m))
                .collect::<Vec<_>>(),
        )
        .iter()
        .filter(|(_, f)| f.reason == FaultReason::TickOverrun)
        .count();
    }
    assert_eq!(again, 1);
}

#[test]
fn a_watchdog_reset_is_reported_on_the_bus() {
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&vector_model()).unwrap();
    sent(&mut dev);
    dev.report_watchdog_reset();
    dev.poll(1_000);
    let log: Vec<_> = sent(&mut dev).into_iter().map(|m| (1_000, m)).collect();
    assert!(first(&log, FaultReason::WatchdogReset).is_some());
}
