//! The transmit queue: frames waiting for the CAN port ([`TX_QUEUE_LEN`], the oldest
//! dropped when full), the counted transmit call the tick's direct hand-over and the flush
//! share, and fault frames.

use myogrip_shared::protocol::{self, Fault, FaultReason, Message};

use super::{BusHealth, CanBus, Controller, Counters, ModelFlash, TX_QUEUE_LEN, Watchdog};

/// Transmit calls one flush makes at most: a frame the port swaps out comes round again, so
/// a bound keeps a flush short.
pub(super) const FLUSH_ATTEMPTS: usize = 2 * TX_QUEUE_LEN;

/// One transmit call, counted (the tick's direct hand-over and `flush` share it): a frame
/// the port took (`tx_frames`, and the one it swapped out), or a bus error (`bus_errors`);
/// `Err` when the frame was not taken.
pub(super) fn transmit_counted<B: CanBus>(
    bus: &mut B,
    counters: &mut Counters,
    frame: &B::Frame,
) -> Result<Option<B::Frame>, ()> {
    match bus.transmit(frame) {
        Ok(replaced) => {
            counters.tx_frames = counters.tx_frames.saturating_add(1);
            Ok(replaced)
        }
        Err(nb::Error::WouldBlock) => Err(()),
        Err(nb::Error::Other(e)) => {
            counters.bus_errors.count(embedded_can::Error::kind(&e));
            Err(())
        }
    }
}

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    pub(super) fn queue(&mut self, msg: &Message) {
        if let Some(frame) = protocol::encode::<B::Frame>(msg) {
            self.queue_frame(frame);
        }
    }

    /// Appends `frame` to the transmit queue, dropping the oldest when it is full.
    pub(super) fn queue_frame(&mut self, frame: B::Frame) {
        if self.tx.is_full() {
            let _ = self.tx.pop_front();
            self.counters.tx_dropped = self.counters.tx_dropped.saturating_add(1);
        }
        let _ = self.tx.push_back(frame);
    }

    /// Hands queued frames to the port until it is full. A frame the port swaps out
    /// (lower priority, not yet sent) goes back to the end of the queue.
    pub(super) fn flush(&mut self) {
        self.flush_attempts(FLUSH_ATTEMPTS);
    }

    /// [`Controller::flush`] with at most `attempts` transmit calls.
    pub(super) fn flush_attempts(&mut self, attempts: usize) {
        for _ in 0..attempts {
            let Some(frame) = self.tx.front() else {
                return;
            };
            match transmit_counted(&mut self.bus, &mut self.counters, frame) {
                Ok(replaced) => {
                    let _ = self.tx.pop_front();
                    if let Some(replaced) = replaced {
                        let _ = self.tx.push_back(replaced);
                    }
                }
                Err(()) => return,
            }
        }
    }

    pub(super) fn fault_frame(&mut self, reason: FaultReason, detail: u8, value: u16) {
        let fault = Fault {
            reason,
            detail,
            state: self.state(),
            counter: self.fault_counter,
            value,
        };
        self.fault_counter = self.fault_counter.wrapping_add(1);
        self.queue(&Message::ControllerFault(fault));
    }
}

#[cfg(test)]
mod tests {
    //! The tick's direct hand-over of its target frames against what it replaces: queue
    //! every frame, then flush.

    use super::*;
    use crate::controller::DeviceConfig;
    use crate::controller::sim::{SimFlash, SimWatchdog};
    use embedded_can::{ErrorKind, Frame, StandardId};
    use myogrip_shared::protocol::{JointAngles, RawFrame};
    use std::collections::VecDeque;

    /// What the port does with one transmit call.
    #[derive(Clone, Copy, Debug)]
    enum Port {
        /// Takes the frame.
        Accept,
        /// Takes it and hands back a lower-priority frame it held.
        Swap,
        /// Full.
        Full,
        /// A bus error.
        Fail,
    }

    /// A port that follows a script (then is full) and records what it was given.
    struct ScriptedPort {
        script: VecDeque<Port>,
        given: Vec<RawFrame>,
        swapped: u16,
    }

    impl embedded_can::nb::Can for ScriptedPort {
        type Frame = RawFrame;
        type Error = ErrorKind;

        fn transmit(&mut self, frame: &RawFrame) -> nb::Result<Option<RawFrame>, ErrorKind> {
            match self.script.pop_front().unwrap_or(Port::Full) {
                Port::Accept => {
                    self.given.push(*frame);
                    Ok(None)
                }
                Port::Swap => {
                    self.given.push(*frame);
                    self.swapped += 1;
                    let id = StandardId::new(0x700 + self.swapped).unwrap();
                    Ok(Some(RawFrame::new(id, &[1, 2]).unwrap()))
                }
                Port::Full => Err(nb::Error::WouldBlock),
                Port::Fail => Err(nb::Error::Other(ErrorKind::Bit)),
            }
        }

        fn receive(&mut self) -> nb::Result<RawFrame, ErrorKind> {
            Err(nb::Error::WouldBlock)
        }
    }

    impl BusHealth for ScriptedPort {}

    type Device = Controller<ScriptedPort, SimFlash<16384, 8, 2048>, SimWatchdog>;

    fn device(script: &[Port], queued: usize) -> Device {
        let port = ScriptedPort {
            script: script.iter().copied().collect(),
            given: Vec::new(),
            swapped: 0,
        };
        let config = DeviceConfig::PAPER;
        let mut dev = Controller::new(port, SimFlash::new(), SimWatchdog::default(), config, 0);
        dev.tx.clear();
        dev.counters = Counters::default();
        dev.targets.0 = core::array::from_fn(|j| j as i16 * 111 - 700);
        for k in 0..queued {
            let id = StandardId::new(0x600 + k as u16).unwrap();
            dev.queue_frame(RawFrame::new(id, &[k as u8]).unwrap());
        }
        dev
    }

    /// What the tick did before: every frame queued, then one flush.
    fn queue_then_flush(dev: &mut Device) {
        let targets = dev.targets.0;
        for group in JointAngles::split(&targets) {
            dev.queue(&Message::JointTargets(group));
        }
        dev.flush();
    }

    fn outcome(mut dev: Device) -> (Vec<RawFrame>, Vec<RawFrame>, Counters) {
        let queue = core::iter::from_fn(|| dev.tx.pop_front()).collect();
        (core::mem::take(&mut dev.bus.given), queue, dev.counters)
    }

    #[test]
    fn target_frames_reach_the_port_as_queue_then_flush_sends_them() {
        let kinds = [Port::Accept, Port::Swap, Port::Full, Port::Fail];
        let mut cases = 0;
        for queued in [0, 1, TX_QUEUE_LEN - 2, TX_QUEUE_LEN] {
            for n in 0..=6u32 {
                for code in 0..kinds.len().pow(n) {
                    let script: Vec<Port> = (0..n)
                        .map(|i| kinds[code / kinds.len().pow(i) % kinds.len()])
                        .collect();
                    let mut direct = device(&script, queued);
                    direct.send_targets();
                    let mut reference = device(&script, queued);
                    queue_then_flush(&mut reference);
                    assert_eq!(
                        outcome(direct),
                        outcome(reference),
                        "{script:?}, {queued} queued"
                    );
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 4 * (1 + 4 + 16 + 64 + 256 + 1024 + 4096));
    }
}
