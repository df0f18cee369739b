//! Shared helpers of the controller's host tests: the simulated device, a simulated hand,
//! a go-back-N flasher with fault injection, the test vectors and model builders.
#![allow(dead_code)]

use std::path::PathBuf;

use embedded_can::Frame;
use myogrip_firmware::controller::sim::{SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, DeviceConfig};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::{Model, TimeBase};
use myogrip_shared::network::{QuantWeights, Topology};
use myogrip_shared::protocol::{
    ACK_TIMEOUT_MS, HandHeartbeat, JointAngles, Message, NodeState, PROTOCOL_VERSION, RawFrame,
    SendOutcome, Sender, Touch, TouchMask, TransferAbort, TransferData, decode, image_crc32,
    segment_count,
};

/// 16 KiB of flash, 8-byte writes (STM32G4), 2 KiB pages: two 8 KiB slots.
pub type Flash = SimFlash<16384, 8, 2048>;
pub type Device = Controller<SimBus, Flash, SimWatchdog>;

pub const RATE_MHZ: u32 = 2_667_683;

/// The device of the tests: the paper's front end.
pub fn config() -> DeviceConfig {
    DeviceConfig::PAPER
}

pub fn boot(flash: Flash, now_us: u64) -> Device {
    Controller::new(
        SimBus::new(),
        flash,
        SimWatchdog::default(),
        config(),
        now_us,
    )
}

pub fn boot_with(flash: Flash, config: DeviceConfig, now_us: u64) -> Device {
    Controller::new(SimBus::new(), flash, SimWatchdog::default(), config, now_us)
}

/// Time of 1-based sample `n` at the paper rate, µs (rounded down).
pub fn sample_time_us(n: u64) -> u64 {
    n * 1_000_000_000 / u64::from(RATE_MHZ)
}

/// Everything the controller sent since the last call, decoded.
pub fn sent(dev: &mut Device) -> Vec<Message> {
    let mut out = Vec::new();
    while let Some(frame) = dev.bus_mut().pop_sent() {
        out.push(decode(&frame).expect("the controller sends only protocol frames"));
    }
    out
}

pub fn push(dev: &mut Device, msg: Message) {
    assert!(dev.bus_mut().push_message(&msg), "sim bus rx queue full");
}

// ---- vectors ---------------------------------------------------------------------------

pub fn vectors_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/vectors")
}

pub fn vector_model() -> Vec<u8> {
    std::fs::read(vectors_dir().join("model.myogrip")).expect("reading model.myogrip")
}

pub fn vector_emg() -> Vec<[i16; 3]> {
    let text = std::fs::read_to_string(vectors_dir().join("emg.csv")).expect("reading emg.csv");
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<i16> = line.split(',').map(|f| f.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

pub struct TickRow {
    pub tick: u64,
    pub sample: u64,
    pub touch: u8,
    pub outputs: [i16; JOINT_COUNT],
    pub targets: [i16; JOINT_COUNT],
}

pub fn vector_ticks() -> Vec<TickRow> {
    let text = std::fs::read_to_string(vectors_dir().join("ticks.csv")).expect("reading ticks.csv");
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<i64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            assert_eq!(v.len(), 3 + 2 * JOINT_COUNT);
            TickRow {
                tick: v[0] as u64,
                sample: v[1] as u64,
                touch: v[2] as u8,
                outputs: std::array::from_fn(|i| v[3 + i] as i16),
                targets: std::array::from_fn(|i| v[3 + JOINT_COUNT + i] as i16),
            }
        })
        .collect()
}

/// `frames.log` (candump `-l` format): `(sec.usec) iface ID#DATA` → (µs, id, data).
pub fn vector_frames() -> Vec<(u64, u16, Vec<u8>)> {
    let text =
        std::fs::read_to_string(vectors_dir().join("frames.log")).expect("reading frames.log");
    text.lines()
        .map(|line| {
            let mut parts = line.split_whitespace();
            let stamp = parts.next().unwrap().trim_matches(|c| c == '(' || c == ')');
            let (sec, usec) = stamp.split_once('.').unwrap();
            let us = sec.parse::<u64>().unwrap() * 1_000_000 + usec.parse::<u64>().unwrap();
            let _iface = parts.next().unwrap();
            let (id, data) = parts.next().unwrap().split_once('#').unwrap();
            let id = u16::from_str_radix(id, 16).unwrap();
            let data = (0..data.len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&data[i..i + 2], 16).unwrap())
                .collect();
            (us, id, data)
        })
        .collect()
}

// ---- models ------------------------------------------------------------------------------

