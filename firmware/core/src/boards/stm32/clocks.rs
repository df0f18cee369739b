//! The clock tree every other timing on this board is derived from.
//!
//! Nucleo-F446RE: HSE = the ST-LINK's 8 MHz MCO in bypass mode (a crystal-grade clock,
//! which CAN at 1 Mbit/s needs: ±0.5 % at most, the HSI is ±1 %). PLL → SYSCLK 180 MHz
//! (the F446's maximum; the HAL switches on the regulator over-drive for it), APB1 45 MHz
//! (its maximum), APB2 90 MHz (its maximum). APB1's prescaler is not 1, so the APB1 timers
//! (TIM2, TIM5) run at 2 × 45 = 90 MHz.
use stm32f4xx_hal::{
    pac,
    prelude::*,
    rcc::{Config, Rcc},
};

/// The external clock (ST-LINK MCO on the Nucleo; a crystal on a custom board).
pub const HSE_HZ: u32 = 8_000_000;
pub const SYSCLK_HZ: u32 = 180_000_000;
/// APB1: bxCAN1 and the timer/ADC trigger's bus.
pub const PCLK1_HZ: u32 = 45_000_000;
/// APB2: ADC1's bus.
pub const PCLK2_HZ: u32 = 90_000_000;
/// TIM2/TIM5 kernel clock: 2 × PCLK1 because APB1 is divided (RM0390 §6.2).
pub const TIMCLK1_HZ: u32 = 2 * PCLK1_HZ;

/// Starts the clock tree. Halts (panics, visible on the probe) if the HAL's PLL search did
/// not land on exactly these frequencies: every rate derived below assumes them.
pub fn init(rcc: pac::RCC) -> Rcc {
    let rcc = rcc.freeze(
        Config::hse(HSE_HZ.Hz())
            .bypass_hse_oscillator()
            .sysclk(SYSCLK_HZ.Hz())
            .pclk1(PCLK1_HZ.Hz())
            .pclk2(PCLK2_HZ.Hz()),
    );
    let c = &rcc.clocks;
    defmt::assert_eq!(c.sysclk().raw(), SYSCLK_HZ, "SYSCLK");
    defmt::assert_eq!(c.pclk1().raw(), PCLK1_HZ, "PCLK1");
    defmt::assert_eq!(c.pclk2().raw(), PCLK2_HZ, "PCLK2");
    defmt::assert_eq!(c.timclk1().raw(), TIMCLK1_HZ, "APB1 timer clock");
    rcc
}
