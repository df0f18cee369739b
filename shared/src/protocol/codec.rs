//! `Message` ↔ frame. Pure functions; a malformed frame is a [`DecodeError`], never a panic.

use embedded_can::{Frame, Id, StandardId};

use super::field::Field;
use super::frame::RawFrame;
use super::id;
use super::layout::{FRAMES, fields};
use super::message::Message;
use super::types::{
    AbortReason, AckStatus, ControllerHeartbeat, Fault, FaultReason, HandHeartbeat, JointAngles,
    JointGroup, ModelSlot, NodeState, Touch, TouchMask, TransferAbort, TransferAck, TransferBegin,
    TransferData, TransferEnd,
};

/// Why a frame is not a protocol message. Variants are listed in the order `decode`
/// checks them: the first that applies is returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DecodeError {
    /// A 29-bit frame: the protocol uses base IDs only.
    ExtendedId {
        /// The frame's 29-bit ID.
        id: u32,
    },
    /// A remote (RTR) frame: the protocol never requests data.
    RemoteFrame {
        /// The frame's 11-bit ID.
        id: u16,
    },
    /// A base ID the protocol does not define.
    UnknownId {
        /// The frame's 11-bit ID.
        id: u16,
    },
    /// The data length differs from the frame's fixed DLC.
    WrongLength {
        /// The frame's 11-bit ID.
        id: u16,
        /// The DLC its layout fixes, bytes.
        expected: u8,
        /// The frame's DLC, bytes.
        found: u8,
    },
    /// A field holds a value the protocol does not define (an unknown enum value, or
    /// reserved bits set); `signal` is its DBC name (`"Reserved"` for reserved bits).
    BadValue {
        /// The frame's 11-bit ID.
        id: u16,
        /// The field's DBC signal name.
        signal: &'static str,
        /// The field's raw value as received.
        raw: u32,
    },
}

/// The frame for `msg` in the crate's own frame type. Never fails.
pub fn encode_raw(msg: &Message) -> RawFrame {
    let (id, dlc) = msg.id_dlc();
    let payload = encode_payload(msg).to_le_bytes();
    // DLC ≤ 8 for every layout (checked by a test), so `get` always succeeds.
    let data = payload.get(..usize::from(dlc)).unwrap_or(&payload);
    RawFrame::standard(id, data).unwrap_or_default()
}

/// The frame for `msg` in any `embedded_can` frame type; `None` only if `F::new` refuses
/// a base-ID data frame of ≤ 8 bytes, which no conforming frame type does.
///
/// Always inlined: where the message kind is known (a controller's joint targets) the
/// layout, ID and DLC fold to constants and only the payload is computed.
#[inline(always)]
pub fn encode<F: Frame>(msg: &Message) -> Option<F> {
    let layout = msg.layout();
    let payload = encode_payload(msg).to_le_bytes();
    let id = StandardId::new(layout.id)?;
    // DLC ≤ 8 for every layout (checked by a test), so `get` always succeeds.
    F::new(
        id,
        payload.get(..usize::from(layout.dlc)).unwrap_or(&payload),
    )
}

/// Decodes any `embedded_can` frame.
pub fn decode(frame: &impl Frame) -> Result<Message, DecodeError> {
    let id = match frame.id() {
        Id::Standard(id) => id.as_raw(),
        Id::Extended(id) => return Err(DecodeError::ExtendedId { id: id.as_raw() }),
    };
    if frame.is_remote_frame() {
        return Err(DecodeError::RemoteFrame { id });
    }
    decode_standard(id, frame.data())
}

/// Decodes a base-ID data frame given as ID and data bytes (for frame types that do not
/// implement `embedded_can::Frame`).
pub fn decode_standard(id: u16, data: &[u8]) -> Result<Message, DecodeError> {
    let (_, dlc) = DLC_BY_ID
        .iter()
        .copied()
        .find(|&(known, _)| known == id)
        .ok_or(DecodeError::UnknownId { id })?;
    if data.len() != usize::from(dlc) {
        let found = u8::try_from(data.len()).unwrap_or(u8::MAX);
        return Err(DecodeError::WrongLength {
            id,
            expected: dlc,
            found,
        });
    }
    let mut bytes = [0u8; 8];
    for (dst, src) in bytes.iter_mut().zip(data) {
        *dst = *src;
    }
    decode_payload(id, u64::from_le_bytes(bytes))
}

