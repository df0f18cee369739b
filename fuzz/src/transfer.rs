//! The controller fed an arbitrary sequence of bus frames, clock advances and EMG samples,
//! after it was provisioned the vector model. Raw frames (any ID, length, payload) sit
//! beside structured transfer messages that carry real segments of a real image, so the
//! fuzzer reaches deep into the transfer state machine (windows, gaps, End, the switch,
//! the trial) instead of stopping at the decoder; a whole go-back-N transfer by the
//! simulated flasher, with segment faults, is one action.
//!
//! Invariants checked after every action: the controller always runs a model (only a
//! completed, verified transfer may replace it, nothing may remove it); the flash never
//! sees a write to already-written bytes; every joint target is inside its joint's range.
//! At the end: a reboot on the same flash finds a model again.

use arbitrary::{Arbitrary, Unstructured};
use embedded_can::{ExtendedId, Frame, StandardId};
use myogrip_firmware::controller::sim::flasher::{Flasher, Seg};
use myogrip_firmware::controller::sim::{SimBus, SimFlash, SimWatchdog};
use myogrip_firmware::controller::{Controller, DeviceConfig};
use myogrip_shared::model::Model;
use myogrip_shared::network::{JOINT_RANGES_CENTIDEG, Topology};
use myogrip_shared::protocol::{
    AbortReason, DETAIL_NONE, HandHeartbeat, Message, NodeState, PROTOCOL_VERSION, RawFrame,
    TransferAbort, TransferBegin, TransferEnd, image_crc32, segment, segment_count,
};
use std::sync::LazyLock;

/// 16 KiB of flash, 8-byte writes, 2 KiB pages: two 8 KiB slots (as the firmware tests).
type Flash = SimFlash<16384, 8, 2048>;
type Device = Controller<SimBus, Flash, SimWatchdog>;

/// The images a run uses, built once: small models so that a whole transfer costs tens of
/// frames instead of hundreds (the fuzzer's rate is in fuzz/README.md), and the layered
/// vector model for transfers across many windows.
struct Images {
    /// What the device runs from the start (counter 1): sent again, a rollback.
    running: Vec<u8>,
    /// A small update (counter 2).
    update: Vec<u8>,
    /// The layered vector model (counter 3).
    large: Vec<u8>,
    /// `(size, CRC-32)` of each, as Begin and End carry them.
    begin: [(u32, u32); 3],
}

#[derive(Arbitrary, Clone, Copy, Debug)]
enum Img {
    Running,
    Update,
    Large,
}

const LAYERED_VECTOR: &[u8] = include_bytes!("../../shared/vectors/model-layered.myogrip");

/// The layered vector model cut down to `hidden` neurons, signed with the test key.
fn small_model(hidden: u8, counter: u64) -> Vec<u8> {
    let base = Model::decode(LAYERED_VECTOR).expect("the layered vector model decodes");
    let topology = Topology {
        hidden,
        ..base.topology
    };
    let model = Model {
        topology,
        weights: &base.weights[..2 * topology.param_count()],
        ..base
    };
    let mut file = vec![0; model.encoded_len().expect("a small model has a length")];
    model.encode(&mut file).expect("a small model encodes");
    myogrip_keys::sign(&mut file, &myogrip_keys::test_key(), counter).expect("signing");
    file
}

fn images() -> &'static Images {
    static IMAGES: LazyLock<Images> = LazyLock::new(|| {
        let running = small_model(1, 1);
        let update = small_model(2, 2);
        let mut large = LAYERED_VECTOR.to_vec();
        myogrip_keys::sign(&mut large, &myogrip_keys::test_key(), 3).expect("signing");
        let begin = [&running, &update, &large].map(|i| (i.len() as u32, image_crc32(i)));
        Images {
            running,
            update,
            large,
            begin,
        }
    });
    &IMAGES
}

/// Actions per input: bounds the time per run.
const MAX_ACTIONS: usize = 512;

