//! Frame and signal layouts: the one definition of every field's position, which the
//! codec reads and writes through, and which `docs/myogrip.dbc` must match (checked by
//! `shared/tests/protocol_dbc.rs`).

use super::field::Field;
use super::id;
use super::types::{
    AbortReason, AckStatus, FaultReason, JOINT_GROUPS, JOINTS_PER_FRAME, ModelSlot, Node, NodeState,
};
use crate::joints::{JOINTS, TOUCH_COUNT};

/// Physical unit of one centidegree, in degrees (DBC factor of every angle).
pub const DEG_PER_CENTIDEG: f64 = 0.01;

/// Field positions, one module per frame kind.
pub mod fields {
    use super::{Field, JOINTS_PER_FRAME, TOUCH_COUNT};

    /// Controller and hand fault frames.
    pub mod fault {
        use super::Field;
        /// Byte 0: the [`FaultReason`](crate::protocol::FaultReason).
        pub const REASON: Field = Field::byte(0);
        /// Byte 1: the reason's detail (channel, joint, group, node or sub-code), or
        /// [`DETAIL_NONE`](crate::protocol::DETAIL_NONE).
        pub const DETAIL: Field = Field::byte(1);
        /// Byte 2: the sender's [`NodeState`](crate::protocol::NodeState) after the fault.
        pub const STATE: Field = Field::byte(2);
        /// Byte 3: fault counter, +1 per fault frame, wrapping.
        pub const COUNTER: Field = Field::byte(3);
        /// Bytes 4–5: the reason's value, `u16` (e.g. ms since the last frame).
        pub const VALUE: Field = Field::unsigned(32, 16);
    }

    /// Controller heartbeat.
    pub mod controller_heartbeat {
        use super::Field;
        /// Byte 0: the controller's [`NodeState`](crate::protocol::NodeState).
        pub const STATE: Field = Field::byte(0);
        /// Byte 1: rolling counter, +1 per heartbeat, wrapping.
        pub const COUNTER: Field = Field::byte(1);
        /// Byte 2: the [`ModelSlot`](crate::protocol::ModelSlot) the controller runs.
        pub const ACTIVE_SLOT: Field = Field::byte(2);
        /// Byte 3: [`PROTOCOL_VERSION`](crate::protocol::PROTOCOL_VERSION).
        pub const PROTOCOL_VERSION: Field = Field::byte(3);
        /// Bytes 4–7: [`IMAGE_CRC`](crate::protocol::IMAGE_CRC) of the active model image,
        /// `u32` (0 without a model).
        pub const MODEL_CRC32: Field = Field::unsigned(32, 32);
    }

    /// Hand heartbeat.
    pub mod hand_heartbeat {
        use super::Field;
        /// Byte 0: the hand's [`NodeState`](crate::protocol::NodeState).
        pub const STATE: Field = Field::byte(0);
        /// Byte 1: rolling counter, +1 per heartbeat, wrapping.
        pub const COUNTER: Field = Field::byte(1);
        /// Byte 2: [`PROTOCOL_VERSION`](crate::protocol::PROTOCOL_VERSION).
        pub const PROTOCOL_VERSION: Field = Field::byte(2);
    }

    /// Joint targets and joint states: angle `k` of the group at bits `16k..16k+16`.
    pub const ANGLE: [Field; JOINTS_PER_FRAME] = [
        Field::signed(0, 16),
        Field::signed(16, 16),
        Field::signed(32, 16),
        Field::signed(48, 16),
    ];

    /// Touch frame.
    pub mod touch {
        use super::{Field, TOUCH_COUNT};

        const fn bit_row(first: u8) -> [Field; TOUCH_COUNT] {
            [
                Field::unsigned(first, 1),
                Field::unsigned(first + 1, 1),
                Field::unsigned(first + 2, 1),
                Field::unsigned(first + 3, 1),
                Field::unsigned(first + 4, 1),
            ]
        }

        /// Sensor `i` touches: bit `i` of byte 0.
        pub const TOUCHED: [Field; TOUCH_COUNT] = bit_row(0);
        /// Sensor `i` is faulty: bit `i` of byte 1.
        pub const FAULTY: [Field; TOUCH_COUNT] = bit_row(8);
        /// Bits above the sensors in bytes 0 and 1: must be 0.
        pub const RESERVED: [Field; 2] = [Field::unsigned(5, 3), Field::unsigned(13, 3)];
        /// Byte 2: rolling counter, +1 per frame, wrapping.
        pub const COUNTER: Field = Field::byte(2);
    }

