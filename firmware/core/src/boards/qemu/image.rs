//! The firmware image's main loop on this board, as a real board runs it: SysTick time
//! (deterministic under `-icount`), the vectors' EMG played at 2667.683 Hz from the image,
//! a scripted hand on the in-memory CAN bus, a RAM NOR flash provisioned with the model
//! embedded at build time. It runs until the last EMG sample and returns what it did: the
//! image (`src/bin/qemu.rs`) logs that, the on-target test `tests/image.rs` checks it.
use cortex_m::peripheral::SYST;
use myogrip_shared::protocol::{Message, ModelSlot, decode};

use super::adc::{AdcError, VectorAdc};
use super::clock::SysTickClock;
use super::hand::ScriptedHand;
use super::{EMG_VECTOR, QemuController, QemuFlash, boot, sample_time_us};
use crate::controller::ports::{Clock, EmgAdc};

/// The default model, embedded at build time (the vectors' model).
pub const DEFAULT_MODEL: &[u8] = include_bytes!("../../../../../shared/vectors/model.myogrip");
/// Samples of the EMG the ADC plays ([`EMG_VECTOR`], 3 channels, 1.5 s).
pub const SAMPLES: u32 = 4_002;
/// Ticks of 10 ms in 4002 samples at 2667.683 Hz.
pub const TICKS: u32 = 150;

/// What one run of the image did.
pub struct ImageRun {
    pub dev: QemuController,
    pub hand: ScriptedHand,
    pub adc_error: Option<AdcError>,
    pub samples: u32,
    pub ticks: u32,
    pub target_frames: u32,
    pub fault_frames: u32,
    /// The latest an ADC sample was served after it was due, µs.
    pub late_max_us: u64,
    pub elapsed_us: u64,
}

/// Boots the controller, provisions [`DEFAULT_MODEL`] if no slot holds a model, and runs
/// the main loop until the ADC has played every sample.
///
/// `#[inline]`: compiled into the image (or test) that calls it, not into this crate,
/// whose own optimisation would otherwise see one more caller of the controller and
/// inline it differently into the benchmark (`fw bench` counted 8 more instructions per
/// sample).
#[inline]
pub fn run(syst: SYST) -> ImageRun {
    let mut clock = SysTickClock::start(syst);
    let mut dev = boot(QemuFlash::new(), clock.now_us());
    defmt::info!("boot: {}", dev.boot_report());
    if dev.active_slot() == ModelSlot::None {
        match dev.provision(DEFAULT_MODEL) {
            Ok(slot) => defmt::info!("provisioned the embedded model into slot {}", slot),
            Err(abort) => defmt::error!("the embedded model was refused: {}", abort),
        }
    }
    let mut adc = VectorAdc::new(EMG_VECTOR.rows(), 3);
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
    let elapsed_us = clock.now_us() - start;
    defmt::info!(
        "{=u32} samples, {=u32} ticks, {=u32} target frames, {=u32} fault frames in {=u64} us; \
         latest sample {=u64} us late",
        samples,
        ticks,
        target_frames,
        fault_frames,
        elapsed_us,
        late_max_us
    );
    defmt::info!(
        "state {}, faults {}, counters {}",
        dev.state(),
        dev.faults(),
        dev.counters()
    );
    ImageRun {
        dev,
        hand,
        adc_error: adc.error(),
        samples,
        ticks,
        target_frames,
        fault_frames,
        late_max_us,
        elapsed_us,
    }
}
