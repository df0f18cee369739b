//! On-target test: the controller's model transfer into the inactive A/B slot on
//! Cortex-M4F, with injected faults — lost, duplicated, reordered and corrupt segments,
//! refused images, a flasher abort, a power cut at every flash operation and at frames of
//! the transfer — plus boot without a model. The flasher is `controller::sim::flasher`
//! (`shared`'s go-back-N `Sender` with fault injection), the one the host tests use.
#![no_std]
#![no_main]

use myogrip_firmware::boards::qemu::{QemuController, QemuFlash, boot, test_model};
use myogrip_firmware::controller::safety::OPEN_POSTURE_CDEG;
use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome as Transfer, Seg};
use myogrip_firmware::controller::{Incompatibility, SlotStatus};
use myogrip_shared::model::{Model, ModelError, SIGNATURE_BLOCK_LEN, TimeBase};
use myogrip_shared::protocol::{
    AbortReason, FaultReason, HandHeartbeat, JointAngles, Message, ModelSlot, NodeState,
    PROTOCOL_VERSION, Touch, TouchMask, decode, image_crc32,
};

const VECTOR_MODEL: &[u8] = include_bytes!("../../../shared/vectors/model.myogrip");
/// Room for a default-topology model file (3472 bytes with 3 channels).
const IMAGE: usize = 4096;

#[defmt_test::tests]
mod tests {
    use super::*;

    #[test]
    fn no_model_at_boot_is_a_fault_with_the_hand_open() {
        let mut dev = boot(QemuFlash::new(), 0);
        defmt::assert_eq!(dev.state(), NodeState::Fault);
        defmt::assert_eq!(dev.active_slot(), ModelSlot::None);
        let (mut no_model_reported, mut targets) = (false, [0i16; 16]);
        let mut groups = 0;
        for n in 1..=200u64 {
            let now = n * 1_000_000_000 / 2_667_683;
            dev.on_sample(&[0, 0, 0], now);
            dev.poll(now);
            while let Some(frame) = dev.bus_mut().pop_sent() {
                match defmt::unwrap!(decode(&frame)) {
                    Message::ControllerFault(f) => {
                        no_model_reported |= f.reason == FaultReason::NoModel;
                    }
                    Message::JointTargets(a) => {
                        a.write_into(&mut targets);
                        groups += 1;
                    }
                    _ => {}
                }
            }
        }
        defmt::assert!(no_model_reported, "no NoModel fault frame");
        defmt::assert_eq!(dev.state(), NodeState::Fault);
        defmt::assert!(groups >= 4, "no joint targets sent without a model");
        // Rate-limited toward the open posture, from the open posture: exactly it.
        defmt::assert_eq!(targets, OPEN_POSTURE_CDEG);
    }

    #[test]
    fn a_transfer_switches_at_a_safe_moment_on_trial_and_stays_once_confirmed() {
        let new = signed_model(1);
        let (mut dev, outcome) = transfer(new.as_slice(), |_, _| Seg::Send);
        defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
        // Stored; the old model runs until the hand has been quiet.
        defmt::assert_eq!(dev.active_slot(), ModelSlot::A);
        defmt::assert_eq!(dev.pending_slot(), ModelSlot::B);
        let now = run_healthy(&mut dev, 1, SWITCH_SAMPLES);
        defmt::assert_eq!(dev.active_slot(), ModelSlot::B);
        defmt::assert_eq!(dev.active_model_crc(), new.crc());
        defmt::assert!(dev.on_trial());
        run_healthy(&mut dev, now, TRIAL_SAMPLES);
        defmt::assert!(!dev.on_trial());
        defmt::assert_eq!(dev.flash().double_writes(), 0);
        let dev = reboot(dev);
        defmt::assert_eq!(dev.active_slot(), ModelSlot::B);
        defmt::assert_eq!(dev.active_model_crc(), new.crc());
        defmt::assert_eq!(dev.boot_report().a, SlotStatus::Standby { seq: 1 });
        defmt::assert_eq!(dev.boot_report().b, SlotStatus::Active { seq: 2 });
    }

