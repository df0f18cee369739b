//! Every CAN decode entry point on an arbitrary frame: `protocol::decode` (any
//! `embedded_can::Frame`), `protocol::decode_standard` (ID + bytes, any length) and the
//! candump text reader. An accepted frame must be the canonical encoding of its message
//! (the codec's promise, `shared/tests/protocol_props.rs`).
//!
//! Input: `[flags, id0, id1, id2, id3, len, data…]`; flags bit 0 = extended ID, bit 1 =
//! remote; the ID is masked to 11 or 29 bits; `len` (0..=15) bytes of data follow.

use embedded_can::{ExtendedId, Frame, StandardId};
use myogrip_shared::protocol::{
    DecodeError, RawFrame, decode, decode_standard, encode, encode_raw,
};
use myogrip_shared::text::candump;

pub fn run(input: &[u8]) {
    // The whole input as candump text: the log reader never panics either.
    if let Ok(text) = core::str::from_utf8(input) {
        for line in candump::lines(text).flatten() {
            let _ = decode(&line.frame);
        }
    }

    let [flags, a, b, c, d, len, rest @ ..] = input else {
        return;
    };
    let extended = flags & 1 != 0;
    let remote = flags & 2 != 0;
    let raw_id = u32::from_le_bytes([*a, *b, *c, *d]);
    let len = usize::from(len & 0x0F).min(rest.len());
    let data = &rest[..len];

    // The byte-slice entry point takes any ID and any length.
    let by_parts = decode_standard(u16::from_le_bytes([*a, *b]), data);
    if let Ok(m) = by_parts {
        assert_eq!(encode_raw(&m).data(), data);
    }

    let frame = if extended {
        let id = ExtendedId::new(raw_id & 0x1FFF_FFFF).expect("masked to 29 bits");
        if remote {
            RawFrame::new_remote(id, len)
        } else {
            RawFrame::new(id, data)
        }
    } else {
        let id = StandardId::new((raw_id & 0x7FF) as u16).expect("masked to 11 bits");
        if remote {
            RawFrame::new_remote(id, len)
        } else {
            RawFrame::new(id, data)
        }
    };
    let Some(frame) = frame else {
        return; // more than 8 bytes: not a classic CAN frame
    };
    let id11 = (raw_id & 0x7FF) as u16;
    match decode(&frame) {
        Ok(m) => {
            assert!(!extended && !remote, "{frame:?} decoded to {m:?}");
            assert_eq!(decode_standard(id11, frame.data()), Ok(m));
            // Canonical: the message re-encodes to exactly this frame, both ways.
            assert_eq!(encode_raw(&m), frame, "{m:?}");
            assert_eq!(encode::<RawFrame>(&m), Some(frame), "{m:?}");
        }
        Err(e) => match e {
            DecodeError::ExtendedId { id } => assert!(extended && id == raw_id & 0x1FFF_FFFF),
            DecodeError::RemoteFrame { id } => assert!(!extended && remote && id == id11),
            other => {
                assert!(!extended && !remote);
                assert_eq!(decode_standard(id11, frame.data()), Err(other));
            }
        },
    }
}
