//! Pinned example frames shared by `protocol_wire.rs` and `protocol_dbc.rs`.
//!
//! Every byte string below was written by hand from the layouts documented in
//! `shared/src/protocol/mod.rs` and `docs/protocol.md` (little-endian, two's complement
//! angles), not produced by the encoder. Comments show the arithmetic.

// Each test crate including this module uses a different part of it.
#![allow(dead_code)]

use myogrip_shared::protocol::*;

/// IDs and DLCs as documented in docs/protocol.md (written out, not read from the code).
pub const DOCUMENTED_DLC: [(u16, u8); 19] = [
    (0x010, 6),
    (0x011, 6),
    (0x020, 8),
    (0x021, 3),
    (0x100, 8),
    (0x101, 8),
    (0x102, 8),
    (0x103, 8),
    (0x108, 3),
    (0x110, 8),
    (0x111, 8),
    (0x112, 8),
    (0x113, 8),
    (0x580, 8),
    (0x581, 8),
    (0x600, 8),
    (0x601, 8),
    (0x602, 8),
    (0x603, 8),
];

pub struct Example {
    pub id: u16,
    pub bytes: &'static [u8],
    pub message: Message,
}

fn group(g: u8) -> JointGroup {
    JointGroup::new(g).expect("groups 0..4 exist")
}

fn mask(bits: u8) -> TouchMask {
    TouchMask::from_bits(bits).expect("five sensor bits")
}

fn targets(g: u8, centideg: [i16; 4]) -> Message {
    Message::JointTargets(JointAngles::from_centideg(group(g), centideg))
}

fn states(g: u8, centideg: [i16; 4]) -> Message {
    Message::JointStates(JointAngles::from_centideg(group(g), centideg))
}

