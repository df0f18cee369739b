//! The A/B model store in NOR flash: two slots, each a header, a commit mark, an image and
//! a trailer of two marks for the trial boot.
//!
//! # Slot format
//!
//! The flash region given to the controller is split in two halves (each rounded down to
//! the erase size): slot A at 0, slot B at `slot_size`. Within a slot:
//!
//! | bytes       | content                                                       |
//! | ----------- | ------------------------------------------------------------- |
//! | `[0..4]`    | magic `b"MGS2"` (slot format 2)                               |
//! | `[4..8]`    | sequence number `u32` LE: +1 per update (wrapping), the newest valid wins ([`seq_newer`]) |
//! | `[8..12]`   | image length `u32` LE                                         |
//! | `[12..16]`  | image CRC-32C (`protocol::IMAGE_CRC`) `u32` LE                |
//! | `[16..20]`  | CRC-32C of bytes `[0..16]`                                    |
//! | `[20..32]`  | erased (`0xFF`)                                               |
//! | `[32..36]`  | commit mark `b"COMT"`, written last                           |
//! | `[36..64]`  | erased                                                        |
//! | `[64..64+n]`| the model image (a model file)                                |
//! | `[t..t+4]`  | trial mark `b"TRYD"`: the image has started to run ([`trailer_offset`] `t`: the image rounded up to 32 bytes) |
//! | `[t+32..t+36]` | confirm mark `b"CONF"`: it ran healthily on trial     |
//!
//! Write order of an update: erase the slot's first `t + 64` bytes (rounded up to erase
//! units) → image → header (one 32-byte write) → commit block (one 32-byte write); later,
//! when the image first runs, the trial block, and once it has run healthily, the confirm
//! block (MCUboot's test-then-confirm). NOR bits only go 1 → 0 and every word is written
//! exactly once after the erase. A power cut at
//! any point before the commit block is complete leaves no commit mark (a torn write of
//! it leaves some bytes `0xFF`; the mark has none), so the slot is not valid and the other
//! slot, never touched, still is. A slot is valid only with magic, header CRC, commit
//! mark, image CRC, a model that decodes and a device that can run it; the valid slot with
//! the newest sequence number ([`seq_newer`]) is the active one at boot, unless it was
//! tried and never confirmed: a reset or a fault ended its trial, and the other slot runs.
//! Any byte of a trial mark counts (a torn one was tried); only a whole confirm mark
//! confirms.
//!
//! Requirements on the flash (checked at compile time): `WRITE_SIZE` and `READ_SIZE`
//! divide 32 (the block size above).

use myogrip_shared::protocol::{ModelSlot, image_crc32};

use super::ports::ModelFlash;

/// Slot magic, which also names the slot format (2: with the trial trailer).
pub const SLOT_MAGIC: [u8; 4] = *b"MGS2";
/// The commit mark: no byte is `0xFF`, so a torn write of it never reads as committed.
pub const COMMIT_MARK: [u8; 4] = *b"COMT";
/// The trial mark, written before a committed image first runs.
pub const TRIAL_MARK: [u8; 4] = *b"TRYD";
/// The confirm mark, written once the image has run healthily on trial.
pub const CONFIRM_MARK: [u8; 4] = *b"CONF";
/// Header block at the start of a slot.
pub const HEADER_OFFSET: u32 = 0;
/// Every write of header or commit is one block of this size.
pub const BLOCK_BYTES: usize = 32;
/// Commit block offset within a slot.
pub const COMMIT_OFFSET: u32 = 32;
/// Image offset within a slot.
pub const IMAGE_OFFSET: u32 = 64;

/// Which slot (the two halves of the flash region).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SlotId {
    A,
    B,
}

impl SlotId {
    pub const BOTH: [SlotId; 2] = [SlotId::A, SlotId::B];

    pub const fn other(self) -> SlotId {
        match self {
            SlotId::A => SlotId::B,
            SlotId::B => SlotId::A,
        }
    }

    pub const fn wire(self) -> ModelSlot {
        match self {
            SlotId::A => ModelSlot::A,
            SlotId::B => ModelSlot::B,
        }
    }

    const fn index(self) -> u32 {
        match self {
            SlotId::A => 0,
            SlotId::B => 1,
        }
    }
}

/// A slot's header fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SlotHeader {
    pub seq: u32,
    pub len: u32,
    pub image_crc: u32,
}

