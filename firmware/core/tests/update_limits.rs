//! What a sender cannot do to the update service: hold it open by repeating a segment,
//! drag it past its deadline, resend without end; what a refused image cannot do to the
//! model that runs; and the slot sequence number wrapping.
mod support;

use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome, Seg};
use myogrip_firmware::controller::{ActiveFault, Incompatibility, SlotStatus};
use myogrip_shared::protocol::{
    AbortReason, IDLE_TIMEOUT_MS, MAX_RESENT_SEGMENTS, Message, ModelSlot, NodeState,
    TRANSFER_DEADLINE_MS, TransferAbort, TransferBegin, TransferEnd, image_crc32, segment,
};
use support::*;

fn device(image: &[u8]) -> Device {
    let mut dev = boot(Flash::new(), 0);
    assert_eq!(dev.provision(image), Ok(ModelSlot::A));
    dev
}

/// The controller's aborts in what it sent.
fn aborts(dev: &mut Device) -> Vec<TransferAbort> {
    sent(dev)
        .into_iter()
        .filter_map(|m| match m {
            Message::TransferAbortFromController(a) => Some(a),
            _ => None,
        })
        .collect()
}

/// Begins a transfer of `image` at `now` (the slot erases in the same poll).
fn begin(dev: &mut Device, image: &[u8], now: u64) {
    push(
        dev,
        Message::TransferBegin(TransferBegin {
            size: image.len() as u32,
            crc32: image_crc32(image),
        }),
    );
    dev.poll(now);
    assert_eq!(dev.state(), NodeState::Updating);
    sent(dev);
}

/// Polls every 100 ms from `from` to `to` (µs); `frame(t)` may queue a frame first.
/// Returns the aborts (but `NotInTransfer`, the answer to frames after the end) and how
/// long the device was `Updating`.
fn drive(
    dev: &mut Device,
    from: u64,
    to: u64,
    mut frame: impl FnMut(&mut Device, u64),
) -> (Vec<TransferAbort>, u64) {
    let (mut out, mut updating) = (Vec::new(), 0);
    let mut t = from;
    while t < to {
        frame(dev, t);
        dev.poll(t);
        out.extend(
            aborts(dev)
                .into_iter()
                .filter(|a| a.reason != AbortReason::NotInTransfer),
        );
        if dev.state() == NodeState::Updating {
            updating += 100_000;
        }
        t += 100_000;
    }
    (out, updating)
}

#[test]
fn repeating_one_segment_cannot_hold_the_update_open() {
    let old = vector_model();
    let new = make_model(41, |_| {});
    let mut dev = device(&old);
    begin(&mut dev, &new, 0);
    let first = segment(&new, 0).unwrap();
    // The first segment, then the same one again every 1.9 s for a minute.
    let (aborts, updating) = drive(&mut dev, 100_000, 60_000_000, |dev, t| {
        if (t - 100_000) % 1_900_000 == 0 {
            push(dev, Message::TransferData(first));
        }
    });
    assert_eq!(aborts.len(), 1, "{aborts:?}");
    assert_eq!(
        (aborts[0].reason, aborts[0].value),
        (AbortReason::Timeout, u32::from(IDLE_TIMEOUT_MS))
    );
    // Stored at 0.1 s, nothing new after it: over 2 s later the transfer is gone.
    let limit = 100_000 + u64::from(IDLE_TIMEOUT_MS) * 1000 + 200_000;
    assert!(updating <= limit, "Updating for {updating} µs");
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
}

#[test]
fn a_transfer_that_crawls_ends_at_its_deadline() {
    let old = vector_model();
    let new = make_model(42, |_| {});
    let mut dev = device(&old);
    begin(&mut dev, &new, 0);
    // A new segment every 1.5 s: always progress, never done (hundreds of segments).
    let mut seq = 0u16;
    let deadline = u64::from(TRANSFER_DEADLINE_MS) * 1000;
    let (aborts, updating) = drive(&mut dev, 100_000, deadline + 5_000_000, |dev, t| {
        if (t - 100_000) % 1_500_000 == 0 {
            push(dev, Message::TransferData(segment(&new, seq).unwrap()));
            seq += 1;
        }
    });
    assert_eq!(aborts.len(), 1, "{aborts:?}");
    assert_eq!(
        (aborts[0].reason, aborts[0].value),
        (AbortReason::Timeout, TRANSFER_DEADLINE_MS)
    );
    assert!(updating <= deadline + 100_000, "Updating for {updating} µs");
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
}

