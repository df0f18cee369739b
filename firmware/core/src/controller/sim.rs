//! Simulated ports for host tests (and usable on any target: no std, no alloc), behind the
//! Cargo feature `sim` (as embassy gates its `mock-driver`): the QEMU board, hil-sim and
//! the crate's own tests enable it; a real board's image never contains them.
//!
//! - [`SimFlash`]: NOR flash in RAM that behaves like NOR (erase to `0xFF`, programming
//!   only clears bits, a word programmed twice is counted as a violation) with a power cut
//!   injected at the N-th write or erase, which is left torn (half applied, one byte only
//!   partly programmed) after which the device is dead until [`SimFlash::reboot`]. With a
//!   [`FlashTiming`] it also counts the time its operations stall the CPU, which a test
//!   adds to its clock.
//! - [`SimBus`]: a scripted CAN bus: frames pushed into `rx` are received, frames sent land
//!   in `tx`; receive errors and bus-off can be injected; [`SimBus::deliver`] models a
//!   hardware receive FIFO of a given depth.
//! - [`SimWatchdog`], [`SimClock`], [`ScriptedAdc`].
//! - [`flasher`]: a model flasher with fault injection, for the transfer tests.

use embedded_can::ErrorKind;
use embedded_storage::nor_flash::{
    ErrorType, NorFlash, NorFlashError, NorFlashErrorKind, ReadNorFlash, check_erase, check_read,
    check_write,
};
use heapless::Deque;
use myogrip_shared::protocol::{Message, RawFrame, encode_raw};

use super::ports::{BusHealth, Clock, EmgAdc, Watchdog};

pub mod flasher;

/// Why a simulated flash operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SimFlashError {
    NotAligned,
    OutOfBounds,
    /// The power was cut (during this operation or before it).
    PowerCut,
}

impl NorFlashError for SimFlashError {
    fn kind(&self) -> NorFlashErrorKind {
        match self {
            SimFlashError::NotAligned => NorFlashErrorKind::NotAligned,
            SimFlashError::OutOfBounds => NorFlashErrorKind::OutOfBounds,
            SimFlashError::PowerCut => NorFlashErrorKind::Other,
        }
    }
}

impl From<NorFlashErrorKind> for SimFlashError {
    fn from(kind: NorFlashErrorKind) -> Self {
        match kind {
            NorFlashErrorKind::NotAligned => SimFlashError::NotAligned,
            _ => SimFlashError::OutOfBounds,
        }
    }
}

/// How long flash operations stall the CPU (on a single-bank MCU nothing else runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlashTiming {
    /// One erase unit (`ERASE_SIZE` bytes), µs.
    pub erase_unit_us: u64,
    /// One programmed byte, µs.
    pub write_byte_us: u64,
}

impl FlashTiming {
    /// Flash emulated in RAM (the QEMU board): no stall.
    pub const INSTANT: FlashTiming = FlashTiming {
        erase_unit_us: 0,
        write_byte_us: 0,
    };
    /// STM32F446 at ×32 erase / ×8 program parallelism, datasheet maximum: a 128 KiB
    /// sector erase 2 s, a byte 100 µs (the board's slot windows erase one sector each).
    pub const STM32F446_MAX: FlashTiming = FlashTiming {
        erase_unit_us: myogrip_shared::protocol::LONGEST_FLASH_STALL_MS as u64 * 1000,
        write_byte_us: 100,
    };
    /// The same, datasheet typical: 1 s per sector, 16 µs per byte.
    pub const STM32F446_TYPICAL: FlashTiming = FlashTiming {
        erase_unit_us: 1_000_000,
        write_byte_us: 16,
    };
}