    /// Transfer begin and end (the same layout).
    pub mod transfer_begin_end {
        use super::Field;
        /// Bytes 0–3: image size in bytes, `u32`.
        pub const SIZE: Field = Field::unsigned(0, 32);
        /// Bytes 4–7: [`IMAGE_CRC`](crate::protocol::IMAGE_CRC) of the image, `u32`.
        pub const CRC32: Field = Field::unsigned(32, 32);
    }

    /// Transfer data segment.
    pub mod transfer_data {
        use super::Field;
        /// Bytes 0–1: the segment's sequence number, `u16`.
        pub const SEQ: Field = Field::unsigned(0, 16);
        /// Image byte `6·seq + k` at byte `2 + k`.
        pub const DATA: [Field; 6] = [
            Field::byte(2),
            Field::byte(3),
            Field::byte(4),
            Field::byte(5),
            Field::byte(6),
            Field::byte(7),
        ];
    }

    /// Transfer acknowledge.
    pub mod transfer_ack {
        use super::Field;
        /// Byte 0: the [`AckStatus`](crate::protocol::AckStatus).
        pub const STATUS: Field = Field::byte(0);
        /// Byte 1: segments the flasher may send from `NEXT_SEQ` on (0 = wait).
        pub const WINDOW: Field = Field::byte(1);
        /// Bytes 2–3: the next sequence number expected, `u16`.
        pub const NEXT_SEQ: Field = Field::unsigned(16, 16);
        /// Bytes 4–7: the CRC-32, `u32`: the announced one in Ready and Progress, the
        /// computed one in Complete.
        pub const CRC32: Field = Field::unsigned(32, 32);
    }

    /// Transfer abort (both directions).
    pub mod transfer_abort {
        use super::Field;
        /// Byte 0: the [`AbortReason`](crate::protocol::AbortReason).
        pub const REASON: Field = Field::byte(0);
        /// Byte 1: the reason's sub-code (e.g. the model decoder's reason), or
        /// [`DETAIL_NONE`](crate::protocol::DETAIL_NONE).
        pub const DETAIL: Field = Field::byte(1);
        /// Bytes 2–3: the next sequence number, `u16`.
        pub const NEXT_SEQ: Field = Field::unsigned(16, 16);
        /// Bytes 4–7: the reason's value, `u32` (computed CRC, size limit, flash offset, or
        /// 0).
        pub const VALUE: Field = Field::unsigned(32, 32);
    }
}

/// When a frame is sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Timing {
    /// Once per control tick (the model's period, 10 ms by default).
    EveryTick,
    /// Periodically, every this many ms.
    PeriodMs(u16),
    /// On an event or as a reply.
    OnEvent,
}

/// One signal as the DBC describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalLayout {
    /// DBC signal name (unique within its frame).
    pub name: &'static str,
    /// Where the raw value sits in the payload.
    pub field: Field,
    /// Physical value = raw · factor (no offset anywhere in this protocol).
    pub factor: f64,
    /// Physical range (DBC `[min|max]`): its lower end, in `unit`.
    pub min: f64,
    /// The physical range's upper end, in `unit`.
    pub max: f64,
    /// DBC unit string (empty for a unitless signal).
    pub unit: &'static str,
    /// Value table (DBC `VAL_`) for enumerated signals, else empty.
    pub values: &'static [(u8, &'static str)],
}

impl SignalLayout {
    /// A plain integer over the field's whole raw range.
    const fn integer(name: &'static str, field: Field, unit: &'static str) -> SignalLayout {
        let span = (1u64 << field.bits()) - 1;
        SignalLayout {
            name,
            field,
            factor: 1.0,
            min: 0.0,
            max: span as f64,
            unit,
            values: &[],
        }
    }

