//! The firmware image for the real board (STM32F446RE, `boards::stm32`): the controller on
//! the board's ports. `cargo xtask fw build --board stm32`; flashing: firmware/README.md.
//!
//! Work split: the `ADC` interrupt only moves each sample into a ring
//! (`adc::on_interrupt`); the main loop takes one sample at a time into the controller's
//! sample path (features, tick schedule, network tick, target frames) and polls it after
//! every sample (CAN receive and transmit, heartbeat and fault timers, watchdog). The loop
//! does not sleep: CAN reception is polled, and bxCAN's receive FIFO holds only three
//! frames (≈ 0.3 ms at 1 Mbit/s), so it must come round far more often than the 375 µs
//! between samples.
#![no_std]
#![no_main]

use myogrip_firmware::boards::stm32::{Board, adc, model};
use myogrip_firmware::controller::{Clock, Controller, DeviceConfig, EmgAdc};
use myogrip_shared::protocol::{ModelSlot, NodeState};
use panic_probe as _;
use stm32f4xx_hal::pac::interrupt;

/// This board's front end: 3 channels at the rate TIM2 actually produces.
const DEVICE: DeviceConfig = DeviceConfig {
    adc_channels: adc::CHANNELS as u8,
    rate: adc::ACHIEVED_RATE,
    ..DeviceConfig::PAPER
};

#[cortex_m_rt::entry]
fn main() -> ! {
    let Some(board) = Board::take() else {
        // `entry` runs once, so the peripherals are always there.
        defmt::panic!("peripherals already taken");
    };
    let Board {
        mut emg,
        can,
        flash,
        mut clock,
        watchdog,
        reset_by_watchdog,
    } = board;

    let mut controller = Controller::new(can, flash, watchdog, DEVICE, clock.now_us());
    if reset_by_watchdog {
        defmt::warn!("the last reset came from the watchdog");
        controller.report_watchdog_reset();
    }
    defmt::info!("boot: {}", controller.boot_report());
    if controller.active_slot() == ModelSlot::None {
        // A fresh board (or both slots damaged): install the built-in model.
        match controller.provision(model::DEFAULT_MODEL) {
            Ok(slot) => defmt::info!("default model installed in slot {}", slot),
            Err(abort) => defmt::error!("default model refused: {}", abort),
        }
    }

    let mut sample = [0i16; adc::CHANNELS];
    let mut state = NodeState::Booting;
    let mut adc_overruns = 0u32;
    loop {
        if emg.read(&mut sample) {
            controller.on_sample(&sample, clock.now_us());
        }
        controller.poll(clock.now_us());

        let now_state = controller.state();
        if now_state != state {
            state = now_state;
            defmt::info!("state {} faults {}", state, controller.faults());
        }
        let overruns = adc::overruns();
        if overruns != adc_overruns {
            adc_overruns = overruns;
            defmt::warn!("EMG samples dropped: {=u32} since boot", overruns);
        }
    }
}

#[interrupt]
fn ADC() {
    adc::on_interrupt();
}
