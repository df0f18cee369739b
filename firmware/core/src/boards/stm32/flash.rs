//! Model storage ([`ModelFlash`]): the two A/B slots in the STM32F446's internal flash.
//!
//! # Flash map (STM32F446RE, 512 KiB, one bank)
//!
//! | sector | address       | size      | use                                        |
//! | ------ | ------------- | --------- | ------------------------------------------ |
//! | 0–5    | `0x0800_0000` | 4 × 16 K + 64 K + 128 K = 256 KiB | firmware image region (`memory/stm32.x` FLASH) |
//! | 6      | `0x0804_0000` | 128 K     | slot A (first [`SLOT_BYTES`] used)          |
//! | 7      | `0x0806_0000` | 128 K     | slot B (first [`SLOT_BYTES`] used)          |
//!
//! The controller sees one region of 2 × [`SLOT_BYTES`]: slot A's window at offset 0,
//! slot B's at [`SLOT_BYTES`] (its `slots::Geometry` halves the region). The erase unit is
//! a whole window ([`SLOT_BYTES`]), which erases that slot's physical sector. Offsets
//! outside the two windows do not exist, so no call can erase or write the firmware.
//!
//! Why these sectors: the image must start at `0x0800_0000` (the boot vector) in one
//! contiguous region, and the linker must refuse any image that would reach a slot
//! (erasing a slot would then erase code). Slots in the last two sectors leave the image
//! region its largest size, 256 KiB: every release build links (≈ 56 KB size-optimised,
//! ≈ 94 KB at opt-level 3); an unoptimised debug build (≈ 264 KB) does not. The product
//! budget of 64 KiB (sectors 0–3) is met by the size-optimised release build
//! (firmware/README.md) and measured, not imposed by the linker. A slot needs 64 + 12 336
//! bytes (the slot header, `slots::IMAGE_OFFSET`, plus
//! `MAX_MODEL_BYTES`); 16 KiB holds that with room to spare.
//!
//! # Timing: a sector erase stalls the CPU
//!
//! The F446 has one flash bank, so code and vectors cannot be fetched while it erases: the
//! whole MCU, interrupts included, waits. Datasheet maximum for a 128 KiB sector at ×32
//! parallelism (which needs VDD ≥ 2.7 V, as on a Nucleo at 3.3 V): 2 s, typically 1 s
//! ([`LONGEST_STALL_MS`]). EMG samples and CAN frames of that time are lost (the ring and
//! the 3-frame FIFO overflow), and the heartbeat pauses; the controller erases at most
//! one sector per poll, after it told the flasher to wait, and only when a transfer
//! begins on a slot that is not blank. The watchdog's timeout is set above the stall. Programming stalls only per byte (×8, ≈ 16 µs each).
use embedded_storage::nor_flash::{
    ErrorType, NorFlash, NorFlashError, NorFlashErrorKind, ReadNorFlash, check_erase, check_read,
    check_write,
};
use myogrip_shared::model::MAX_MODEL_BYTES;
use stm32f4xx_hal::pac::{self, flash::cr::PSIZE};

use crate::controller::slots::IMAGE_OFFSET;

/// Bytes of each slot window the controller sees.
pub const SLOT_BYTES: u32 = 16 * 1024;
/// Longest CPU stall of an erase (a 128 KiB sector, datasheet maximum at ×32): the
/// protocol's worst case, which flashers wait for.
pub const LONGEST_STALL_MS: u32 = myogrip_shared::protocol::LONGEST_FLASH_STALL_MS as u32;
/// First byte after the firmware image region of `memory/stm32.x`.
pub const FIRMWARE_END: u32 = 0x0804_0000;

/// A physical flash sector.
#[derive(Clone, Copy)]
struct Sector {
    number: u8,
    address: u32,
    size: u32,
}

/// Slot A, slot B.
const SLOTS: [Sector; 2] = [
    Sector {
        number: 6,
        address: 0x0804_0000,
        size: 128 * 1024,
    },
    Sector {
        number: 7,
        address: 0x0806_0000,
        size: 128 * 1024,
    },
];