    /// An enumerated `u8`, ranging over its defined values.
    const fn enumerated(
        name: &'static str,
        field: Field,
        values: &'static [(u8, &'static str)],
    ) -> SignalLayout {
        let mut min = u8::MAX;
        let mut max = 0;
        let mut i = 0;
        while i < values.len() {
            let v = values[i].0;
            if v < min {
                min = v;
            }
            if v > max {
                max = v;
            }
            i += 1;
        }
        SignalLayout {
            name,
            field,
            factor: 1.0,
            min: min as f64,
            max: max as f64,
            unit: "",
            values,
        }
    }

    /// Joint `joint`'s angle in its group frame, ranging over the joint's motion.
    const fn angle(joint: usize) -> SignalLayout {
        SignalLayout {
            name: JOINTS[joint].name,
            field: fields::ANGLE[joint % JOINTS_PER_FRAME],
            factor: DEG_PER_CENTIDEG,
            min: JOINTS[joint].min_deg as f64,
            max: JOINTS[joint].max_deg as f64,
            unit: "deg",
            values: &[],
        }
    }
}

/// One frame as the DBC describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameLayout {
    /// DBC message name.
    pub name: &'static str,
    /// 11-bit base ID ([`id`]).
    pub id: u16,
    /// Data length code: every frame of this ID has exactly this many bytes.
    pub dlc: u8,
    /// The one node that sends this ID.
    pub sender: Node,
    /// The nodes that read it (DBC receivers).
    pub receivers: &'static [Node],
    /// When it is sent.
    pub timing: Timing,
    /// Its signals, in payload order.
    pub signals: &'static [SignalLayout],
}

const TO_ALL_BUT_CONTROLLER: &[Node] = &[Node::Hand, Node::Flasher];
const TO_ALL_BUT_HAND: &[Node] = &[Node::Controller, Node::Flasher];
const TO_HAND: &[Node] = &[Node::Hand];
const TO_CONTROLLER: &[Node] = &[Node::Controller];
const TO_FLASHER: &[Node] = &[Node::Flasher];

/// Nominal heartbeat period of both nodes.
pub const HEARTBEAT_PERIOD_MS: u16 = 100;
/// A peer whose heartbeat is this late is lost (three missed heartbeats).
pub const HEARTBEAT_TIMEOUT_MS: u16 = 3 * HEARTBEAT_PERIOD_MS;

const FAULT_SIGNALS: &[SignalLayout] = {
    use fields::fault::*;
    &[
        SignalLayout::enumerated("Reason", REASON, FaultReason::VALUES),
        SignalLayout::integer("Detail", DETAIL, ""),
        SignalLayout::enumerated("State", STATE, NodeState::VALUES),
        SignalLayout::integer("Counter", COUNTER, ""),
        SignalLayout::integer("Value", VALUE, ""),
    ]
};

/// The controller's fault report ([`id::CONTROLLER_FAULT`], payload [`fields::fault`]).
pub const CONTROLLER_FAULT: FrameLayout = FrameLayout {
    name: "ControllerFault",
    id: id::CONTROLLER_FAULT,
    dlc: 6,
    sender: Node::Controller,
    receivers: TO_ALL_BUT_CONTROLLER,
    timing: Timing::OnEvent,
    signals: FAULT_SIGNALS,
};

/// The hand's fault report ([`id::HAND_FAULT`], payload [`fields::fault`]).
pub const HAND_FAULT: FrameLayout = FrameLayout {
    name: "HandFault",
    id: id::HAND_FAULT,
    sender: Node::Hand,
    receivers: TO_ALL_BUT_HAND,
    ..CONTROLLER_FAULT
};

/// The controller's heartbeat ([`id::CONTROLLER_HEARTBEAT`], payload
/// [`fields::controller_heartbeat`]).
pub const CONTROLLER_HEARTBEAT: FrameLayout = FrameLayout {
    name: "ControllerHeartbeat",
    id: id::CONTROLLER_HEARTBEAT,
    dlc: 8,
    sender: Node::Controller,
    receivers: TO_ALL_BUT_CONTROLLER,
    timing: Timing::PeriodMs(HEARTBEAT_PERIOD_MS),
    signals: {
        use fields::controller_heartbeat::*;
        &[
            SignalLayout::enumerated("State", STATE, NodeState::VALUES),
            SignalLayout::integer("Counter", COUNTER, ""),
            SignalLayout::enumerated("ActiveSlot", ACTIVE_SLOT, ModelSlot::VALUES),
            SignalLayout::integer("ProtocolVersion", PROTOCOL_VERSION, ""),
            SignalLayout::integer("ModelCrc32", MODEL_CRC32, ""),
        ]
    },
};

