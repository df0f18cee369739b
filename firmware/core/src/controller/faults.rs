//! The controller's active faults as a bit set, and its counters.

use embedded_can::ErrorKind;
use myogrip_shared::protocol::DecodeError;

/// One fault the controller can be in. Each is a bit of [`FaultSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ActiveFault {
    /// EMG channel (0..8) flat.
    EmgFlat(u8),
    /// EMG channel (0..8) saturated.
    EmgSaturated(u8),
    /// No joint-state frame of this group (0..4) within the peer timeout.
    JointStateTimeout(u8),
    /// No touch frame within the peer timeout.
    TouchTimeout,
    /// No hand heartbeat within [`super::safety::HAND_HEARTBEAT_TIMEOUT_MS`].
    HandHeartbeatLost,
    /// No valid model in either slot (the fault frame says why).
    NoModel,
    /// The hand reports Fault or SafeHold in its heartbeat, or sent a fault frame that it
    /// has not cleared.
    HandNotOperational,
    /// The network step failed (latched until another model is activated).
    NetworkStep,
}

impl ActiveFault {
    /// The bit of this fault (channels and groups past their ranges share the last bit).
    pub const fn bit(self) -> u32 {
        match self {
            ActiveFault::EmgFlat(ch) => 1 << min(ch, 7),
            ActiveFault::EmgSaturated(ch) => 1 << (8 + min(ch, 7)),
            ActiveFault::JointStateTimeout(g) => 1 << (16 + min(g, 3)),
            ActiveFault::TouchTimeout => 1 << 20,
            ActiveFault::HandHeartbeatLost => 1 << 21,
            ActiveFault::NoModel => 1 << 22,
            ActiveFault::HandNotOperational => 1 << 23,
            ActiveFault::NetworkStep => 1 << 24,
        }
    }

    /// Every fault, in bit order (the order fault frames are sent in).
    pub const ALL: [ActiveFault; 25] = {
        let mut all = [ActiveFault::NoModel; 25];
        let mut i = 0;
        while i < 8 {
            all[i] = ActiveFault::EmgFlat(i as u8);
            all[8 + i] = ActiveFault::EmgSaturated(i as u8);
            i += 1;
        }
        let mut g = 0;
        while g < 4 {
            all[16 + g] = ActiveFault::JointStateTimeout(g as u8);
            g += 1;
        }
        all[20] = ActiveFault::TouchTimeout;
        all[21] = ActiveFault::HandHeartbeatLost;
        all[22] = ActiveFault::NoModel;
        all[23] = ActiveFault::HandNotOperational;
        all[24] = ActiveFault::NetworkStep;
        all
    };
}

const fn min(a: u8, b: u8) -> u8 {
    if a < b { a } else { b }
}

/// A set of [`ActiveFault`]s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FaultSet(u32);

impl FaultSet {
    pub const EMPTY: FaultSet = FaultSet(0);
    /// EMG faults: hold the last targets.
    pub const EMG: FaultSet = FaultSet(0xFFFF);
    /// Faults of the hand's reporting: stop motion at the last measured posture.
    pub const HAND_SILENT: FaultSet = FaultSet(0x3F << 16);
    /// Faults that end a new model's trial (the hand's silences count only once the hand
    /// was heard: `trial`).
    pub const TRIAL_FAILURES: FaultSet =
        FaultSet(ActiveFault::HandNotOperational.bit() | ActiveFault::NetworkStep.bit());
    /// Faults that hold the last targets: EMG, the hand not operational, the network.
    pub const HOLD: FaultSet = FaultSet(Self::EMG.0 | Self::TRIAL_FAILURES.0);

    pub const fn contains(self, fault: ActiveFault) -> bool {
        self.0 & fault.bit() != 0
    }

    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub const fn intersects(self, other: FaultSet) -> bool {
        self.0 & other.0 != 0
    }

    pub const fn bits(self) -> u32 {
        self.0
    }