/// A valid model file with seeded weights, edited by `edit` before encoding.
pub fn make_model(seed: u64, edit: impl FnOnce(&mut Model<'_>)) -> Vec<u8> {
    let channels = 3;
    let topology = Topology::for_channels(channels);
    let mut rng = seed;
    let weights: Vec<u8> = (0..topology.param_count())
        .flat_map(|_| ((splitmix(&mut rng) >> 52) as i16 - 2048).to_le_bytes())
        .collect();
    let quant = QuantWeights {
        hidden_shift: 12,
        output_shift: 12,
        bytes: &weights,
    };
    let mut model = Model::with_defaults(channels, quant);
    edit(&mut model);
    // Edits may need a different weight count: rebuild the weights if the topology changed.
    let weights2: Vec<u8>;
    if model.topology != topology {
        let mut rng = seed;
        weights2 = (0..model.topology.param_count())
            .flat_map(|_| ((splitmix(&mut rng) >> 52) as i16 - 2048).to_le_bytes())
            .collect();
        model.weights = &weights2;
    }
    let mut out = vec![0u8; 16384];
    let n = model.encode(&mut out).expect("a valid model");
    out.truncate(n);
    out
}

/// A model in the paper time base (valid, but no device can run it).
pub fn paper_model(seed: u64) -> Vec<u8> {
    make_model(seed, |m| m.time_base = TimeBase::Paper)
}

/// SplitMix64: the tests' seeded generator.
pub fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

// ---- the hand ----------------------------------------------------------------------------

/// A simulated hand: joint states (echoing the targets, as a perfect motor would) and touch
/// every tick, its heartbeat every 100 ms; each stream can be switched off.
pub struct Hand {
    pub joint_states: bool,
    pub touch: bool,
    pub heartbeat: bool,
    pub touch_mask: u8,
    pub posture: [i16; JOINT_COUNT],
    next_heartbeat_us: u64,
    counter: u8,
}

impl Default for Hand {
    fn default() -> Self {
        Hand {
            joint_states: true,
            touch: true,
            heartbeat: true,
            touch_mask: 0,
            posture: [0; JOINT_COUNT],
            next_heartbeat_us: 0,
            counter: 0,
        }
    }
}

impl Hand {
    /// Frames the hand sends for the control cycle after a tick.
    pub fn after_tick(&mut self, dev: &mut Device) {
        self.posture = *dev.targets();
        if self.joint_states {
            for group in JointAngles::split(&self.posture) {
                push(dev, Message::JointStates(group));
            }
        }
        if self.touch {
            push(
                dev,
                Message::Touch(Touch {
                    touched: TouchMask::from_bits(self.touch_mask).unwrap(),
                    faulty: TouchMask::EMPTY,
                    counter: self.counter,
                }),
            );
            self.counter = self.counter.wrapping_add(1);
        }
    }

    /// The heartbeat, when due.
    pub fn before_poll(&mut self, dev: &mut Device, now_us: u64) {
        if self.heartbeat && now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us + 100_000;
            push(
                dev,
                Message::HandHeartbeat(HandHeartbeat {
                    state: NodeState::Operational,
                    counter: self.counter,
                    protocol_version: PROTOCOL_VERSION,
                }),
            );
        }
    }
}

/// Runs samples `first..first+count` (1-based) through the device with `emg(n)` and the
/// hand, polling every 4 samples; returns every message sent, stamped with its time.
pub fn run(
    dev: &mut Device,
    hand: &mut Hand,
    first: u64,
    count: u64,
    mut emg: impl FnMut(u64) -> [i16; 3],
) -> Vec<(u64, Message)> {
    let mut log = Vec::new();
    for n in first..first + count {
        let now = sample_time_us(n);
        if dev.on_sample(&emg(n), now) {
            hand.after_tick(dev);
        }
        if n % 4 == 0 {
            hand.before_poll(dev, now);
            dev.poll(now);
        }
        for msg in sent(dev) {
            log.push((now, msg));
        }
    }
    log
}

/// Seeded EMG noise of the given amplitude (counts) on 3 channels.
pub fn noise(seed: u64, amplitude: i32) -> impl FnMut(u64) -> [i16; 3] {
    let mut state = seed;
    move |_| {
        std::array::from_fn(|_| {
            let r = (splitmix(&mut state) >> 33) as i32; // 0..2^31
            let v = (r % (2 * amplitude + 1)) - amplitude;
            v.clamp(-8192, 8191) as i16
        })
    }
}

// ---- the flasher -------------------------------------------------------------------------

/// What the flasher does with one data segment (injected faults).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seg {
    Send,
    Drop,
    Duplicate,
    /// Flip bits of the payload (the announced CRC stays that of the good image).
    Corrupt,
    /// Hold it back and send it after the next segment.
    Swap,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Complete {
        crc: u32,
    },
    Aborted(TransferAbort),
    /// The flasher stopped (frame budget used up, or retries exhausted).
    Stopped,
}