/// The hand's heartbeat ([`id::HAND_HEARTBEAT`], payload [`fields::hand_heartbeat`]).
pub const HAND_HEARTBEAT: FrameLayout = FrameLayout {
    name: "HandHeartbeat",
    id: id::HAND_HEARTBEAT,
    dlc: 3,
    sender: Node::Hand,
    receivers: TO_ALL_BUT_HAND,
    timing: Timing::PeriodMs(HEARTBEAT_PERIOD_MS),
    signals: {
        use fields::hand_heartbeat::*;
        &[
            SignalLayout::enumerated("State", STATE, NodeState::VALUES),
            SignalLayout::integer("Counter", COUNTER, ""),
            SignalLayout::integer("ProtocolVersion", PROTOCOL_VERSION, ""),
        ]
    },
};

const fn joint_signals(group: usize) -> [SignalLayout; JOINTS_PER_FRAME] {
    let first = group * JOINTS_PER_FRAME;
    [
        SignalLayout::angle(first),
        SignalLayout::angle(first + 1),
        SignalLayout::angle(first + 2),
        SignalLayout::angle(first + 3),
    ]
}

/// Group `g`'s signals, named after the joints of shared::joints.
const JOINT_SIGNALS: [[SignalLayout; JOINTS_PER_FRAME]; JOINT_GROUPS] = [
    joint_signals(0),
    joint_signals(1),
    joint_signals(2),
    joint_signals(3),
];

const JOINT_TARGETS_0: FrameLayout = FrameLayout {
    name: "JointTargets0",
    id: id::JOINT_TARGETS_BASE,
    dlc: 8,
    sender: Node::Controller,
    receivers: TO_HAND,
    timing: Timing::EveryTick,
    signals: &JOINT_SIGNALS[0],
};

const JOINT_STATES_0: FrameLayout = FrameLayout {
    name: "JointStates0",
    id: id::JOINT_STATES_BASE,
    sender: Node::Hand,
    receivers: TO_CONTROLLER,
    ..JOINT_TARGETS_0
};

/// Joint targets, one frame per group, in group order.
pub const JOINT_TARGETS: [FrameLayout; JOINT_GROUPS] = [
    JOINT_TARGETS_0,
    FrameLayout {
        name: "JointTargets1",
        id: id::JOINT_TARGETS_BASE + 1,
        signals: &JOINT_SIGNALS[1],
        ..JOINT_TARGETS_0
    },
    FrameLayout {
        name: "JointTargets2",
        id: id::JOINT_TARGETS_BASE + 2,
        signals: &JOINT_SIGNALS[2],
        ..JOINT_TARGETS_0
    },
    FrameLayout {
        name: "JointTargets3",
        id: id::JOINT_TARGETS_BASE + 3,
        signals: &JOINT_SIGNALS[3],
        ..JOINT_TARGETS_0
    },
];

/// Joint states, one frame per group, in group order.
pub const JOINT_STATES: [FrameLayout; JOINT_GROUPS] = [
    JOINT_STATES_0,
    FrameLayout {
        name: "JointStates1",
        id: id::JOINT_STATES_BASE + 1,
        signals: &JOINT_SIGNALS[1],
        ..JOINT_STATES_0
    },
    FrameLayout {
        name: "JointStates2",
        id: id::JOINT_STATES_BASE + 2,
        signals: &JOINT_SIGNALS[2],
        ..JOINT_STATES_0
    },
    FrameLayout {
        name: "JointStates3",
        id: id::JOINT_STATES_BASE + 3,
        signals: &JOINT_SIGNALS[3],
        ..JOINT_STATES_0
    },
];

/// DBC names of the touch bits, in the order of shared::joints::TOUCH_NAMES.
const TOUCH_SIGNAL_NAMES: [&str; TOUCH_COUNT] = [
    "Touch_thumb",
    "Touch_index",
    "Touch_middle",
    "Touch_ring",
    "Touch_little",
];
const FAULTY_SIGNAL_NAMES: [&str; TOUCH_COUNT] = [
    "Faulty_thumb",
    "Faulty_index",
    "Faulty_middle",
    "Faulty_ring",
    "Faulty_little",
];

