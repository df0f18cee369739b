//! No rollback (docs/safety.md H5): the floor is the running model's counter, an update
//! must be above it, and the floor rises only once the new model runs, so a power cut or
//! a corrupted write at any flash operation leaves a model that runs and still takes the
//! update.
mod support;

use myogrip_firmware::controller::SlotStatus;
use myogrip_shared::protocol::{AbortReason, ModelSlot, image_crc32};
use support::*;

fn device_with(image: &[u8]) -> Device {
    let mut dev = boot(Flash::new(), 0);
    assert_eq!(dev.provision(image), Ok(ModelSlot::A));
    dev
}

fn reboot(dev: Device) -> Device {
    let (_, flash, _) = dev.into_parts();
    boot(flash.reboot(), 0)
}

fn send(dev: &mut Device, image: &[u8]) -> Outcome {
    let mut now = 0;
    Flasher::new(image).run(dev, &mut now, |_, _| Seg::Send)
}

fn trial_ms() -> u64 {
    u64::from(myogrip_firmware::controller::safety::TRIAL_MS)
}

fn rollback(outcome: Outcome) -> bool {
    matches!(outcome, Outcome::Aborted(a) if a.reason == AbortReason::Rollback)
}

#[test]
fn the_floor_rises_only_once_the_new_model_runs_and_then_refuses_the_old_one() {
    let old = make_model(71, |_| {});
    let new = make_model(72, |_| {});
    let mut dev = device_with(&old);
    assert_eq!(dev.active_counter(), model_counter(&old));
    assert!(matches!(send(&mut dev, &new), Outcome::Complete { .. }));
    // Stored and committed, not yet running: the floor is still the old model's, so a
    // reset now that boots the old one (the new one reverted) does not refuse it.
    assert_eq!(dev.pending_slot(), ModelSlot::B);
    assert_eq!(dev.active_counter(), model_counter(&old));
    let (now, _) = run_quiet(&mut dev, 0, 1_500);
    assert_eq!(dev.active_slot(), ModelSlot::B);
    assert_eq!(dev.active_counter(), model_counter(&new));
    // No transfer during the trial: let it confirm.
    run_quiet(&mut dev, now, trial_ms() + 200);
    // The old model replayed, and the running one again: both refused, it runs on.
    for replay in [&old, &new] {
        assert!(rollback(send(&mut dev, replay)));
        assert_eq!(dev.active_model_crc(), image_crc32(&new));
    }
    // The floor survives a reboot: it is in the running model's signed file.
    let mut dev = reboot(dev);
    assert_eq!(dev.active_counter(), model_counter(&new));
    assert!(rollback(send(&mut dev, &old)));
    let newer = make_model(73, |_| {});
    assert!(matches!(send(&mut dev, &newer), Outcome::Complete { .. }));
}

/// Every flash operation of the transfer cut by a power loss, and (separately) every
/// write reading back wrong: after the reboot the old or the new model runs, signed, with
/// its own counter as the floor, and the device takes the update (the old one ran) or
/// refuses the old model (the new one ran): never both slots refused, never none.
#[test]
fn a_power_cut_or_a_bad_write_at_any_operation_never_refuses_both_slots() {
    let old = make_model(74, |_| {});
    let new = make_model(75, |_| {});
    let ops = {
        let mut dev = device_with(&old);
        let before = dev.flash().ops();
        assert!(matches!(send(&mut dev, &new), Outcome::Complete { .. }));
        dev.flash().ops() - before
    };
    let (mut cuts, mut saw_new) = (0, 0);
    for op in 0..=ops {
        for corrupt in [false, true] {
            let mut dev = device_with(&old);
            if corrupt {
                dev.flash_mut().corrupt_write_at(op);
            } else {
                dev.flash_mut().cut_power_at(op);
            }
            send(&mut dev, &new);
            let mut dev = reboot(dev);
            let crc = dev.active_model_crc();
            let runs_new = crc == image_crc32(&new);
            assert!(
                runs_new || crc == image_crc32(&old),
                "op {op} corrupt {corrupt}"
            );
            let expected = if runs_new { &new } else { &old };
            assert_eq!(dev.active_counter(), model_counter(expected), "op {op}");
            if runs_new {
                saw_new += 1;
                // Committed before the cut: it boots on trial; once confirmed, the old
                // model is refused.
                run_quiet(&mut dev, 0, trial_ms() + 200);
                assert!(rollback(send(&mut dev, &old)), "op {op} corrupt {corrupt}");
            } else {
                let outcome = send(&mut dev, &new);
                assert!(
                    matches!(outcome, Outcome::Complete { .. }),
                    "op {op} corrupt {corrupt}: the update is refused: {outcome:?}"
                );
            }
            cuts += 1;
        }
    }
    eprintln!(
        "{ops} flash operations: {cuts} power cuts and bad writes, {saw_new} with the new model"
    );
    assert!(saw_new > 0);
}

/// A slot whose bytes are intact and committed but whose model is not signed by the
/// clinic (written by something other than a verified transfer) never runs: the boot
/// scan checks the signature too, and the other slot runs.
#[test]
fn boot_runs_only_a_signed_model_whatever_wrote_the_slot() {
    let good = make_model(76, |_| {});
    let mut dev = device_with(&good);
    let (_, mut flash, _) = dev.into_parts();
    let forged = unsigned(&make_model(77, |_| {}));
    // Slot B at half the flash, a newer sequence than A's.
    write_slot_raw(&mut flash, 8192, 9, &forged);
    dev = boot(flash.reboot(), 0);
    assert_eq!(dev.active_model_crc(), image_crc32(&good));
    assert_eq!(
        dev.boot_report().b,
        SlotStatus::Unverified(myogrip_shared::model::verify::SignatureError::Unsigned)
    );
}
