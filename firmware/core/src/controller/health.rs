//! Health: CAN bus-off and its recovery, the hand's timeouts (joint states, touch,
//! heartbeat), fault frames when a fault starts and `Cleared` when the last one ends, the
//! controller's heartbeat (with overruns), and the watchdog, fed only while ticks come.

use myogrip_shared::protocol::{
    ControllerHeartbeat, DETAIL_NONE, FaultReason, HEARTBEAT_PERIOD_MS, Message, Node, NodeState,
    PROTOCOL_VERSION,
};

use super::{ActiveFault, BusHealth, CanBus, Controller, ModelFlash, Watchdog, safety};

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    pub(super) fn check_bus_off(&mut self) {
        if self.bus.is_bus_off() {
            if !self.in_bus_off {
                self.in_bus_off = true;
                self.counters.bus_off = self.counters.bus_off.saturating_add(1);
                self.bus.start_recovery();
            }
        } else if self.in_bus_off {
            self.in_bus_off = false;
            let count = u16::try_from(self.counters.bus_off).unwrap_or(u16::MAX);
            self.fault_frame(FaultReason::BusOffRecovered, DETAIL_NONE, count);
        }
    }

    pub(super) fn update_hand_faults(&mut self, now_us: u64) {
        let late = |last: u64, timeout: u64| now_us.saturating_sub(last) > timeout;
        let peer = self.peer_timeout_us;
        for (g, &last) in (0u8..).zip(&self.last_joint_state_us) {
            self.faults
                .set(ActiveFault::JointStateTimeout(g), late(last, peer));
        }
        self.faults
            .set(ActiveFault::TouchTimeout, late(self.last_touch_us, peer));
        let hb = u64::from(safety::HAND_HEARTBEAT_TIMEOUT_MS) * 1000;
        self.faults.set(
            ActiveFault::HandHeartbeatLost,
            late(self.last_heartbeat_us, hb),
        );
        self.faults.set(ActiveFault::NoModel, self.active.is_none());
        let hand_down = matches!(
            self.hand_state,
            Some(NodeState::Fault | NodeState::SafeHold)
        );
        self.faults.set(
            ActiveFault::HandNotOperational,
            hand_down || self.hand_fault,
        );
    }

    /// A fault frame for every fault that started; `Cleared` when the last one ended.
    pub(super) fn report_faults(&mut self, now_us: u64) {
        let started = self.faults.minus(self.reported);
        let had_any = !self.reported.is_empty();
        self.reported = self.faults;
        for fault in ActiveFault::ALL {
            if started.contains(fault) {
                let (reason, detail, value) = self.describe(fault, now_us);
                self.fault_frame(reason, detail, value);
            }
        }
        if had_any && self.faults.is_empty() {
            self.fault_frame(FaultReason::Cleared, DETAIL_NONE, 0);
        }
    }

    fn describe(&self, fault: ActiveFault, now_us: u64) -> (FaultReason, u8, u16) {
        let since = |last: u64| ms_u16(now_us.saturating_sub(last));
        let emg_ms = |ticks: u32| ms_u16(u64::from(ticks) * u64::from(self.period_us));
        match fault {
            ActiveFault::EmgFlat(ch) => {
                let ticks = self.active.as_ref().map_or(0, |a| {
                    a.emg.flat.get(usize::from(ch)).map_or(0, |d| d.bad_ticks())
                });
                (FaultReason::EmgFlat, ch, emg_ms(ticks))
            }
            ActiveFault::EmgSaturated(ch) => {
                let ticks = self.active.as_ref().map_or(0, |a| {
                    a.emg
                        .saturated
                        .get(usize::from(ch))
                        .map_or(0, |d| d.bad_ticks())
                });
                (FaultReason::EmgSaturated, ch, emg_ms(ticks))
            }
            ActiveFault::JointStateTimeout(g) => {
                let last = self
                    .last_joint_state_us
                    .get(usize::from(g))
                    .copied()
                    .unwrap_or(0);
                (FaultReason::JointStateTimeout, g, since(last))
            }
            ActiveFault::TouchTimeout => (
                FaultReason::TouchTimeout,
                DETAIL_NONE,
                since(self.last_touch_us),
            ),
            ActiveFault::HandHeartbeatLost => (
                FaultReason::HeartbeatLost,
                Node::Hand.to_u8(),
                since(self.last_heartbeat_us),
            ),
            ActiveFault::NoModel => (self.no_model.0, self.no_model.1, 0),
            ActiveFault::HandNotOperational => {
                let detail = match self.hand_state {
                    Some(s @ (NodeState::Fault | NodeState::SafeHold)) => s.to_u8(),
                    _ => DETAIL_NONE,
                };
                (FaultReason::HandNotOperational, detail, 0)
            }
            ActiveFault::NetworkStep => (FaultReason::NetworkStepFailed, DETAIL_NONE, 0),
        }
    }

    pub(super) fn heartbeat(&mut self, now_us: u64) {
        if now_us < self.next_heartbeat_us {
            return;
        }
        let period = u64::from(HEARTBEAT_PERIOD_MS) * 1000;
        self.next_heartbeat_us = self.next_heartbeat_us.saturating_add(period);
        if self.next_heartbeat_us <= now_us {
            self.next_heartbeat_us = now_us.saturating_add(period);
        }
        let hb = ControllerHeartbeat {
            state: self.state(),
            counter: self.heartbeat_counter,
            active_slot: self.active_slot(),
            protocol_version: PROTOCOL_VERSION,
            model_crc32: self.active_model_crc(),
        };
        self.heartbeat_counter = self.heartbeat_counter.wrapping_add(1);
        self.queue(&Message::ControllerHeartbeat(hb));
        // Overruns are reported at most once per heartbeat period, so they cannot flood.
        let overruns = self.counters.bus_errors.overrun;
        if overruns != self.overruns_reported {
            self.overruns_reported = overruns;
            let value = u16::try_from(overruns).unwrap_or(u16::MAX);
            self.fault_frame(FaultReason::RxOverrun, DETAIL_NONE, value);
        }
    }

    /// `TickOverrun` (value: µs since the last tick, saturating) once per gap in which no
    /// tick came for [`safety::WATCHDOG_MAX_TICK_GAP_TICKS`] periods (a flash stall, a
    /// stopped ADC).
    pub(super) fn report_tick_overrun(&mut self, now_us: u64) {
        let since = now_us.saturating_sub(self.last_tick_us);
        if !self.ticks_stopped(now_us) {
            self.tick_overrun_reported = false;
        } else if !self.tick_overrun_reported && self.schedule.is_some() {
            self.tick_overrun_reported = true;
            let value = u16::try_from(since).unwrap_or(u16::MAX);
            self.fault_frame(FaultReason::TickOverrun, DETAIL_NONE, value);
        }
    }

    /// No tick for [`safety::WATCHDOG_MAX_TICK_GAP_TICKS`] control periods: the loop that
    /// ticks has stopped (the watchdog is not fed, a trial fails, `TickOverrun` is sent).
    pub(super) fn ticks_stopped(&self, now_us: u64) -> bool {
        let gap = u64::from(safety::WATCHDOG_MAX_TICK_GAP_TICKS) * u64::from(self.period_us);
        now_us.saturating_sub(self.last_tick_us) > gap
    }

    pub(super) fn feed_watchdog(&mut self, now_us: u64) {
        if !self.ticks_stopped(now_us) {
            self.watchdog.feed();
            self.counters.watchdog_feeds = self.counters.watchdog_feeds.saturating_add(1);
        }
    }
}

/// µs as whole ms, saturated to `u16` (the fault frame's value).
fn ms_u16(us: u64) -> u16 {
    u16::try_from(us / 1000).unwrap_or(u16::MAX)
}