#[derive(Arbitrary, Debug)]
enum Action {
    /// Any frame at all (mostly refused by the decoder, which is the point).
    Raw {
        id: u32,
        extended: bool,
        len: u8,
        data: [u8; 8],
    },
    /// Begin for image `image`, or with an arbitrary size and CRC.
    Begin {
        image: Img,
        fake: Option<(u32, u32)>,
    },
    /// Segment `seq` of image `image` (wrapped into its range unless `raw_seq`), with one
    /// byte optionally flipped.
    Data {
        image: Img,
        seq: u16,
        raw_seq: bool,
        flip: Option<(u8, u8)>,
    },
    /// Segments `first..first+count` of image `image` in order: a whole window at once.
    Window { image: Img, first: u16, count: u8 },
    /// End for image `image`, or with an arbitrary size and CRC.
    End {
        image: Img,
        fake: Option<(u32, u32)>,
    },
    /// The flasher's abort.
    Abort { reason_timeout: bool, next_seq: u16 },
    /// A hand heartbeat (the trial waits for the hand).
    Hand { operational: bool },
    /// Poll after `ms` milliseconds.
    Poll { ms: u16 },
    /// `count` EMG samples of amplitude `amp` at the paper rate, polling every 4th.
    Samples { count: u8, amp: i16 },
    /// Bus-off on or off.
    BusOff(bool),
    /// A whole transfer by the simulated go-back-N flasher (`sim::Flasher`): at most
    /// `budget` frames, segment faults from `faults` (seq mod 64 → drop, duplicate,
    /// corrupt, swap), an optional cancel after `abort_at` acked segments.
    Flasher {
        image: Img,
        budget: u16,
        faults: Vec<(u8, u8)>,
        abort_at: Option<u16>,
    },
}

struct Harness {
    dev: Device,
    now_us: u64,
    sample_no: u64,
}

pub fn run(input: &[u8]) {
    let mut u = Unstructured::new(input);
    let mut h = Harness::new();
    for _ in 0..MAX_ACTIONS {
        let Ok(action) = Action::arbitrary(&mut u) else {
            break;
        };
        h.act(action);
        h.check();
    }
    // Power cycle on the same flash: a model still runs. Booting is a function of the
    // flash's bytes, and the provisioned flash was rebooted once in `provisioned()`, so
    // only a changed flash is booted again (each boot checks a signature: most of a short
    // run's time).
    if h.dev.flash().contents() != provisioned().flash().contents() {
        assert_boots(h.dev.flash(), h.now_us);
    }
}

/// A reboot on `flash` finds a model and writes nothing twice.
fn assert_boots(flash: &Flash, now_us: u64) {
    let dev = boot(flash.reboot(), now_us);
    assert_ne!(dev.active_model_crc(), 0, "no model after a reboot");
    assert_eq!(dev.flash().double_writes(), 0);
}

/// A device booted on an empty flash and provisioned with the running image, built once
/// and cloned for every run.
fn provisioned() -> &'static Device {
    static DEVICE: LazyLock<Device> = LazyLock::new(|| {
        let mut dev = boot(Flash::new(), 0);
        dev.provision(&images().running)
            .expect("the small model provisions");
        assert_boots(dev.flash(), 0);
        dev
    });
    &DEVICE
}

fn boot(flash: Flash, now_us: u64) -> Device {
    Controller::new(
        SimBus::new(),
        flash,
        SimWatchdog::default(),
        DeviceConfig::PAPER,
        now_us,
    )
}

fn image(i: Img) -> &'static [u8] {
    let images = images();
    match i {
        Img::Running => &images.running,
        Img::Update => &images.update,
        Img::Large => &images.large,
    }
}

impl Harness {
    fn new() -> Harness {
        Harness {
            dev: provisioned().clone(),
            now_us: 0,
            sample_no: 0,
        }
    }

