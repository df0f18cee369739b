//! The update's flash work against the flash's failures, on the test geometry and on the
//! STM32F446's (byte writes, one 16 KiB erase unit per slot window): a power cut at every
//! byte of every write, and writes that report success but read back differently.
mod support;

use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome, Seg};
use myogrip_firmware::controller::sim::{SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, ModelFlash};
use myogrip_shared::protocol::{ModelSlot, image_crc32};
use support::{config, make_model, model_counter, resigned, sign_with, vector_model};

type Dev<F> = Controller<SimBus, F, SimWatchdog>;
/// The STM32F446 board's slot windows.
type StmFlash = SimFlash<32768, 1, 16384>;
/// The host tests' flash (8-byte writes, 2 KiB pages).
type TestFlash = SimFlash<16384, 8, 2048>;

trait Reboot: ModelFlash + Sized {
    fn fresh() -> Self;
    fn rebooted(&self) -> Self;
    fn cut_at_byte(&mut self, op: u32, byte: usize);
    fn corrupt_at(&mut self, op: u32);
    fn ops(&self) -> u32;
    fn dead(&self) -> bool;
    fn double_writes(&self) -> u32;
}

impl<const C: usize, const W: usize, const E: usize> Reboot for SimFlash<C, W, E> {
    fn fresh() -> Self {
        SimFlash::new()
    }
    fn rebooted(&self) -> Self {
        self.reboot()
    }
    fn cut_at_byte(&mut self, op: u32, byte: usize) {
        self.cut_power_at_byte(op, byte);
    }
    fn corrupt_at(&mut self, op: u32) {
        self.corrupt_write_at(op);
    }
    fn ops(&self) -> u32 {
        SimFlash::ops(self)
    }
    fn dead(&self) -> bool {
        self.is_dead()
    }
    fn double_writes(&self) -> u32 {
        SimFlash::double_writes(self)
    }
}

fn boot<F: Reboot>(flash: F) -> Dev<F> {
    Controller::new(SimBus::new(), flash, SimWatchdog::default(), config(), 0)
}

/// A device running `old` from slot A and an older model in B (so B must be erased).
fn device<F: Reboot>(old: &[u8]) -> Dev<F> {
    let mut dev = boot(F::fresh());
    // Below every counter the tests' models get.
    let mut older = make_model(61, |_| {});
    sign_with(&mut older, &myogrip_keys::test_key(), 2);
    assert!(model_counter(&older) < model_counter(old));
    assert_eq!(dev.provision(&older), Ok(ModelSlot::A));
    assert_eq!(dev.provision(old), Ok(ModelSlot::B));
    dev
}

fn reboot<F: Reboot>(dev: Dev<F>) -> Dev<F> {
    let (_, flash, _) = dev.into_parts();
    boot(flash.rebooted())
}

/// Flash operations of one clean transfer of `new` (from the device's set-up on).
fn transfer_ops<F: Reboot>(old: &[u8], new: &[u8]) -> u32 {
    let mut dev = device::<F>(old);
    let before = dev.flash().ops();
    let mut now = 0;
    let outcome = Flasher::new(new).run(&mut dev, &mut now, |_, _| Seg::Send);
    assert!(matches!(outcome, Outcome::Complete { .. }));
    dev.flash().ops() - before
}

/// A power cut at every byte of every flash operation of a transfer: after the reboot
/// the old or the new model runs, never none, and no word was programmed twice.
fn power_cut_at_every_byte<F: Reboot>(name: &str) {
    let old = resigned(&vector_model());
    let new = make_model(62, |_| {});
    let ops = transfer_ops::<F>(&old, &new);
    let (mut runs, mut saw_new) = (0u32, 0u32);
    for op in 0..ops {
        // Writes are at most a 96-byte stage; bytes past a write's end cut after it.
        for byte in 0..=96 {
            let mut dev = device::<F>(&old);
            dev.flash_mut().cut_at_byte(op, byte);
            let mut now = 0;
            Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send);
            assert!(dev.flash().dead(), "{name}: op {op} byte {byte}");
            assert_eq!(
                dev.flash().double_writes(),
                0,
                "{name}: op {op} byte {byte}"
            );
            let dev = reboot(dev);
            let crc = dev.active_model_crc();
            assert!(
                crc == image_crc32(&old) || crc == image_crc32(&new),
                "{name}: op {op} byte {byte}: runs {crc:08x}"
            );
            saw_new += u32::from(crc == image_crc32(&new));
            runs += 1;
        }
    }
    eprintln!(
        "{name}: {ops} flash operations × 97 tear points = {runs} power cuts, {saw_new} with the new model after reboot"
    );
    assert!(saw_new > 0);
}