const _: () = assert!(SLOT_BYTES as usize >= IMAGE_OFFSET as usize + MAX_MODEL_BYTES);
const _: () = assert!(SLOT_BYTES <= SLOTS[0].size && SLOT_BYTES <= SLOTS[1].size);
const _: () = assert!(SLOTS[0].address >= FIRMWARE_END && SLOTS[1].address >= FIRMWARE_END);

const UNLOCK_KEY1: u32 = 0x4567_0123;
const UNLOCK_KEY2: u32 = 0xCDEF_89AB;

/// Why a flash operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub enum FlashError {
    /// Offset or length outside the two slot windows.
    OutOfBounds,
    /// Erase bounds not on a slot window boundary.
    NotAligned,
    /// The unlock sequence did not unlock the flash controller.
    Locked,
    /// FLASH_SR reported an error: PGSERR, PGPERR, PGAERR, WRPERR or OPERR (its bits).
    Hardware { status: u32 },
    /// A programmed byte did not read back.
    Verify { address: u32 },
}

impl NorFlashError for FlashError {
    fn kind(&self) -> NorFlashErrorKind {
        match self {
            FlashError::OutOfBounds => NorFlashErrorKind::OutOfBounds,
            FlashError::NotAligned => NorFlashErrorKind::NotAligned,
            _ => NorFlashErrorKind::Other,
        }
    }
}

/// FLASH_SR error bits: PGSERR 7, PGPERR 6, PGAERR 5, WRPERR 4, OPERR 1.
const SR_ERRORS: u32 = 0b1111_0010;

/// The two slots of the internal flash.
pub struct SlotFlash {
    flash: pac::FLASH,
}

impl SlotFlash {
    pub fn new(flash: pac::FLASH) -> SlotFlash {
        SlotFlash { flash }
    }

    fn wait_idle(&self) {
        // BSY clears when the operation ends; the hardware bounds its duration.
        while self.flash.sr().read().bsy().bit_is_set() {}
    }

    fn status_errors(&self) -> Result<(), FlashError> {
        let status = self.flash.sr().read().bits() & SR_ERRORS;
        if status == 0 {
            Ok(())
        } else {
            Err(FlashError::Hardware { status })
        }
    }

    /// Unlocks, runs `op`, locks again whatever `op` returned.
    fn unlocked<T>(
        &mut self,
        op: impl FnOnce(&mut Self) -> Result<T, FlashError>,
    ) -> Result<T, FlashError> {
        self.wait_idle();
        // Clear stale error flags (rc_w1) so they are not taken for this operation's.
        // SAFETY: writing 1s to the error and EOP flags only clears them.
        self.flash.sr().write(|w| unsafe { w.bits(SR_ERRORS | 1) });
        if self.flash.cr().read().lock().bit_is_set() {
            // SAFETY: the documented key sequence (RM0390 §3.7.2).
            self.flash
                .keyr()
                .write(|w| unsafe { w.key().bits(UNLOCK_KEY1) });
            self.flash
                .keyr()
                .write(|w| unsafe { w.key().bits(UNLOCK_KEY2) });
        }
        let result = if self.flash.cr().read().lock().bit_is_set() {
            Err(FlashError::Locked)
        } else {
            op(self)
        };
        self.flash.cr().modify(|_, w| {
            w.pg().clear_bit();
            w.ser().clear_bit();
            w.lock().set_bit()
        });
        result
    }

    fn erase_sector(&mut self, sector: Sector) -> Result<(), FlashError> {
        self.unlocked(|f| {
            // SAFETY: SNB takes a sector number; 6 and 7 exist on the 512 KiB F446RE.
            f.flash.cr().modify(|_, w| unsafe {
                w.psize().variant(PSIZE::Psize32);
                w.pg().clear_bit();
                w.ser().set_bit();
                w.snb().bits(sector.number)
            });
            f.flash.cr().modify(|_, w| w.strt().set_bit());
            f.wait_idle();
            f.status_errors()
        })?;
        self.flush_data_cache();
        Ok(())
    }

