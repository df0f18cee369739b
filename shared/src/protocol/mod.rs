//! The CAN protocol between the controller (the prosthesis MCU), the hand (joint motor
//! nodes and fingertip sensors, or hil-sim) and the flasher (the host tool).
//!
//! Classic CAN 2.0A, 11-bit base IDs, 1 Mbit/s, data frames only (no RTR). Every ID has
//! one sender and a fixed DLC; every multi-byte field is little-endian (DBC `@1`, bit
//! `8·b + i` = bit `i` of byte `b`); no field has an offset. Lower ID wins arbitration,
//! so faults come first and the model transfer last. `docs/protocol.md` says the same in
//! prose, with the transfer sequence; `docs/myogrip.dbc` describes every frame for bus
//! tools, and a test checks it against [`layout`].
//!
//! Pure functions: [`encode`] / [`encode_raw`] (`Message` → frame, never fails for a
//! conforming frame type) and [`decode`] / [`decode_standard`] (frame → `Message` or a
//! [`DecodeError`], never a panic).
//!
//! # ID map
//!
//! | ID            | frame                          | sender     | DLC | sent           |
//! | ------------- | ------------------------------ | ---------- | --- | -------------- |
//! | `0x010`       | ControllerFault                | Controller | 6   | on fault       |
//! | `0x011`       | HandFault                      | Hand       | 6   | on fault       |
//! | `0x020`       | ControllerHeartbeat            | Controller | 8   | every 100 ms   |
//! | `0x021`       | HandHeartbeat                  | Hand       | 3   | every 100 ms   |
//! | `0x100–0x103` | JointTargets0–3                | Controller | 8   | every tick     |
//! | `0x108`       | Touch                          | Hand       | 3   | every tick     |
//! | `0x110–0x113` | JointStates0–3                 | Hand       | 8   | every tick     |
//! | `0x580`       | TransferAck                    | Controller | 8   | reply          |
//! | `0x581`       | TransferAbortFromController    | Controller | 8   | on abort       |
//! | `0x600`       | TransferBegin                  | Flasher    | 8   | request        |
//! | `0x601`       | TransferData                   | Flasher    | 8   | request        |
//! | `0x602`       | TransferEnd                    | Flasher    | 8   | request        |
//! | `0x603`       | TransferAbortFromFlasher       | Flasher    | 8   | on abort       |
//!
//! A tick is the model's control period (10 ms by default, docs/method.md §6.1). Two senders never
//! share an ID (an abort has one ID per side), as arbitration requires.
//!
//! # Layouts (byte offsets)
//!
//! **Joint targets / joint states** (group `g` = joints `4g..4g+4` of shared::joints):
//! `[0..2]`, `[2..4]`, `[4..6]`, `[6..8]` = joint `4g+k` angle, `i16` centidegrees
//! (0.01°). Encodable range -327.68°..327.67°; meaningful range the joint's range of
//! motion (-45°..100° over the table). Targets are the network's outputs in exactly this
//! unit; the hand clamps every target to the joint's range.
//!
//! **Touch**: `[0]` bit `i` = sensor `i` touches (thumb, index, middle, ring, little),
//! bits 5–7 reserved 0; `[1]` bit `i` = sensor `i` faulty, bits 5–7 reserved 0;
//! `[2]` rolling counter (`u8`, +1 per frame, wrapping).
//!
//! **ControllerHeartbeat**: `[0]` [`NodeState`]; `[1]` rolling counter; `[2]` active
//! [`ModelSlot`]; `[3]` [`PROTOCOL_VERSION`]; `[4..8]` [`IMAGE_CRC`] of the active model
//! image, `u32` (0 without a model).
//!
//! **HandHeartbeat**: `[0]` [`NodeState`]; `[1]` rolling counter; `[2]` protocol version.
//!
//! **ControllerFault / HandFault**: `[0]` [`FaultReason`]; `[1]` detail (channel, joint,
//! group, node or sub-code, [`DETAIL_NONE`] = none); `[2]` [`NodeState`] after the fault;
//! `[3]` fault counter (+1 per fault frame, wrapping); `[4..6]` value, `u16`
//! (reason-specific, e.g. ms since the last frame for a timeout).
//!
//! **TransferBegin / TransferEnd**: `[0..4]` image size in bytes, `u32`; `[4..8]`
//! [`IMAGE_CRC`] of the image, `u32`. End repeats Begin's values.
//!
//! **TransferData**: `[0..2]` sequence `u16`; `[2..8]` image bytes `6·seq..6·seq+6`
//! (zeros past the end of the image). Up to [`MAX_SEGMENTS`] segments,
//! [`MAX_IMAGE_BYTES`] = 384 KiB.
//!
//! **TransferAck**: `[0]` [`AckStatus`]; `[1]` window (segments the flasher may send from
//! `next_seq` on; 0 = wait); `[2..4]` next expected sequence `u16`; `[4..8]` CRC-32
//! (the announced one in Ready/Progress, the computed one in Complete).
//!
//! **TransferAbortFromController / FromFlasher**: `[0]` [`AbortReason`]; `[1]` detail
//! (sub-code, e.g. the model decoder's reason, [`DETAIL_NONE`] = none); `[2..4]` next
//! sequence `u16`; `[4..8]` value `u32` (computed CRC, size limit, flash offset, or 0).
//!
//! Enum values and the meaning of each detail/value are on [`NodeState`], [`ModelSlot`],
//! [`FaultReason`], [`AckStatus`] and [`AbortReason`]. Undefined enum values and set
//! reserved bits decode to [`DecodeError::BadValue`].
//!
//! # Model transfer
//!
//! Flasher → `Begin(size, crc)`; controller erases the inactive A/B slot and answers
//! `Ack(Ready, window, 0, crc)` (or aborts: SizeTooLarge, EmptyImage, Busy). The flasher
//! sends segments `next_seq..next_seq+window` and waits; the controller acks
//! `Progress(next_seq)` when a window is stored, or early with the first missing
//! segment after a gap (the flasher resends from there: go-back-N). After the last
//! segment the flasher sends `End(size, crc)`; the controller checks the CRC and the
//! model decoder, commits the slot and answers `Ack(Complete, crc computed)`, or aborts
//! (CrcMismatch, ModelInvalid with the decoder's reason in `detail`, Incompatible,
//! FlashWriteFailed). Either side may abort at any time; a new Begin restarts the
//! transfer. The active slot is never touched, so a failed transfer leaves the running
//! model as it was; the flasher confirms the update from a later ControllerHeartbeat
//! whose model CRC equals the image's.

