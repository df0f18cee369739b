//! Boot and slot activation: the scan of both A/B slots at boot, loading a committed slot
//! into the RAM buffer, activating a decoded and compatible model (from rest), reloading
//! the active slot after a refused image overwrote the buffer, and the period-dependent
//! limits of the schedule that runs. The transfer ([`super::transfer`]) writes slots and
//! calls [`Controller::activate_buffer`] and [`Controller::reload_active`].

use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::emg::{FeatureExtractor, TickSchedule};
use myogrip_shared::model::{Model, ModelError};
use myogrip_shared::network::{NetState, PackedNet};
use myogrip_shared::protocol::{DETAIL_NONE, FaultReason};

use super::emg_monitor::EmgMonitor;
use super::slots::{self, SlotHeader};
use super::{
    Active, ActiveFault, BusHealth, CanBus, Controller, DeviceConfig, FaultSet, Incompatibility,
    ModelFlash, SlotError, SlotId, Watchdog, compat, safety,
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
    /// Committed, with a lower sequence than the active slot; not verified.
    Standby { seq: u32 },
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
    pub(super) fn scan(&mut self) {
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
                Ok(h) => {
                    self.max_seq = self.max_seq.max(h.seq);
                    headers[i] = Some(h);
                }
                Err(e) => self.boot.set(slot, SlotStatus::Invalid(e)),
            }
        }
        let seq = |i: usize| headers[i].map(|h| h.seq);
        // Newest first; a tie (never written by this code) prefers A.
        let order = if seq(1) > seq(0) { [1, 0] } else { [0, 1] };
        for i in order {
            let (Some(header), Some(slot)) = (headers[i], SlotId::BOTH.get(i).copied()) else {
                continue;
            };
            if self.active.is_some() {
                self.boot.set(slot, SlotStatus::Standby { seq: header.seq });
                continue;
            }
            let status = self.load(slot, &header);
            self.boot.set(slot, status);
            if self.active.is_none() && self.no_model.0 == FaultReason::NoModel {
                // The newest refused slot names the reason.
                self.no_model = match status {
                    SlotStatus::ModelInvalid(e) => (FaultReason::ModelRejected, e.code()),
                    SlotStatus::Incompatible(i) => (FaultReason::ModelIncompatible, i.code()),
                    _ => self.no_model,
                };
            }
        }
        self.faults.set(ActiveFault::NoModel, self.active.is_none());
    }

    /// Reads a committed slot into the buffer and, if it is valid and compatible, makes it
    /// the active model (from rest).
    fn load(&mut self, slot: SlotId, header: &SlotHeader) -> SlotStatus {
        let Some(geometry) = self.geometry else {
            return SlotStatus::Invalid(SlotError::ReadFailed);
        };
        if let Err(e) = slots::read_image(&mut self.flash, &geometry, slot, header, &mut self.buf) {
            return SlotStatus::Invalid(e);
        }
        // read_image succeeded, so the length fits the buffer.
        let len = usize::try_from(header.len).unwrap_or(0);
        match self.activate_buffer(slot, header.seq, header.image_crc, len) {
            Ok(()) => SlotStatus::Active { seq: header.seq },
            Err(status) => status,
        }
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
        self.active = Some(Active {
            slot,
            seq,
            image_crc,
            net,
            channels: model.features.used_channels(),
            extractor,
            emg: EmgMonitor::new(model.features.temg, model.features.emgmax, period),
            state: NetState::new(),
        });
        self.schedule = Some(schedule);
        self.apply_timing(period);
        self.faults = self.faults.minus(FaultSet::EMG);
        Ok(())
    }

    /// After a refused image overwrote the buffer: loads the active slot again (from rest).
    pub(super) fn reload_active(&mut self) {
        let Some((slot, seq)) = self.active.as_ref().map(|a| (a.slot, a.seq)) else {
            return;
        };
        self.active = None;
        let status = match self.geometry {
            Some(g) => match slots::read_header(&mut self.flash, &g, slot) {
                Ok(h) if h.seq == seq => self.load(slot, &h),
                Ok(_) => SlotStatus::Invalid(SlotError::BadHeader),
                Err(e) => SlotStatus::Invalid(e),
            },
            None => SlotStatus::Invalid(SlotError::ReadFailed),
        };
        self.boot.set(slot, status);
        if self.active.is_none() {
            self.no_model = (FaultReason::NoModel, DETAIL_NONE);
            self.schedule = idle_schedule(&self.config);
            self.apply_timing(DEFAULT_CONTROL_PERIOD_US);
        }
    }
}

/// The schedule without a model: the device's rate, the default 10 ms period (`None` only
/// for a device rate of 0, a board bug: then nothing ticks and the watchdog resets).
pub(super) fn idle_schedule(config: &DeviceConfig) -> Option<TickSchedule> {
    TickSchedule::new(config.rate, DEFAULT_CONTROL_PERIOD_US).ok()
}