#[test]
fn a_sender_that_resends_without_end_is_aborted() {
    let old = vector_model();
    let new = make_model(43, |_| {});
    let mut dev = device(&old);
    begin(&mut dev, &new, 0);
    let first = segment(&new, 0).unwrap();
    push(&mut dev, Message::TransferData(first));
    let mut got = Vec::new();
    let mut t = 1_000;
    // Duplicates, 30 per poll 1 ms apart (well inside every timeout).
    for _ in 0..=(MAX_RESENT_SEGMENTS / 30 + 1) {
        for _ in 0..30 {
            push(&mut dev, Message::TransferData(first));
        }
        dev.poll(t);
        got.extend(aborts(&mut dev));
        t += 1_000;
    }
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(
        (got[0].reason, got[0].value),
        (AbortReason::OutOfOrder, MAX_RESENT_SEGMENTS + 1)
    );
    assert_ne!(dev.state(), NodeState::Updating);
}

/// A 1-byte image with the right CRC: stored, then refused by the model decoder.
fn refused_transfer(dev: &mut Device, now: u64) -> TransferAbort {
    let image = [0x42u8];
    let crc = image_crc32(&image);
    push(
        dev,
        Message::TransferBegin(TransferBegin {
            size: 1,
            crc32: crc,
        }),
    );
    dev.poll(now);
    push(dev, Message::TransferData(segment(&image, 0).unwrap()));
    dev.poll(now + 1_000);
    push(
        dev,
        Message::TransferEnd(TransferEnd {
            size: 1,
            crc32: crc,
        }),
    );
    dev.poll(now + 2_000);
    let got = aborts(dev);
    assert_eq!(got.len(), 1, "{got:?}");
    got[0]
}

#[test]
fn a_refused_image_keeps_the_emg_fault_and_the_hold() {
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&vector_model()).unwrap();
    let mut hand = Hand::default();
    let mut healthy = noise(1, 600);
    run(&mut dev, &mut hand, 1, 2_668, &mut healthy);
    assert_eq!(dev.state(), NodeState::Operational);
    // Channel 0 at the rail until the controller holds.
    run(&mut dev, &mut hand, 2_669, 1_334, |n| {
        let mut s = healthy(n);
        s[0] = 8191;
        s
    });
    assert!(dev.faults().contains(ActiveFault::EmgSaturated(0)));
    assert_eq!(dev.state(), NodeState::SafeHold);
    let crc = dev.active_model_crc();
    let now = sample_time_us(4_003);
    let abort = refused_transfer(&mut dev, now);
    assert_eq!(abort.reason, AbortReason::ModelInvalid);
    // Nothing that runs changed: the same model, the fault and the hold still there.
    assert_eq!(dev.active_model_crc(), crc);
    assert!(dev.faults().contains(ActiveFault::EmgSaturated(0)));
    assert_eq!(dev.state(), NodeState::SafeHold);
}

#[test]
fn a_refused_image_keeps_the_model_even_if_its_slot_decayed() {
    let old = vector_model();
    let mut dev = device(&old);
    // Bit rot in the running model's slot after boot (its image starts at offset 64).
    dev.flash_mut().contents_mut()[64 + 100] ^= 0x10;
    let abort = refused_transfer(&mut dev, 10_000);
    assert_eq!(abort.reason, AbortReason::ModelInvalid);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert!(!dev.faults().contains(ActiveFault::NoModel));
}