    fn act(&mut self, action: Action) {
        match action {
            Action::Raw {
                id,
                extended,
                len,
                data,
            } => {
                let data = &data[..usize::from(len % 9)];
                let frame = if extended {
                    ExtendedId::new(id & 0x1FFF_FFFF).and_then(|id| RawFrame::new(id, data))
                } else {
                    StandardId::new((id & 0x7FF) as u16).and_then(|id| RawFrame::new(id, data))
                };
                if let Some(frame) = frame {
                    self.push(frame);
                }
            }
            Action::Begin { image: i, fake } => {
                let (size, crc32) = fake.unwrap_or_else(|| real(i));
                self.send(Message::TransferBegin(TransferBegin { size, crc32 }));
            }
            Action::Data {
                image: i,
                seq,
                raw_seq,
                flip,
            } => {
                let img = image(i);
                let n = segment_count(img.len() as u32).max(1) as u16;
                let seq = if raw_seq { seq } else { seq % n };
                if let Some(mut d) = segment(img, seq) {
                    if let Some((at, mask)) = flip {
                        d.bytes[usize::from(at) % d.bytes.len()] ^= mask;
                    }
                    self.send(Message::TransferData(d));
                }
            }
            Action::Window {
                image: i,
                first,
                count,
            } => {
                let img = image(i);
                for seq in first..first.saturating_add(u16::from(count)) {
                    match segment(img, seq) {
                        Some(d) => self.send(Message::TransferData(d)),
                        None => break,
                    }
                }
            }
            Action::End { image: i, fake } => {
                let (size, crc32) = fake.unwrap_or_else(|| real(i));
                self.send(Message::TransferEnd(TransferEnd { size, crc32 }));
            }
            Action::Abort {
                reason_timeout,
                next_seq,
            } => {
                let reason = if reason_timeout {
                    AbortReason::Timeout
                } else {
                    AbortReason::OutOfOrder
                };
                self.send(Message::TransferAbortFromFlasher(TransferAbort {
                    reason,
                    detail: DETAIL_NONE,
                    next_seq,
                    value: 0,
                }));
            }
            Action::Hand { operational } => {
                let state = if operational {
                    NodeState::Operational
                } else {
                    NodeState::Fault
                };
                self.send(Message::HandHeartbeat(HandHeartbeat {
                    state,
                    counter: 0,
                    protocol_version: PROTOCOL_VERSION,
                }));
            }
            Action::Poll { ms } => {
                self.now_us += u64::from(ms) * 1000;
                self.poll();
            }
            Action::Samples { count, amp } => {
                for k in 0..count {
                    self.sample_no += 1;
                    let t = myogrip_shared::emg::sample_time_us(
                        myogrip_shared::units::MilliHertz::new(2_667_683),
                        self.sample_no,
                    );
                    self.now_us = self.now_us.max(t);
                    let s = if k % 2 == 0 { amp } else { amp.wrapping_neg() };
                    self.dev.on_sample(&[s, s / 2, s / 3], self.now_us);
                    if k % 4 == 3 {
                        self.poll();
                    }
                }
            }
            Action::BusOff(on) => self.dev.bus_mut().bus_off = on,
            Action::Flasher {
                image: i,
                budget,
                faults,
                abort_at,
            } => {
                let mut flasher = Flasher::new(image(i));
                flasher.frame_budget = usize::from(budget);
                flasher.abort_at = abort_at.map(u32::from);
                let fault = |seq: u16, attempt: u32| {
                    // First attempts only, so that resends get through.
                    let kind = faults
                        .iter()
                        .find(|&&(at, _)| attempt == 0 && u16::from(at % 64) == seq % 64)
                        .map(|&(_, k)| k % 4);
                    match kind {
                        None => Seg::Send,
                        Some(0) => Seg::Drop,
                        Some(1) => Seg::Duplicate,
                        Some(2) => Seg::Corrupt,
                        Some(_) => Seg::Swap,
                    }
                };
                let _ = flasher.run(&mut self.dev, &mut self.now_us, fault);
                while self.dev.bus_mut().pop_sent().is_some() {}
            }
        }
    }

    fn send(&mut self, msg: Message) {
        self.push(myogrip_shared::protocol::encode_raw(&msg));
    }

    /// Queues a frame; a full receive queue is drained by a poll first.
    fn push(&mut self, frame: RawFrame) {
        if !self.dev.bus_mut().push_frame(frame) {
            self.poll();
            let _ = self.dev.bus_mut().push_frame(frame);
        }
    }

    fn poll(&mut self) {
        self.dev.poll(self.now_us);
        // The bus takes everything sent, so the transmit queue never stalls the test.
        while self.dev.bus_mut().pop_sent().is_some() {}
    }

    fn check(&self) {
        assert_ne!(
            self.dev.active_model_crc(),
            0,
            "the controller lost its model"
        );
        assert_eq!(self.dev.flash().double_writes(), 0, "a flash double write");
        for (i, (&t, r)) in self
            .dev
            .targets()
            .iter()
            .zip(&JOINT_RANGES_CENTIDEG)
            .enumerate()
        {
            let (lo, hi) = (r.min.min(r.max), r.min.max(r.max));
            assert!(
                (lo..=hi).contains(&t),
                "joint {i} target {t} outside {lo}..={hi}"
            );
        }
    }
}

fn real(i: Img) -> (u32, u32) {
    images().begin[i as usize]
}
