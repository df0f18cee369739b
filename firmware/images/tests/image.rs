//! On-target test: the firmware image's main loop ([`image::run`], what `src/bin/qemu.rs`
//! runs) over the vectors' 1.5 s of EMG in real time under `-icount` — `#[init]` runs it
//! once, each test checks one thing it did.
#![no_std]
#![no_main]

use myogrip_firmware::boards::qemu::image::{self, ImageRun, SAMPLES, TICKS};

#[defmt_test::tests]
mod tests {
    use super::*;
    use myogrip_firmware::boards::qemu::sample_time_us;
    use myogrip_shared::protocol::{ModelSlot, NodeState};

    #[init]
    fn init() -> ImageRun {
        let cp = defmt::unwrap!(cortex_m::Peripherals::take());
        image::run(cp.SYST)
    }

    #[test]
    fn image_runs_the_embedded_model(run: &mut ImageRun) {
        defmt::assert_ne!(run.dev.active_slot(), ModelSlot::None);
    }

    #[test]
    fn image_plays_every_emg_sample(run: &mut ImageRun) {
        defmt::assert_eq!(run.samples, SAMPLES);
        defmt::assert_eq!(run.adc_error, None);
    }

    /// A sample served more than one sample period late would be an ADC overrun.
    #[test]
    fn image_keeps_up_with_the_adc(run: &mut ImageRun) {
        defmt::assert!(
            run.late_max_us < sample_time_us(1),
            "a sample was served {=u64} us late",
            run.late_max_us
        );
    }

    #[test]
    fn image_ticks_on_the_model_schedule(run: &mut ImageRun) {
        defmt::assert_eq!(run.ticks, TICKS);
    }

    #[test]
    fn image_sends_four_target_frames_per_tick(run: &mut ImageRun) {
        defmt::assert_eq!(run.target_frames, 4 * TICKS);
    }

    #[test]
    fn image_hand_frames_all_delivered(run: &mut ImageRun) {
        defmt::assert_eq!(run.hand.dropped, 0);
    }

    #[test]
    fn image_ends_operational(run: &mut ImageRun) {
        defmt::assert_eq!(run.dev.state(), NodeState::Operational);
    }
}
