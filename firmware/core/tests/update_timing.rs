//! A model update on the STM32F446's flash timing and geometry: the real go-back-N
//! `Sender` (the one `myogrip flash` drives) against the controller, on a CAN bus of
//! 1 Mbit/s whose frames land in a 3-deep receive FIFO (bxCAN, newest overwrites the
//! last when full) that the controller drains when it polls, with a simulated hand on the
//! same bus. A flash erase stalls the whole MCU for its datasheet time: samples, polls and
//! watchdog feeds stop, frames keep arriving.
mod support;

use std::collections::VecDeque;

use myogrip_firmware::controller::safety::{SWITCH_QUIET_MS, WATCHDOG_BUDGET_MS};
use myogrip_firmware::controller::sim::{FlashTiming, SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, ModelFlash};
use myogrip_shared::protocol::{
    ACK_TIMEOUT_MS, AckStatus, HandHeartbeat, JointAngles, Message, ModelSlot, NodeState,
    PROTOCOL_VERSION, RawFrame, SendOutcome, Sender, Touch, TouchMask, decode, encode_raw,
    image_crc32,
};
use support::{config, make_model, noise, sample_time_us, sign_with};

/// Two 16 KiB slot windows, byte writes, one erase unit per window (each erases its own
/// 128 KiB sector on the board: boards/stm32/flash.rs).
type StmFlash = SimFlash<32768, 1, 16384>;
type StmDevice = Controller<SimBus, StmFlash, SimWatchdog>;

/// bxCAN's receive FIFO.
const FIFO_DEPTH: usize = 3;
/// One 8-byte classic frame at 1 Mbit/s (≈ 111–135 bits with stuffing): the bus carries
/// at most one frame per step of the simulation.
const FRAME_US: u64 = 125;

#[derive(Debug)]
struct Measured {
    outcome: Option<SendOutcome>,
    erases: u32,
    /// Longest time between two watchdog feeds, µs, over the whole run.
    longest_feed_gap_us: u64,
    /// Longest gap between two control ticks, µs: before, during the erase, and from the
    /// first `Ready` with a window to the end (the download proper).
    longest_tick_gap_us: u64,
    longest_tick_gap_downloading_us: u64,
    control_period_us: u64,
    /// Longest erase stall, and longest programming in one poll, µs.
    stall_us: u64,
    longest_write_us: u64,
    flasher_frames: u32,
    flasher_timeouts: u32,
    fifo_overwritten: u32,
    transfer_us: u64,
}

