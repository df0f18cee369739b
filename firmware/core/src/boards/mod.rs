//! Board support (MCU builds only): thin glue from each MCU's peripherals to the
//! controller's traits, one module per board, selected by its Cargo feature. The images
//! are the binaries of the firmware workspace's `images` package (firmware/images).
//!
//! - [`qemu`] (`board-qemu`): QEMU `mps2-an386`, for the on-target tests and the benchmark;
//! - [`stm32`] (`board-stm32`): the real board, STM32F446RE.
#[cfg(feature = "board-qemu")]
pub mod qemu;
#[cfg(feature = "board-stm32")]
pub mod stm32;
