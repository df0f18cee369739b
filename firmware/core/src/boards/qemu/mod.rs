//! The QEMU `mps2-an386` board (Cortex-M4F) that the on-target tests run on.
//!
//! QEMU emulates no CAN controller and no EMG front end, so the ports are played from
//! memory: EMG from an in-image vector ([`adc::VectorAdc`]), CAN through the controller's
//! scripted bus ([`SimBus`]), model storage in RAM ([`QemuFlash`], NOR rules and an
//! injectable power cut), time from SysTick ([`clock::SysTickClock`], instruction
//! accurate under `-icount`). The simulated ports are the controller's own
//! (`controller::sim`), so host tests and on-target tests drive the same parts. Logs are defmt over semihosting, decoded on the host by
//! `defmt-print`; results leave as semihosting exit codes ([`exit`]). A HardFault or a
//! panic (a failed assertion of an on-target test, core's or defmt's) exits with a failure
//! code, so a crash never hangs the runner.
pub mod adc;
pub mod clock;
pub mod csv;
pub mod hand;
pub mod image;
pub mod stack;

use defmt_semihosting as _;

use crate::controller::sim::{SimBus, SimFlash, SimWatchdog};
use crate::controller::{Controller, DeviceConfig};

/// The model flash: 16 KiB (two 8 KiB A/B slots), 4-byte words, 1 KiB pages.
pub type QemuFlash = SimFlash<16384, 4, 1024>;
/// The controller as this board runs it.
pub type QemuController = Controller<SimBus, QemuFlash, SimWatchdog>;
/// The board's front end: the paper's 3 channels at 2667.683 Hz.
pub const DEVICE: DeviceConfig = DeviceConfig::PAPER;

/// Boots the controller on `flash` at time `now_us`.
pub fn boot(flash: QemuFlash, now_us: u64) -> QemuController {
    boot_with(flash, DEVICE, now_us)
}

/// [`boot`] with another device configuration (replay tests switch the rate limit off).
pub fn boot_with(flash: QemuFlash, config: DeviceConfig, now_us: u64) -> QemuController {
    Controller::new(SimBus::new(), flash, SimWatchdog::default(), config, now_us)
}

// EMG_COLUMNS, EMG_ROWS: the shape of the vector (build.rs, `emg_vector`).
include!(concat!(env!("OUT_DIR"), "/emg_vector.rs"));

/// The vectors' EMG (`shared/vectors/emg.csv`, as `i16` LE counts row after row, converted
/// by build.rs), which the image and the benchmark play: test input of this board, not
/// firmware, so it lives in `.test_data` (memory/qemu.x), which the flash budget of
/// `fw bench` leaves out.
#[unsafe(link_section = ".test_data")]
pub static EMG_VECTOR: EmgVector<{ EMG_ROWS * EMG_COLUMNS * 2 }> = EmgVector {
    columns: EMG_COLUMNS,
    counts: *include_bytes!(concat!(env!("OUT_DIR"), "/emg.i16")),
};

// TEST_MODEL_LENS, TEST_MODEL_SLOT (build.rs, `test_models`).
include!(concat!(env!("OUT_DIR"), "/test_models.rs"));

/// The on-target tests' models, signed with the test key at build time (an image cannot
/// sign): test input, in `.test_data` like the EMG.
#[unsafe(link_section = ".test_data")]
static TEST_MODELS: [u8; TEST_MODEL_SLOT * TEST_MODEL_LENS.len()] =
    *include_bytes!(concat!(env!("OUT_DIR"), "/test_models.bin"));

/// The signed test model of `seed` (1..=11; seed 6 is in the paper's time base), with
/// counter 100 + seed.
pub fn test_model(seed: usize) -> Option<&'static [u8]> {
    let len = *TEST_MODEL_LENS.get(seed.checked_sub(1)?)?;
    let at = (seed - 1) * TEST_MODEL_SLOT;
    TEST_MODELS.get(at..at + len)
}

/// An EMG recording in the image: ADC counts as `i16` LE, `columns` per row (sample).
pub struct EmgVector<const BYTES: usize> {
    pub columns: usize,
    pub counts: [u8; BYTES],
}

impl<const BYTES: usize> EmgVector<BYTES> {
    /// The rows, each `columns` counts of 2 bytes.
    pub fn rows(&'static self) -> EmgRows {
        EmgRows {
            columns: self.columns,
            counts: &self.counts,
        }
    }
}

/// The rows of an [`EmgVector`], without its length in the type.
#[derive(Clone, Copy)]
pub struct EmgRows {
    pub columns: usize,
    pub counts: &'static [u8],
}

/// Time of 1-based sample `n` at the board's ADC rate, µs (shared's formula).
pub fn sample_time_us(n: u64) -> u64 {
    myogrip_shared::emg::sample_time_us(DEVICE.rate, n)
}

/// Exit code of a HardFault (the runner reports it as a crash, not as a test count).
pub const EXIT_HARD_FAULT: i32 = 0x7F;
/// Exit code of a panic.
pub const EXIT_PANIC: i32 = 0x7E;

/// Ends the QEMU run with `code` (`SYS_EXIT_EXTENDED`: QEMU exits with exactly it).
pub fn exit(code: i32) -> ! {
    semihosting::process::exit(code)
}

#[cortex_m_rt::exception]
unsafe fn HardFault(frame: &cortex_m_rt::ExceptionFrame) -> ! {
    defmt::error!(
        "HardFault at pc {=u32:#x} (lr {=u32:#x})",
        frame.pc(),
        frame.lr()
    );
    exit(EXIT_HARD_FAULT)
}

/// `defmt::panic!` and defmt's failed assertions have logged their message already: exit
/// (defmt's default would call `core::panic!` and print a place inside defmt).
#[defmt::panic_handler]
fn defmt_panic() -> ! {
    exit(EXIT_PANIC)
}

/// Prints the panic's place and, when it is a plain string, its message: formatting the
/// message (`Display2Format`) links `core::fmt`: its symbols in the `qemu` image measured
/// 2954 B with it, 690 B without.
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let message = info.message().as_str().unwrap_or("(formatted message)");
    match info.location() {
        Some(at) => defmt::error!(
            "panic: {=str} at {=str}:{=u32}",
            message,
            at.file(),
            at.line()
        ),
        None => defmt::error!("panic: {=str}", message),
    }
    exit(EXIT_PANIC)
}
