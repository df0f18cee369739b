//! The hardware-independent controller: EMG features, the network tick, the CAN joint bus,
//! A/B model updates and fault states, generic over its [`ports`] and tested on the host.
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
//!   (the network's layers and the targets on the Cortex-M4 kernels of [`dsp`] where they
//!   apply), the four joint-target frames handed to the bus (behind any frames still
//!   queued). Returns whether it ticked.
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
//! | model transfer in progress                          | Updating       | the last targets (hold) |
//! | EMG channel flat or saturated                       | SafeHold       | the last targets (hold) |
//! | otherwise                                           | Operational    | network → Eq. 19 → rate limit → clamp |
//!
//! During a hold the network is not stepped; it resumes from its state when the hold ends,
//! and the rate limit carries the targets smoothly from the held posture. A fault frame is
//! sent when a fault starts, `Cleared` when the last one ends. Every limit and timeout is a
//! constant in [`safety`] with its reason.
//!
//! # Model updates
//!
//! The protocol's transfer (docs/protocol.md) writes into the inactive slot only: `Begin`
//! erases it, segments are stored in order through a 96-byte stage, `End` reads the image
//! back, checks its CRC-32C, the model decoder and this device's compatibility, then writes
//! the slot header and, last, the commit mark, and switches to the new model at once
//! (extractor, schedule and network from rest). Any failure is an abort with its reason and
//! the running model continues (from rest). Acks: `Ready` after Begin, `Progress` after
//! every [`TRANSFER_WINDOW`] segments or at once after a gap (go-back-N), `Complete` after
//! End (repeated for a repeated End). The controller never answers "busy": it does its
//! flash work inside `poll` before the next frame is read.
//!
//! # Memory
//!
//! The active model's image is copied into a RAM buffer of [`MAX_ACTIVE_IMAGE_BYTES`]
//! (NOR flash is read through `ReadNorFlash`, not mapped); at activation its weights are
//! copied into shared's packed layout ([`MAX_PACKED_GROUPS`]), which the tick's network
//! step reads, with the network state ([`NetState`]) kept in the active model.
pub mod compat;
pub mod dsp;
mod faults;
pub mod ports;
pub mod safety;
pub mod sim;
pub mod slots;
mod transfer;

pub use compat::{DeviceConfig, Incompatibility, RATE_TOLERANCE_PPM};
pub use faults::{ActiveFault, BusErrorCounts, Counters, FaultSet, RejectCounts};
pub use ports::{BusHealth, CanBus, Clock, EmgAdc, ModelFlash, Watchdog};
pub use slots::{Geometry, SlotError, SlotId};
pub use transfer::TRANSFER_WINDOW;

use embedded_can::Frame;
use heapless::Deque;
use myogrip_shared::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
use myogrip_shared::emg::{FeatureExtractor, MAX_CHANNELS, TickSchedule};
use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};
use myogrip_shared::model::{Model, ModelError};
use myogrip_shared::network::{
    MAX_HIDDEN, MAX_OUTPUTS, NetState, NetworkError, PACK_LANES, PackedNet,
};
use myogrip_shared::protocol::{
    self, ControllerHeartbeat, DETAIL_NONE, Fault, FaultReason, HEARTBEAT_PERIOD_MS, JointAngles,
    Message, ModelSlot, Node, NodeState, PROTOCOL_VERSION,
};

use dsp::{DspLayer, WordAligned};
use safety::Debounce;
use slots::SlotHeader;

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
/// Transmit calls one flush makes at most: a frame the port swaps out comes round again, so
/// a bound keeps a flush short.
const FLUSH_ATTEMPTS: usize = 2 * TX_QUEUE_LEN;
/// Frames [`Controller::poll`] reads per call, so one poll's work is bounded even under a
/// frame storm (at 1 Mbit/s about 15 frames arrive per ms).
pub const RX_FRAMES_PER_POLL: usize = 32;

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

    fn set(&mut self, slot: SlotId, status: SlotStatus) {
        match slot {
            SlotId::A => self.a = status,
            SlotId::B => self.b = status,
        }
    }
}

