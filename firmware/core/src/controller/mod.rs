//! The hardware-independent controller: EMG features, the network tick, the CAN joint bus,
//! A/B model updates and fault states, generic over its [`ports`] and tested on the host.
//!
//! This module holds the [`Controller`] struct, its entry points (`new`, `poll`,
//! `on_frame`) and accessors; the work is split by concern:
//! - `boot`: the slot scan at boot and model activation (load, decode, check, pack),
//!   the reload after a refused image; [`SlotStatus`], [`BootReport`];
//! - `tick`: [`Controller::on_sample`] and the control tick (network, targets, frames);
//! - `tx`: the transmit queue and fault frames;
//! - `health`: bus-off, the hand's timeouts, fault reports, heartbeat, watchdog;
//! - `emg_monitor`: flat and saturated EMG channels;
//! - `transfer`, `trial` and [`slots`]: the model update service (the switch at a safe
//!   moment, the trial with confirm or revert) and the slot layout on flash;
//!   [`compat`], [`safety`], [`faults`](FaultSet): the device check, limits, fault state;
//! - `sim` (Cargo feature `sim`, and the crate's own tests): the simulated ports.
//!
//! # How a board runs it
//!
//! ```text
//! let mut c = Controller::new(bus, flash, watchdog, DeviceConfig { .. }, clock.now_us());
//! loop {
//!     if adc.read(&mut sample) { c.on_sample(&sample, clock.now_us()); } // ADC rate
//!     c.poll(clock.now_us());                                            // often: ≥ once per tick
//! }
//! ```
//!
//! - [`Controller::new`] scans the A/B slots ([`slots`]) and activates the newest valid model
//!   that this device can run ([`compat`]); without one it idles safely: it sends the open
//!   posture ([`safety::OPEN_POSTURE_CDEG`]) every 10 ms and reports the fault (`NoModel`, or
//!   `ModelRejected` / `ModelIncompatible` with the reason code of the newest slot).
//! - [`Controller::on_sample`] (per ADC sample): shared's feature chain, then shared's tick
//!   schedule on the model's sample indices (the trainer's); on a tick: one network step
//!   with the latest feature frame and touch state, Eq. 19 targets, clamp and rate limit
//!   (the network's layers and the targets on the Cortex-M4 kernels of [`crate::kernels`]
//!   where they apply), the four joint-target frames handed to the bus (behind any frames
//!   still queued). Returns whether it ticked.
//! - [`Controller::poll`] (main loop): bus-off check and recovery, up to
//!   [`RX_FRAMES_PER_POLL`] received frames ([`Controller::on_frame`]), the transfer's idle
//!   timeout, the hand's timers, fault frames, the heartbeat every 100 ms, the watchdog,
//!   and the transmit queue.
//! - Time is an input: every method that needs it takes `now_us` (a monotonic µs clock).
//!
//! # States and what the hand is told (per tick)
//!
//! | condition (first that applies)                      | state          | targets sent |
//! | --------------------------------------------------- | -------------- | ------------ |
//! | hand silent: joint states, touch or heartbeat lost  | SafeHold       | last measured posture, clamped |
//! | no valid model                                      | Fault          | toward the open posture, rate-limited |
//! | EMG flat or saturated, hand not operational, network step failed | SafeHold | the last targets (hold) |
//! | a transfer in progress, or a stored update waiting  | Updating       | network → Eq. 19 → rate limit → clamp |
//! | otherwise                                           | Operational    | network → Eq. 19 → rate limit → clamp |
//!
//! During a hold the network is not stepped; it resumes from its state when the hold ends,
//! and the rate limit carries the targets smoothly from the held posture. A fault frame is
//! sent when a fault starts, `Cleared` when the last one ends. Every limit and timeout is a
//! constant in [`safety`] with its reason.
//!
//! # Model updates
//!
//! The protocol's transfer (docs/protocol.md) writes into the inactive slot only. `Begin`
//! is answered at once with "wait" (`Ready`, window 0); the slot is then erased one erase
//! unit per poll, after that poll's frames went out (units that read blank are skipped), and
//! `Ready` with the window follows. A repeated `Begin` before the first segment gets the
//! same answer without a second erase. Segments are stored in order through a 96-byte
//! stage; `End` reads the image back, checks its CRC-32C, the model decoder and this
//! device's compatibility, then writes the slot header and, last, the commit mark, and
//! keeps it pending until a safe moment, then switches to it on trial (extractor, schedule
//! and network from rest; `trial` confirms or reverts it). Any failure is an abort with its
//! reason and changes nothing that runs. Acks: `Ready` after Begin,
//! `Progress` after every [`TRANSFER_WINDOW`] segments or at once after a gap (go-back-N),
//! `Complete` after End (repeated for a repeated End). A transfer ends with `Timeout` after
//! `IDLE_TIMEOUT_MS` without progress or `TRANSFER_DEADLINE_MS` after its Begin, and with
//! `OutOfOrder` after `MAX_RESENT_SEGMENTS` duplicates and gaps (shared's protocol).
//!
//! # Memory
//!
//! The active model's image is copied into a RAM buffer of [`MAX_ACTIVE_IMAGE_BYTES`]
//! (NOR flash is read through `ReadNorFlash`, not mapped); at activation its weights are
//! copied into shared's packed layout ([`MAX_PACKED_GROUPS`]), which the tick's network
//! step reads, with the network state ([`NetState`]) kept in the active model.
pub mod compat;
mod faults;
pub mod ports;
pub mod safety;
mod signing;
#[cfg(any(test, feature = "sim"))]
pub mod sim;
pub mod slots;
mod transfer;
mod trial;