#[test]
fn a_power_cut_at_every_byte_of_every_write_keeps_a_valid_model() {
    power_cut_at_every_byte::<TestFlash>("test geometry");
}

#[test]
fn a_power_cut_at_every_byte_keeps_a_valid_model_on_the_stm32_geometry() {
    power_cut_at_every_byte::<StmFlash>("STM32 geometry");
}

/// Every write of a transfer in turn reports success but stores its first byte erased:
/// either the controller refuses the transfer (and the old model runs, now and after a
/// reboot) or it completes and the new model is what boots — never a Complete that a
/// reboot does not see.
fn silently_failed_writes<F: Reboot>(name: &str) {
    let old = resigned(&vector_model());
    let new = make_model(63, |_| {});
    let ops = transfer_ops::<F>(&old, &new);
    let mut refused = 0;
    for op in 0..ops {
        let mut dev = device::<F>(&old);
        dev.flash_mut().corrupt_at(op);
        let mut now = 0;
        let outcome = Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send);
        let complete = matches!(outcome, Outcome::Complete { .. });
        if !complete {
            refused += 1;
            assert_eq!(dev.active_model_crc(), image_crc32(&old), "{name}: op {op}");
        }
        let want = if complete { &new } else { &old };
        assert_eq!(
            reboot(dev).active_model_crc(),
            image_crc32(want),
            "{name}: op {op}: {outcome:?}"
        );
    }
    eprintln!("{name}: {ops} flash operations, {refused} silently failed writes refused");
    assert!(refused > 0);
}

#[test]
fn a_write_that_reads_back_differently_is_never_acted_on() {
    silently_failed_writes::<TestFlash>("test geometry");
    silently_failed_writes::<StmFlash>("STM32 geometry");
}

#[test]
fn bit_rot_in_the_newest_slot_falls_back_to_the_other_at_boot() {
    let old = resigned(&vector_model());
    let newest = make_model(64, |_| {});
    let mut dev = boot(TestFlash::new());
    assert_eq!(dev.provision(&old), Ok(ModelSlot::A));
    assert_eq!(dev.provision(&newest), Ok(ModelSlot::B));
    let (_, mut flash, _) = dev.into_parts();
    // One bit of slot B's image (slot B starts at 8 KiB, its image 64 bytes in).
    flash.contents_mut()[8192 + 64 + 1000] ^= 0x04;
    let dev = boot(flash);
    assert_eq!(dev.active_slot(), ModelSlot::A);
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    assert!(matches!(
        dev.boot_report().b,
        myogrip_firmware::controller::SlotStatus::Invalid(
            myogrip_firmware::controller::SlotError::ImageCrc { .. }
        )
    ));
}

#[test]
fn a_flash_that_refuses_writes_aborts_the_transfer_and_the_old_model_runs_on() {
    let old = resigned(&vector_model());
    let new = make_model(65, |_| {});
    let mut dev = device::<TestFlash>(&old);
    dev.flash_mut().fail_writes(true);
    let mut now = 0;
    match Flasher::new(&new).run(&mut dev, &mut now, |_, _| Seg::Send) {
        Outcome::Aborted(a) => {
            assert_eq!(
                a.reason,
                myogrip_shared::protocol::AbortReason::FlashWriteFailed
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(dev.active_model_crc(), image_crc32(&old));
    dev.flash_mut().fail_writes(false);
    assert_eq!(reboot(dev).active_model_crc(), image_crc32(&old));
}