/// At least one example per ID, plus edge values.
pub fn examples() -> Vec<Example> {
    let ex = |id, bytes, message| Example { id, bytes, message };
    vec![
        // EmgFlat 0x10, channel 2, SafeHold 2, counter 7, 1500 ms = 0x05DC.
        ex(
            0x010,
            &[0x10, 0x02, 0x02, 0x07, 0xDC, 0x05],
            Message::ControllerFault(Fault {
                reason: FaultReason::EmgFlat,
                detail: 2,
                state: NodeState::SafeHold,
                counter: 7,
                value: 1500,
            }),
        ),
        // Cleared 0x00, detail none 0xFF, Operational 1, counter 8, value 0.
        ex(
            0x010,
            &[0x00, 0xFF, 0x01, 0x08, 0x00, 0x00],
            Message::ControllerFault(Fault {
                reason: FaultReason::Cleared,
                detail: DETAIL_NONE,
                state: NodeState::Operational,
                counter: 8,
                value: 0,
            }),
        ),
        // HeartbeatLost 0x30, lost node Hand = 2, Fault 3, counter 0, 65535 ms.
        ex(
            0x010,
            &[0x30, 0x02, 0x03, 0x00, 0xFF, 0xFF],
            Message::ControllerFault(Fault {
                reason: FaultReason::HeartbeatLost,
                detail: Node::Hand.to_u8(),
                state: NodeState::Fault,
                counter: 0,
                value: u16::MAX,
            }),
        ),
        // JointTargetTimeout 0x22, group 3, SafeHold 2, counter 255, 60 ms = 0x003C.
        ex(
            0x011,
            &[0x22, 0x03, 0x02, 0xFF, 0x3C, 0x00],
            Message::HandFault(Fault {
                reason: FaultReason::JointTargetTimeout,
                detail: 3,
                state: NodeState::SafeHold,
                counter: 255,
                value: 60,
            }),
        ),
        // Operational 1, counter 0x2A, slot B 2, version 1, CRC 0xDEADBEEF LE.
        ex(
            0x020,
            &[0x01, 0x2A, 0x02, 0x01, 0xEF, 0xBE, 0xAD, 0xDE],
            Message::ControllerHeartbeat(ControllerHeartbeat {
                state: NodeState::Operational,
                counter: 0x2A,
                active_slot: ModelSlot::B,
                protocol_version: 1,
                model_crc32: 0xDEAD_BEEF,
            }),
        ),
        // Updating 4, counter 0, no slot 0, version 1, CRC 0.
        ex(
            0x020,
            &[0x04, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00],
            Message::ControllerHeartbeat(ControllerHeartbeat {
                state: NodeState::Updating,
                counter: 0,
                active_slot: ModelSlot::None,
                protocol_version: 1,
                model_crc32: 0,
            }),
        ),
        // Booting 0, counter 0x80, version 1.
        ex(
            0x021,
            &[0x00, 0x80, 0x01],
            Message::HandHeartbeat(HandHeartbeat {
                state: NodeState::Booting,
                counter: 0x80,
                protocol_version: 1,
            }),
        ),
        // 1000 = 0x03E8; -1000 = 0xFC18; 0; 9000 = 0x2328.
        ex(
            0x100,
            &[0xE8, 0x03, 0x18, 0xFC, 0x00, 0x00, 0x28, 0x23],
            targets(0, [1000, -1000, 0, 9000]),
        ),
        // i16::MIN = 0x8000; i16::MAX = 0x7FFF; 1; -1 = 0xFFFF.
        ex(
            0x101,
            &[0x00, 0x80, 0xFF, 0x7F, 0x01, 0x00, 0xFF, 0xFF],
            targets(1, [i16::MIN, i16::MAX, 1, -1]),
        ),
        // 4500 = 0x1194; 10000 = 0x2710; -4500 = 0xEE6C; 1.
        ex(
            0x102,
            &[0x94, 0x11, 0x10, 0x27, 0x6C, 0xEE, 0x01, 0x00],
            targets(2, [4500, 10000, -4500, 1]),
        ),
        // 123 = 0x007B; -123 = 0xFF85; 256 = 0x0100; -256 = 0xFF00.
        ex(
            0x103,
            &[0x7B, 0x00, 0x85, 0xFF, 0x00, 0x01, 0x00, 0xFF],
            targets(3, [123, -123, 256, -256]),
        ),
        // Thumb, middle, little touch: bits 0, 2, 4 = 0x15; ring faulty: bit 3 = 0x08;
        // counter 200 = 0xC8.
        ex(
            0x108,
            &[0x15, 0x08, 0xC8],
            Message::Touch(Touch {
                touched: mask(0x15),
                faulty: mask(0x08),
                counter: 200,
            }),
        ),
        // All five touch, none faulty, counter 0.
        ex(
            0x108,
            &[0x1F, 0x00, 0x00],
            Message::Touch(Touch {
                touched: mask(0x1F),
                faulty: TouchMask::EMPTY,
                counter: 0,
            }),
        ),
        // 8000 = 0x1F40; 6000 = 0x1770; 9000 = 0x2328 twice.
        ex(
            0x110,
            &[0x40, 0x1F, 0x70, 0x17, 0x28, 0x23, 0x28, 0x23],
            states(0, [8000, 6000, 9000, 9000]),
        ),
        // -1000 = 0xFC18; 0; -4500 = 0xEE6C; 50 = 0x0032.
        ex(
            0x111,
            &[0x18, 0xFC, 0x00, 0x00, 0x6C, 0xEE, 0x32, 0x00],
            states(1, [-1000, 0, -4500, 50]),
        ),
        ex(
            0x112,
            &[0x01, 0x00, 0x02, 0x00, 0x03, 0x00, 0x04, 0x00],
            states(2, [1, 2, 3, 4]),
        ),
        // -1..-4 = 0xFFFF, 0xFFFE, 0xFFFD, 0xFFFC.
        ex(
            0x113,
            &[0xFF, 0xFF, 0xFE, 0xFF, 0xFD, 0xFF, 0xFC, 0xFF],
            states(3, [-1, -2, -3, -4]),
        ),
        // Ready 1, window 32 = 0x20, next 0, CRC 0x12345678 LE.
        ex(
            0x580,
            &[0x01, 0x20, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12],
            Message::TransferAck(TransferAck {
                status: AckStatus::Ready,
                window: 32,
                next_seq: 0,
                crc32: 0x1234_5678,
            }),
        ),
        // Progress 2, window 16, next 258 = 0x0102.
        ex(
            0x580,
            &[0x02, 0x10, 0x02, 0x01, 0x78, 0x56, 0x34, 0x12],
            Message::TransferAck(TransferAck {
                status: AckStatus::Progress,
                window: 16,
                next_seq: 258,
                crc32: 0x1234_5678,
            }),
        ),
        // Complete 3, window 0, next 500 = 0x01F4, CRC 0xCAFEF00D LE.
        ex(
            0x580,
            &[0x03, 0x00, 0xF4, 0x01, 0x0D, 0xF0, 0xFE, 0xCA],
            Message::TransferAck(TransferAck {
                status: AckStatus::Complete,
                window: 0,
                next_seq: 500,
                crc32: 0xCAFE_F00D,
            }),
        ),
        // CrcMismatch 3, detail none, next 0x0200, computed 0x89ABCDEF LE.
        ex(
            0x581,
            &[0x03, 0xFF, 0x00, 0x02, 0xEF, 0xCD, 0xAB, 0x89],
            Message::TransferAbortFromController(TransferAbort {
                reason: AbortReason::CrcMismatch,
                detail: DETAIL_NONE,
                next_seq: 0x0200,
                value: 0x89AB_CDEF,
            }),
        ),
        // ModelInvalid 8, decoder reason 7, next 16 = 0x0010, value 0.
        ex(
            0x581,
            &[0x08, 0x07, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00],
            Message::TransferAbortFromController(TransferAbort {
                reason: AbortReason::ModelInvalid,
                detail: 7,
                next_seq: 16,
                value: 0,
            }),
        ),
        // SizeTooLarge 1, next 0, limit 65536 = 0x00010000 LE.
        ex(
            0x581,
            &[0x01, 0xFF, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00],
            Message::TransferAbortFromController(TransferAbort {
                reason: AbortReason::SizeTooLarge,
                detail: DETAIL_NONE,
                next_seq: 0,
                value: 65_536,
            }),
        ),
        // Size 3000 = 0x00000BB8 LE, CRC 0x12345678 LE.
        ex(
            0x600,
            &[0xB8, 0x0B, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12],
            Message::TransferBegin(TransferBegin {
                size: 3000,
                crc32: 0x1234_5678,
            }),
        ),
        // Seq 0x1234 LE, then "MYOG" 0x01 0x00.
        ex(
            0x601,
            &[0x34, 0x12, 0x4D, 0x59, 0x4F, 0x47, 0x01, 0x00],
            Message::TransferData(TransferData {
                seq: 0x1234,
                bytes: [0x4D, 0x59, 0x4F, 0x47, 0x01, 0x00],
            }),
        ),
        // Seq 65535 = 0xFFFF, bytes 0xFF.
        ex(
            0x601,
            &[0xFF; 8],
            Message::TransferData(TransferData {
                seq: u16::MAX,
                bytes: [0xFF; 6],
            }),
        ),
        ex(
            0x602,
            &[0xB8, 0x0B, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12],
            Message::TransferEnd(TransferEnd {
                size: 3000,
                crc32: 0x1234_5678,
            }),
        ),
        // Cancelled 0x0C, detail none, next 5, value 0.
        ex(
            0x603,
            &[0x0C, 0xFF, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00],
            Message::TransferAbortFromFlasher(TransferAbort {
                reason: AbortReason::Cancelled,
                detail: DETAIL_NONE,
                next_seq: 5,
                value: 0,
            }),
        ),
    ]
}