/// A device whose inactive slot holds an older model (so the update must erase it), the
/// hand running, then one update of `new`.
fn update(timing: FlashTiming, new: &[u8]) -> Measured {
    let mut dev: StmDevice = Controller::new(
        SimBus::new(),
        StmFlash::new().with_timing(timing),
        SimWatchdog::default(),
        config(),
        0,
    );
    // Counters below every model the tests make (the update's is above them).
    for (seed, counter, slot) in [(31, 2, ModelSlot::A), (32, 3, ModelSlot::B)] {
        let mut model = make_model(seed, |_| {});
        sign_with(&mut model, &myogrip_keys::test_key(), counter);
        assert_eq!(dev.provision(&model), Ok(slot));
    }
    dev.flash_mut().take_stall();
    let erases_before = dev.flash().erases();

    let mut sender = Sender::new(new).unwrap();
    let start_us = 500_000;
    let mut wire: VecDeque<RawFrame> = VecDeque::new();
    let mut m = Measured {
        outcome: None,
        erases: 0,
        longest_feed_gap_us: 0,
        longest_tick_gap_us: 0,
        longest_tick_gap_downloading_us: 0,
        control_period_us: u64::from(dev.control_period_us()),
        stall_us: 0,
        longest_write_us: 0,
        flasher_frames: 0,
        flasher_timeouts: 0,
        fifo_overwritten: 0,
        transfer_us: 0,
    };
    let (mut t, mut n) = (0u64, 1u64);
    let (mut last_feed_us, mut feeds) = (0u64, dev.watchdog().feeds);
    let mut last_tick_us: Option<u64> = None;
    // From the first `Ready` with a window until the outcome.
    let mut downloading_since: Option<u64> = None;
    let mut next_heartbeat_us = 0u64;
    let mut touch_counter = 0u8;
    let mut deadline: Option<u64> = None;
    let mut emg = noise(7, 600);
    let mut done_at: Option<u64> = None;
    // After the outcome, long enough for the switch (the hand touches nothing).
    let switch_us = u64::from(SWITCH_QUIET_MS) * 1000 + 500_000;
    while t < 60_000_000 && done_at.is_none_or(|d| t < d + switch_us) {
        // The wire: one frame per step into the FIFO.
        if let Some(frame) = wire.pop_front() {
            assert!(dev.bus_mut().deliver(frame, FIFO_DEPTH));
        }
        if done_at.is_some() {
            downloading_since = None;
        }
        // The ADC: every sample that is due; a tick makes the hand answer.
        while sample_time_us(n) <= t {
            let sample = emg(n);
            if dev.on_sample(&sample, t) {
                if let Some(last) = last_tick_us {
                    m.longest_tick_gap_us = m.longest_tick_gap_us.max(t - last);
                    if downloading_since.is_some_and(|since| last >= since) {
                        m.longest_tick_gap_downloading_us =
                            m.longest_tick_gap_downloading_us.max(t - last);
                    }
                }
                last_tick_us = Some(t);
                for group in JointAngles::split(dev.targets()) {
                    wire.push_back(encode_raw(&Message::JointStates(group)));
                }
                wire.push_back(encode_raw(&Message::Touch(Touch {
                    touched: TouchMask::EMPTY,
                    faulty: TouchMask::EMPTY,
                    counter: touch_counter,
                })));
                touch_counter = touch_counter.wrapping_add(1);
            }
            n += 1;
        }
        if t >= next_heartbeat_us {
            next_heartbeat_us = t + 100_000;
            wire.push_back(encode_raw(&Message::HandHeartbeat(HandHeartbeat {
                state: NodeState::Operational,
                counter: touch_counter,
                protocol_version: PROTOCOL_VERSION,
            })));
        }
        dev.poll(t);
        if dev.watchdog().feeds != feeds {
            feeds = dev.watchdog().feeds;
            m.longest_feed_gap_us = m.longest_feed_gap_us.max(t - last_feed_us);
            last_feed_us = t;
        }
        // What the controller sent reaches the flasher.
        while let Some(frame) = dev.bus_mut().pop_sent() {
            let msg = decode(&frame).expect("the controller sends protocol frames");
            if t >= start_us && sender.on_message(&msg) {
                deadline = None;
                if let Message::TransferAck(a) = msg
                    && a.status == AckStatus::Ready
                    && a.window > 0
                    && downloading_since.is_none()
                {
                    downloading_since = Some(t);
                }
            }
        }
        // Flash work: the main loop waits; the bus does not. An erase stops the MCU (the
        // ADC's samples of that time are lost); programming lets the ADC interrupt fill
        // its ring between bytes, so those samples are only processed late.
        let stall = dev.flash_mut().take_stall();
        let busy = stall.erase_us + stall.write_us;
        if busy > 0 {
            m.stall_us = m.stall_us.max(stall.erase_us);
            m.longest_write_us = m.longest_write_us.max(stall.write_us);
            for _ in 0..busy / FRAME_US {
                if let Some(frame) = wire.pop_front() {
                    dev.bus_mut().deliver(frame, FIFO_DEPTH);
                }
            }
            t += stall.erase_us;
            while sample_time_us(n) <= t {
                n += 1;
            }
            t += stall.write_us;
        }
        // The flasher.
        if t >= start_us && done_at.is_none() {
            if let Some(outcome) = sender.outcome() {
                m.outcome = Some(outcome);
                m.transfer_us = t - start_us;
                done_at = Some(t);
            }
            while let Some(msg) = sender.poll() {
                wire.push_back(encode_raw(&msg));
                m.flasher_frames += 1;
                deadline = None;
            }
            let timeout_us =
                (u64::from(ACK_TIMEOUT_MS) + u64::from(sender.stall_allowance_ms())) * 1000;
            if sender.waiting() && deadline.is_none() {
                deadline = Some(t + wire.len() as u64 * FRAME_US + timeout_us);
            }
            if deadline.is_some_and(|d| t >= d) {
                sender.on_timeout();
                m.flasher_timeouts += 1;
                deadline = None;
            }
        }
        t += FRAME_US;
    }
    m.erases = dev.flash().erases() - erases_before;
    m.fifo_overwritten = dev.bus().rx_overwritten;
    assert_eq!(dev.active_model_crc(), image_crc32(new), "{m:?}");
    m
}

