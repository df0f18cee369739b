//! The trial of a new model (MCUboot's test-then-confirm): a model that runs for the first
//! time has its trial mark on flash; it is confirmed (the confirm mark) after
//! [`safety::TRIAL_MS`] of healthy operation — ticks on time, no network step, bus or
//! hand fault, and the hand heard from — and reverted to the other slot on such a fault.
//! A reset during the trial reverts too: boot does not run a slot that was tried and never
//! confirmed ([`super::slots`]). EMG faults are the electrodes', not the model's: they
//! restart the healthy period instead of ending the trial. While a model is on trial no
//! transfer may begin, since it would erase the only confirmed model. A device without a
//! model confirms the first one it receives at once: a trial could only revert to nothing.

use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::protocol::{DETAIL_NONE, FaultReason};

use super::boot::{SlotStatus, idle_schedule};
use super::slots;
use super::{ActiveFault, BusHealth, CanBus, Controller, FaultSet, ModelFlash, Watchdog, safety};

/// A trial in progress.
#[derive(Clone, Copy, Debug)]
pub(super) struct Trial {
    /// Start of the current healthy period.
    healthy_since_us: u64,
    /// The hand has sent a heartbeat since the trial began: only then do its silences
    /// count, and only then can the trial end well.
    hand_heard: bool,
}

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    pub(super) fn start_trial(&mut self, now_us: u64) {
        self.trial = Some(Trial {
            healthy_since_us: now_us,
            hand_heard: false,
        });
    }

    /// Whether the active model runs on trial.
    pub fn on_trial(&self) -> bool {
        self.trial.is_some()
    }

    pub(super) fn trial_heard_hand(&mut self) {
        if let Some(t) = self.trial.as_mut() {
            t.hand_heard = true;
        }
    }

    /// Once per poll: confirm, revert, or wait.
    #[inline(never)]
    pub(super) fn check_trial(&mut self, now_us: u64) {
        let Some(trial) = self.trial else {
            return;
        };
        let hand_silent = trial.hand_heard && self.faults.intersects(FaultSet::HAND_SILENT);
        let failed = self.faults.intersects(FaultSet::TRIAL_FAILURES)
            || hand_silent
            || self.in_bus_off
            || self.ticks_stopped(now_us);
        if failed {
            return self.revert(now_us);
        }
        if self.faults.intersects(FaultSet::EMG) || !trial.hand_heard {
            self.trial = Some(Trial {
                healthy_since_us: now_us,
                ..trial
            });
            return;
        }
        if now_us.saturating_sub(trial.healthy_since_us) < u64::from(safety::TRIAL_MS) * 1000 {
            return;
        }
        self.trial = None;
        let (Some(a), Some(geometry)) = (self.active.as_ref(), self.geometry) else {
            return;
        };
        let (slot, seq, len) = (a.slot, a.seq, a.image_len);
        // A confirm mark that does not get written leaves the model running unconfirmed:
        // the next boot reverts it, which is the safe side.
        if slots::write_mark(&mut self.flash, &geometry, slot, len, true).is_ok() {
            self.boot.set(slot, SlotStatus::Active { seq });
        }
    }

    /// Ends a failed trial: the model stops, its slot is reverted (it never runs again),
    /// `ModelReverted` goes on the bus, and the other slot's model runs if it is valid.
    fn revert(&mut self, now_us: u64) {
        self.trial = None;
        let Some(a) = self.active.take() else {
            return;
        };
        self.boot.set(a.slot, SlotStatus::Reverted { seq: a.seq });
        self.fault_frame(FaultReason::ModelReverted, a.slot.wire().to_u8(), 0);
        let other = a.slot.other();
        let status = match self.geometry {
            Some(g) => match slots::read_header(&mut self.flash, &g, other) {
                Ok(h) => self.load(other, &h, now_us, false),
                Err(e) => SlotStatus::Invalid(e),
            },
            None => SlotStatus::Invalid(slots::SlotError::ReadFailed),
        };
        self.boot.set(other, status);
        if self.active.is_none() {
            self.no_model = (FaultReason::NoModel, DETAIL_NONE);
            self.schedule = idle_schedule(&self.config);
            self.apply_timing(DEFAULT_CONTROL_PERIOD_US);
        }
        self.faults.set(ActiveFault::NoModel, self.active.is_none());
    }
}