    #[test]
    fn lost_segments_are_resent() {
        let new = signed_model(2);
        let (dev, outcome) = transfer(new.as_slice(), |seq, attempt| {
            if (seq % 7 == 3 || seq % 16 == 15) && attempt == 0 {
                Seg::Drop
            } else {
                Seg::Send
            }
        });
        defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
        defmt::assert!(dev.counters().segments_gap > 0);
        defmt::assert_eq!(switched(dev), new.crc());
    }

    #[test]
    fn duplicated_segments_are_ignored() {
        let new = signed_model(3);
        let (dev, outcome) = transfer(new.as_slice(), |seq, _| {
            if seq % 5 == 0 {
                Seg::Duplicate
            } else {
                Seg::Send
            }
        });
        defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
        defmt::assert!(dev.counters().segments_duplicate > 0);
        defmt::assert_eq!(dev.flash().double_writes(), 0);
        defmt::assert_eq!(switched(dev), new.crc());
    }

    #[test]
    fn reordered_segments_are_recovered() {
        let new = signed_model(4);
        let (dev, outcome) = transfer(new.as_slice(), |seq, attempt| {
            if seq % 9 == 2 && attempt == 0 {
                Seg::Swap
            } else {
                Seg::Send
            }
        });
        defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
        defmt::assert!(dev.counters().segments_gap > 0);
        defmt::assert_eq!(switched(dev), new.crc());
    }

    #[test]
    fn a_corrupt_segment_aborts_and_the_old_model_runs_on() {
        let new = signed_model(5);
        let (dev, outcome) = transfer(new.as_slice(), |seq, _| {
            if seq == 40 { Seg::Corrupt } else { Seg::Send }
        });
        let mut corrupt = Image {
            bytes: new.bytes,
            len: new.len,
        };
        corrupt.bytes[240] ^= 0x5A; // segment 40's first byte
        let Transfer::Aborted(abort) = outcome else {
            defmt::panic!("expected an abort, got {}", outcome);
        };
        defmt::assert_eq!(abort.reason, AbortReason::CrcMismatch);
        defmt::assert_eq!(abort.value, corrupt.crc());
        defmt::assert_eq!(dev.active_model_crc(), image_crc32(VECTOR_MODEL));
        defmt::assert!(dev.state() != NodeState::Updating);
        defmt::assert_eq!(reboot(dev).active_model_crc(), image_crc32(VECTOR_MODEL));
    }

    #[test]
    fn a_paper_time_base_model_is_refused() {
        let paper = signed_model(6);
        defmt::assert_eq!(
            defmt::unwrap!(Model::decode(paper.as_slice())).time_base,
            TimeBase::Paper
        );
        expect_refused(
            paper.as_slice(),
            AbortReason::Incompatible,
            Incompatibility::PaperTimeBase.code(),
        )
    }

    #[test]
    fn a_corrupt_model_file_is_refused() {
        // The transfer is intact (its CRC-32C is the corrupt file's); the file's own CRC is not.
        let mut bad = signed_model(7);
        bad.bytes[bad.len - SIGNATURE_BLOCK_LEN - 1] ^= 1;
        let code = ModelError::CrcMismatch {
            stored: 0,
            computed: 0,
        }
        .code();
        expect_refused(bad.as_slice(), AbortReason::ModelInvalid, code);
        // A wrong magic is refused from the first window, before End.
        let mut magic = signed_model(8);
        magic.bytes[0] = b'X';
        let code = ModelError::BadMagic { found: [0; 4] }.code();
        expect_refused(magic.as_slice(), AbortReason::ModelInvalid, code)
    }

    #[test]
    fn a_flasher_abort_keeps_the_old_model() {
        let new = signed_model(9);
        let mut dev = device();
        let mut now = 0;
        let mut flasher = Flasher::new(new.as_slice());
        flasher.abort_at = Some(300);
        let outcome = flasher.run(&mut dev, &mut now, |_, _| Seg::Send);
        defmt::assert!(
            matches!(outcome, Transfer::Aborted(a) if a.reason == AbortReason::Cancelled)
        );
        defmt::assert!(dev.state() != NodeState::Updating);
        defmt::assert_eq!(dev.active_model_crc(), image_crc32(VECTOR_MODEL));
        // A fresh transfer afterwards still works.
        let outcome = Flasher::new(new.as_slice()).run(&mut dev, &mut now, |_, _| Seg::Send);
        defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
        defmt::assert_eq!(switched(dev), new.crc());
    }