fn check(timing: FlashTiming, name: &str) -> Measured {
    let new = make_model(33, |_| {});
    let m = update(timing, &new);
    eprintln!("{name}: {m:?}");
    assert!(
        matches!(m.outcome, Some(SendOutcome::Complete { crc }) if crc == image_crc32(&new)),
        "{m:?}"
    );
    assert_eq!(m.erases, 1, "one erase per transfer: {m:?}");
    assert!(
        m.longest_feed_gap_us < u64::from(WATCHDOG_BUDGET_MS) * 1000,
        "watchdog feeds {m:?}"
    );
    // While the image downloads every tick comes, late by at most one poll's programming
    // (a 96-byte stage), which is shorter than a control period, and one bus step.
    assert!(m.longest_write_us < m.control_period_us, "{m:?}");
    let late = m.control_period_us + m.longest_write_us + 2 * FRAME_US;
    assert!(m.longest_tick_gap_downloading_us <= late, "{m:?}");
    // The one erase is the only long gap; the new model starts its schedule from rest.
    assert!(
        m.longest_tick_gap_us <= timing.erase_unit_us + 2 * m.control_period_us,
        "{m:?}"
    );
    m
}

#[test]
fn an_update_on_the_stm32_worst_case_timing_erases_once_and_keeps_the_watchdog_fed() {
    let m = check(FlashTiming::STM32F446_MAX, "stm32 max");
    assert_eq!(m.stall_us, FlashTiming::STM32F446_MAX.erase_unit_us);
}

#[test]
fn an_update_on_the_stm32_typical_timing_erases_once() {
    check(FlashTiming::STM32F446_TYPICAL, "stm32 typical");
}

#[test]
fn an_update_on_instant_flash_keeps_every_tick_on_time() {
    let m = check(FlashTiming::INSTANT, "instant");
    assert!(
        m.longest_tick_gap_downloading_us <= m.control_period_us + 2 * FRAME_US,
        "{m:?}"
    );
}

#[test]
fn a_repeated_begin_erases_once() {
    let new = make_model(34, |_| {});
    let mut dev: StmDevice = Controller::new(
        SimBus::new(),
        StmFlash::new(),
        SimWatchdog::default(),
        config(),
        0,
    );
    // Counters below every model the tests make (the update's is above them).
    for (seed, counter, slot) in [(31, 2, ModelSlot::A), (32, 3, ModelSlot::B)] {
        let mut model = make_model(seed, |_| {});
        sign_with(&mut model, &myogrip_keys::test_key(), counter);
        assert_eq!(dev.provision(&model), Ok(slot));
    }
    let before = dev.flash().erases();
    let begin = encode_raw(&Message::TransferBegin(
        myogrip_shared::protocol::TransferBegin {
            size: new.len() as u32,
            crc32: image_crc32(&new),
        },
    ));
    // Begin, resent Begins waiting in the FIFO while the first erases, and one more later.
    for _ in 0..3 {
        dev.bus_mut().deliver(begin, FIFO_DEPTH);
    }
    dev.poll(1_000);
    dev.poll(2_000);
    dev.bus_mut().deliver(begin, FIFO_DEPTH);
    dev.poll(600_000);
    assert_eq!(dev.flash().erases() - before, 1);
    let readies: Vec<_> = std::iter::from_fn(|| dev.bus_mut().pop_sent())
        .filter_map(|f| match decode(&f) {
            Ok(Message::TransferAck(a)) if a.status == AckStatus::Ready => Some(a.window),
            _ => None,
        })
        .collect();
    // Every Begin is answered; "wait" before the erase, the window after it.
    assert_eq!(readies.first(), Some(&0), "{readies:?}");
    assert!(
        readies.iter().filter(|&&w| w > 0).count() >= 2,
        "{readies:?}"
    );
    assert_eq!(StmFlash::ERASE_SIZE, 16384);
}
