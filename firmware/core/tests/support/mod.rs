//! Shared helpers of the controller's host tests: the simulated device, a simulated hand,
//! a go-back-N flasher with fault injection, the test vectors and model builders.
#![allow(dead_code)]

use std::path::PathBuf;

use embedded_can::{Frame, Id};
use myogrip_firmware::controller::sim::{SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, DeviceConfig};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::model::{Model, TimeBase};
use myogrip_shared::network::{QuantWeights, Topology};
use myogrip_shared::protocol::{
    HandHeartbeat, JointAngles, Message, NodeState, PROTOCOL_VERSION, RawFrame, Touch, TouchMask,
    decode,
};
use myogrip_shared::text::candump;
use myogrip_shared::text::csv::{CsvError, Fields, Rows};
use myogrip_shared::units::MilliHertz;

/// 16 KiB of flash, 8-byte writes (STM32G4), 2 KiB pages: two 8 KiB slots.
pub type Flash = SimFlash<16384, 8, 2048>;
pub type Device = Controller<SimBus, Flash, SimWatchdog>;

pub const RATE: MilliHertz = MilliHertz::new(2_667_683);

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
    myogrip_shared::emg::sample_time_us(RATE, n)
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
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/vectors")
}

pub fn vector_model() -> Vec<u8> {
    std::fs::read(vectors_dir().join("model.myogrip")).expect("reading model.myogrip")
}

pub fn vector_emg() -> Vec<[i16; 3]> {
    let text = std::fs::read_to_string(vectors_dir().join("emg.csv")).expect("reading emg.csv");
    let mut rows = Rows::new(&text);
    let mut out = Vec::new();
    while let Some(mut fields) = rows.next_fields() {
        out.push(
            fields
                .next_ints()
                .and_then(|row| fields.finish().map(|()| row))
                .expect("emg.csv"),
        );
    }
    out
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
    let mut rows = Rows::new(&text);
    let mut out = Vec::new();
    while let Some(fields) = rows.next_fields() {
        out.push(tick_row(fields).expect("ticks.csv"));
    }
    out
}

fn tick_row(mut f: Fields<'_>) -> Result<TickRow, CsvError> {
    let row = TickRow {
        tick: f.next_int()?,
        sample: f.next_int()?,
        touch: f.next_int()?,
        outputs: f.next_ints()?,
        targets: f.next_ints()?,
    };
    f.finish()?;
    Ok(row)
}