/// The physical value of every DBC signal of `msg`, read from the decoded message's
/// fields (for comparison with the DBC's own decoding of the bytes).
pub fn physical_values(msg: &Message) -> Vec<(String, f64)> {
    let v = |name: &str, x: f64| (name.to_string(), x);
    let fault = |f: &Fault| {
        vec![
            v("Reason", f64::from(f.reason.to_u8())),
            v("Detail", f64::from(f.detail)),
            v("State", f64::from(f.state.to_u8())),
            v("Counter", f64::from(f.counter)),
            v("Value", f64::from(f.value)),
        ]
    };
    let angles = |a: &JointAngles| {
        a.group
            .joints()
            .zip(a.angles)
            .map(|(j, c)| {
                v(
                    myogrip_shared::joints::JOINTS[j].name,
                    f64::from(c.get()) / 100.0,
                )
            })
            .collect()
    };
    let abort = |a: &TransferAbort| {
        vec![
            v("Reason", f64::from(a.reason.to_u8())),
            v("Detail", f64::from(a.detail)),
            v("NextSeq", f64::from(a.next_seq)),
            v("Value", f64::from(a.value)),
        ]
    };
    match msg {
        Message::ControllerFault(f) | Message::HandFault(f) => fault(f),
        Message::ControllerHeartbeat(h) => vec![
            v("State", f64::from(h.state.to_u8())),
            v("Counter", f64::from(h.counter)),
            v("ActiveSlot", f64::from(h.active_slot.to_u8())),
            v("ProtocolVersion", f64::from(h.protocol_version)),
            v("ModelCrc32", f64::from(h.model_crc32)),
        ],
        Message::HandHeartbeat(h) => vec![
            v("State", f64::from(h.state.to_u8())),
            v("Counter", f64::from(h.counter)),
            v("ProtocolVersion", f64::from(h.protocol_version)),
        ],
        Message::JointTargets(a) | Message::JointStates(a) => angles(a),
        Message::Touch(t) => {
            let names = myogrip_shared::joints::TOUCH_NAMES;
            let mut out = Vec::new();
            for (i, n) in names.iter().enumerate() {
                out.push(v(
                    &format!("Touch_{n}"),
                    f64::from(u8::from(t.touched.contains(i))),
                ));
            }
            for (i, n) in names.iter().enumerate() {
                out.push(v(
                    &format!("Faulty_{n}"),
                    f64::from(u8::from(t.faulty.contains(i))),
                ));
            }
            out.push(v("Counter", f64::from(t.counter)));
            out
        }
        Message::TransferBegin(b) => {
            vec![v("Size", f64::from(b.size)), v("Crc32", f64::from(b.crc32))]
        }
        Message::TransferEnd(e) => {
            vec![v("Size", f64::from(e.size)), v("Crc32", f64::from(e.crc32))]
        }
        Message::TransferData(d) => {
            let mut out = vec![v("Seq", f64::from(d.seq))];
            for (k, b) in d.bytes.iter().enumerate() {
                out.push(v(&format!("Data{k}"), f64::from(*b)));
            }
            out
        }
        Message::TransferAbortFromFlasher(a) | Message::TransferAbortFromController(a) => abort(a),
        Message::TransferAck(a) => vec![
            v("Status", f64::from(a.status.to_u8())),
            v("Window", f64::from(a.window)),
            v("NextSeq", f64::from(a.next_seq)),
            v("Crc32", f64::from(a.crc32)),
        ],
    }
}