/// `CAP` bytes of NOR flash with write size `WRITE` and erase size `ERASE`.
#[derive(Clone, Debug)]
pub struct SimFlash<const CAP: usize, const WRITE: usize, const ERASE: usize> {
    data: [u8; CAP],
    ops: u32,
    erases: u32,
    cut_at: Option<u32>,
    /// The write with this operation number reports success but leaves its first byte
    /// erased: a flash without program verify.
    corrupt_at: Option<u32>,
    /// Where a write torn by the power cut stops: bytes before it are programmed, the
    /// byte at it only partly (the midpoint of the write if `None`).
    tear_at_byte: Option<usize>,
    dead: bool,
    double_writes: u32,
    fail_writes: bool,
    timing: FlashTiming,
    stall: FlashStall,
}

/// CPU time flash operations took, µs: erases (flash unreadable, so no code or interrupt
/// runs from it) and programming (per byte: interrupts run between bytes, the caller
/// waits).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlashStall {
    pub erase_us: u64,
    pub write_us: u64,
}

impl<const CAP: usize, const WRITE: usize, const ERASE: usize> Default
    for SimFlash<CAP, WRITE, ERASE>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<const CAP: usize, const WRITE: usize, const ERASE: usize> SimFlash<CAP, WRITE, ERASE> {
    /// Erased flash, no power cut.
    pub const fn new() -> Self {
        SimFlash {
            data: [0xFF; CAP],
            ops: 0,
            erases: 0,
            cut_at: None,
            corrupt_at: None,
            tear_at_byte: None,
            dead: false,
            double_writes: 0,
            fail_writes: false,
            timing: FlashTiming::INSTANT,
            stall: FlashStall {
                erase_us: 0,
                write_us: 0,
            },
        }
    }

    /// The same flash with the stall times of `timing`.
    pub const fn with_timing(mut self, timing: FlashTiming) -> Self {
        self.timing = timing;
        self
    }

    /// CPU time the operations since the last call took (the caller's clock should
    /// advance by it).
    pub fn take_stall(&mut self) -> FlashStall {
        core::mem::take(&mut self.stall)
    }

    /// Erase units erased so far (including a torn one).
    pub fn erases(&self) -> u32 {
        self.erases
    }

    /// The power fails during write-or-erase number `op` (0-based, counted from now on).
    pub fn cut_power_at(&mut self, op: u32) {
        self.cut_at = Some(self.ops.saturating_add(op));
    }

    /// The power fails during write-or-erase number `op` (as [`SimFlash::cut_power_at`]),
    /// and if it is a write, after `byte` bytes of it (a torn erase still reaches half of
    /// its range).
    pub fn cut_power_at_byte(&mut self, op: u32, byte: usize) {
        self.cut_power_at(op);
        self.tear_at_byte = Some(byte);
    }

    /// Write-or-erase number `op` (0-based, from now on), if a write, reports success but
    /// leaves its first byte erased.
    pub fn corrupt_write_at(&mut self, op: u32) {
        self.corrupt_at = Some(self.ops.saturating_add(op));
    }

    /// Every later write and erase fails (without damage): a worn or locked flash.
    pub fn fail_writes(&mut self, on: bool) {
        self.fail_writes = on;
    }

    /// Writes and erases performed so far (including a torn one).
    pub fn ops(&self) -> u32 {
        self.ops
    }

    /// Whether the power has been cut.
    pub fn is_dead(&self) -> bool {
        self.dead
    }

    /// Words programmed a second time without an erase in between (must stay 0).
    pub fn double_writes(&self) -> u32 {
        self.double_writes
    }

    pub fn contents(&self) -> &[u8; CAP] {
        &self.data
    }

    pub fn contents_mut(&mut self) -> &mut [u8; CAP] {
        &mut self.data
    }

    /// The same cells after a power cycle: power back, counters reset.
    pub fn reboot(&self) -> Self {
        SimFlash {
            data: self.data,
            timing: self.timing,
            ..Self::new()
        }
    }

    /// True (and the device dies) if this operation is the one the power fails in.
    fn cut_now(&mut self) -> bool {
        let cut = self.cut_at == Some(self.ops);
        self.ops = self.ops.saturating_add(1);
        if cut {
            self.dead = true;
        }
        cut
    }
}