/// Packed weights on a word boundary, as the network kernel's `LDM` needs ([`dsp`]).
#[repr(C, align(4))]
struct PackedWeights([[i16; PACK_LANES]; MAX_PACKED_GROUPS]);

/// The model that runs, with its decoded parameters and runtime state.
#[derive(Clone, Debug)]
struct Active {
    slot: SlotId,
    seq: u32,
    image_crc: u32,
    /// Shape and shifts of the weights in [`Controller`]'s packed copy.
    net: PackedNet,
    channels: usize,
    extractor: FeatureExtractor,
    emg: EmgMonitor,
    state: NetState,
}

/// Flat and saturated detection per channel, checked once per tick.
#[derive(Clone, Copy, Debug)]
struct EmgMonitor {
    /// A frame's iEMG sum (Q4 counts) below this is flat.
    flat_below_q4: u32,
    /// |raw sample| at or above this is at the rail.
    rail_counts: i32,
    flat_trip: u32,
    saturated_trip: u32,
    clear: u32,
    flat: [Debounce; MAX_CHANNELS],
    saturated: [Debounce; MAX_CHANNELS],
}

impl EmgMonitor {
    fn new(temg: u16, emgmax: u16, period_us: u32) -> EmgMonitor {
        // ≤ 2 · 64 · 16: no overflow.
        let flat_below_q4 = safety::EMG_FLAT_MEAN_ABS_COUNTS * u32::from(temg) * 16;
        let rail_counts = i32::from(emgmax) - i32::from(safety::EMG_RAIL_MARGIN_COUNTS);
        EmgMonitor {
            flat_below_q4,
            rail_counts,
            flat_trip: safety::ticks_for_ms(safety::EMG_FLAT_MS, period_us),
            saturated_trip: safety::ticks_for_ms(safety::EMG_SATURATED_MS, period_us),
            clear: safety::ticks_for_ms(safety::EMG_RECOVERY_MS, period_us),
            flat: [Debounce::default(); MAX_CHANNELS],
            saturated: [Debounce::default(); MAX_CHANNELS],
        }
    }

    /// Updates every channel; writes the EMG bits of `faults`.
    #[inline]
    fn check(&mut self, sums: &[u32], raw: &[i16], faults: &mut FaultSet) {
        // Copied out first: the loop writes the debouncers, so LLVM would reload them.
        let (flat_below, rail) = (self.flat_below_q4, self.rail_counts);
        let (flat_trip, saturated_trip, clear) = (self.flat_trip, self.saturated_trip, self.clear);
        let debouncers = self.flat.iter_mut().zip(self.saturated.iter_mut());
        // At most MAX_CHANNELS = 8 channels: `ch` fits u8.
        for (ch, ((flat, saturated), &sum)) in (0u8..).zip(debouncers.zip(sums)) {
            let x = i32::from(raw.get(usize::from(ch)).copied().unwrap_or(0));
            let at_rail = x.abs() >= rail;
            // A channel stuck at a rail is quiet after the high-pass too: it is reported
            // as saturated, not as flat.
            let quiet = sum < flat_below && !at_rail;
            let flat = flat.update(quiet, flat_trip, clear);
            let sat = saturated.update(at_rail, saturated_trip, clear);
            faults.set(ActiveFault::EmgFlat(ch), flat);
            faults.set(ActiveFault::EmgSaturated(ch), sat);
        }
    }
}

