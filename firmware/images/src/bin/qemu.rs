//! The firmware image for the QEMU board: the controller's main loop as a real board runs
//! it, on the board's ports ([`image::run`]), over the vectors' 1.5 s of EMG; then it logs
//! what it did and exits. `cargo xtask fw bench` measures this image's flash and RAM; the
//! on-target test `tests/image.rs` runs the same loop and checks it.
#![no_std]
#![no_main]

use myogrip_firmware::boards::qemu::{self, image};

#[cortex_m_rt::entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        qemu::exit(qemu::EXIT_PANIC)
    };
    image::run(cp.SYST);
    qemu::exit(0)
}
