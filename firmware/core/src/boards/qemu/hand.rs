//! The hand as a script: what the joint motor nodes and touch sensors would send, pushed
//! into the board's scripted bus — joint states echoing the targets (a perfect motor),
//! a touch frame per tick and a heartbeat every 100 ms — so the controller runs with no
//! hand fault.
use myogrip_shared::protocol::{
    HEARTBEAT_PERIOD_MS, HandHeartbeat, JointAngles, Message, NodeState, PROTOCOL_VERSION, Touch,
    TouchMask,
};

use super::QemuController;

#[derive(Default)]
pub struct ScriptedHand {
    next_heartbeat_us: u64,
    counter: u8,
    /// Frames the bus could not take (its queue was full).
    pub dropped: u32,
}

impl ScriptedHand {
    /// The frames of one control cycle: touch (`mask`, bit i = sensor i) and the joint
    /// states at the controller's current targets.
    pub fn cycle(&mut self, dev: &mut QemuController, mask: u8) {
        let touch = Touch {
            touched: TouchMask::from_bits(mask & 0x1F).unwrap_or(TouchMask::EMPTY),
            faulty: TouchMask::EMPTY,
            counter: self.counter,
        };
        self.counter = self.counter.wrapping_add(1);
        self.push(dev, Message::Touch(touch));
        for group in JointAngles::split(dev.targets()) {
            self.push(dev, Message::JointStates(group));
        }
    }

    /// The heartbeat, when due at `now_us`.
    pub fn heartbeat(&mut self, dev: &mut QemuController, now_us: u64) {
        if now_us < self.next_heartbeat_us {
            return;
        }
        self.next_heartbeat_us = now_us + u64::from(HEARTBEAT_PERIOD_MS) * 1_000;
        let beat = HandHeartbeat {
            state: NodeState::Operational,
            counter: self.counter,
            protocol_version: PROTOCOL_VERSION,
        };
        self.push(dev, Message::HandHeartbeat(beat));
    }

    fn push(&mut self, dev: &mut QemuController, msg: Message) {
        if !dev.bus_mut().push_message(&msg) {
            self.dropped = self.dropped.saturating_add(1);
        }
    }
}
