//! The firmware image for the QEMU board: the controller's main loop as a real board runs
//! it, on the board's ports — SysTick time (deterministic under `-icount`), the vectors'
//! EMG played at 2667.683 Hz from the image, a scripted hand on the in-memory CAN bus, a
//! RAM NOR flash provisioned with the model embedded at build time. After the last EMG
//! sample it reports what it did as checks (`cargo xtask fw test` counts them).
#![no_std]
#![no_main]

use myogrip_firmware::boards::qemu::adc::VectorAdc;
use myogrip_firmware::boards::qemu::clock::SysTickClock;
use myogrip_firmware::boards::qemu::hand::ScriptedHand;
use myogrip_firmware::boards::qemu::{self, QemuFlash, boot, harness, sample_time_us};
use myogrip_firmware::controller::ports::{Clock, EmgAdc};
use myogrip_shared::protocol::{Message, ModelSlot, NodeState, decode};

/// The default model, embedded at build time (the vectors' model).
const DEFAULT_MODEL: &[u8] = include_bytes!("../../../../shared/vectors/model.myogrip");
/// Samples of the EMG the ADC plays ([`qemu::EMG_VECTOR`], 3 channels, 1.5 s).
const SAMPLES: u32 = 4_002;
/// Ticks of 10 ms in 4002 samples at 2667.683 Hz.
const TICKS: u32 = 150;

#[cortex_m_rt::entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        qemu::exit(qemu::EXIT_PANIC)
    };
    let mut clock = SysTickClock::start(cp.SYST);
    let mut dev = boot(QemuFlash::new(), clock.now_us());
    defmt::info!("boot: {}", dev.boot_report());
    if dev.active_slot() == ModelSlot::None {
        match dev.provision(DEFAULT_MODEL) {
            Ok(slot) => defmt::info!("provisioned the embedded model into slot {}", slot),
            Err(abort) => defmt::error!("the embedded model was refused: {}", abort),
        }
    }
    let mut adc = VectorAdc::new(qemu::EMG_VECTOR.rows(), 3);
    let mut hand = ScriptedHand::default();
    let mut sample = [0i16; 3];
    let start = clock.now_us();
    let (mut samples, mut ticks, mut target_frames, mut fault_frames) = (0u32, 0u32, 0u32, 0u32);
    let mut late_max_us = 0u64;
    let mut next_due = start + sample_time_us(1);
    loop {
        let now = clock.now_us();
        if now >= next_due {
            // The ADC interrupt: one conversion of every channel.
            if !adc.read(&mut sample) {
                break;
            }
            samples += 1;
            late_max_us = late_max_us.max(now - next_due);
            if dev.on_sample(&sample, now) {
                ticks += 1;
                hand.cycle(&mut dev, 0);
            }
            next_due = start + sample_time_us(u64::from(samples) + 1);
        }
        hand.heartbeat(&mut dev, now);
        dev.poll(now);
        while let Some(frame) = dev.bus_mut().pop_sent() {
            match decode(&frame) {
                Ok(Message::JointTargets(_)) => target_frames += 1,
                Ok(Message::ControllerFault(f)) => {
                    fault_frames += 1;
                    defmt::info!("fault frame at {=u64} us: {}", now - start, f);
                }
                _ => {}
            }
        }
    }
    let elapsed = clock.now_us() - start;
    defmt::info!(
        "{=u32} samples, {=u32} ticks, {=u32} target frames, {=u32} fault frames in {=u64} us; \
         latest sample {=u64} us late",
        samples,
        ticks,
        target_frames,
        fault_frames,
        elapsed,
        late_max_us
    );
    defmt::info!(
        "state {}, faults {}, counters {}",
        dev.state(),
        dev.faults(),
        dev.counters()
    );
    harness::report(
        "image",
        &[
            (
                "image_runs_the_embedded_model",
                dev.active_slot() != ModelSlot::None,
            ),
            (
                "image_plays_every_emg_sample",
                samples == SAMPLES && adc.error().is_none(),
            ),
            // A sample served more than one sample period late would be an ADC overrun.
            (
                "image_keeps_up_with_the_adc",
                late_max_us < sample_time_us(1),
            ),
            ("image_ticks_on_the_model_schedule", ticks == TICKS),
            (
                "image_sends_four_target_frames_per_tick",
                target_frames == 4 * TICKS,
            ),
            ("image_hand_frames_all_delivered", hand.dropped == 0),
            (
                "image_ends_operational",
                dev.state() == NodeState::Operational,
            ),
        ],
    )
}