impl<const CAP: usize, const WRITE: usize, const ERASE: usize> ErrorType
    for SimFlash<CAP, WRITE, ERASE>
{
    type Error = SimFlashError;
}

impl<const CAP: usize, const WRITE: usize, const ERASE: usize> ReadNorFlash
    for SimFlash<CAP, WRITE, ERASE>
{
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        if self.dead {
            return Err(SimFlashError::PowerCut);
        }
        check_read(self, offset, bytes.len())?;
        let start = offset as usize;
        let src = self
            .data
            .get(start..start + bytes.len())
            .ok_or(SimFlashError::OutOfBounds)?;
        bytes.copy_from_slice(src);
        Ok(())
    }

    fn capacity(&self) -> usize {
        CAP
    }
}

impl<const CAP: usize, const WRITE: usize, const ERASE: usize> NorFlash
    for SimFlash<CAP, WRITE, ERASE>
{
    const WRITE_SIZE: usize = WRITE;
    const ERASE_SIZE: usize = ERASE;

    fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
        if self.dead || self.fail_writes {
            return Err(SimFlashError::PowerCut);
        }
        check_erase(self, from, to)?;
        let (from, to) = (from as usize, to as usize);
        let units = (to - from).div_ceil(ERASE.max(1)) as u64;
        self.erases = self.erases.saturating_add(units as u32);
        self.stall.erase_us = self
            .stall
            .erase_us
            .saturating_add(units * self.timing.erase_unit_us);
        let torn = self.cut_now();
        // A torn erase reaches only the first half of the range.
        let end = if torn { from + (to - from) / 2 } else { to };
        if let Some(cells) = self.data.get_mut(from..end) {
            cells.fill(0xFF);
        }
        if torn {
            Err(SimFlashError::PowerCut)
        } else {
            Ok(())
        }
    }

    fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
        if self.dead || self.fail_writes {
            return Err(SimFlashError::PowerCut);
        }
        check_write(self, offset, bytes.len())?;
        let start = offset as usize;
        let corrupt = self.corrupt_at == Some(self.ops);
        self.stall.write_us = self
            .stall
            .write_us
            .saturating_add(bytes.len() as u64 * self.timing.write_byte_us);
        let torn = self.cut_now();
        let Some(cells) = self.data.get_mut(start..start + bytes.len()) else {
            return Err(SimFlashError::OutOfBounds);
        };
        for (old, new) in cells.chunks(WRITE.max(1)).zip(bytes.chunks(WRITE.max(1))) {
            if old.iter().any(|&b| b != 0xFF) && new.iter().any(|&b| b != 0xFF) {
                self.double_writes = self.double_writes.saturating_add(1);
            }
        }
        // A torn write programs the first bytes fully (half, or up to the tear) and the
        // next byte partly.
        let full = match (torn, self.tear_at_byte) {
            (false, _) => bytes.len(),
            (true, Some(at)) => at.min(bytes.len()),
            (true, None) => bytes.len() / 2,
        };
        for (i, (cell, &b)) in cells.iter_mut().zip(bytes).enumerate() {
            if corrupt && i == 0 {
                continue;
            }
            if i < full {
                *cell &= b;
            } else if i == full {
                *cell &= b | 0x0F;
            }
        }
        if torn {
            Err(SimFlashError::PowerCut)
        } else {
            Ok(())
        }
    }
}

/// Frames the scripted bus holds in each direction.
pub const SIM_BUS_QUEUE: usize = 64;

