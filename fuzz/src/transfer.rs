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
use myogrip_shared::network::JOINT_RANGES_CENTIDEG;
use myogrip_shared::protocol::{
    AbortReason, DETAIL_NONE, HandHeartbeat, Message, NodeState, PROTOCOL_VERSION, RawFrame,
    TransferAbort, TransferBegin, TransferEnd, image_crc32, segment, segment_count,
};

/// 16 KiB of flash, 8-byte writes, 2 KiB pages: two 8 KiB slots (as the firmware tests).
type Flash = SimFlash<16384, 8, 2048>;
type Device = Controller<SimBus, Flash, SimWatchdog>;

/// What the device runs from the start.
const PROVISIONED: &[u8] = include_bytes!("../../shared/vectors/model.myogrip");
/// What a transfer may carry: the same model (its counter is the running one's: a
/// rollback), the other vector model signed again with a higher counter (an update).
fn images() -> &'static [Vec<u8>; 2] {
    static IMAGES: std::sync::LazyLock<[Vec<u8>; 2]> = std::sync::LazyLock::new(|| {
        let mut update = include_bytes!("../../shared/vectors/model-layered.myogrip").to_vec();
        myogrip_keys::sign(&mut update, &myogrip_keys::test_key(), 2).expect("signing");
        [PROVISIONED.to_vec(), update]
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
        image: bool,
        fake: Option<(u32, u32)>,
    },
    /// Segment `seq` of image `image` (wrapped into its range unless `raw_seq`), with one
    /// byte optionally flipped.
    Data {
        image: bool,
        seq: u16,
        raw_seq: bool,
        flip: Option<(u8, u8)>,
    },
    /// Segments `first..first+count` of image `image` in order: a whole window at once.
    Window { image: bool, first: u16, count: u8 },
    /// End for image `image`, or with an arbitrary size and CRC.
    End {
        image: bool,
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
        image: bool,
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
    // Power cycle on the same flash: a model still runs.
    let flash = h.dev.flash().reboot();
    let dev = boot(flash, h.now_us);
    assert_ne!(dev.active_model_crc(), 0, "no model after a reboot");
    assert_eq!(dev.flash().double_writes(), 0);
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

fn image(second: bool) -> &'static [u8] {
    &images()[usize::from(second)]
}

impl Harness {
    fn new() -> Harness {
        let mut dev = boot(Flash::new(), 0);
        dev.provision(PROVISIONED)
            .expect("the vector model provisions");
        Harness {
            dev,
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

fn real(second: bool) -> (u32, u32) {
    let img = image(second);
    (img.len() as u32, image_crc32(img))
}
