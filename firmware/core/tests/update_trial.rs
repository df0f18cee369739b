//! The trial of a new model: confirmed after a healthy period, reverted to the previous
//! slot by a fault or a reset before that, and no transfer while it lasts.
mod support;

use myogrip_firmware::controller::SlotStatus;
use myogrip_firmware::controller::safety::TRIAL_MS;
use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome, Seg};
use myogrip_shared::protocol::{
    AbortReason, FaultReason, Message, ModelSlot, NodeState, TransferBegin, image_crc32,
};
use support::*;

/// A device confirmed on `old` in slot A that has just switched `new` (slot B) in, on
/// trial; and the time.
fn on_trial(old: &[u8], new: &[u8]) -> (Device, u64) {
    let mut dev = boot(Flash::new(), 0);
    assert_eq!(dev.provision(old), Ok(ModelSlot::A));
    let mut now = 0;
    assert!(matches!(
        Flasher::new(new).run(&mut dev, &mut now, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
    let (now, _) = run_quiet(&mut dev, now, 1_500);
    assert!(dev.on_trial());
    assert_eq!(dev.active_model_crc(), image_crc32(new));
    assert_eq!(dev.boot_report().b, SlotStatus::Trial { seq: 2 });
    (dev, now)
}

fn reboot(dev: Device) -> Device {
    let (_, flash, _) = dev.into_parts();
    boot(flash.reboot(), 0)
}

fn reverted_frames(log: &[(u64, Message)]) -> Vec<u8> {
    log.iter()
        .filter_map(|(_, m)| match m {
            Message::ControllerFault(f) if f.reason == FaultReason::ModelReverted => Some(f.detail),
            _ => None,
        })
        .collect()
}

#[test]
fn a_reset_during_the_trial_reverts_to_the_confirmed_model() {
    let old = vector_model();
    let new = make_model(51, |_| {});
    let (dev, _) = on_trial(&old, &new);
    let mut dev = reboot(dev);
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert_eq!(dev.boot_report().b, SlotStatus::Reverted { seq: 2 });
    assert!(!dev.on_trial());
    // And for good: the reverted slot never runs again, however often the device boots.
    let (now, _) = run_quiet(&mut dev, 0, 500);
    let dev = reboot(dev);
    assert_eq!(dev.active_slot(), ModelSlot::A, "{now}");
}

#[test]
fn a_fault_during_the_trial_reverts_at_once() {
    let old = vector_model();
    let new = make_model(52, |_| {});
    let (mut dev, now) = on_trial(&old, &new);
    // The hand reports SafeHold one second into the trial.
    let mut hand = Hand::default();
    hand.state = NodeState::SafeHold;
    let mut n = first_sample_after(now);
    let log = run(&mut dev, &mut hand, n, 1_334, noise(3, 600));
    n += 1_334;
    assert_eq!(reverted_frames(&log), vec![ModelSlot::B.to_u8()]);
    assert!(!dev.on_trial());
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert_eq!(dev.boot_report().b, SlotStatus::Reverted { seq: 2 });
    assert_eq!(dev.boot_report().a, SlotStatus::Active { seq: 1 });
    // The old model is held until the hand is back, then runs; B stays reverted at boot.
    hand.state = NodeState::Operational;
    run(&mut dev, &mut hand, n, 2_668, noise(4, 600));
    assert_eq!(dev.state(), NodeState::Operational);
    assert_eq!(reboot(dev).active_slot(), ModelSlot::A);
}

#[test]
fn an_emg_fault_during_the_trial_restarts_its_period_but_does_not_revert() {
    let old = vector_model();
    let new = make_model(53, |_| {});
    let (mut dev, now) = on_trial(&old, &new);
    let mut hand = Hand::default();
    let mut n = first_sample_after(now);
    let mut healthy = noise(5, 600);
    // Half a second into the trial, an electrode saturates for half a second.
    run(&mut dev, &mut hand, n, 1_334, &mut healthy);
    n += 1_334;
    let log = run(&mut dev, &mut hand, n, 1_334, |k| {
        let mut s = healthy(k);
        s[0] = 8191;
        s
    });
    n += 1_334;
    assert!(reverted_frames(&log).is_empty());
    assert!(dev.on_trial());
    // The trial period counts from the end of the fault (and its recovery): still on trial
    // just short of it, confirmed after it.
    let trial_samples = u64::from(TRIAL_MS) * 2_668 / 1000;
    run(&mut dev, &mut hand, n, trial_samples, &mut healthy);
    n += trial_samples;
    assert!(dev.on_trial(), "the saturation restarted the trial period");
    run(&mut dev, &mut hand, n, 2_668, &mut healthy);
    assert!(!dev.on_trial());
    assert_eq!(dev.boot_report().b, SlotStatus::Active { seq: 2 });
    assert_eq!(reboot(dev).active_slot(), ModelSlot::B);
}

#[test]
fn no_transfer_begins_while_a_model_is_on_trial() {
    let old = vector_model();
    let new = make_model(54, |_| {});
    let third = make_model(55, |_| {});
    let (mut dev, now) = on_trial(&old, &new);
    let before = dev.flash().contents()[..8192].to_vec();
    push(
        &mut dev,
        Message::TransferBegin(TransferBegin {
            size: third.len() as u32,
            crc32: image_crc32(&third),
        }),
    );
    dev.poll(now + 1_000);
    let aborts: Vec<_> = sent(&mut dev)
        .into_iter()
        .filter_map(|m| match m {
            Message::TransferAbortFromController(a) => Some(a.reason),
            _ => None,
        })
        .collect();
    assert_eq!(aborts, vec![AbortReason::Busy]);
    assert_eq!(
        &dev.flash().contents()[..8192],
        &before[..],
        "slot A, the only confirmed model, untouched"
    );
    // After the trial the same transfer goes through (into slot A).
    let (now, _) = run_quiet(&mut dev, now, u64::from(TRIAL_MS) + 200);
    let mut now = now;
    assert!(matches!(
        Flasher::new(&third).run(&mut dev, &mut now, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
}

#[test]
fn a_committed_image_that_never_ran_boots_on_trial() {
    // A power cut after the commit and before the switch: the newer slot has never run.
    let old = vector_model();
    let new = make_model(56, |_| {});
    let mut flash = Flash::new();
    write_slot_raw(&mut flash, 0, 1, &old);
    write_slot_raw(&mut flash, 8192, 2, &new);
    // Slot B as a commit leaves it: no trial, no confirm mark.
    let trailer = 8192 + 64 + new.len().div_ceil(32) * 32;
    flash.contents_mut()[trailer..trailer + 64].fill(0xFF);
    let dev = boot(flash, 0);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert!(dev.on_trial());
    assert_eq!(dev.boot_report().b, SlotStatus::Trial { seq: 2 });
    // Its trial mark is on flash now: another reset before confirming reverts it.
    let dev = reboot(dev);
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.boot_report().b, SlotStatus::Reverted { seq: 2 });
}

#[test]
fn the_first_model_of_an_empty_device_runs_at_once_and_confirmed() {
    // Nothing to go back to: a trial could only revert to no model.
    let new = make_model(57, |_| {});
    let mut dev = boot(Flash::new(), 0);
    assert_eq!(dev.active_slot(), ModelSlot::None);
    let mut now = 0;
    assert!(matches!(
        Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send),
        Outcome::Complete { .. }
    ));
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
    assert!(!dev.on_trial());
    assert_eq!(dev.boot_report().a, SlotStatus::Active { seq: 1 });
    let dev = reboot(dev);
    assert_eq!(dev.active_model_crc(), image_crc32(&new));
}