// What decoding needs of the layouts, taken from `FRAMES` at compile time: with only
// these tables referenced, the layouts' signal descriptions (DBC names, ranges, value
// tables: ≈ 5 KB) stay out of a firmware image that decodes frames.

/// `(id, dlc)` of every frame, in `FRAMES` order.
const DLC_BY_ID: [(u16, u8); FRAMES.len()] = {
    let mut table = [(0, 0); FRAMES.len()];
    let mut i = 0;
    while i < FRAMES.len() {
        table[i] = (FRAMES[i].id, FRAMES[i].dlc);
        i += 1;
    }
    table
};

/// Enumerated signals (those with a value table) of all frames.
const ENUMERATED_COUNT: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < FRAMES.len() {
        let mut j = 0;
        while j < FRAMES[i].signals.len() {
            if !FRAMES[i].signals[j].values.is_empty() {
                n += 1;
            }
            j += 1;
        }
        i += 1;
    }
    n
};

/// `(frame id, field, DBC name)` of every enumerated signal: the names a
/// [`DecodeError::BadValue`] reports.
const ENUMERATED: [(u16, Field, &str); ENUMERATED_COUNT] = {
    let mut table = [(0, Field::byte(0), ""); ENUMERATED_COUNT];
    let mut n = 0;
    let mut i = 0;
    while i < FRAMES.len() {
        let mut j = 0;
        while j < FRAMES[i].signals.len() {
            let signal = &FRAMES[i].signals[j];
            if !signal.values.is_empty() {
                table[n] = (FRAMES[i].id, signal.field, signal.name);
                n += 1;
            }
            j += 1;
        }
        i += 1;
    }
    table
};

/// Reads fields of one frame's payload, turning undefined values into `BadValue`.
struct Reader {
    id: u16,
    payload: u64,
}

impl Reader {
    fn u8(&self, field: Field) -> u8 {
        // Only fields of at most 8 bits are read through here.
        u8::try_from(field.read_raw(self.payload)).unwrap_or(u8::MAX)
    }

    fn u16(&self, field: Field) -> u16 {
        u16::try_from(field.read_raw(self.payload)).unwrap_or(u16::MAX)
    }

    fn u32(&self, field: Field) -> u32 {
        field.read_raw(self.payload)
    }

    fn i16(&self, field: Field) -> i16 {
        i16::try_from(field.read_i32(self.payload)).unwrap_or(i16::MAX)
    }

    /// The DBC name of the enumerated signal at `field` (for error reports).
    fn name_of(&self, field: Field) -> &'static str {
        ENUMERATED
            .iter()
            .find(|&&(id, f, _)| id == self.id && f == field)
            .map_or("Reserved", |&(_, _, name)| name)
    }

    fn enumerated<T>(&self, field: Field, from_u8: fn(u8) -> Option<T>) -> Result<T, DecodeError> {
        let raw = self.u8(field);
        from_u8(raw).ok_or(DecodeError::BadValue {
            id: self.id,
            signal: self.name_of(field),
            raw: u32::from(raw),
        })
    }

    fn zero(&self, field: Field) -> Result<(), DecodeError> {
        match self.u32(field) {
            0 => Ok(()),
            raw => Err(DecodeError::BadValue {
                id: self.id,
                signal: "Reserved",
                raw,
            }),
        }
    }

    fn fault(&self) -> Result<Fault, DecodeError> {
        use fields::fault::*;
        Ok(Fault {
            reason: self.enumerated(REASON, FaultReason::from_u8)?,
            detail: self.u8(DETAIL),
            state: self.enumerated(STATE, NodeState::from_u8)?,
            counter: self.u8(COUNTER),
            value: self.u16(VALUE),
        })
    }

    fn angles(&self, group: JointGroup) -> JointAngles {
        JointAngles::from_centideg(group, fields::ANGLE.map(|f| self.i16(f)))
    }

    fn abort(&self) -> Result<TransferAbort, DecodeError> {
        use fields::transfer_abort::*;
        Ok(TransferAbort {
            reason: self.enumerated(REASON, AbortReason::from_u8)?,
            detail: self.u8(DETAIL),
            next_seq: self.u16(NEXT_SEQ),
            value: self.u32(VALUE),
        })
    }

    fn begin_end(&self) -> (u32, u32) {
        use fields::transfer_begin_end::*;
        (self.u32(SIZE), self.u32(CRC32))
    }
}