/// `frames.log` (candump `-l` format): `(sec.usec) iface ID#DATA` → (µs, id, data).
pub fn vector_frames() -> Vec<(u64, u16, Vec<u8>)> {
    let text =
        std::fs::read_to_string(vectors_dir().join("frames.log")).expect("reading frames.log");
    candump::lines(&text)
        .map(|line| {
            let line = line.expect("frames.log");
            let Id::Standard(id) = line.frame.id() else {
                panic!("frames.log: an extended ID");
            };
            (line.time_us, id.as_raw(), line.data().to_vec())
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
    sign(&mut out);
    out
}

/// Counters of the models the tests make: each later model's above every earlier one's,
/// as a clinic's signing tool gives them.
static NEXT_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1000);

/// Signs `file` with the test key (the one the firmware is built with) and the next
/// counter; returns the counter.
pub fn sign(file: &mut [u8]) -> u64 {
    let counter = NEXT_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    sign_with(file, &myogrip_keys::test_key(), counter);
    counter
}

/// Signs `file` with `key` and `counter`.
pub fn sign_with(file: &mut [u8], key: &ed25519_dalek::SigningKey, counter: u64) {
    myogrip_keys::sign(file, key, counter).expect("a valid model signs");
}

/// `file` signed again with the next counter: above every model made before.
pub fn resigned(file: &[u8]) -> Vec<u8> {
    let mut out = file.to_vec();
    sign(&mut out);
    out
}

/// The second test clinic's key (firmware/keys/other-clinic.key): a valid signer this
/// firmware does not trust.
pub fn other_key() -> ed25519_dalek::SigningKey {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../keys/other-clinic.key");
    myogrip_keys::read_signing_key(&path).expect("firmware/keys/other-clinic.key")
}

/// The anti-rollback counter of a signed file.
pub fn model_counter(file: &[u8]) -> u64 {
    myogrip_shared::model::SignatureBlock::of(file)
        .expect("a version-3 file")
        .counter
}

/// Recomputes the model CRC of a version-3 file after an edit (the signature then no
/// longer verifies).
pub fn fix_crc(file: &mut [u8]) {
    let n = file.len() - myogrip_shared::model::SIGNATURE_BLOCK_LEN - 4;
    let crc = myogrip_shared::model::CRC.checksum(&file[..n]);
    file[n..n + 4].copy_from_slice(&crc.to_le_bytes());
}

/// The same model as a format-version-2 file: no signature block.
pub fn version_2(file: &[u8]) -> Vec<u8> {
    let n = file.len() - myogrip_shared::model::SIGNATURE_BLOCK_LEN - 4;
    let mut out = file[..n].to_vec();
    out[4..6].copy_from_slice(&2u16.to_le_bytes());
    let crc = myogrip_shared::model::CRC.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// `file` unsigned: its signature block cleared.
pub fn unsigned(file: &[u8]) -> Vec<u8> {
    let mut out = file.to_vec();
    let n = out.len();
    out[n - myogrip_shared::model::SIGNATURE_BLOCK_LEN..].fill(0);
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
    /// The state its heartbeat reports.
    pub state: NodeState,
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
            state: NodeState::Operational,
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
                    state: self.state,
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

// One fault-injecting flasher for these tests and the on-target ones (not every test
// binary uses it).
#[allow(unused_imports)]
pub use myogrip_firmware::controller::sim::flasher::{Flasher, Outcome, Seg};

/// A frame with an arbitrary (possibly non-protocol) shape.
pub fn raw(id: u16, data: &[u8]) -> RawFrame {
    RawFrame::standard(id, data).unwrap()
}

/// A remote frame.
pub fn remote(id: u16, dlc: usize) -> RawFrame {
    RawFrame::new_remote(embedded_can::StandardId::new(id).unwrap(), dlc).unwrap()
}

/// Writes a committed and confirmed slot in the documented format (slots.rs) by hand:
/// header at 0, commit mark at 32, image at 64, then the trial and confirm marks.
pub fn write_slot_raw(flash: &mut Flash, slot_base: usize, seq: u32, image: &[u8]) {
    use myogrip_shared::protocol::image_crc32;
    let cells = flash.contents_mut();
    let mut header = [0xFFu8; 32];
    header[0..4].copy_from_slice(b"MGS2");
    header[4..8].copy_from_slice(&seq.to_le_bytes());
    header[8..12].copy_from_slice(&(image.len() as u32).to_le_bytes());
    header[12..16].copy_from_slice(&image_crc32(image).to_le_bytes());
    let crc = image_crc32(&header[0..16]);
    header[16..20].copy_from_slice(&crc.to_le_bytes());
    cells[slot_base..slot_base + 32].copy_from_slice(&header);
    cells[slot_base + 32..slot_base + 36].copy_from_slice(b"COMT");
    cells[slot_base + 64..slot_base + 64 + image.len()].copy_from_slice(image);
    write_slot_marks(flash, slot_base, image.len(), true, true);
}

/// Writes a slot's trial and / or confirm mark by hand (the trailer after the image,
/// rounded up to 32 bytes).
pub fn write_slot_marks(
    flash: &mut Flash,
    slot_base: usize,
    len: usize,
    tried: bool,
    confirmed: bool,
) {
    let at = slot_base + 64 + len.div_ceil(32) * 32;
    let cells = flash.contents_mut();
    if tried {
        cells[at..at + 4].copy_from_slice(b"TRYD");
    }
    if confirmed {
        cells[at + 32..at + 36].copy_from_slice(b"CONF");
    }
}

/// The index of the first sample later than `now` (µs).
pub fn first_sample_after(now: u64) -> u64 {
    let mut n = (u128::from(now) * u128::from(RATE.get()) / 1_000_000_000) as u64 + 1;
    while sample_time_us(n) <= now {
        n += 1;
    }
    n
}

/// Runs the device from `now` for `ms` with a hand that touches nothing and healthy EMG
/// (1.5 s: long enough for a stored update to find its safe moment,
/// `safety::SWITCH_QUIET_MS` without contact and no fault). Returns the time after it and
/// what the device sent.
pub fn run_quiet(dev: &mut Device, now: u64, ms: u64) -> (u64, Vec<(u64, Message)>) {
    let first = first_sample_after(now);
    let count = ms * u64::from(RATE.get()) / 1_000_000;
    let log = run(dev, &mut Hand::default(), first, count, noise(99, 600));
    (sample_time_us(first + count - 1), log)
}

/// [`run_quiet`] for 1.5 s: a stored update switches in (and starts its trial).
pub fn run_idle(dev: &mut Device, now: u64) -> u64 {
    run_quiet(dev, now, 1_500).0
}
