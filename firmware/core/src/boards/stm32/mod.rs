//! The real board: an STM32F446RE (Cortex-M4F, 180 MHz, 512 KiB flash, 128 KiB RAM, two
//! bxCAN) on a Nucleo-F446RE, through `stm32f4xx-hal` 0.23 and `bxcan` 0.8.
//!
//! Each module implements one controller port on the hardware:
//! - [`adc`]: TIM2 → ADC1 injected group at 2667.694 Hz (the paper's 2667.683 Hz, +4.2 ppm),
//!   3 channels, interrupt → ring → [`EmgAdc`](crate::controller::ports::EmgAdc);
//! - [`can`]: bxCAN1 at 1 Mbit/s, sample point 86.7 %, `embedded_can::nb::Can` + bus-off;
//! - [`flash`]: the A/B model slots in flash sectors 6 and 7 (NorFlash), flash map there;
//! - [`clock`]: TIM5 at 1 MHz, extended to a 64-bit microsecond count;
//! - [`watchdog`]: the IWDG;
//! - [`model`]: the default model embedded at build time.
//!
//! Logs are defmt over RTT (`defmt-rtt`), read by `probe-rs run`. Nothing here has run on
//! hardware yet: see `firmware/README.md`.
pub mod adc;
pub mod can;
pub mod clock;
pub mod clocks;
pub mod flash;
pub mod model;
pub mod watchdog;

use defmt_rtt as _;
use stm32f4xx_hal::{gpio::GpioExt, pac};

/// Every port the controller needs, on this board's hardware.
pub struct Board {
    pub emg: adc::TimerAdc,
    pub can: can::JointBus,
    pub flash: flash::SlotFlash,
    pub clock: clock::MicrosClock,
    pub watchdog: watchdog::Iwdg,
    /// The last reset came from the independent watchdog (RCC_CSR.WDGRSTF, read and
    /// cleared at boot): the controller reports it on the bus.
    pub reset_by_watchdog: bool,
}

impl Board {
    /// Brings the board up: clocks, watchdog (first, so a hang during the rest resets),
    /// CAN, flash, clock, and last the EMG sampling with its interrupt unmasked.
    /// `None` if the peripherals were already taken.
    pub fn take() -> Option<Board> {
        let dp = pac::Peripherals::take()?;
        // The reset flags survive a reset until cleared: read them, then clear them so
        // the next boot reports its own cause.
        let reset_by_watchdog = dp.RCC.csr().read().wdgrstf().is_reset();
        dp.RCC.csr().modify(|_, w| w.rmvf().clear());
        let mut rcc = clocks::init(dp.RCC);
        let watchdog = watchdog::Iwdg::start(dp.IWDG, &dp.DBGMCU);

        let gpioa = dp.GPIOA.split(&mut rcc);
        let gpiob = dp.GPIOB.split(&mut rcc);

        let can = can::start(dp.CAN1, gpiob.pb9, gpiob.pb8, &mut rcc);
        let flash = flash::SlotFlash::new(dp.FLASH);
        let clock = clock::MicrosClock::start(dp.TIM5, &mut rcc);
        let emg = adc::TimerAdc::start(
            dp.ADC1,
            dp.ADC_COMMON,
            dp.TIM2,
            (
                gpioa.pa0.into_analog(),
                gpioa.pa1.into_analog(),
                gpioa.pa4.into_analog(),
            ),
            &mut rcc,
        );
        // SAFETY: the handler (`adc::on_interrupt`, from the binary's `ADC` vector) only
        // shares the ring, behind a critical section.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::ADC) };
        defmt::info!(
            "stm32f446: EMG {=u64} mHz ({=u32} ticks), CAN {=u32} bit/s sample point {=u32}‰",
            adc::ACHIEVED_RATE_MILLIHZ,
            adc::TIMER_PERIOD_TICKS,
            can::BITRATE,
            can::SAMPLE_POINT_PERMILLE
        );
        Some(Board {
            emg,
            can,
            flash,
            clock,
            watchdog,
            reset_by_watchdog,
        })
    }
}

// A product image runs only signed models: the development feature that accepts unsigned
// ones cannot be built into a release for the real board.
#[cfg(all(feature = "allow-unsigned", not(debug_assertions)))]
compile_error!(
    "`allow-unsigned` is a development feature: an STM32 release build refuses it (a product image runs only signed models)"
);
