//! Model-transfer constants and the sender-side helpers every implementation needs.
//! The exchange itself is documented in `docs/protocol.md` and the module doc.

use super::types::TransferData;
use crate::crc32::Crc32;

/// Image bytes per data segment.
pub const SEGMENT_BYTES: usize = 6;
/// Segments a transfer can number (`u16` sequence).
pub const MAX_SEGMENTS: u32 = 1 << 16;
/// Largest image the protocol can carry: 384 KiB. A controller accepts at most its slot
/// size and aborts a larger `Begin` with `SizeTooLarge`.
pub const MAX_IMAGE_BYTES: u32 = MAX_SEGMENTS * SEGMENT_BYTES as u32;

/// The image checksum of `Begin`, `End`, the acks and the controller heartbeat:
/// CRC-32C (Castagnoli, `CRC_32_ISCSI`) over every byte of the image.
///
/// Not the model file's own CRC-32/ISO-HDLC: a file that ends in its own ISO-HDLC CRC
/// has the same ISO-HDLC CRC as every other valid file (the CRC residue 0x2144DF1C), so
/// it could not tell two models apart. A different polynomial has no such residue.
pub const IMAGE_CRC: Crc32 = Crc32::new(&crc::CRC_32_ISCSI);

/// [`IMAGE_CRC`] of a whole image.
pub fn image_crc32(image: &[u8]) -> u32 {
    IMAGE_CRC.checksum(image)
}

/// Segments of an image of `size` bytes.
pub const fn segment_count(size: u32) -> u32 {
    size.div_ceil(SEGMENT_BYTES as u32)
}

/// Data segment `seq` of `image` (zero-padded past its end); `None` past the last one.
pub fn segment(image: &[u8], seq: u16) -> Option<TransferData> {
    let start = usize::from(seq).checked_mul(SEGMENT_BYTES)?;
    let chunk = image.get(start..)?;
    if chunk.is_empty() {
        return None;
    }
    let mut bytes = [0u8; SEGMENT_BYTES];
    for (dst, src) in bytes.iter_mut().zip(chunk) {
        *dst = *src;
    }
    Some(TransferData { seq, bytes })
}

/// Suggested timing (the firmware and the flasher own the state machines).
///
/// The flasher waits this long for an ack after `Begin`, `End` or the last segment of a
/// window before it resends from the last acknowledged `next_seq`.
pub const ACK_TIMEOUT_MS: u16 = 500;
/// While busy (erasing, writing, verifying) the controller repeats its last ack with
/// window 0 at least this often, so that the flasher does not time out.
pub const BUSY_ACK_INTERVAL_MS: u16 = ACK_TIMEOUT_MS / 2;
/// Resends of one window (or of `Begin`/`End`) before the flasher aborts with `Timeout`.
pub const MAX_RETRIES: u8 = 5;
/// The controller aborts with `Timeout` (value: this limit) after this long without a
/// transfer frame that moved the transfer on (a duplicate or a resent `End` does not).
pub const IDLE_TIMEOUT_MS: u16 = 2_000;
/// The longest a controller may be silent after it said "wait" (an ack with window 0),
/// because one flash operation stalls its CPU: a 128 KiB sector erase of the STM32F446,
/// datasheet maximum. The flasher waits this much longer than [`ACK_TIMEOUT_MS`] then.
pub const LONGEST_FLASH_STALL_MS: u16 = 2_000;
/// The controller aborts with `Timeout` (value: this limit) a transfer that has not
/// completed this long after its `Begin`, however busy its sender: a largest image
/// ([`MAX_IMAGE_BYTES`]) takes well under a second on an idle 1 Mbit/s bus, and an
/// erase at most [`LONGEST_FLASH_STALL_MS`].
pub const TRANSFER_DEADLINE_MS: u32 = 30_000;
/// The controller aborts with `OutOfOrder` (value: the count) a transfer in which more
/// segments than this arrived again or out of order (duplicates and gaps): a sender that
/// resends each segment of a largest image once stays below it.
pub const MAX_RESENT_SEGMENTS: u32 = 1_024;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_cover_the_image_once() {
        let image: [u8; 13] = core::array::from_fn(|i| i as u8 + 1);
        assert_eq!(segment_count(13), 3);
        assert_eq!(segment_count(12), 2);
        assert_eq!(segment_count(0), 0);
        assert_eq!(segment_count(MAX_IMAGE_BYTES), MAX_SEGMENTS);
        assert_eq!(
            segment(&image, 0).map(|s| s.bytes),
            Some([1, 2, 3, 4, 5, 6])
        );
        assert_eq!(
            segment(&image, 2).map(|s| s.bytes),
            Some([13, 0, 0, 0, 0, 0])
        );
        assert_eq!(segment(&image, 3), None);
        assert_eq!(segment(&image, u16::MAX), None);
    }

    #[test]
    fn image_crc_is_crc32c_and_separates_self_checked_files() {
        // The CRC-32C check value ("123456789").
        assert_eq!(image_crc32(b"123456789"), 0xE306_9283);
        // Every byte value (the bitwise update sees each one); value from a reference
        // implementation of CRC-32C.
        let all: [u8; 256] = core::array::from_fn(|i| i as u8);
        assert_eq!(image_crc32(&all), 0x9C44_184B);
        // Two files each ending in their own ISO-HDLC CRC: equal ISO-HDLC residue,
        // different CRC-32C.
        let hdlc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
        let file = |body: &[u8]| {
            let mut f = [0u8; 8];
            f[..4].copy_from_slice(body);
            f[4..].copy_from_slice(&hdlc.checksum(body).to_le_bytes());
            f
        };
        let (a, b) = (file(b"MYOa"), file(b"MYOb"));
        assert_eq!(hdlc.checksum(&a), hdlc.checksum(&b));
        assert_ne!(image_crc32(&a), image_crc32(&b));
    }
}