mod boot;
mod emg_monitor;
mod health;
mod tick;
mod tx;

pub use boot::{BootReport, SlotStatus};
pub use compat::{DeviceConfig, Incompatibility, RATE_TOLERANCE_PPM};
pub use faults::{ActiveFault, BusErrorCounts, Counters, FaultSet, RejectCounts};
pub use ports::{BusHealth, CanBus, Clock, EmgAdc, ModelFlash, Watchdog};
pub use signing::CLINIC_KEY;
pub use slots::{Geometry, SlotError, SlotId};
pub use transfer::TRANSFER_WINDOW;

use embedded_can::Frame;
use heapless::Deque;
use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::emg::{FeatureExtractor, TickSchedule};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::verify::TrustedKey;
use myogrip_shared::network::{MAX_HIDDEN, MAX_OUTPUTS, NetState, PACK_LANES, PackedNet};
use myogrip_shared::protocol::{self, DETAIL_NONE, FaultReason, Message, ModelSlot, NodeState};

use crate::kernels::WordAligned;
use boot::idle_schedule;
use emg_monitor::EmgMonitor;

/// The RAM copy of the active model image. 4 KiB holds the default topology (30 hidden,
/// 16 outputs) for up to 8 channels (3.8 KiB at 8; the shipped 3-channel file is 3472 B)
/// and keeps the controller's RAM near 5 KiB of the 16 KiB budget. Larger images are
/// refused with `SizeTooLarge` (the protocol's "at most its slot size").
pub const MAX_ACTIVE_IMAGE_BYTES: usize = 4096;
/// The active model's weights in shared's packed layout ([`PackedNet`]), groups of
/// [`PACK_LANES`]: every model that fits [`MAX_ACTIVE_IMAGE_BYTES`] fits (its weights are
/// fewer than half as many, and each of its at most `MAX_HIDDEN + MAX_OUTPUTS` rows is
/// padded by less than one group). 5.3 KiB: a packed RAM copy makes the tick's network
/// step about 4× cheaper than reading the image's little-endian bytes (fw bench).
pub const MAX_PACKED_GROUPS: usize =
    MAX_ACTIVE_IMAGE_BYTES / 2 / PACK_LANES + MAX_HIDDEN + MAX_OUTPUTS;
/// Frames waiting for the CAN port: one tick's 4 targets, a heartbeat, fault frames and a
/// transfer reply fit; when full the oldest is dropped (a stale target is worthless).
pub const TX_QUEUE_LEN: usize = 16;
/// Frames [`Controller::poll`] reads per call, so one poll's work is bounded even under a
/// frame storm (at 1 Mbit/s about 15 frames arrive per ms).
pub const RX_FRAMES_PER_POLL: usize = 32;

/// Packed weights on a word boundary, as the network kernel's `LDM` needs ([`crate::kernels`]).
#[derive(Clone)]
#[repr(C, align(4))]
struct PackedWeights([[i16; PACK_LANES]; MAX_PACKED_GROUPS]);

/// The model that runs, with its decoded parameters and runtime state.
#[derive(Clone, Debug)]
struct Active {
    slot: SlotId,
    seq: u32,
    image_crc: u32,
    image_len: u32,
    /// Its anti-rollback counter: the floor an update must exceed.
    counter: u64,
    /// Shape and shifts of the weights in [`Controller`]'s packed copy.
    net: PackedNet,
    channels: usize,
    extractor: FeatureExtractor,
    emg: EmgMonitor,
    state: NetState,
}