mod codec;
mod field;
mod frame;
pub mod id;
mod incompatibility;
pub mod layout;
mod message;
mod sender;
mod transfer;
mod types;

pub use codec::{DecodeError, decode, decode_standard, encode, encode_raw};
pub use field::Field;
pub use frame::RawFrame;
pub use incompatibility::Incompatibility;
pub use layout::{
    CONTROL_CYCLE_FRAMES, FRAMES, FrameLayout, HEARTBEAT_PERIOD_MS, HEARTBEAT_TIMEOUT_MS,
    SignalLayout, Timing, frame_layout,
};
pub use message::Message;
pub use sender::{SendOutcome, SendProgress, Sender, SenderError};
pub use transfer::{
    ACK_TIMEOUT_MS, BUSY_ACK_INTERVAL_MS, IDLE_TIMEOUT_MS, IMAGE_CRC, LONGEST_FLASH_STALL_MS,
    MAX_IMAGE_BYTES, MAX_RESENT_SEGMENTS, MAX_RETRIES, MAX_SEGMENTS, SEGMENT_BYTES,
    TRANSFER_DEADLINE_MS, image_crc32, segment, segment_count,
};
pub use types::{
    AbortReason, AckStatus, ControllerHeartbeat, DETAIL_NONE, Fault, FaultReason, HandHeartbeat,
    JOINT_GROUPS, JOINTS_PER_FRAME, JointAngles, JointGroup, ModelSlot, Node, NodeState, Touch,
    TouchMask, TransferAbort, TransferAck, TransferBegin, TransferData, TransferEnd,
};

/// Version of this protocol, sent in both heartbeats. Any change of a layout, ID or enum
/// value increments it.
pub const PROTOCOL_VERSION: u8 = 1;
/// Bus bit rate.
pub const BITRATE_BPS: u32 = 1_000_000;