/// One transmit call, counted (the tick's direct hand-over and `flush` share it): a frame
/// the port took (`tx_frames`, and the one it swapped out), or a bus error (`bus_errors`);
/// `Err` when the frame was not taken.
fn transmit_counted<B: CanBus>(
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

/// The controller. `B`: the CAN bus; `F`: the model flash region (both A/B slots);
/// `W`: the independent watchdog.
pub struct Controller<B: CanBus, F, W> {
    bus: B,
    flash: F,
    watchdog: W,
    config: DeviceConfig,
    geometry: Option<Geometry>,
    buf: [u8; MAX_ACTIVE_IMAGE_BYTES],
    /// The active model's weights, packed (outside `Active` so that activating packs in
    /// place instead of moving 5.3 KiB through the stack).
    packed: PackedWeights,
    active: Option<Active>,
    boot: BootReport,
    /// Highest slot sequence seen on flash (a new image gets one more).
    max_seq: u32,
    /// The fault frame sent while there is no model: reason and detail.
    no_model: (FaultReason, u8),
    schedule: Option<TickSchedule>,
    period_us: u32,
    step_limit: u16,
    peer_timeout_us: u64,
    /// Touch bits fed to the network (touched and not faulty).
    touch: u8,
    measured: [i16; JOINT_COUNT],
    /// On a word boundary for the targets kernel ([`dsp::limit_targets`]).
    targets: WordAligned<[i16; JOINT_COUNT]>,
    last_tick_us: u64,
    last_touch_us: u64,
    last_joint_state_us: [u64; protocol::JOINT_GROUPS],
    last_heartbeat_us: u64,
    hand_state: Option<NodeState>,
    faults: FaultSet,
    reported: FaultSet,
    fault_counter: u8,
    heartbeat_counter: u8,
    next_heartbeat_us: u64,
    in_bus_off: bool,
    overruns_reported: u32,
    transfer: transfer::Transfer,
    tx: Deque<B::Frame, TX_QUEUE_LEN>,
    counters: Counters,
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
            faults: FaultSet::EMPTY,
            reported: FaultSet::EMPTY,
            fault_counter: 0,
            heartbeat_counter: 0,
            next_heartbeat_us: now_us,
            in_bus_off: false,
            overruns_reported: 0,
            transfer: transfer::Transfer::IDLE,
            tx: Deque::new(),
            counters: Counters::default(),
        };
        c.apply_timing(DEFAULT_CONTROL_PERIOD_US);
        c.scan();
        c
    }

    /// One ADC sample (one value per ADC channel, 14-bit counts). Runs the feature chain
    /// and the tick schedule; on a tick, the control step. Returns whether it ticked.
    #[inline]
    pub fn on_sample(&mut self, sample: &[i16], now_us: u64) -> bool {
        self.counters.samples = self.counters.samples.wrapping_add(1);
        if let Some(active) = self.active.as_mut()
            && active.extractor.push_sums(sample)
        {
            self.counters.feature_frames = self.counters.feature_frames.wrapping_add(1);
        }
        let Some(schedule) = self.schedule.as_mut() else {
            return false;
        };
        if !schedule.on_sample() {
            return false;
        }
        self.features_and_tick(sample, now_us);
        true
    }

    /// The tick of [`Controller::on_sample`], kept out of line so that the sample path
    /// (every sample) is not compiled around the tick's registers and stack.
    #[inline(never)]
    fn features_and_tick(&mut self, sample: &[i16], now_us: u64) {
        // The frame is scaled here, once per tick, not in every window's sample.
        if let Some(active) = self.active.as_mut() {
            active.extractor.update_frame();
        }
        self.tick(sample, now_us);
    }

    /// The main-loop step: bus health, received frames, timers, faults, heartbeat,
    /// watchdog and the transmit queue. Call it at least once per control tick.
    pub fn poll(&mut self, now_us: u64) {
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
        self.transfer_timeout(now_us);
        self.update_hand_faults(now_us);
        self.report_faults(now_us);
        self.heartbeat(now_us);
        self.feed_watchdog(now_us);
        self.flush();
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
                self.touch = t.touched.bits() & !t.faulty.bits();
                self.last_touch_us = now_us;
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
                self.hand_state = Some(h.state);
                self.last_heartbeat_us = now_us;
            }
            Message::HandFault(_) => {
                self.counters.hand_faults = self.counters.hand_faults.saturating_add(1);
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

    /// Installs `image` (a model file) into the inactive slot through the same checks as
    /// a transfer's End, and activates it: for a board that embeds a default model and
    /// finds no valid one at boot. On failure the reason is the abort the transfer would
    /// have sent, and the running model (if any) continues.
    pub fn provision(&mut self, image: &[u8]) -> Result<ModelSlot, protocol::TransferAbort> {
        self.install(image)
    }

    /// What the controller tells the bus it is doing.
    pub fn state(&self) -> NodeState {
        if self.transfer.receiving() {
            NodeState::Updating
        } else if self.active.is_none() {
            NodeState::Fault
        } else if self.faults.is_empty() {
            NodeState::Operational
        } else {
            NodeState::SafeHold
        }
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

    // ---- the control tick -------------------------------------------------------------

    fn tick(&mut self, sample: &[i16], now_us: u64) {
        self.counters.ticks = self.counters.ticks.wrapping_add(1);
        self.last_tick_us = now_us;
        self.update_targets(sample);
        self.send_targets();
    }

    /// Queues this tick's four joint-target frames and flushes, as `queue` then `flush`
    /// would, but hands them to the port directly while the queue stays empty (the usual
    /// case), with the same transmit attempts in the same order and the same counts.
    fn send_targets(&mut self) {
        let targets = self.targets.0;
        // Encoded here, where the message kind is known, so the encoder folds to it.
        let mut frames = JointAngles::split(&targets)
            .into_iter()
            .filter_map(|group| protocol::encode::<B::Frame>(&Message::JointTargets(group)));
        let mut attempts = FLUSH_ATTEMPTS;
        while self.tx.is_empty() && attempts > 0 {
            // The queue would hold this frame and the rest, this one first.
            let Some(frame) = frames.next() else {
                return;
            };
            attempts -= 1;
            match transmit_counted(&mut self.bus, &mut self.counters, &frame) {
                Ok(None) => {}
                Ok(Some(replaced)) => {
                    for rest in frames {
                        self.queue_frame(rest);
                    }
                    let _ = self.tx.push_back(replaced);
                    self.flush_attempts(attempts);
                    return;
                }
                Err(()) => {
                    self.queue_frame(frame);
                    for rest in frames {
                        self.queue_frame(rest);
                    }
                    return;
                }
            }
        }
        for frame in frames {
            self.queue_frame(frame);
        }
        self.flush_attempts(attempts);
    }

    /// Sets this tick's targets (the state table of the module docs).
    fn update_targets(&mut self, sample: &[i16]) {
        if let Some(targets) = self.next_targets(sample) {
            self.targets.0 = targets;
        }
    }

    /// The targets of this tick, `None` where they are left as they are: a hold, or the
    /// network's when the targets kernel has already written them in place.
    fn next_targets(&mut self, sample: &[i16]) -> Option<[i16; JOINT_COUNT]> {
        let mut faults = self.faults;
        if let Some(a) = self.active.as_mut() {
            a.emg
                .check(a.extractor.latest_iemg_sums(), sample, &mut faults);
        }
        self.faults = faults;
        if faults.intersects(FaultSet::HAND_SILENT) {
            let mut held = self.measured;
            safety::clamp_targets(&mut held);
            return Some(held);
        }
        let Some(a) = self.active.as_mut() else {
            let open = &safety::OPEN_POSTURE_CDEG;
            return Some(safety::rate_limit(&self.targets.0, open, self.step_limit));
        };
        if self.transfer.receiving() || faults.intersects(FaultSet::EMG) {
            return None;
        }
        // Inputs: the features (0 past the frame), then the touch bits; written straight
        // into the network's input slots. A model whose input count differs is refused as
        // the step would refuse it.
        let channels = a.channels;
        let frame = a.extractor.latest_frame();
        let touch = self.touch;
        let fill = |slots: &mut [i16]| {
            let (features, touched) = slots.split_at_mut(channels.min(slots.len()));
            let mut frame = frame.iter();
            for slot in features {
                *slot = frame.next().copied().unwrap_or(0);
            }
            // Bit i of the mask is touch input i: ACT_ONE (1 << 14) or 0.
            let input = |i: usize| ((u32::from(touch) << 14 >> i) & 1 << 14) as i16;
            if let Ok(touched) = <&mut [i16; TOUCH_COUNT]>::try_from(&mut *touched) {
                *touched = core::array::from_fn(input);
            } else {
                for (i, slot) in touched.iter_mut().enumerate() {
                    *slot = input(i);
                }
            }
        };
        let step = if channels + TOUCH_COUNT == usize::from(a.net.topology().inputs) {
            a.net
                .step_with_inputs(&DspLayer, &self.packed.0, &mut a.state, fill)
        } else {
            Err(NetworkError::InputLengthMismatch {
                expected: usize::from(a.net.topology().inputs),
                actual: channels + TOUCH_COUNT,
            })
        };
        let Ok(outputs) = step else {
            self.counters.network_errors = self.counters.network_errors.saturating_add(1);
            return None;
        };
        match <&[i16; JOINT_COUNT]>::try_from(outputs) {
            Ok(y) => dsp::limit_targets(&mut self.targets, y, self.step_limit),
            Err(_) => {
                let mut y = [0i16; JOINT_COUNT];
                for (dst, src) in y.iter_mut().zip(outputs) {
                    *dst = *src;
                }
                dsp::limit_targets(&mut self.targets, &y, self.step_limit);
            }
        }
        None
    }

    // ---- frames out ---------------------------------------------------------------------

    fn queue(&mut self, msg: &Message) {
        if let Some(frame) = protocol::encode::<B::Frame>(msg) {
            self.queue_frame(frame);
        }
    }

    /// Appends `frame` to the transmit queue, dropping the oldest when it is full.
    fn queue_frame(&mut self, frame: B::Frame) {
        if self.tx.is_full() {
            let _ = self.tx.pop_front();
            self.counters.tx_dropped = self.counters.tx_dropped.saturating_add(1);
        }
        let _ = self.tx.push_back(frame);
    }

    /// Hands queued frames to the port until it is full. A frame the port swaps out
    /// (lower priority, not yet sent) goes back to the end of the queue.
    fn flush(&mut self) {
        self.flush_attempts(FLUSH_ATTEMPTS);
    }

    /// [`Controller::flush`] with at most `attempts` transmit calls.
    fn flush_attempts(&mut self, attempts: usize) {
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

    fn fault_frame(&mut self, reason: FaultReason, detail: u8, value: u16) {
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

    // ---- timers, faults, heartbeat, watchdog ------------------------------------------

    fn check_bus_off(&mut self) {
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

    fn update_hand_faults(&mut self, now_us: u64) {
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
    }

    /// A fault frame for every fault that started; `Cleared` when the last one ended.
    fn report_faults(&mut self, now_us: u64) {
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
        }
    }

    fn heartbeat(&mut self, now_us: u64) {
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

    fn feed_watchdog(&mut self, now_us: u64) {
        let gap = u64::from(safety::WATCHDOG_MAX_TICK_GAP_TICKS) * u64::from(self.period_us);
        if now_us.saturating_sub(self.last_tick_us) <= gap {
            self.watchdog.feed();
            self.counters.watchdog_feeds = self.counters.watchdog_feeds.saturating_add(1);
        }
    }

    // ---- models -----------------------------------------------------------------------

    /// Period-dependent limits for the current schedule.
    fn apply_timing(&mut self, period_us: u32) {
        self.period_us = period_us;
        self.step_limit = safety::step_per_tick(self.config.max_target_rate_cdeg_per_s, period_us);
        let ticks = u64::from(safety::PEER_TIMEOUT_TICKS) * u64::from(period_us);
        let floor = u64::from(safety::PEER_TIMEOUT_MIN_MS) * 1000;
        self.peer_timeout_us = ticks.max(floor);
    }

    /// Boot scan: headers of both slots, then the committed ones newest first until one
    /// loads.
    fn scan(&mut self) {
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
    fn activate_buffer(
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
        let schedule = TickSchedule::new(model.features.rate_mhz, model.control_period_us)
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
    fn reload_active(&mut self) {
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
fn idle_schedule(config: &DeviceConfig) -> Option<TickSchedule> {
    TickSchedule::new(config.rate_mhz, DEFAULT_CONTROL_PERIOD_US).ok()
}

/// µs as whole ms, saturated to `u16` (the fault frame's value).
fn ms_u16(us: u64) -> u16 {
    u16::try_from(us / 1000).unwrap_or(u16::MAX)
}

#[cfg(test)]
mod tests {
    //! The tick's direct hand-over of its target frames against what it replaces: queue
    //! every frame, then flush.

    use super::*;
    use crate::controller::sim::{SimFlash, SimWatchdog};
    use embedded_can::{ErrorKind, StandardId};
    use myogrip_shared::protocol::RawFrame;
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
