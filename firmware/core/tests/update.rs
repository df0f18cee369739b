//! Model updates over CAN into the inactive A/B slot: power cuts at every flash operation
//! and at every frame of a transfer, and transfers with injected faults.
mod support;

use myogrip_firmware::controller::{Incompatibility, MAX_ACTIVE_IMAGE_BYTES, SlotStatus};
use myogrip_shared::model::{ModelError, SIGNATURE_BLOCK_LEN};
use myogrip_shared::protocol::{
    AbortReason, AckStatus, DETAIL_NONE, Message, ModelSlot, NodeState, TransferAbort,
    TransferBegin, TransferData, TransferEnd, image_crc32,
};
use myogrip_shared::units::MilliHertz;
use support::*;

/// A device running `image` from slot A (and, if given, `second` from slot B after it).
fn device_with(image: &[u8], second: Option<&[u8]>) -> Device {
    let mut dev = boot(Flash::new(), 0);
    assert_eq!(dev.provision(image), Ok(ModelSlot::A));
    if let Some(second) = second {
        assert_eq!(dev.provision(second), Ok(ModelSlot::B));
    }
    dev
}

fn reboot(dev: Device) -> Device {
    let (_, flash, _) = dev.into_parts();
    boot(flash.reboot(), 0)
}

fn abort(outcome: Outcome) -> TransferAbort {
    match outcome {
        Outcome::Aborted(a) => a,
        other => panic!("expected an abort, got {other:?}"),
    }
}

#[test]
fn a_transfer_activates_the_new_model_at_a_safe_moment_and_after_reboot() {
    let old = vector_model();
    let new = make_model(1, |_| {});
    let mut dev = device_with(&old, None);
    let mut now = 0;
    let outcome = Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send);
    assert_eq!(
        outcome,
        Outcome::Complete {
            crc: image_crc32(&new)
        }
    );
    // Stored and committed; the old model runs until the hand is quiet.
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.pending_slot(), ModelSlot::B);
    assert_eq!(dev.boot_report().b, SlotStatus::Pending { seq: 2 });
    let (now, _) = run_quiet(&mut dev, now, 1_500);
    assert_eq!(dev.pending_slot(), ModelSlot::None);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
    assert!(dev.on_trial());
    assert_eq!(dev.boot_report().b, SlotStatus::Trial { seq: 2 });
    // Healthy for the trial period: confirmed, and it stays after a reboot.
    let trial_ms = u64::from(myogrip_firmware::controller::safety::TRIAL_MS);
    run_quiet(&mut dev, now, trial_ms + 200);
    assert!(!dev.on_trial());
    assert_eq!(dev.boot_report().a, SlotStatus::Standby { seq: 1 });
    assert_eq!(dev.boot_report().b, SlotStatus::Active { seq: 2 });
    assert_eq!(dev.flash().double_writes(), 0);
    let dev = reboot(dev);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
    assert_eq!(dev.boot_report().a, SlotStatus::Standby { seq: 1 });
}

