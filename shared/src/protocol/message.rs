//! [`Message`]: every frame of the protocol as one value.

use super::layout::{self, FrameLayout};
use super::types::{
    ControllerHeartbeat, Fault, HandHeartbeat, JOINT_GROUPS, JointAngles, Touch, TransferAbort,
    TransferAck, TransferBegin, TransferData, TransferEnd,
};

/// One decoded frame. Each variant has exactly one CAN ID (the joint variants one per
/// group), so the sender is implied by the variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Message {
    /// Controller → hand and flasher: a fault, or that its faults cleared.
    ControllerFault(Fault),
    /// Hand → controller and flasher: a fault, or that its faults cleared.
    HandFault(Fault),
    /// Controller → hand and flasher, every [`HEARTBEAT_PERIOD_MS`](super::HEARTBEAT_PERIOD_MS).
    ControllerHeartbeat(ControllerHeartbeat),
    /// Hand → controller and flasher, every [`HEARTBEAT_PERIOD_MS`](super::HEARTBEAT_PERIOD_MS).
    HandHeartbeat(HandHeartbeat),
    /// Controller → hand, every tick.
    JointTargets(JointAngles),
    /// Hand → controller, every tick: measured angles.
    JointStates(JointAngles),
    /// Hand → controller, every tick.
    Touch(Touch),
    /// Flasher → controller: start a model transfer.
    TransferBegin(TransferBegin),
    /// Flasher → controller: one image segment.
    TransferData(TransferData),
    /// Flasher → controller: all segments sent.
    TransferEnd(TransferEnd),
    /// Flasher → controller: the flasher gives up the transfer.
    TransferAbortFromFlasher(TransferAbort),
    /// Controller → flasher: flow control and completion.
    TransferAck(TransferAck),
    /// Controller → flasher: the controller refuses or ends the transfer.
    TransferAbortFromController(TransferAbort),
}

impl Message {
    /// The layout (ID, DLC, signals) this message is sent with.
    pub const fn layout(&self) -> &'static FrameLayout {
        match self {
            Message::ControllerFault(_) => &layout::CONTROLLER_FAULT,
            Message::HandFault(_) => &layout::HAND_FAULT,
            Message::ControllerHeartbeat(_) => &layout::CONTROLLER_HEARTBEAT,
            Message::HandHeartbeat(_) => &layout::HAND_HEARTBEAT,
            Message::JointTargets(a) => &layout::JOINT_TARGETS[a.group.index() as usize],
            Message::JointStates(a) => &layout::JOINT_STATES[a.group.index() as usize],
            Message::Touch(_) => &layout::TOUCH,
            Message::TransferBegin(_) => &layout::TRANSFER_BEGIN,
            Message::TransferData(_) => &layout::TRANSFER_DATA,
            Message::TransferEnd(_) => &layout::TRANSFER_END,
            Message::TransferAbortFromFlasher(_) => &layout::TRANSFER_ABORT_FROM_FLASHER,
            Message::TransferAck(_) => &layout::TRANSFER_ACK,
            Message::TransferAbortFromController(_) => &layout::TRANSFER_ABORT_FROM_CONTROLLER,
        }
    }

    /// The 11-bit CAN ID.
    pub const fn id(&self) -> u16 {
        self.id_dlc().0
    }

    /// The ID and data length of [`Message::layout`], as constants: what the encoder
    /// needs at run time. Reading them through `layout()` would keep every layout, with
    /// its DBC signal descriptions (≈ 5 KB), in a firmware image.
    pub const fn id_dlc(&self) -> (u16, u8) {
        const fn of(layout: &FrameLayout) -> (u16, u8) {
            (layout.id, layout.dlc)
        }
        const fn groups(layouts: &[FrameLayout; JOINT_GROUPS]) -> [(u16, u8); JOINT_GROUPS] {
            let mut table = [(0, 0); JOINT_GROUPS];
            let mut g = 0;
            while g < JOINT_GROUPS {
                table[g] = of(&layouts[g]);
                g += 1;
            }
            table
        }
        const TARGETS: [(u16, u8); JOINT_GROUPS] = groups(&layout::JOINT_TARGETS);
        const STATES: [(u16, u8); JOINT_GROUPS] = groups(&layout::JOINT_STATES);
        match self {
            Message::ControllerFault(_) => const { of(&layout::CONTROLLER_FAULT) },
            Message::HandFault(_) => const { of(&layout::HAND_FAULT) },
            Message::ControllerHeartbeat(_) => const { of(&layout::CONTROLLER_HEARTBEAT) },
            Message::HandHeartbeat(_) => const { of(&layout::HAND_HEARTBEAT) },
            Message::JointTargets(a) => TARGETS[a.group.index() as usize],
            Message::JointStates(a) => STATES[a.group.index() as usize],
            Message::Touch(_) => const { of(&layout::TOUCH) },
            Message::TransferBegin(_) => const { of(&layout::TRANSFER_BEGIN) },
            Message::TransferData(_) => const { of(&layout::TRANSFER_DATA) },
            Message::TransferEnd(_) => const { of(&layout::TRANSFER_END) },
            Message::TransferAbortFromFlasher(_) => {
                const { of(&layout::TRANSFER_ABORT_FROM_FLASHER) }
            }
            Message::TransferAck(_) => const { of(&layout::TRANSFER_ACK) },
            Message::TransferAbortFromController(_) => {
                const { of(&layout::TRANSFER_ABORT_FROM_CONTROLLER) }
            }
        }
    }
}
