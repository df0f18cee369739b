//! Boot and slot activation: the scan of both A/B slots at boot, loading a committed slot
//! into the RAM buffer, activating a decoded and compatible model (from rest), and the
//! period-dependent limits of the schedule that runs. The transfer ([`super::transfer`])
//! writes slots and calls [`Controller::activate_buffer`].

use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::emg::{FeatureExtractor, TickSchedule};
use myogrip_shared::model::verify::SignatureError;
use myogrip_shared::model::{Model, ModelError};
use myogrip_shared::network::{NetState, PackedNet};
use myogrip_shared::protocol::FaultReason;

use super::emg_monitor::EmgMonitor;
use super::slots::{self, SlotHeader};
use super::{
    Active, ActiveFault, BusHealth, CanBus, Controller, DeviceConfig, FaultSet, Incompatibility,
    ModelFlash, SlotError, SlotId, Watchdog, compat, safety, signing,
};

/// What boot (or the last reload) found in a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SlotStatus {
    /// Not examined (the other slot's newer model was valid, and this one's header is not).
    NotRead,
    /// The slot's flash data is not a committed image.
    Invalid(SlotError),
    /// The image is intact but the model decoder refuses it.
    ModelInvalid(ModelError),
    /// The model is valid but this device cannot run it.
    Incompatible(Incompatibility),
    /// The model is not signed by the clinic's key this firmware trusts (a slot that
    /// something other than a verified transfer wrote, or a firmware built with another
    /// key).
    Unverified(SignatureError),
    /// Committed, with a lower sequence than the active slot; not verified.
    Standby { seq: u32 },
    /// Stored, verified and committed by a transfer; runs at the next safe moment (and,
    /// being the newest, after a reboot).
    Pending { seq: u32 },
    /// The model that runs, on trial: confirmed after [`safety::TRIAL_MS`] of healthy
    /// operation, reverted on a fault or a reset before that.
    Trial { seq: u32 },
    /// Tried and never confirmed (a fault or a reset ended its trial): not run again.
    Reverted { seq: u32 },
    /// The model that runs.
    Active { seq: u32 },
}

/// The scan of both slots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BootReport {
    pub a: SlotStatus,
    pub b: SlotStatus,
}

impl BootReport {
    pub fn slot(&self, slot: SlotId) -> SlotStatus {
        match slot {
            SlotId::A => self.a,
            SlotId::B => self.b,
        }
    }