/// A scripted CAN bus.
#[derive(Clone, Debug, Default)]
pub struct SimBus {
    /// Frames the controller will receive, in order.
    pub rx: Deque<RawFrame, SIM_BUS_QUEUE>,
    /// Frames the controller sent, in order (a full queue refuses with `WouldBlock`).
    pub tx: Deque<RawFrame, SIM_BUS_QUEUE>,
    /// Errors returned by `receive` before the next frame.
    pub rx_errors: Deque<ErrorKind, 8>,
    /// While set, the controller is bus-off and transmit refuses.
    pub bus_off: bool,
    /// Recoveries started by the controller.
    pub recoveries: u32,
    /// Frames [`SimBus::deliver`] overwrote in a full receive FIFO.
    pub rx_overwritten: u32,
}

impl SimBus {
    pub fn new() -> Self {
        Self::default()
    }

    /// Queues `msg` for the controller; false if the queue is full.
    pub fn push_message(&mut self, msg: &Message) -> bool {
        self.rx.push_back(encode_raw(msg)).is_ok()
    }

    /// Queues a raw frame for the controller; false if the queue is full.
    pub fn push_frame(&mut self, frame: RawFrame) -> bool {
        self.rx.push_back(frame).is_ok()
    }

    /// A frame arriving at a hardware receive FIFO of `depth` frames that the controller
    /// reads only when it polls: when full, the newest frame overwrites the last one
    /// (bxCAN with `RFLM = 0`, its reset value) and the loss is counted. False if `rx`
    /// itself is full.
    pub fn deliver(&mut self, frame: RawFrame, depth: usize) -> bool {
        if self.rx.len() >= depth.max(1) {
            self.rx_overwritten = self.rx_overwritten.saturating_add(1);
            let _ = self.rx.pop_back();
        }
        self.rx.push_back(frame).is_ok()
    }

    /// The oldest frame the controller sent.
    pub fn pop_sent(&mut self) -> Option<RawFrame> {
        self.tx.pop_front()
    }
}

impl embedded_can::nb::Can for SimBus {
    type Frame = RawFrame;
    type Error = ErrorKind;

    fn transmit(&mut self, frame: &RawFrame) -> nb::Result<Option<RawFrame>, ErrorKind> {
        if self.bus_off {
            return Err(nb::Error::WouldBlock);
        }
        self.tx
            .push_back(*frame)
            .map(|()| None)
            .map_err(|_| nb::Error::WouldBlock)
    }

    fn receive(&mut self) -> nb::Result<RawFrame, ErrorKind> {
        if let Some(e) = self.rx_errors.pop_front() {
            return Err(nb::Error::Other(e));
        }
        self.rx.pop_front().ok_or(nb::Error::WouldBlock)
    }
}

impl BusHealth for SimBus {
    fn is_bus_off(&mut self) -> bool {
        self.bus_off
    }

    fn start_recovery(&mut self) {
        self.recoveries = self.recoveries.saturating_add(1);
    }
}

/// Counts feeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SimWatchdog {
    pub feeds: u32,
}

impl Watchdog for SimWatchdog {
    fn feed(&mut self) {
        self.feeds = self.feeds.saturating_add(1);
    }
}

/// A clock the test sets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SimClock {
    pub now_us: u64,
}

impl Clock for SimClock {
    fn now_us(&mut self) -> u64 {
        self.now_us
    }
}

/// Plays recorded samples, one per `read`, then reports no new sample.
#[derive(Clone, Copy, Debug)]
pub struct ScriptedAdc<'a, const N: usize> {
    samples: &'a [[i16; N]],
    next: usize,
}

impl<'a, const N: usize> ScriptedAdc<'a, N> {
    pub fn new(samples: &'a [[i16; N]]) -> Self {
        ScriptedAdc { samples, next: 0 }
    }

    /// Samples played so far.
    pub fn played(&self) -> usize {
        self.next
    }
}

impl<const N: usize> EmgAdc for ScriptedAdc<'_, N> {
    fn channels(&self) -> usize {
        N
    }

    fn read(&mut self, out: &mut [i16]) -> bool {
        let Some(sample) = self.samples.get(self.next) else {
            return false;
        };
        self.next += 1;
        for (dst, src) in out.iter_mut().zip(sample) {
            *dst = *src;
        }
        true
    }
}