/// The flasher: `shared`'s go-back-N [`Sender`] (the one `myogrip flash` uses) driven
/// against the simulated device, with `fault(seq, attempt)` deciding each data segment's
/// fate and at most `frame_budget` frames sent (then the power is cut: [`Outcome::Stopped`]).
pub struct Flasher<'a> {
    pub image: &'a [u8],
    pub announced_crc: u32,
    pub frame_budget: usize,
    pub frames_sent: usize,
    /// Acks and aborts received.
    pub replies: Vec<Message>,
}

impl<'a> Flasher<'a> {
    pub fn new(image: &'a [u8]) -> Self {
        Flasher {
            image,
            announced_crc: image_crc32(image),
            frame_budget: usize::MAX,
            frames_sent: 0,
            replies: Vec::new(),
        }
    }

    fn send(&mut self, dev: &mut Device, msg: Message) -> bool {
        if self.frames_sent >= self.frame_budget {
            return false;
        }
        self.frames_sent += 1;
        push(dev, msg);
        true
    }

    /// Polls the device a few times; returns its transfer replies in order.
    fn exchange(&mut self, dev: &mut Device, now: &mut u64) -> Vec<Message> {
        let mut replies = Vec::new();
        for _ in 0..4 {
            *now += 1_000;
            dev.poll(*now);
            for msg in sent(dev) {
                if matches!(
                    msg,
                    Message::TransferAck(_) | Message::TransferAbortFromController(_)
                ) {
                    replies.push(msg);
                }
            }
        }
        self.replies.extend(replies.iter().copied());
        replies
    }

    /// One data segment through the fault injector; false when the budget ran out.
    fn send_segment(
        &mut self,
        dev: &mut Device,
        mut seg: TransferData,
        action: Seg,
        held: &mut Option<TransferData>,
    ) -> bool {
        let ok = match action {
            Seg::Send => self.send(dev, Message::TransferData(seg)),
            Seg::Drop => true,
            Seg::Duplicate => {
                self.send(dev, Message::TransferData(seg))
                    && self.send(dev, Message::TransferData(seg))
            }
            Seg::Corrupt => {
                seg.bytes[0] ^= 0x5A;
                self.send(dev, Message::TransferData(seg))
            }
            Seg::Swap => {
                *held = Some(seg);
                return true;
            }
        };
        // A held-back segment follows the next one.
        match held.take() {
            Some(h) => ok && self.send(dev, Message::TransferData(h)),
            None => ok,
        }
    }

    pub fn run(
        &mut self,
        dev: &mut Device,
        now: &mut u64,
        mut fault: impl FnMut(u16, u32) -> Seg,
    ) -> Outcome {
        let Ok(mut sender) = Sender::with_crc(self.image, self.announced_crc) else {
            return Outcome::Stopped;
        };
        let mut attempts = vec![0u32; segment_count(self.image.len() as u32) as usize];
        let mut held = None;
        for _ in 0..100_000 {
            while let Some(msg) = sender.poll() {
                let ok = match msg {
                    Message::TransferData(seg) => {
                        let attempt = &mut attempts[usize::from(seg.seq)];
                        let action = fault(seg.seq, *attempt);
                        *attempt += 1;
                        self.send_segment(dev, seg, action, &mut held)
                    }
                    other => {
                        let flushed = match held.take() {
                            Some(h) => self.send(dev, Message::TransferData(h)),
                            None => true,
                        };
                        flushed && self.send(dev, other)
                    }
                };
                if !ok {
                    return Outcome::Stopped;
                }
            }
            if let Some(h) = held.take()
                && !self.send(dev, Message::TransferData(h))
            {
                return Outcome::Stopped;
            }
            match sender.outcome() {
                Some(SendOutcome::Complete { crc }) => return Outcome::Complete { crc },
                Some(SendOutcome::Aborted(a)) => return Outcome::Aborted(a),
                Some(SendOutcome::TimedOut | SendOutcome::Cancelled) => return Outcome::Stopped,
                None => {}
            }
            let replies = self.exchange(dev, now);
            if replies.is_empty() {
                // No ack: the flasher's ack timeout, then the unacknowledged part again.
                *now += u64::from(ACK_TIMEOUT_MS) * 1000;
                sender.on_timeout();
            }
            for reply in &replies {
                sender.on_message(reply);
            }
        }
        Outcome::Stopped
    }
}

/// A frame with an arbitrary (possibly non-protocol) shape.
pub fn raw(id: u16, data: &[u8]) -> RawFrame {
    RawFrame::standard(id, data).unwrap()
}

/// A remote frame.
pub fn remote(id: u16, dlc: usize) -> RawFrame {
    RawFrame::new_remote(embedded_can::StandardId::new(id).unwrap(), dlc).unwrap()
}