impl SlotHeader {
    /// The header block (see the module docs).
    pub fn to_block(&self) -> [u8; BLOCK_BYTES] {
        let mut b = [0xFF; BLOCK_BYTES];
        b[0..4].copy_from_slice(&SLOT_MAGIC);
        b[4..8].copy_from_slice(&self.seq.to_le_bytes());
        b[8..12].copy_from_slice(&self.len.to_le_bytes());
        b[12..16].copy_from_slice(&self.image_crc.to_le_bytes());
        let crc = image_crc32(&b[0..16]);
        b[16..20].copy_from_slice(&crc.to_le_bytes());
        b
    }

    fn from_block(b: &[u8; BLOCK_BYTES]) -> Result<SlotHeader, SlotError> {
        if b.iter().all(|&x| x == 0xFF) {
            return Err(SlotError::Empty);
        }
        let word = |i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        if b[0..4] != SLOT_MAGIC || word(16) != image_crc32(&b[0..16]) {
            return Err(SlotError::BadHeader);
        }
        Ok(SlotHeader {
            seq: word(4),
            len: word(8),
            image_crc: word(12),
        })
    }
}

/// The commit block.
pub fn commit_block() -> [u8; BLOCK_BYTES] {
    mark_block(COMMIT_MARK)
}

/// A block holding `mark` (the rest erased).
pub fn mark_block(mark: [u8; 4]) -> [u8; BLOCK_BYTES] {
    let mut b = [0xFF; BLOCK_BYTES];
    b[0..4].copy_from_slice(&mark);
    b
}

/// The trial block's offset in a slot holding an image of `len` bytes: the image rounded
/// up to a block; the confirm block follows it.
pub const fn trailer_offset(len: u32) -> u32 {
    IMAGE_OFFSET + len.div_ceil(BLOCK_BYTES as u32) * BLOCK_BYTES as u32
}

/// Bytes after the image: the trial and the confirm block.
const TRAILER_BYTES: u32 = 2 * BLOCK_BYTES as u32;

/// What a committed slot's trailer says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Marks {
    /// It has started to run.
    pub tried: bool,
    /// It ran healthily on trial.
    pub confirmed: bool,
}

/// Reads a slot's trial and confirm marks.
pub fn read_marks<F: ModelFlash>(
    flash: &mut F,
    geometry: &Geometry,
    slot: SlotId,
    header: &SlotHeader,
) -> Result<Marks, SlotError> {
    let mut blocks = [0u8; 2 * BLOCK_BYTES];
    let at = geometry.base(slot) + trailer_offset(header.len);
    flash
        .read(at, &mut blocks)
        .map_err(|_| SlotError::ReadFailed)?;
    let (trial, confirm) = blocks.split_at(BLOCK_BYTES);
    Ok(Marks {
        tried: trial.iter().take(4).any(|&b| b != 0xFF),
        confirmed: confirm.get(0..4) == Some(&CONFIRM_MARK[..]),
    })
}

/// Writes the trial (`confirm` false) or the confirm mark of a slot.
pub fn write_mark<F: ModelFlash>(
    flash: &mut F,
    geometry: &Geometry,
    slot: SlotId,
    len: u32,
    confirm: bool,
) -> Result<(), SlotError> {
    let (offset, mark) = if confirm {
        (BLOCK_BYTES as u32, CONFIRM_MARK)
    } else {
        (0, TRIAL_MARK)
    };
    let at = geometry.base(slot) + trailer_offset(len) + offset;
    write_block(flash, at, &mark_block(mark))
}

/// Writes a header, commit or mark block and reads it back: a flash without its own
/// program verify could otherwise report success for a block that reads differently,
/// and the controller would act on a slot that boot does not see.
pub fn write_block<F: ModelFlash>(
    flash: &mut F,
    at: u32,
    block: &[u8; BLOCK_BYTES],
) -> Result<(), SlotError> {
    flash.write(at, block).map_err(|_| SlotError::WriteFailed)?;
    let mut back = [0u8; BLOCK_BYTES];
    flash
        .read(at, &mut back)
        .map_err(|_| SlotError::ReadFailed)?;
    if back == *block {
        Ok(())
    } else {
        Err(SlotError::WriteFailed)
    }
}

/// Why a slot is not valid at the flash level (model-level reasons are added by the
/// controller's [`super::SlotStatus`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SlotError {
    /// Header block erased: never written.
    Empty,
    /// Header magic or CRC wrong (torn or foreign data).
    BadHeader,
    /// Header present but no commit mark: an update that did not finish.
    Uncommitted,
    /// The image length is 0 or does not fit the slot or the model buffer.
    BadLength { len: u32 },
    /// The flash refused a read.
    ReadFailed,
    /// The flash refused to write a header, commit or mark block, or it reads back
    /// differently.
    WriteFailed,
    /// The image's CRC-32C differs from the header's.
    ImageCrc { stored: u32, computed: u32 },
}