    #[test]
    fn power_cut_at_every_flash_operation_keeps_a_valid_model() {
        let new = signed_model(10);
        let ops = {
            let mut dev = device();
            let before = dev.flash().ops();
            let mut now = 0;
            let outcome = Flasher::new(new.as_slice()).run(&mut dev, &mut now, |_, _| Seg::Send);
            defmt::assert_eq!(outcome, Transfer::Complete { crc: new.crc() });
            dev.flash().ops() - before
        };
        defmt::assert!(ops > 30, "only {=u32} flash operations", ops);
        let (mut saw_old, mut saw_new) = (0u32, 0u32);
        for cut in 0..=ops {
            let mut dev = device();
            dev.flash_mut().cut_power_at(cut);
            let mut now = 0;
            let outcome = Flasher::new(new.as_slice()).run(&mut dev, &mut now, |_, _| Seg::Send);
            if cut < ops {
                defmt::assert!(dev.flash().is_dead(), "cut {=u32}", cut);
                defmt::assert!(
                    !matches!(outcome, Transfer::Complete { .. }),
                    "cut {=u32}",
                    cut
                );
            }
            defmt::assert_eq!(dev.flash().double_writes(), 0);
            let dev = reboot(dev);
            let crc = dev.active_model_crc();
            defmt::assert!(
                dev.active_slot() != ModelSlot::None,
                "cut {=u32}: no model",
                cut
            );
            if crc == new.crc() {
                saw_new += 1;
            } else {
                defmt::assert_eq!((cut, crc), (cut, image_crc32(VECTOR_MODEL)));
                saw_old += 1;
            }
            if cut >= ops {
                defmt::assert_eq!(crc, new.crc());
            }
        }
        defmt::assert!(
            saw_old + 1 >= ops && saw_new >= 1,
            "{=u32} old, {=u32} new",
            saw_old,
            saw_new
        );
        defmt::info!("{=u32} power cuts, one per flash operation", ops + 1);
    }

    #[test]
    fn power_cut_during_the_transfer_keeps_the_old_model() {
        let new = signed_model(11);
        let frames = {
            let mut dev = device();
            let mut flasher = Flasher::new(new.as_slice());
            let mut now = 0;
            defmt::assert_eq!(
                flasher.run(&mut dev, &mut now, |_, _| Seg::Send),
                Transfer::Complete { crc: new.crc() }
            );
            flasher.frames_sent
        };
        // The power fails after every frame of the transfer in turn.
        for budget in 0..frames {
            let mut dev = device();
            let mut flasher = Flasher::new(new.as_slice());
            flasher.frame_budget = budget;
            let mut now = 0;
            defmt::assert_eq!(
                (budget, flasher.run(&mut dev, &mut now, |_, _| Seg::Send)),
                (budget, Transfer::Stopped)
            );
            let dev = reboot(dev);
            defmt::assert_eq!(
                (budget, dev.active_model_crc()),
                (budget, image_crc32(VECTOR_MODEL))
            );
        }
        defmt::info!(
            "{=usize} power cuts, one after each frame of the transfer",
            frames
        );
    }
}

// ---- models --------------------------------------------------------------------------------

/// A model file in a fixed buffer.
struct Image {
    bytes: [u8; IMAGE],
    len: usize,
}