/// The controller. `B`: the CAN bus; `F`: the model flash region (both A/B slots);
/// `W`: the independent watchdog.
// `repr(C)`: the fields the sample path and the tick read come first, so that Thumb-2
// reaches them with one load each (immediate offsets stop at 4 KiB); the image buffer and
// the packed weights, read through one pointer each, come last (fw bench).
#[derive(Clone)]
#[repr(C)]
pub struct Controller<B: CanBus, F, W> {
    counters: Counters,
    schedule: Option<TickSchedule>,
    active: Option<Active>,
    faults: FaultSet,
    /// Touch bits fed to the network (touched and not faulty).
    touch: u8,
    step_limit: u16,
    period_us: u32,
    last_tick_us: u64,
    /// On a word boundary for the targets kernel ([`kernels::limit_targets`](crate::kernels::limit_targets)).
    targets: WordAligned<[i16; JOINT_COUNT]>,
    measured: [i16; JOINT_COUNT],
    tx: Deque<B::Frame, TX_QUEUE_LEN>,
    bus: B,
    reported: FaultSet,
    fault_counter: u8,
    heartbeat_counter: u8,
    in_bus_off: bool,
    hand_state: Option<NodeState>,
    /// The hand sent a fault frame and no `Cleared` since.
    hand_fault: bool,
    overruns_reported: u32,
    peer_timeout_us: u64,
    last_touch_us: u64,
    last_joint_state_us: [u64; protocol::JOINT_GROUPS],
    last_heartbeat_us: u64,
    next_heartbeat_us: u64,
    /// The last touch frame with a fingertip in contact (or faulty).
    last_contact_us: u64,
    /// Rolling counters of the hand's last touch frame and heartbeat.
    touch_counter: Option<u8>,
    hand_heartbeat_counter: Option<u8>,
    /// `TickOverrun` was sent for the current gap in the ticks.
    tick_overrun_reported: bool,
    watchdog: W,
    config: DeviceConfig,
    geometry: Option<Geometry>,
    boot: BootReport,
    /// The newest slot sequence on flash (a new image gets one more, wrapping:
    /// [`slots::seq_newer`]).
    max_seq: u32,
    /// The fault frame sent while there is no model: reason and detail.
    no_model: (FaultReason, u8),
    /// A stored update waiting for a safe moment.
    pending: Option<transfer::Pending>,
    /// The active model's trial, while it runs on one.
    trial: Option<trial::Trial>,
    flash: F,
    /// After what the sample path reads: with a model's signature check in it, it is
    /// large.
    transfer: transfer::Transfer,
    /// The clinic's key, decoded ([`signing`]); `None` only for a key build.rs refuses.
    trusted: Option<TrustedKey>,
    buf: [u8; MAX_ACTIVE_IMAGE_BYTES],
    /// The active model's weights, packed (outside `Active` so that activating packs in
    /// place instead of moving 5.3 KiB through the stack).
    packed: PackedWeights,
}

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    /// Boots: scans the slots, activates the newest valid model, queues the fault frame if
    /// there is none. Never fails: a missing or broken store is a fault state, not an error.
    pub fn new(bus: B, flash: F, watchdog: W, config: DeviceConfig, now_us: u64) -> Self {
        const { slots::check_flash::<F>() };
        let geometry = Geometry::new(flash.capacity(), F::ERASE_SIZE);
        let idle = idle_schedule(&config);
        let mut c = Controller {
            bus,
            flash,
            watchdog,
            config,
            geometry,
            buf: [0xFF; MAX_ACTIVE_IMAGE_BYTES],
            packed: PackedWeights([[0; PACK_LANES]; MAX_PACKED_GROUPS]),
            active: None,
            boot: BootReport {
                a: SlotStatus::NotRead,
                b: SlotStatus::NotRead,
            },
            max_seq: 0,
            no_model: (FaultReason::NoModel, DETAIL_NONE),
            schedule: idle,
            period_us: DEFAULT_CONTROL_PERIOD_US,
            step_limit: 0,
            peer_timeout_us: 0,
            touch: 0,
            measured: safety::OPEN_POSTURE_CDEG,
            targets: WordAligned(safety::OPEN_POSTURE_CDEG),
            last_tick_us: now_us,
            last_touch_us: now_us,
            last_joint_state_us: [now_us; protocol::JOINT_GROUPS],
            last_heartbeat_us: now_us,
            hand_state: None,
            hand_fault: false,
            faults: FaultSet::EMPTY,
            reported: FaultSet::EMPTY,
            fault_counter: 0,
            heartbeat_counter: 0,
            next_heartbeat_us: now_us,
            in_bus_off: false,
            overruns_reported: 0,
            transfer: transfer::Transfer::IDLE,
            pending: None,
            trial: None,
            trusted: signing::trusted_key(),
            last_contact_us: now_us,
            touch_counter: None,
            hand_heartbeat_counter: None,
            tick_overrun_reported: false,
            tx: Deque::new(),
            counters: Counters::default(),
        };
        c.apply_timing(DEFAULT_CONTROL_PERIOD_US);
        c.scan(now_us);
        c
    }

    /// The main-loop step: bus health, received frames, timers, faults, heartbeat,
    /// watchdog and the transmit queue. Call it at least once per control tick.
    pub fn poll(&mut self, now_us: u64) {
        self.after_stall(now_us);
        self.check_bus_off();
        for _ in 0..RX_FRAMES_PER_POLL {
            match self.bus.receive() {
                Ok(frame) => self.on_frame(&frame, now_us),
                Err(nb::Error::WouldBlock) => break,
                Err(nb::Error::Other(e)) => {
                    self.counters
                        .bus_errors
                        .count(embedded_can::Error::kind(&e));
                }
            }
        }
        // A step of a received model's signature check (CPU only, no stall): before the
        // reports, so that a model it activates is named by this poll's heartbeat and
        // fault frames, as one activated by End is; its answer goes out with them.
        self.check_work(now_us);
        self.transfer_timeout(now_us);
        self.update_hand_faults(now_us);
        self.check_trial(now_us);
        self.switch_when_safe(now_us);
        self.report_faults(now_us);
        self.report_tick_overrun(now_us);
        self.heartbeat(now_us);
        self.feed_watchdog(now_us);
        self.flush();
        // Flash work last, once this poll's frames (a "wait" among them) are out.
        if self.transfer_work(now_us) {
            self.flush();
        }
    }

    /// One received frame (for boards that receive in an interrupt; `poll` calls it for
    /// what it reads itself). Malformed, unknown and foreign frames are counted and ignored.
    pub fn on_frame(&mut self, frame: &impl Frame, now_us: u64) {
        let msg = match protocol::decode(frame) {
            Ok(msg) => msg,
            Err(e) => {
                self.counters.rx_rejected.count(&e);
                return;
            }
        };
        let used = &mut self.counters.rx_frames;
        *used = used.saturating_add(1);
        match msg {
            Message::Touch(t) => {
                if self.stale(t.counter, false) {
                    return;
                }
                self.touch = t.touched.bits() & !t.faulty.bits();
                self.last_touch_us = now_us;
                if t.touched.bits() | t.faulty.bits() != 0 {
                    self.last_contact_us = now_us;
                }
            }
            Message::JointStates(angles) => {
                angles.write_into(&mut self.measured);
                if let Some(last) = self
                    .last_joint_state_us
                    .get_mut(usize::from(angles.group.index()))
                {
                    *last = now_us;
                }
            }
            Message::HandHeartbeat(h) => {
                if self.stale(h.counter, true) {
                    return;
                }
                self.hand_state = Some(h.state);
                self.last_heartbeat_us = now_us;
                if h.state == NodeState::Operational {
                    self.trial_heard_hand();
                }
            }
            Message::HandFault(f) => {
                self.counters.hand_faults = self.counters.hand_faults.saturating_add(1);
                self.hand_fault = f.reason != FaultReason::Cleared;
            }
            Message::TransferBegin(b) => self.on_transfer_begin(b, now_us),
            Message::TransferData(d) => self.on_transfer_data(d, now_us),
            Message::TransferEnd(e) => self.on_transfer_end(e, now_us),
            Message::TransferAbortFromFlasher(_) => self.on_transfer_cancel(),
            Message::ControllerFault(_)
            | Message::ControllerHeartbeat(_)
            | Message::JointTargets(_)
            | Message::TransferAck(_)
            | Message::TransferAbortFromController(_) => {
                // Not used after all: counted as rejected, not as received.
                let c = &mut self.counters;
                c.rx_frames = c.rx_frames.saturating_sub(1);
                c.rx_rejected.foreign_sender = c.rx_rejected.foreign_sender.saturating_add(1);
            }
        }
    }

    /// Whether a touch frame (or, with `heartbeat`, a hand heartbeat) repeats the previous
    /// one's rolling counter: a stale repeat (a node replaying old frames, a stuck
    /// gateway) is counted and ignored, so it cannot keep a frozen hand looking alive.
    fn stale(&mut self, counter: u8, heartbeat: bool) -> bool {
        let last = if heartbeat {
            &mut self.hand_heartbeat_counter
        } else {
            &mut self.touch_counter
        };
        if *last == Some(counter) {
            self.counters.stale_frames = self.counters.stale_frames.saturating_add(1);
            return true;
        }
        *last = Some(counter);
        false
    }

    /// Installs `image` (a model file) into the inactive slot through the same checks as
    /// a transfer's End, and activates it: for a board that embeds a default model and
    /// finds no valid one at boot. On failure the reason is the abort the transfer would
    /// have sent, and the running model (if any) continues.
    pub fn provision(&mut self, image: &[u8]) -> Result<ModelSlot, protocol::TransferAbort> {
        self.install(image)
    }

    /// The board found that the last reset came from the watchdog: `WatchdogReset` goes on
    /// the bus (a hang or a missed feed the user should know of).
    pub fn report_watchdog_reset(&mut self) {
        self.fault_frame(FaultReason::WatchdogReset, DETAIL_NONE, 0);
    }

    /// What the controller tells the bus it is doing.
    pub fn state(&self) -> NodeState {
        if self.active.is_none() {
            NodeState::Fault
        } else if !self.faults.is_empty() {
            NodeState::SafeHold
        } else if self.transfer.receiving() || self.pending.is_some() {
            // The running model controls the hand meanwhile.
            NodeState::Updating
        } else {
            NodeState::Operational
        }
    }

    /// The slot of a stored update that waits for a safe moment to run.
    pub fn pending_slot(&self) -> ModelSlot {
        self.pending
            .as_ref()
            .map_or(ModelSlot::None, |p| p.slot().wire())
    }

    /// The slot that runs (`None` without a model).
    pub fn active_slot(&self) -> ModelSlot {
        self.active
            .as_ref()
            .map_or(ModelSlot::None, |a| a.slot.wire())
    }

    /// CRC-32C of the active image (the heartbeat's `model_crc32`; 0 without a model).
    pub fn active_model_crc(&self) -> u32 {
        self.active.as_ref().map_or(0, |a| a.image_crc)
    }

    /// The active model's anti-rollback counter: an update must be above it (0 without a
    /// model).
    pub fn active_counter(&self) -> u64 {
        self.active.as_ref().map_or(0, |a| a.counter)
    }

    /// The active slot's sequence number (0 without a model).
    pub fn active_seq(&self) -> u32 {
        self.active.as_ref().map_or(0, |a| a.seq)
    }

    /// What the scan at boot (and every reload since) found in each slot.
    pub fn boot_report(&self) -> BootReport {
        self.boot
    }

    /// Active faults.
    pub fn faults(&self) -> FaultSet {
        self.faults
    }

    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The joint targets of the last tick (centidegrees), as sent.
    pub fn targets(&self) -> &[i16; JOINT_COUNT] {
        &self.targets.0
    }

    /// The network's output states (Q2.14) after its last step (all 0 without a model).
    pub fn outputs(&self) -> [i16; JOINT_COUNT] {
        let mut out = [0; JOINT_COUNT];
        if let Some(a) = &self.active {
            for (dst, src) in out.iter_mut().zip(a.state.get(a.net.topology()).1) {
                *dst = *src;
            }
        }
        out
    }

    /// The feature frame of the last tick (Q2.14, one per model channel; empty without a
    /// model): scaled from the window sums on each tick, not on each window.
    pub fn features(&self) -> &[i16] {
        self.active
            .as_ref()
            .map_or(&[], |a| a.extractor.latest_frame())
    }

    /// The control period of the current schedule (the model's, or 10 ms without one).
    pub fn control_period_us(&self) -> u32 {
        self.period_us
    }

    /// The last posture the hand reported.
    pub fn measured(&self) -> &[i16; JOINT_COUNT] {
        &self.measured
    }

    /// The hand's state from its last heartbeat.
    pub fn hand_state(&self) -> Option<NodeState> {
        self.hand_state
    }

    pub fn config(&self) -> &DeviceConfig {
        &self.config
    }

    pub fn bus(&self) -> &B {
        &self.bus
    }

    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    pub fn flash(&self) -> &F {
        &self.flash
    }

    pub fn flash_mut(&mut self) -> &mut F {
        &mut self.flash
    }

    pub fn watchdog(&self) -> &W {
        &self.watchdog
    }

    /// The ports back (e.g. to reboot a simulated device on the same flash).
    pub fn into_parts(self) -> (B, F, W) {
        (self.bus, self.flash, self.watchdog)
    }
}