/// The hand's fingertip sensors ([`id::TOUCH`], payload [`fields::touch`]).
pub const TOUCH: FrameLayout = FrameLayout {
    name: "Touch",
    id: id::TOUCH,
    dlc: 3,
    sender: Node::Hand,
    receivers: TO_CONTROLLER,
    timing: Timing::EveryTick,
    signals: {
        use fields::touch::*;
        const fn bit(name: &'static str, field: Field) -> SignalLayout {
            SignalLayout::integer(name, field, "")
        }
        &[
            bit(TOUCH_SIGNAL_NAMES[0], TOUCHED[0]),
            bit(TOUCH_SIGNAL_NAMES[1], TOUCHED[1]),
            bit(TOUCH_SIGNAL_NAMES[2], TOUCHED[2]),
            bit(TOUCH_SIGNAL_NAMES[3], TOUCHED[3]),
            bit(TOUCH_SIGNAL_NAMES[4], TOUCHED[4]),
            bit(FAULTY_SIGNAL_NAMES[0], FAULTY[0]),
            bit(FAULTY_SIGNAL_NAMES[1], FAULTY[1]),
            bit(FAULTY_SIGNAL_NAMES[2], FAULTY[2]),
            bit(FAULTY_SIGNAL_NAMES[3], FAULTY[3]),
            bit(FAULTY_SIGNAL_NAMES[4], FAULTY[4]),
            SignalLayout::integer("Counter", COUNTER, ""),
        ]
    },
};

const TRANSFER_BEGIN_END_SIGNALS: &[SignalLayout] = {
    use fields::transfer_begin_end::*;
    &[
        SignalLayout::integer("Size", SIZE, "byte"),
        SignalLayout::integer("Crc32", CRC32, ""),
    ]
};

/// The flasher's transfer request ([`id::TRANSFER_BEGIN`], payload
/// [`fields::transfer_begin_end`]).
pub const TRANSFER_BEGIN: FrameLayout = FrameLayout {
    name: "TransferBegin",
    id: id::TRANSFER_BEGIN,
    dlc: 8,
    sender: Node::Flasher,
    receivers: TO_CONTROLLER,
    timing: Timing::OnEvent,
    signals: TRANSFER_BEGIN_END_SIGNALS,
};

/// One 6-byte image segment from the flasher ([`id::TRANSFER_DATA`], payload
/// [`fields::transfer_data`]).
pub const TRANSFER_DATA: FrameLayout = FrameLayout {
    name: "TransferData",
    id: id::TRANSFER_DATA,
    signals: {
        use fields::transfer_data::*;
        &[
            SignalLayout::integer("Seq", SEQ, ""),
            SignalLayout::integer("Data0", DATA[0], ""),
            SignalLayout::integer("Data1", DATA[1], ""),
            SignalLayout::integer("Data2", DATA[2], ""),
            SignalLayout::integer("Data3", DATA[3], ""),
            SignalLayout::integer("Data4", DATA[4], ""),
            SignalLayout::integer("Data5", DATA[5], ""),
        ]
    },
    ..TRANSFER_BEGIN
};

/// The flasher's end of transfer, repeating Begin's values ([`id::TRANSFER_END`], payload
/// [`fields::transfer_begin_end`]).
pub const TRANSFER_END: FrameLayout = FrameLayout {
    name: "TransferEnd",
    id: id::TRANSFER_END,
    ..TRANSFER_BEGIN
};

const TRANSFER_ABORT_SIGNALS: &[SignalLayout] = {
    use fields::transfer_abort::*;
    &[
        SignalLayout::enumerated("Reason", REASON, AbortReason::VALUES),
        SignalLayout::integer("Detail", DETAIL, ""),
        SignalLayout::integer("NextSeq", NEXT_SEQ, ""),
        SignalLayout::integer("Value", VALUE, ""),
    ]
};

/// The flasher's abort ([`id::TRANSFER_ABORT_FROM_FLASHER`], payload
/// [`fields::transfer_abort`]).
pub const TRANSFER_ABORT_FROM_FLASHER: FrameLayout = FrameLayout {
    name: "TransferAbortFromFlasher",
    id: id::TRANSFER_ABORT_FROM_FLASHER,
    signals: TRANSFER_ABORT_SIGNALS,
    ..TRANSFER_BEGIN
};