impl Image {
    fn as_slice(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    fn crc(&self) -> u32 {
        image_crc32(self.as_slice())
    }
}

/// The signed test model of `seed` (built and signed by firmware/core/build.rs: the
/// default topology, SplitMix64 weights; seed 6 in the paper's time base), in a buffer
/// that a test may edit.
fn signed_model(seed: usize) -> Image {
    let file = defmt::unwrap!(test_model(seed));
    let mut image = Image {
        bytes: [0; IMAGE],
        len: file.len(),
    };
    image.bytes[..file.len()].copy_from_slice(file);
    image
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

// ---- the device ------------------------------------------------------------------------------

/// A device running the vectors' model from slot A.
fn device() -> QemuController {
    let mut dev = boot(QemuFlash::new(), 0);
    defmt::assert_eq!(defmt::unwrap!(dev.provision(VECTOR_MODEL)), ModelSlot::A);
    defmt::assert_eq!(dev.active_model_crc(), image_crc32(VECTOR_MODEL));
    dev
}

/// The same flash after a power cycle.
fn reboot(dev: QemuController) -> QemuController {
    let (_, flash, _) = dev.into_parts();
    boot(flash.reboot(), 0)
}

/// Samples of 1.5 s: a stored update finds its safe moment (1 s without contact).
const SWITCH_SAMPLES: u64 = 4_002;
/// Samples of the trial period and 200 ms more.
const TRIAL_SAMPLES: u64 =
    (myogrip_firmware::controller::safety::TRIAL_MS as u64 + 200) * 2_667_683 / 1_000_000;

/// Runs samples `first..first + count` (1-based, at the paper rate) with seeded EMG noise
/// and a healthy hand that touches nothing (joint states echoing the targets and touch
/// after every tick, a heartbeat every 100 ms), polling every 4 samples; returns the next
/// sample index.
fn run_healthy(dev: &mut QemuController, first: u64, count: u64) -> u64 {
    let mut rng = first;
    let mut next_heartbeat = 0u64;
    for n in first..first + count {
        let now = myogrip_shared::emg::sample_time_us(myogrip_shared::emg::PAPER_RATE, n);
        let mut noise = || (splitmix(&mut rng) >> 54) as i16 - 512;
        let sample = [noise(), noise(), noise()];
        if dev.on_sample(&sample, now) {
            for group in JointAngles::split(dev.targets()) {
                dev.bus_mut().push_message(&Message::JointStates(group));
            }
            dev.bus_mut().push_message(&Message::Touch(Touch {
                touched: TouchMask::EMPTY,
                faulty: TouchMask::EMPTY,
                counter: n as u8,
            }));
        }
        if now >= next_heartbeat {
            next_heartbeat = now + 100_000;
            dev.bus_mut()
                .push_message(&Message::HandHeartbeat(HandHeartbeat {
                    state: NodeState::Operational,
                    counter: n as u8,
                    protocol_version: PROTOCOL_VERSION,
                }));
        }
        if n % 4 == 0 {
            dev.poll(now);
            while dev.bus_mut().pop_sent().is_some() {}
        }
    }
    first + count
}

/// The CRC of the model that runs after a stored update has had its safe moment.
fn switched(mut dev: QemuController) -> u32 {
    run_healthy(&mut dev, 1, SWITCH_SAMPLES);
    dev.active_model_crc()
}

/// Runs a transfer of `image` with `fault` onto a fresh device; returns both.
fn transfer(image: &[u8], fault: fn(u16, u32) -> Seg) -> (QemuController, Transfer) {
    let mut dev = device();
    let mut now = 0;
    let outcome = Flasher::new(image).run(&mut dev, &mut now, fault);
    (dev, outcome)
}

// ---- tests ---------------------------------------------------------------------------------

/// Transfers `image`; expects an abort with `reason` and `detail` and the old model kept.
fn expect_refused(image: &[u8], reason: AbortReason, detail: u8) {
    let (dev, outcome) = transfer(image, |_, _| Seg::Send);
    let Transfer::Aborted(abort) = outcome else {
        defmt::panic!("expected an abort, got {}", outcome);
    };
    defmt::assert_eq!((abort.reason, abort.detail), (reason, detail));
    defmt::assert_eq!(dev.active_slot(), ModelSlot::A);
    defmt::assert_eq!(dev.active_model_crc(), image_crc32(VECTOR_MODEL));
    defmt::assert!(dev.state() != NodeState::Updating);
    defmt::assert_eq!(reboot(dev).active_model_crc(), image_crc32(VECTOR_MODEL));
}