fn group_of(id: u16, base: u16) -> Option<JointGroup> {
    let offset = id.checked_sub(base)?;
    JointGroup::new(u8::try_from(offset).ok()?)
}

fn decode_payload(id: u16, payload: u64) -> Result<Message, DecodeError> {
    let r = Reader { id, payload };
    let msg = match id {
        id::CONTROLLER_FAULT => Message::ControllerFault(r.fault()?),
        id::HAND_FAULT => Message::HandFault(r.fault()?),
        id::CONTROLLER_HEARTBEAT => {
            use fields::controller_heartbeat::*;
            Message::ControllerHeartbeat(ControllerHeartbeat {
                state: r.enumerated(STATE, NodeState::from_u8)?,
                counter: r.u8(COUNTER),
                active_slot: r.enumerated(ACTIVE_SLOT, ModelSlot::from_u8)?,
                protocol_version: r.u8(PROTOCOL_VERSION),
                model_crc32: r.u32(MODEL_CRC32),
            })
        }
        id::HAND_HEARTBEAT => {
            use fields::hand_heartbeat::*;
            Message::HandHeartbeat(HandHeartbeat {
                state: r.enumerated(STATE, NodeState::from_u8)?,
                counter: r.u8(COUNTER),
                protocol_version: r.u8(PROTOCOL_VERSION),
            })
        }
        id::TOUCH => {
            use fields::touch::*;
            for reserved in RESERVED {
                r.zero(reserved)?;
            }
            let mask = |row: [Field; 5]| {
                let bits = row
                    .iter()
                    .enumerate()
                    .fold(0u8, |acc, (i, f)| acc | (r.u8(*f) << i));
                TouchMask::from_bits(bits).unwrap_or_default()
            };
            Message::Touch(Touch {
                touched: mask(TOUCHED),
                faulty: mask(FAULTY),
                counter: r.u8(COUNTER),
            })
        }
        id::TRANSFER_BEGIN => {
            let (size, crc32) = r.begin_end();
            Message::TransferBegin(TransferBegin { size, crc32 })
        }
        id::TRANSFER_DATA => {
            use fields::transfer_data::*;
            Message::TransferData(TransferData {
                seq: r.u16(SEQ),
                bytes: DATA.map(|f| r.u8(f)),
            })
        }
        id::TRANSFER_END => {
            let (size, crc32) = r.begin_end();
            Message::TransferEnd(TransferEnd { size, crc32 })
        }
        id::TRANSFER_ABORT_FROM_FLASHER => Message::TransferAbortFromFlasher(r.abort()?),
        id::TRANSFER_ACK => {
            use fields::transfer_ack::*;
            Message::TransferAck(TransferAck {
                status: r.enumerated(STATUS, AckStatus::from_u8)?,
                window: r.u8(WINDOW),
                next_seq: r.u16(NEXT_SEQ),
                crc32: r.u32(CRC32),
            })
        }
        id::TRANSFER_ABORT_FROM_CONTROLLER => Message::TransferAbortFromController(r.abort()?),
        _ => {
            if let Some(group) = group_of(id, id::JOINT_TARGETS_BASE) {
                Message::JointTargets(r.angles(group))
            } else if let Some(group) = group_of(id, id::JOINT_STATES_BASE) {
                Message::JointStates(r.angles(group))
            } else {
                // A layout without a decoder: impossible while FRAMES and this match
                // agree (a test decodes every layout), but an error rather than a panic.
                return Err(DecodeError::UnknownId { id });
            }
        }
    };
    Ok(msg)
}