/// The controller's reply to the flasher ([`id::TRANSFER_ACK`], payload
/// [`fields::transfer_ack`]).
pub const TRANSFER_ACK: FrameLayout = FrameLayout {
    name: "TransferAck",
    id: id::TRANSFER_ACK,
    dlc: 8,
    sender: Node::Controller,
    receivers: TO_FLASHER,
    timing: Timing::OnEvent,
    signals: {
        use fields::transfer_ack::*;
        &[
            SignalLayout::enumerated("Status", STATUS, AckStatus::VALUES),
            SignalLayout::integer("Window", WINDOW, ""),
            SignalLayout::integer("NextSeq", NEXT_SEQ, ""),
            SignalLayout::integer("Crc32", CRC32, ""),
        ]
    },
};

/// The controller's abort ([`id::TRANSFER_ABORT_FROM_CONTROLLER`], payload
/// [`fields::transfer_abort`]).
pub const TRANSFER_ABORT_FROM_CONTROLLER: FrameLayout = FrameLayout {
    name: "TransferAbortFromController",
    id: id::TRANSFER_ABORT_FROM_CONTROLLER,
    signals: TRANSFER_ABORT_SIGNALS,
    ..TRANSFER_ACK
};

/// Every frame of the protocol, in ID order.
pub const FRAMES: [&FrameLayout; 19] = [
    &CONTROLLER_FAULT,
    &HAND_FAULT,
    &CONTROLLER_HEARTBEAT,
    &HAND_HEARTBEAT,
    &JOINT_TARGETS[0],
    &JOINT_TARGETS[1],
    &JOINT_TARGETS[2],
    &JOINT_TARGETS[3],
    &TOUCH,
    &JOINT_STATES[0],
    &JOINT_STATES[1],
    &JOINT_STATES[2],
    &JOINT_STATES[3],
    &TRANSFER_ACK,
    &TRANSFER_ABORT_FROM_CONTROLLER,
    &TRANSFER_BEGIN,
    &TRANSFER_DATA,
    &TRANSFER_END,
    &TRANSFER_ABORT_FROM_FLASHER,
];

/// The frames of one control cycle at their worst: every tick's targets, touch and
/// states, plus both heartbeats as if one of each fell into every cycle. The bus-load
/// test (`shared/tests/protocol_bus_load.rs`) sums these.
pub const CONTROL_CYCLE_FRAMES: [&FrameLayout; 11] = [
    &CONTROLLER_HEARTBEAT,
    &HAND_HEARTBEAT,
    &JOINT_TARGETS[0],
    &JOINT_TARGETS[1],
    &JOINT_TARGETS[2],
    &JOINT_TARGETS[3],
    &TOUCH,
    &JOINT_STATES[0],
    &JOINT_STATES[1],
    &JOINT_STATES[2],
    &JOINT_STATES[3],
];

/// The layout of frame `id`, if the protocol defines it.
pub fn frame_layout(id: u16) -> Option<&'static FrameLayout> {
    FRAMES.iter().copied().find(|layout| layout.id == id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joints::TOUCH_NAMES;

    #[test]
    fn frames_are_sorted_unique_and_fit_their_dlc() {
        assert!(FRAMES.windows(2).all(|w| w[0].id < w[1].id));
        for frame in FRAMES {
            assert!(frame.id <= 0x7FF && frame.dlc <= 8, "{}", frame.name);
            for s in frame.signals {
                assert!(s.field.end_byte() <= frame.dlc, "{}.{}", frame.name, s.name);
            }
            // No two signals overlap.
            let mut used = 0u64;
            for s in frame.signals {
                let mask = ((1u64 << s.field.bits()) - 1) << s.field.start_bit();
                assert_eq!(used & mask, 0, "{}.{} overlaps", frame.name, s.name);
                used |= mask;
            }
        }
    }

    #[test]
    fn every_tick_frames_are_in_the_cycle_list() {
        for frame in FRAMES {
            let listed = CONTROL_CYCLE_FRAMES.iter().any(|f| f.id == frame.id);
            let cyclic = !matches!(frame.timing, Timing::OnEvent);
            assert_eq!(listed, cyclic, "{}", frame.name);
        }
    }

    #[test]
    fn touch_signal_names_follow_the_sensor_names() {
        for (i, name) in TOUCH_NAMES.iter().enumerate() {
            assert_eq!(TOUCH_SIGNAL_NAMES[i].strip_prefix("Touch_"), Some(*name));
            assert_eq!(FAULTY_SIGNAL_NAMES[i].strip_prefix("Faulty_"), Some(*name));
        }
    }
}