    /// The ART data cache may still hold words of an erased or just programmed sector
    /// (RM0390 §3.5.2; ST's own driver flushes it after an erase).
    fn flush_data_cache(&mut self) {
        let acr = self.flash.acr();
        if acr.read().dcen().bit_is_set() {
            acr.modify(|_, w| w.dcen().clear_bit());
            acr.modify(|_, w| w.dcrst().set_bit());
            acr.modify(|_, w| w.dcrst().clear_bit());
            acr.modify(|_, w| w.dcen().set_bit());
        }
    }

    fn program(&mut self, address: u32, bytes: &[u8]) -> Result<(), FlashError> {
        self.unlocked(|f| {
            f.flash.cr().modify(|_, w| {
                w.psize().variant(PSIZE::Psize8);
                w.ser().clear_bit();
                w.pg().set_bit()
            });
            for (address, &byte) in (address..).zip(bytes) {
                // SAFETY: `address` lies in a slot window (checked by the caller), which is
                // flash memory; with PG set a byte store programs it.
                unsafe { core::ptr::write_volatile(address as *mut u8, byte) };
                cortex_m::asm::dsb();
                f.wait_idle();
                f.status_errors()?;
            }
            Ok(())
        })?;
        // Read back through a clean cache: the bytes must now be what was asked for.
        self.flush_data_cache();
        for (address, &byte) in (address..).zip(bytes) {
            // SAFETY: as above, a read of mapped flash.
            if unsafe { core::ptr::read_volatile(address as *const u8) } != byte {
                return Err(FlashError::Verify { address });
            }
        }
        Ok(())
    }

    /// Splits a window range into (physical address, sub-range of `0..len`) per slot.
    fn chunks(offset: u32, len: usize) -> impl Iterator<Item = (u32, core::ops::Range<usize>)> {
        let mut done = 0usize;
        core::iter::from_fn(move || {
            if done >= len {
                return None;
            }
            // Callers have checked offset + len ≤ capacity (2 · SLOT_BYTES), so no overflow.
            let at = offset + done as u32;
            let slot = SLOTS.get((at / SLOT_BYTES) as usize)?;
            let within = at % SLOT_BYTES;
            let n = ((SLOT_BYTES - within) as usize).min(len - done);
            let range = done..done + n;
            done += n;
            Some((slot.address + within, range))
        })
    }
}

impl ErrorType for SlotFlash {
    type Error = FlashError;
}

impl ReadNorFlash for SlotFlash {
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), FlashError> {
        check_read(self, offset, bytes.len()).map_err(|_| FlashError::OutOfBounds)?;
        for (address, range) in Self::chunks(offset, bytes.len()) {
            let Some(dst) = bytes.get_mut(range) else {
                return Err(FlashError::OutOfBounds);
            };
            for (address, d) in (address..).zip(dst) {
                // SAFETY: inside a slot window of mapped flash.
                *d = unsafe { core::ptr::read_volatile(address as *const u8) };
            }
        }
        Ok(())
    }

    fn capacity(&self) -> usize {
        2 * SLOT_BYTES as usize
    }
}

impl NorFlash for SlotFlash {
    const WRITE_SIZE: usize = 1;
    const ERASE_SIZE: usize = SLOT_BYTES as usize;

    fn erase(&mut self, from: u32, to: u32) -> Result<(), FlashError> {
        check_erase(self, from, to).map_err(|e| match e {
            NorFlashErrorKind::NotAligned => FlashError::NotAligned,
            _ => FlashError::OutOfBounds,
        })?;
        for slot in (from / SLOT_BYTES)..(to / SLOT_BYTES) {
            let sector = *SLOTS.get(slot as usize).ok_or(FlashError::OutOfBounds)?;
            self.erase_sector(sector)?;
        }
        Ok(())
    }

    fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), FlashError> {
        check_write(self, offset, bytes.len()).map_err(|_| FlashError::OutOfBounds)?;
        for (address, range) in Self::chunks(offset, bytes.len()) {
            let src = bytes.get(range).ok_or(FlashError::OutOfBounds)?;
            self.program(address, src)?;
        }
        Ok(())
    }
}