    pub(super) fn set(&mut self, slot: SlotId, status: SlotStatus) {
        match slot {
            SlotId::A => self.a = status,
            SlotId::B => self.b = status,
        }
    }
}

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    /// Period-dependent limits for the current schedule.
    pub(super) fn apply_timing(&mut self, period_us: u32) {
        self.period_us = period_us;
        self.step_limit = safety::step_per_tick(self.config.max_target_rate_cdeg_per_s, period_us);
        let ticks = u64::from(safety::PEER_TIMEOUT_TICKS) * u64::from(period_us);
        let floor = u64::from(safety::PEER_TIMEOUT_MIN_MS) * 1000;
        self.peer_timeout_us = ticks.max(floor);
    }

    /// Boot scan: headers of both slots, then the committed ones newest first until one
    /// loads.
    pub(super) fn scan(&mut self, now_us: u64) {
        let Some(geometry) = self.geometry else {
            self.boot.set(
                SlotId::A,
                SlotStatus::Invalid(SlotError::BadLength { len: 0 }),
            );
            self.boot.set(
                SlotId::B,
                SlotStatus::Invalid(SlotError::BadLength { len: 0 }),
            );
            return;
        };
        let mut headers: [Option<SlotHeader>; 2] = [None, None];
        for (i, slot) in SlotId::BOTH.into_iter().enumerate() {
            match slots::read_header(&mut self.flash, &geometry, slot) {
                Ok(h) => headers[i] = Some(h),
                Err(e) => self.boot.set(slot, SlotStatus::Invalid(e)),
            }
        }
        // Newest first (serial-number order, so a sequence that wrapped is still newer); a
        // tie (never written by this code) prefers A.
        let order = match (headers[0], headers[1]) {
            (Some(a), Some(b)) if slots::seq_newer(b.seq, a.seq) => [1, 0],
            (None, Some(_)) => [1, 0],
            _ => [0, 1],
        };
        if let Some(newest) = headers[order[0]] {
            self.max_seq = newest.seq;
        }
        for i in order {
            let (Some(header), Some(slot)) = (headers[i], SlotId::BOTH.get(i).copied()) else {
                continue;
            };
            if self.active.is_some() {
                self.boot.set(slot, SlotStatus::Standby { seq: header.seq });
                continue;
            }
            let status = self.load(slot, &header, now_us, true);
            self.boot.set(slot, status);
            if self.active.is_none() && self.no_model.0 == FaultReason::NoModel {
                // The newest refused slot names the reason.
                self.no_model = match status {
                    SlotStatus::ModelInvalid(e) => (FaultReason::ModelRejected, e.code()),
                    SlotStatus::Incompatible(i) => (FaultReason::ModelIncompatible, i.code()),
                    SlotStatus::Unverified(e) => {
                        (FaultReason::ModelRejected, signing::abort_reason(e).to_u8())
                    }
                    _ => self.no_model,
                };
            }
        }
        self.faults.set(ActiveFault::NoModel, self.active.is_none());
    }

    /// Reads a committed slot into the buffer and, if it is valid and compatible, makes it
    /// the active model (from rest): a confirmed one as it is, one that never ran on trial
    /// (its trial mark written first, so that a reset reverts it); one tried and never
    /// confirmed not at all.
    ///
    /// `verify_signature`: check the signature first, at once (≈ 2 M instructions). Boot
    /// does; a trial's revert does not, while the hand waits: the slot it goes back to
    /// holds the model that ran before the trial, verified when it was written and at the
    /// boot that loaded it.
    pub(super) fn load(
        &mut self,
        slot: SlotId,
        header: &SlotHeader,
        now_us: u64,
        verify_signature: bool,
    ) -> SlotStatus {
        let Some(geometry) = self.geometry else {
            return SlotStatus::Invalid(SlotError::ReadFailed);
        };
        if let Err(e) = slots::read_image(&mut self.flash, &geometry, slot, header, &mut self.buf) {
            return SlotStatus::Invalid(e);
        }
        let marks = match slots::read_marks(&mut self.flash, &geometry, slot, header) {
            Ok(m) => m,
            Err(e) => return SlotStatus::Invalid(e),
        };
        if marks.tried && !marks.confirmed {
            return SlotStatus::Reverted { seq: header.seq };
        }
        // read_image succeeded, so the length fits the buffer.
        let len = usize::try_from(header.len).unwrap_or(0);
        // Checked again at boot (nothing ticks yet): only a signed model runs, whatever
        // wrote the slot.
        let image = self.buf.get(..len).unwrap_or_default();
        if verify_signature && let Err(e) = signing::check(image, self.trusted.as_ref()) {
            return SlotStatus::Unverified(e);
        }
        if !marks.tried {
            // Checked before the mark: a model that cannot run is refused, not tried.
            if let Err(status) = self.check_buffer(len) {
                return status;
            }
            if let Err(e) = slots::write_mark(&mut self.flash, &geometry, slot, header.len, false) {
                return SlotStatus::Invalid(e);
            }
        }
        match self.activate_buffer(slot, header.seq, header.image_crc, len) {
            Ok(()) if marks.confirmed => SlotStatus::Active { seq: header.seq },
            Ok(()) => {
                self.start_trial(now_us);
                SlotStatus::Trial { seq: header.seq }
            }
            Err(status) => status,
        }
    }

    /// Decodes `buf[..len]` and checks it against the device, without activating it.
    pub(super) fn check_buffer(&self, len: usize) -> Result<(), SlotStatus> {
        let image = self.buf.get(..len).unwrap_or_default();
        let model = Model::decode(image).map_err(SlotStatus::ModelInvalid)?;
        compat::check(&model, &self.config).map_err(SlotStatus::Incompatible)
    }

    /// Decodes `buf[..len]`, checks it against the device and makes it the active model.
    pub(super) fn activate_buffer(
        &mut self,
        slot: SlotId,
        seq: u32,
        image_crc: u32,
        len: usize,
    ) -> Result<(), SlotStatus> {
        let image = self.buf.get(..len).unwrap_or_default();
        let model = Model::decode(image).map_err(SlotStatus::ModelInvalid)?;
        compat::check(&model, &self.config).map_err(SlotStatus::Incompatible)?;
        let extractor = FeatureExtractor::new(&model.features)
            .map_err(|e| SlotStatus::ModelInvalid(ModelError::FeatureParams(e)))?;
        let schedule = TickSchedule::new(model.features.rate, model.control_period_us)
            .map_err(|_| SlotStatus::Incompatible(Incompatibility::Schedule))?;
        // Last of the checks: it writes the packed weights only once it cannot fail (every
        // model that fits the buffer fits `packed`), so a refusal keeps the running model.
        let net = PackedNet::pack(model.topology, model.quant_weights(), &mut self.packed.0)
            .map_err(|e| SlotStatus::ModelInvalid(ModelError::Network(e)))?;
        let period = model.control_period_us;
        let counter = signing::counter(image);
        self.active = Some(Active {
            slot,
            seq,
            image_crc,
            image_len: u32::try_from(len).unwrap_or(u32::MAX),
            counter,
            net,
            channels: model.features.used_channels(),
            extractor,
            emg: EmgMonitor::new(model.features.temg, self.config.adc_full_scale, period),
            state: NetState::new(),
        });
        self.schedule = Some(schedule);
        self.apply_timing(period);
        self.faults = self.faults.minus(FaultSet::EMG);
        self.faults.set(ActiveFault::NetworkStep, false);
        // The heartbeat names the new model at once.
        self.next_heartbeat_us = 0;
        Ok(())
    }
}

/// The schedule without a model: the device's rate, the default 10 ms period (`None` only
/// for a device rate of 0, a board bug: then nothing ticks and the watchdog resets).
pub(super) fn idle_schedule(config: &DeviceConfig) -> Option<TickSchedule> {
    TickSchedule::new(config.rate, DEFAULT_CONTROL_PERIOD_US).ok()
}