/// The little-endian payload of `msg` as one `u64` (bytes past the DLC are 0).
#[inline]
fn encode_payload(msg: &Message) -> u64 {
    let fault = |f: &Fault| {
        use fields::fault::*;
        [
            (REASON, u32::from(f.reason.to_u8())),
            (DETAIL, u32::from(f.detail)),
            (STATE, u32::from(f.state.to_u8())),
            (COUNTER, u32::from(f.counter)),
            (VALUE, u32::from(f.value)),
        ]
        .iter()
        .fold(0, |p, &(field, raw)| field.write(p, raw))
    };
    let angles = |a: &JointAngles| {
        fields::ANGLE
            .iter()
            .zip(a.centideg())
            // Two's complement into the 16-bit field: `as` keeps the bit pattern.
            .fold(0, |p, (field, v)| field.write(p, v as u32))
    };
    let begin_end = |size: u32, crc32: u32| {
        use fields::transfer_begin_end::*;
        CRC32.write(SIZE.write(0, size), crc32)
    };
    let abort = |a: &TransferAbort| {
        use fields::transfer_abort::*;
        let p = REASON.write(0, u32::from(a.reason.to_u8()));
        let p = DETAIL.write(p, u32::from(a.detail));
        let p = NEXT_SEQ.write(p, u32::from(a.next_seq));
        VALUE.write(p, a.value)
    };
    match msg {
        Message::ControllerFault(f) | Message::HandFault(f) => fault(f),
        Message::ControllerHeartbeat(h) => {
            use fields::controller_heartbeat::*;
            let p = STATE.write(0, u32::from(h.state.to_u8()));
            let p = COUNTER.write(p, u32::from(h.counter));
            let p = ACTIVE_SLOT.write(p, u32::from(h.active_slot.to_u8()));
            let p = PROTOCOL_VERSION.write(p, u32::from(h.protocol_version));
            MODEL_CRC32.write(p, h.model_crc32)
        }
        Message::HandHeartbeat(h) => {
            use fields::hand_heartbeat::*;
            let p = STATE.write(0, u32::from(h.state.to_u8()));
            let p = COUNTER.write(p, u32::from(h.counter));
            PROTOCOL_VERSION.write(p, u32::from(h.protocol_version))
        }
        Message::JointTargets(a) | Message::JointStates(a) => angles(a),
        Message::Touch(t) => {
            use fields::touch::*;
            let row = |p: u64, fields: [Field; 5], mask: TouchMask| {
                fields
                    .iter()
                    .enumerate()
                    .fold(p, |p, (i, f)| f.write(p, u32::from(mask.contains(i))))
            };
            let p = row(0, TOUCHED, t.touched);
            let p = row(p, FAULTY, t.faulty);
            COUNTER.write(p, u32::from(t.counter))
        }
        Message::TransferBegin(b) => begin_end(b.size, b.crc32),
        Message::TransferEnd(e) => begin_end(e.size, e.crc32),
        Message::TransferData(d) => {
            use fields::transfer_data::*;
            DATA.iter()
                .zip(d.bytes)
                .fold(SEQ.write(0, u32::from(d.seq)), |p, (f, b)| {
                    f.write(p, u32::from(b))
                })
        }
        Message::TransferAbortFromFlasher(a) | Message::TransferAbortFromController(a) => abort(a),
        Message::TransferAck(a) => {
            use fields::transfer_ack::*;
            let p = STATUS.write(0, u32::from(a.status.to_u8()));
            let p = WINDOW.write(p, u32::from(a.window));
            let p = NEXT_SEQ.write(p, u32::from(a.next_seq));
            CRC32.write(p, a.crc32)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_tables_follow_the_layouts() {
        assert_eq!(DLC_BY_ID.len(), FRAMES.len());
        for (layout, &(id, dlc)) in FRAMES.iter().zip(&DLC_BY_ID) {
            assert_eq!((id, dlc), (layout.id, layout.dlc));
            let r = Reader { id, payload: 0 };
            for signal in layout.signals {
                if !signal.values.is_empty() {
                    assert_eq!(r.name_of(signal.field), signal.name, "{}", layout.name);
                }
            }
        }
        let enumerated: usize = FRAMES
            .iter()
            .map(|l| l.signals.iter().filter(|s| !s.values.is_empty()).count())
            .sum();
        assert_eq!(ENUMERATED.len(), enumerated);
    }
}