    pub fn set(&mut self, fault: ActiveFault, on: bool) {
        if on {
            self.0 |= fault.bit();
        } else {
            self.0 &= !fault.bit();
        }
    }

    /// Faults in `self` that are not in `other`.
    pub const fn minus(self, other: FaultSet) -> FaultSet {
        FaultSet(self.0 & !other.0)
    }
}

/// Bus errors reported by the CAN port, per `embedded_can::ErrorKind`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BusErrorCounts {
    pub overrun: u32,
    pub bit: u32,
    pub stuff: u32,
    pub crc: u32,
    pub form: u32,
    pub acknowledge: u32,
    pub other: u32,
}

impl BusErrorCounts {
    pub fn count(&mut self, kind: ErrorKind) {
        let slot = match kind {
            ErrorKind::Overrun => &mut self.overrun,
            ErrorKind::Bit => &mut self.bit,
            ErrorKind::Stuff => &mut self.stuff,
            ErrorKind::Crc => &mut self.crc,
            ErrorKind::Form => &mut self.form,
            ErrorKind::Acknowledge => &mut self.acknowledge,
            _ => &mut self.other,
        };
        *slot = slot.saturating_add(1);
    }
}

/// Received frames the controller did not use, per reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RejectCounts {
    pub extended_id: u32,
    pub remote: u32,
    pub unknown_id: u32,
    pub wrong_length: u32,
    pub bad_value: u32,
    /// Well-formed frames the controller itself sends (its heartbeat, targets, faults,
    /// transfer acks): another node using the controller's IDs, or an echo.
    pub foreign_sender: u32,
}

impl RejectCounts {
    pub fn count(&mut self, err: &DecodeError) {
        let slot = match err {
            DecodeError::ExtendedId { .. } => &mut self.extended_id,
            DecodeError::RemoteFrame { .. } => &mut self.remote,
            DecodeError::UnknownId { .. } => &mut self.unknown_id,
            DecodeError::WrongLength { .. } => &mut self.wrong_length,
            DecodeError::BadValue { .. } => &mut self.bad_value,
        };
        *slot = slot.saturating_add(1);
    }

    pub fn total(&self) -> u32 {
        self.extended_id
            .saturating_add(self.remote)
            .saturating_add(self.unknown_id)
            .saturating_add(self.wrong_length)
            .saturating_add(self.bad_value)
            .saturating_add(self.foreign_sender)
    }
}

/// Everything the controller counts (all saturating or wrapping, never panicking).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Counters {
    /// ADC samples seen (wrapping).
    pub samples: u64,
    /// Feature frames completed (wrapping).
    pub feature_frames: u64,
    /// Control ticks run (wrapping).
    pub ticks: u64,
    /// Frames received, decoded and used (everything the hand and the flasher send).
    pub rx_frames: u32,
    /// Frames received but not used.
    pub rx_rejected: RejectCounts,
    /// Errors the CAN port reported.
    pub bus_errors: BusErrorCounts,
    /// Bus-off events.
    pub bus_off: u32,
    /// Frames handed to the CAN port.
    pub tx_frames: u32,
    /// Frames dropped because the transmit queue was full (oldest first).
    pub tx_dropped: u32,
    /// Network steps that failed (never expected after validation; the tick holds).
    pub network_errors: u32,
    /// Watchdog feeds.
    pub watchdog_feeds: u32,
    /// Hand fault frames received.
    pub hand_faults: u32,
    /// Touch and hand heartbeat frames that repeated the previous frame's rolling counter:
    /// stale repeats, which do not count as the hand being alive.
    pub stale_frames: u32,
    /// Transfers: completed, aborted by the controller, aborted by the flasher.
    pub transfers_completed: u32,
    pub transfers_aborted: u32,
    pub transfers_cancelled: u32,
    /// Data segments ignored as duplicates, dropped after a gap.
    pub segments_duplicate: u32,
    pub segments_gap: u32,
}