/// Where the two slots lie in a flash region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Geometry {
    /// Bytes per slot, a multiple of the erase size.
    pub slot_size: u32,
}

impl Geometry {
    /// Halves of `capacity`, each rounded down to `erase_size`; `None` if a slot cannot
    /// hold the header blocks and at least one image byte.
    pub fn new(capacity: usize, erase_size: usize) -> Option<Geometry> {
        let half = capacity / 2;
        let slot = half.checked_sub(half % erase_size.max(1))?;
        let slot_size = u32::try_from(slot).ok()?;
        (slot_size > IMAGE_OFFSET + TRAILER_BYTES).then_some(Geometry { slot_size })
    }

    pub fn base(&self, slot: SlotId) -> u32 {
        // slot_size ≤ capacity / 2, so 1 · slot_size fits.
        slot.index() * self.slot_size
    }

    /// Largest image a slot holds (with its trailer).
    pub fn max_image(&self) -> u32 {
        self.slot_size - IMAGE_OFFSET - TRAILER_BYTES
    }

    /// End of the erase needed for an image of `len` bytes and its trailer (relative to
    /// the slot base).
    pub fn erase_len(&self, len: u32, erase_size: usize) -> u32 {
        let erase = u32::try_from(erase_size).unwrap_or(u32::MAX).max(1);
        let need = trailer_offset(len.min(self.max_image())) + TRAILER_BYTES;
        need.div_ceil(erase)
            .saturating_mul(erase)
            .min(self.slot_size)
    }
}

/// Compile-time requirements on a flash type (module docs).
pub const fn check_flash<F: ModelFlash>() {
    assert!(
        F::WRITE_SIZE >= 1 && BLOCK_BYTES.is_multiple_of(F::WRITE_SIZE),
        "flash write size must divide 32"
    );
    assert!(
        F::READ_SIZE >= 1 && BLOCK_BYTES.is_multiple_of(F::READ_SIZE),
        "flash read size must divide 32"
    );
}

/// Whether slot sequence `a` is newer than `b`, in serial-number arithmetic (RFC 1982):
/// the sequence wraps from `u32::MAX` to 0 and stays ordered, since the two slots'
/// sequences differ by one when this code wrote both.
pub const fn seq_newer(a: u32, b: u32) -> bool {
    (a.wrapping_sub(b) as i32) > 0
}

/// Reads and checks a slot's header and commit mark.
pub fn read_header<F: ModelFlash>(
    flash: &mut F,
    geometry: &Geometry,
    slot: SlotId,
) -> Result<SlotHeader, SlotError> {
    let mut blocks = [0u8; 2 * BLOCK_BYTES];
    let base = geometry.base(slot);
    flash
        .read(base + HEADER_OFFSET, &mut blocks)
        .map_err(|_| SlotError::ReadFailed)?;
    let (head, commit) = blocks.split_at(BLOCK_BYTES);
    let head: &[u8; BLOCK_BYTES] = head.try_into().map_err(|_| SlotError::BadHeader)?;
    let header = SlotHeader::from_block(head)?;
    if commit.get(0..4) != Some(&COMMIT_MARK[..]) {
        return Err(SlotError::Uncommitted);
    }
    if header.len == 0 || header.len > geometry.max_image() {
        return Err(SlotError::BadLength { len: header.len });
    }
    Ok(header)
}

/// Reads a slot's image into the start of `buf` and checks its CRC; returns its length.
pub fn read_image<F: ModelFlash>(
    flash: &mut F,
    geometry: &Geometry,
    slot: SlotId,
    header: &SlotHeader,
    buf: &mut [u8],
) -> Result<usize, SlotError> {
    let len = usize::try_from(header.len).map_err(|_| SlotError::BadLength { len: header.len })?;
    // Reads must be whole READ_SIZE units; buf's length is a multiple of 32 (≥ READ_SIZE).
    let padded = len.div_ceil(F::READ_SIZE) * F::READ_SIZE;
    let Some(dst) = buf.get_mut(..padded) else {
        return Err(SlotError::BadLength { len: header.len });
    };
    flash
        .read(geometry.base(slot) + IMAGE_OFFSET, dst)
        .map_err(|_| SlotError::ReadFailed)?;
    let image = buf.get(..len).unwrap_or_default();
    let computed = image_crc32(image);
    if computed != header.image_crc {
        return Err(SlotError::ImageCrc {
            stored: header.image_crc,
            computed,
        });
    }
    Ok(len)
}