#[test]
fn the_heartbeat_confirms_the_update() {
    let new = make_model(2, |_| {});
    let mut dev = device_with(&vector_model(), None);
    let mut now = 0;
    Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send);
    let (_, log) = run_quiet(&mut dev, now, 1_500);
    let hb = log
        .into_iter()
        .rev()
        .find_map(|(_, m)| match m {
            Message::ControllerHeartbeat(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(hb.active_slot, ModelSlot::B);
    assert_eq!(hb.model_crc32, image_crc32(&new));
}

/// Flash operations of one full transfer of `new` onto a device made by `setup`.
fn ops_of_transfer(setup: &dyn Fn() -> Device, new: &[u8]) -> u32 {
    let mut dev = setup();
    let before = dev.flash().ops();
    let mut now = 0;
    let outcome = Flasher::new(new).run(&mut dev, &mut now, |_, _| Seg::Send);
    assert!(matches!(outcome, Outcome::Complete { .. }));
    dev.flash().ops() - before
}

/// Cuts the power at every write and erase of a transfer; after each reboot a valid model
/// runs: one of `allowed`, and the new one once the commit mark is written.
fn power_cut_at_every_flash_operation(setup: &dyn Fn() -> Device, new: &[u8], allowed: &[u32]) {
    let ops = ops_of_transfer(setup, new);
    assert!(ops > 30, "{ops} operations");
    let mut saw_old = 0;
    let mut saw_new = 0;
    for cut in 0..=ops {
        let mut dev = setup();
        dev.flash_mut().cut_power_at(cut);
        let mut now = 0;
        let outcome = Flasher::new(new).run(&mut dev, &mut now, |_, _| Seg::Send);
        if cut < ops {
            assert!(dev.flash().is_dead(), "cut {cut}");
            assert!(!matches!(outcome, Outcome::Complete { .. }), "cut {cut}");
        }
        assert_eq!(dev.flash().double_writes(), 0);
        let dev = reboot(dev);
        let crc = dev.active_model_crc();
        assert!(
            allowed.contains(&crc),
            "cut {cut}: no allowed model ({crc:#x})"
        );
        assert_ne!(dev.active_slot(), ModelSlot::None, "cut {cut}");
        if crc == image_crc32(new) {
            saw_new += 1;
        } else {
            saw_old += 1;
        }
        // Only the cut of the very last operation (the commit) or none gives the new one.
        if cut >= ops {
            assert_eq!(crc, image_crc32(new), "no cut: the new model");
        }
    }
    assert!(
        saw_old >= ops as usize - 1 && saw_new >= 1,
        "{saw_old} old, {saw_new} new"
    );
}

#[test]
fn power_cut_at_every_write_and_erase_keeps_a_valid_model() {
    let old = vector_model();
    let new = make_model(3, |_| {});
    let setup = || device_with(&old, None);
    power_cut_at_every_flash_operation(&setup, &new, &[image_crc32(&old), image_crc32(&new)]);
}

#[test]
fn power_cut_while_overwriting_the_older_slot_keeps_the_newer() {
    // A holds the oldest, B the running model: the transfer erases and rewrites A.
    let oldest = vector_model();
    let running = make_model(4, |_| {});
    let new = make_model(5, |_| {});
    let setup = || device_with(&oldest, Some(&running));
    power_cut_at_every_flash_operation(&setup, &new, &[image_crc32(&running), image_crc32(&new)]);
}

#[test]
fn power_cut_at_every_frame_of_the_transfer_keeps_the_old_model() {
    let old = vector_model();
    let new = make_model(6, |_| {});
    let frames = {
        let mut dev = device_with(&old, None);
        let mut flasher = Flasher::new(&new);
        let mut now = 0;
        flasher.run(&mut dev, &mut now, |_, _| Seg::Send);
        flasher.frames_sent
    };
    for budget in 0..frames {
        let mut dev = device_with(&old, None);
        let mut flasher = Flasher::new(&new);
        flasher.frame_budget = budget;
        let mut now = 0;
        assert_eq!(
            flasher.run(&mut dev, &mut now, |_, _| Seg::Send),
            Outcome::Stopped
        );
        // Power off after `budget` frames: the old model still runs after the reboot.
        let dev = reboot(dev);
        assert_eq!(
            dev.active_model_crc(),
            image_crc32(&old),
            "after {budget} frames"
        );
    }
}

/// A fault script: the fate of segment `seq` at its `attempt`-th sending.
type Script = fn(u16, u32) -> Seg;

#[test]
fn lost_duplicated_and_reordered_segments_are_recovered() {
    let old = vector_model();
    let new = make_model(7, |_| {});
    let scripts: [(&str, Script); 4] = [
        ("lost", |seq, attempt| {
            if seq % 7 == 3 && attempt == 0 {
                Seg::Drop
            } else {
                Seg::Send
            }
        }),
        ("duplicated", |seq, _| {
            if seq % 5 == 0 {
                Seg::Duplicate
            } else {
                Seg::Send
            }
        }),
        ("reordered", |seq, attempt| {
            if seq % 9 == 2 && attempt == 0 {
                Seg::Swap
            } else {
                Seg::Send
            }
        }),
        ("last of a window lost", |seq, attempt| {
            if seq % 16 == 15 && attempt == 0 {
                Seg::Drop
            } else {
                Seg::Send
            }
        }),
    ];
    for (name, script) in scripts {
        let mut dev = device_with(&old, None);
        let mut now = 0;
        let mut flasher = Flasher::new(&new);
        let outcome = flasher.run(&mut dev, &mut now, script);
        assert_eq!(
            outcome,
            Outcome::Complete {
                crc: image_crc32(&new)
            },
            "{name}"
        );
        run_idle(&mut dev, now);
        assert_eq!(dev.active_model_crc(), image_crc32(&new), "{name}");
        let c = dev.counters();
        match name {
            "duplicated" => assert!(c.segments_duplicate > 0, "{name}"),
            "lost" | "reordered" => assert!(c.segments_gap > 0, "{name}"),
            _ => {}
        }
        assert_eq!(dev.flash().double_writes(), 0, "{name}");
    }
}

#[test]
fn a_corrupt_segment_is_a_crc_mismatch_and_the_old_model_runs_on() {
    let old = vector_model();
    let new = make_model(8, |_| {});
    let mut dev = device_with(&old, None);
    let mut now = 0;
    let a = abort(Flasher::new(&new).run(&mut dev, &mut now, |seq, _| {
        if seq == 40 { Seg::Corrupt } else { Seg::Send }
    }));
    let mut corrupt = new.clone();
    corrupt[240] ^= 0x5A;
    assert_eq!(a.reason, AbortReason::CrcMismatch);
    assert_eq!(a.value, image_crc32(&corrupt));
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert_ne!(dev.state(), NodeState::Updating);
    assert_eq!(reboot(dev).active_model_crc(), image_crc32(&old));
}

#[test]
fn refused_images_name_their_reason_and_the_old_model_keeps_running() {
    let old = vector_model();
    let good = make_model(9, |_| {});
    // A model whose own file CRC is wrong (the transfer CRC is that of the bad file).
    let mut bad_crc = good.clone();
    let last = bad_crc.len() - SIGNATURE_BLOCK_LEN - 1;
    bad_crc[last] ^= 1;
    // The signature refusals: none, another clinic's, a forged one, a byte changed after
    // signing (with the CRC made good again), a model older than the running one.
    let unsigned_model = unsigned(&make_model(14, |_| {}));
    let mut other_clinic = make_model(15, |_| {});
    sign_with(&mut other_clinic, &other_key(), u64::MAX);
    let mut forged = make_model(16, |_| {});
    let n = forged.len();
    forged[n - 1] ^= 0x01;
    let mut changed = make_model(17, |_| {});
    let weight = changed.len() - SIGNATURE_BLOCK_LEN - 4 - 10;
    changed[weight] ^= 0x01;
    fix_crc(&mut changed);
    let mut replayed = make_model(18, |_| {});
    sign_with(
        &mut replayed,
        &myogrip_keys::test_key(),
        model_counter(&old),
    );
    let mut bad_magic = good.clone();
    bad_magic[0] = b'X';
    let cases: Vec<(&str, Vec<u8>, AbortReason, u8)> = vec![
        (
            "paper time base",
            paper_model(10),
            AbortReason::Incompatible,
            Incompatibility::PaperTimeBase.code(),
        ),
        (
            "four channels on a three-channel ADC",
            make_model(11, |m| {
                m.features.channels = 4;
                m.features.iemgmax[3] = 1.0;
                m.topology = myogrip_shared::network::Topology::for_channels(4);
            }),
            AbortReason::Incompatible,
            Incompatibility::TooManyChannels.code(),
        ),
        (
            "1 kHz armband model",
            make_model(12, |m| {
                m.features.rate = MilliHertz::new(1_000_000);
            }),
            AbortReason::Incompatible,
            Incompatibility::RateMismatch.code(),
        ),
        (
            "model file CRC",
            bad_crc,
            AbortReason::ModelInvalid,
            ModelError::CrcMismatch {
                stored: 0,
                computed: 0,
            }
            .code(),
        ),
        (
            "magic",
            bad_magic,
            AbortReason::ModelInvalid,
            ModelError::BadMagic { found: [0; 4] }.code(),
        ),
        (
            "unsigned",
            unsigned_model,
            AbortReason::Unsigned,
            DETAIL_NONE,
        ),
        (
            "format version 2 (no signature)",
            version_2(&make_model(19, |_| {})),
            AbortReason::Unsigned,
            2,
        ),
        (
            "another clinic's key",
            other_clinic,
            AbortReason::WrongKey,
            DETAIL_NONE,
        ),
        (
            "forged signature",
            forged,
            AbortReason::BadSignature,
            DETAIL_NONE,
        ),
        (
            "a byte changed after signing",
            changed,
            AbortReason::BadSignature,
            DETAIL_NONE,
        ),
        (
            "the running model's counter again",
            replayed,
            AbortReason::Rollback,
            DETAIL_NONE,
        ),
    ];
    for (name, image, reason, detail) in cases {
        let mut dev = device_with(&old, None);
        let mut now = 0;
        let a = abort(Flasher::new(&image).run(&mut dev, &mut now, |_, _| Seg::Send));
        assert_eq!((a.reason, a.detail), (reason, detail), "{name}");
        assert_eq!(dev.active_model_crc(), image_crc32(&old), "{name}");
        assert_eq!(dev.active_slot(), ModelSlot::A, "{name}");
        assert_ne!(dev.state(), NodeState::Updating, "{name}");
        assert_eq!(reboot(dev).active_model_crc(), image_crc32(&old), "{name}");
    }
}

#[test]
fn a_bad_header_is_refused_after_its_first_two_segments() {
    let mut image = make_model(13, |_| {});
    image[0] = 0;
    let mut dev = device_with(&vector_model(), None);
    let mut now = 0;
    let mut flasher = Flasher::new(&image);
    let a = abort(flasher.run(&mut dev, &mut now, |_, _| Seg::Send));
    assert_eq!((a.reason, a.detail), (AbortReason::ModelInvalid, 1));
    // Begin + one window: refused before End.
    assert!(flasher.frames_sent <= 17, "{}", flasher.frames_sent);
    assert_eq!(a.next_seq, 2);
}

#[test]
fn protocol_violations_are_aborted_with_their_reason() {
    let old = vector_model();
    let new = make_model(14, |_| {});
    let size = new.len() as u32;
    let crc = image_crc32(&new);
    let mut dev = device_with(&old, None);
    let now = std::cell::Cell::new(0u64);
    let step = |dev: &mut Device, msg: Message| {
        push(dev, msg);
        now.set(now.get() + 1000);
        dev.poll(now.get());
        sent(dev)
            .into_iter()
            .filter(|m| {
                matches!(
                    m,
                    Message::TransferAck(_) | Message::TransferAbortFromController(_)
                )
            })
            .collect::<Vec<_>>()
    };
    let abort_of = |replies: Vec<Message>| match replies.as_slice() {
        [Message::TransferAbortFromController(a)] => *a,
        other => panic!("{other:?}"),
    };
    // Data and End without a transfer.
    let seg = TransferData {
        seq: 0,
        bytes: [0; 6],
    };
    assert_eq!(
        abort_of(step(&mut dev, Message::TransferData(seg))).reason,
        AbortReason::NotInTransfer
    );
    // Size limits.
    let a = abort_of(step(
        &mut dev,
        Message::TransferBegin(TransferBegin { size: 0, crc32: 0 }),
    ));
    assert_eq!(a.reason, AbortReason::EmptyImage);
    let big = MAX_ACTIVE_IMAGE_BYTES as u32 + 1;
    let a = abort_of(step(
        &mut dev,
        Message::TransferBegin(TransferBegin {
            size: big,
            crc32: 0,
        }),
    ));
    assert_eq!(
        (a.reason, a.value),
        (AbortReason::SizeTooLarge, MAX_ACTIVE_IMAGE_BYTES as u32)
    );
    // A segment beyond the window.
    let begin = Message::TransferBegin(TransferBegin { size, crc32: crc });
    // "Wait" (window 0) goes out before the erase, then the window once the slot is erased
    // (blank here, so in the same poll).
    match step(&mut dev, begin).as_slice() {
        [Message::TransferAck(wait), Message::TransferAck(a)] => {
            assert_eq!((wait.status, wait.window), (AckStatus::Ready, 0));
            assert_eq!(
                (a.status, a.window, a.next_seq, a.crc32),
                (AckStatus::Ready, 16, 0, crc)
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(dev.state(), NodeState::Updating);
    let far = TransferData {
        seq: 16,
        bytes: [0; 6],
    };
    assert_eq!(
        abort_of(step(&mut dev, Message::TransferData(far))).reason,
        AbortReason::OutOfOrder
    );
    // A segment past the image.
    step(&mut dev, begin);
    let past = TransferData {
        seq: 60_000,
        bytes: [0; 6],
    };
    assert_eq!(
        abort_of(step(&mut dev, Message::TransferData(past))).reason,
        AbortReason::OutOfOrder
    );
    // End with other values than Begin.
    step(&mut dev, begin);
    let end = Message::TransferEnd(TransferEnd {
        size: size + 1,
        crc32: crc,
    });
    assert_eq!(
        abort_of(step(&mut dev, end)).reason,
        AbortReason::EndMismatch
    );
    // The flasher cancels: no answer, the old model runs on.
    step(&mut dev, begin);
    let cancel = Message::TransferAbortFromFlasher(TransferAbort {
        reason: AbortReason::Cancelled,
        detail: 0xFF,
        next_seq: 0,
        value: 0,
    });
    assert!(step(&mut dev, cancel).is_empty());
    assert_ne!(dev.state(), NodeState::Updating);
    assert_eq!(dev.counters().transfers_cancelled, 1);
    // Silence: Timeout after IDLE_TIMEOUT_MS.
    step(&mut dev, begin);
    now.set(now.get() + 2_100_000);
    dev.poll(now.get());
    let a = abort_of(
        sent(&mut dev)
            .into_iter()
            .filter(|m| matches!(m, Message::TransferAbortFromController(_)))
            .collect(),
    );
    assert_eq!(a.reason, AbortReason::Timeout);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    // After all that, a clean transfer still works, and a repeated End gets Complete again.
    let mut n = now.get();
    assert!(matches!(
        Flasher::new(&new).run(&mut dev, &mut n, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
    now.set(n);
    let replies = step(
        &mut dev,
        Message::TransferEnd(TransferEnd { size, crc32: crc }),
    );
    match replies.as_slice() {
        [Message::TransferAck(a)] => assert_eq!((a.status, a.crc32), (AckStatus::Complete, crc)),
        other => panic!("{other:?}"),
    }
    run_idle(&mut dev, now.get());
    assert_eq!(dev.active_model_crc(), crc);
}

#[test]
fn the_running_model_controls_the_hand_during_a_transfer() {
    let old = vector_model();
    let new = make_model(15, |_| {});
    let mut dev = device_with(&old, None);
    let mut hand = Hand::default();
    let mut emg = noise(16, 800);
    run(&mut dev, &mut hand, 1, 2_668, &mut emg);
    let size = new.len() as u32;
    push(
        &mut dev,
        Message::TransferBegin(TransferBegin {
            size,
            crc32: image_crc32(&new),
        }),
    );
    let before = *dev.targets();
    let ticks = dev.counters().ticks;
    let log = run(&mut dev, &mut hand, 2_669, 1_334, &mut emg);
    assert_eq!(dev.state(), NodeState::Updating);
    assert!(
        log.iter()
            .any(|(_, m)| matches!(m, Message::TransferAck(_)))
    );
    // Half a second of ticks, each stepping the network: not a hold.
    assert!(dev.counters().ticks - ticks >= 45);
    assert_ne!(*dev.targets(), before);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
}