#[test]
fn the_slot_sequence_wraps_and_the_newer_slot_still_wins() {
    let old = vector_model();
    let new = make_model(44, |_| {});
    let mut flash = Flash::new();
    write_slot_raw(&mut flash, 0, u32::MAX, &old);
    let mut dev = boot(flash, 0);
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.active_seq(), u32::MAX);
    let mut now = 0;
    assert!(matches!(
        Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
    // Switched in, then confirmed by a healthy trial.
    let trial_ms = u64::from(myogrip_firmware::controller::safety::TRIAL_MS);
    run_quiet(&mut dev, now, 1_500 + trial_ms + 200);
    assert!(!dev.on_trial());
    assert_eq!(dev.active_seq(), 0);
    let (_, flash, _) = dev.into_parts();
    let dev = boot(flash.reboot(), 0);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
    assert_eq!(
        dev.boot_report()
            .slot(myogrip_firmware::controller::SlotId::A),
        SlotStatus::Standby { seq: u32::MAX }
    );
}

#[test]
fn an_update_stored_during_a_grasp_waits_until_the_hand_has_let_go() {
    let old = vector_model();
    let new = make_model(45, |_| {});
    let mut dev = device(&old);
    let mut hand = Hand::default();
    hand.touch_mask = 0b00011; // thumb and index on an object
    let mut emg = noise(5, 700);
    let n0 = 2_668;
    run(&mut dev, &mut hand, 1, n0, &mut emg);
    assert_eq!(dev.state(), NodeState::Operational);
    // The whole transfer while the hand holds the object.
    let mut now = sample_time_us(n0);
    assert!(matches!(
        Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
    let mut n = n0 + 1;
    while sample_time_us(n) <= now {
        n += 1;
    }
    // Three more seconds of holding: the old model runs, the update waits and says so.
    let log = run(&mut dev, &mut hand, n, 3 * 2_668, &mut emg);
    n += 3 * 2_668;
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert_eq!(dev.pending_slot(), ModelSlot::B);
    assert_eq!(dev.state(), NodeState::Updating);
    let pending: Vec<_> = log
        .iter()
        .filter_map(|(t, m)| match m {
            Message::ControllerFault(f)
                if f.reason == myogrip_shared::protocol::FaultReason::UpdatePending =>
            {
                Some((*t, f.detail))
            }
            _ => None,
        })
        .collect();
    // One a second; the first went out in the poll that committed the image, among the
    // flasher's frames, so three seconds hold two or three more.
    assert!((2..=4).contains(&pending.len()), "{pending:?}");
    assert!(
        pending.windows(2).all(|w| w[1].0 - w[0].0 >= 999_000),
        "{pending:?}"
    );
    assert!(
        pending
            .iter()
            .all(|&(_, slot)| slot == ModelSlot::B.to_u8())
    );
    // The hand lets go: one quiet second later the new model runs.
    hand.touch_mask = 0;
    let released = sample_time_us(n);
    let log = run(&mut dev, &mut hand, n, 2 * 2_668, &mut emg);
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
    assert_eq!(dev.pending_slot(), ModelSlot::None);
    assert_eq!(dev.state(), NodeState::Operational);
    let switched = log
        .iter()
        .find_map(|(t, m)| match m {
            Message::ControllerHeartbeat(h) if h.model_crc32 == image_crc32(&new) => Some(*t),
            _ => None,
        })
        .expect("a heartbeat naming the new model");
    let after_ms = (switched - released) / 1000;
    let quiet = u64::from(myogrip_firmware::controller::safety::SWITCH_QUIET_MS);
    // Counted from the last touch frame with contact, up to one tick before `released`.
    assert!(
        (quiet - 20..=quiet + 20).contains(&after_ms),
        "{after_ms} ms"
    );
}

#[test]
fn the_safety_thresholds_are_the_devices_not_the_models() {
    let old = vector_model();
    // A model whose emgmax would move the saturation rail past the ADC's full scale
    // (|x| ≤ 8192: saturation never detected), and one without a high-pass (an electrode
    // off at a DC offset never flat): both refused, with their reason.
    let cases: [(&str, Vec<u8>, Incompatibility); 3] = [
        (
            "emgmax 16384",
            make_model(46, |m| m.features.emgmax = 16384),
            Incompatibility::EmgmaxMismatch,
        ),
        (
            "emgmax 64",
            make_model(47, |m| m.features.emgmax = 64),
            Incompatibility::EmgmaxMismatch,
        ),
        (
            "no high-pass",
            make_model(48, |m| m.features.highpass_hz = 0),
            Incompatibility::HighpassTooLow,
        ),
    ];
    for (name, image, reason) in cases {
        let mut dev = device(&old);
        let mut now = 0;
        let outcome = Flasher::new(&image).run(&mut dev, &mut now, |_, _| Seg::Send);
        match outcome {
            Outcome::Aborted(a) => {
                assert_eq!(
                    (a.reason, a.detail),
                    (AbortReason::Incompatible, reason.code()),
                    "{name}"
                )
            }
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(dev.active_model_crc(), image_crc32(&old), "{name}");
        // Nor does one boot from a slot written by hand.
        let mut flash = Flash::new();
        write_slot_raw(&mut flash, 0, 1, &image);
        let dev = boot(flash, 0);
        assert_eq!(dev.active_slot(), ModelSlot::None, "{name}");
        assert_eq!(
            dev.boot_report().a,
            SlotStatus::Incompatible(reason),
            "{name}"
        );
    }
}
