//! The firmware core (`myogrip_firmware::controller::Controller`, unchanged) as a host
//! process: the [`LinkBus`] for its CAN port, a [`HostFlash`] (optionally kept in a
//! folder), and as its ADC the EMG sample stream the trainer's evaluation plays.
//!
//! # Time and the EMG stream (docs/sil.md)
//! - **Bus time** is the sample clock: sample `n` (1-based, counted from the process start)
//!   is fed at `n · 10⁹ / rate_mHz` µs. Every timeout of the core (50 ms peer timeout,
//!   heartbeat period, transfer idle timeout) is in this time.
//! - **Activation**: when a model becomes active (at boot from the store or `--model`, or
//!   through a transfer, i.e. whenever `active_seq` changes) the core restarts it from rest
//!   (fresh feature extractor, tick schedule from 0, network state 0). From the next sample
//!   on the process feeds the held-out sequence-2 stream of the model (`EmgInputs::sources`
//!   of `myogrip_world::emg_data::heldout_inputs`, the trainer's evaluation) from its first
//!   sample, so tick `k` of the core sees exactly the features of the trainer's step `k`.
//!   In lock-step it first waits for the hand's report of the reset world (the touch
//!   `c(0)` of the trainer).
//! - After the stream's end the last second of it (open EMG) is played in a loop.
//! - **Lock-step**: after every tick the process waits (at most `lockstep_timeout` of wall
//!   clock) for the hand's `Touch` frame of that step, which ends the hand's report, and
//!   hands it to the core before the next sample: tick `k + 1` uses the touch after step
//!   `k`, as in the trainer. While no episode runs (no model, after the stream, during a
//!   transfer) bus time is paced to the wall clock, so a flasher's wall-clock timeouts and
//!   the core's bus-time timeouts agree; during an episode lock-step alone paces it.
//!   Without `--lockstep` bus time is always paced to the wall clock (real time).
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use myogrip_can::link::CanLink;
use myogrip_firmware::controller::sim::SimWatchdog;
use myogrip_firmware::controller::slots::{self, Geometry};
use myogrip_firmware::controller::{Controller, DeviceConfig, SlotId};
use myogrip_shared::emg::MAX_CHANNELS;
use myogrip_shared::model::Model;
use myogrip_shared::protocol::{self, Message, ModelSlot, NodeState};
use myogrip_shared::units::MilliHertz;
use myogrip_world::emg_data::{Dataset, EmgRecording};

use crate::board::{FlashFile, HostFlash, LinkBus};
use crate::buslog::BusLog;

/// Steps of the episode the stream drives (Tgen, docs/method.md §2).
pub const EPISODE_TICKS: u64 = 1200;

/// Faults the controller process injects into its own inputs.
#[derive(Clone, Debug, Default)]
pub struct Injections {
    /// From this episode tick on, this EMG channel reads 0 (an electrode off).
    pub flat_channel: Option<(usize, u64)>,
    /// At this episode tick, bus-off for this many ms of bus time.
    pub bus_off: Option<(u64, u64)>,
    /// Rest EMG (seeded noise of ±20 counts) for this many ms before the stream: a step
    /// rest → grasp for the latency measurement. Breaks the alignment with the trainer.
    pub rest_prelude_ms: u64,
}

/// What the controller process runs.
pub struct ControllerOptions {
    pub recording: EmgRecording,
    /// The dataset the model was trained on: the stream is the other one's sequence 2.
    pub trained_on: Dataset,
    pub lockstep: bool,
    pub lockstep_timeout: Duration,
    /// A model file provisioned at boot (as a board with an embedded default does).
    pub model: Option<Vec<u8>>,
    /// A folder keeping the model flash between runs.
    pub store: Option<PathBuf>,
    pub injections: Injections,
    /// Ticks of an episode (the hand's steps; Tgen = 1200, docs/method.md §2).
    pub episode_ticks: u64,
    /// Exit this many ticks after an episode ended.
    pub exit_after_episode: Option<u64>,
    pub max_wall: Option<Duration>,
    pub log: Option<BusLog>,
    /// JSON lines: activation, state changes, fault frames, EMG step, bus-off.
    pub events: Option<PathBuf>,
}

type Core<L> = Controller<LinkBus<L>, HostFlash, SimWatchdog>;

/// The stream being played.
struct Stream {
    samples: Vec<[i16; MAX_CHANNELS]>,
    prelude: u64,
    pos: u64,
    ticks: u64,
    episode_ticks: u64,
}

impl Stream {
    fn idle() -> Stream {
        Stream {
            samples: Vec::new(),
            prelude: 0,
            pos: 0,
            ticks: 0,
            episode_ticks: 0,
        }
    }

    fn next(&mut self, rng: &mut u64) -> [i16; MAX_CHANNELS] {
        let pos = self.pos;
        self.pos += 1;
        if pos < self.prelude {
            return std::array::from_fn(|c| {
                if c < 3 {
                    ((crate::splitmix(rng) % 41) as i16) - 20
                } else {
                    0
                }
            });
        }
        let len = self.samples.len() as u64;
        if len == 0 {
            return [0; MAX_CHANNELS];
        }
        let i = pos - self.prelude;
        let index = if i < len {
            i
        } else {
            let tail = len.min(2668);
            len - tail + (i - len) % tail
        };
        self.samples[index as usize]
    }

    fn running(&self) -> bool {
        !self.samples.is_empty() && self.ticks < self.episode_ticks
    }
}

struct Events {
    out: Option<std::io::LineWriter<std::fs::File>>,
}

impl Events {
    fn emit(&mut self, value: serde_json::Value) {
        if let Some(out) = &mut self.out
            && let Err(e) = writeln!(out, "{value}")
        {
            eprintln!("events: {e}");
        }
    }
}

fn state_name(s: NodeState) -> String {
    format!("{s:?}")
}

/// The active model's image, read back from the core's flash.
fn active_image<L: CanLink>(core: &mut Core<L>) -> Option<Vec<u8>> {
    let slot = match core.active_slot() {
        ModelSlot::A => SlotId::A,
        ModelSlot::B => SlotId::B,
        ModelSlot::None => return None,
    };
    use embedded_storage::nor_flash::ReadNorFlash;
    let capacity = core.flash().capacity();
    let geometry = Geometry::new(capacity, 2048)?;
    let header = slots::read_header(core.flash_mut(), &geometry, slot).ok()?;
    let mut buf = vec![0u8; (header.len as usize).div_ceil(32) * 32 + 32];
    let len = slots::read_image(core.flash_mut(), &geometry, slot, &header, &mut buf).ok()?;
    buf.truncate(len);
    Some(buf)
}

/// The held-out sequence-2 sample stream of `image` on the recording.
fn stream_for(image: &[u8], opts: &ControllerOptions, rate: MilliHertz) -> anyhow::Result<Stream> {
    let model = Model::decode(image).map_err(|e| anyhow::anyhow!("active model: {e}"))?;
    let inputs = myogrip_world::emg_data::heldout_inputs(&model, &opts.recording, opts.trained_on)?;
    let samples = inputs
        .sources()
        .iter()
        .map(|&i| opts.recording.samples[i as usize])
        .collect();
    let prelude = opts.injections.rest_prelude_ms * u64::from(rate.get()) / 1_000_000;
    Ok(Stream {
        samples,
        prelude,
        pos: 0,
        ticks: 0,
        episode_ticks: opts.episode_ticks,
    })
}

/// Runs the controller on `link` until an exit condition; returns the core's final state.
pub fn run<L: CanLink>(link: L, mut opts: ControllerOptions) -> anyhow::Result<NodeState> {
    let config = DeviceConfig::PAPER;
    let rate = config.rate;
    let mut flash = HostFlash::new();
    let mut store = match &opts.store {
        Some(dir) => Some(FlashFile::open(dir, &mut flash)?),
        None => None,
    };
    let mut bus = LinkBus::new(link);
    bus.log = opts.log.take();
    let mut core: Core<L> = Controller::new(bus, flash, SimWatchdog::default(), config, 0);
    if let Some(image) = &opts.model {
        let slot = core
            .provision(image)
            .map_err(|a| anyhow::anyhow!("the model was refused: {:?}", a))?;
        eprintln!("controller: model provisioned into slot {slot:?}");
    }
    let mut events = Events {
        out: match &opts.events {
            Some(p) => Some(std::io::LineWriter::new(
                std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
            )),
            None => None,
        },
    };
    let wall0 = Instant::now();
    let mut rng = 0x5EED_u64;
    let mut n: u64 = 0;
    let mut now = 0u64;
    let mut seen_seq = 0u32;
    let mut stream = Stream::idle();
    let mut state = core.state();
    let mut bus_off_reported = false;
    let mut flat_reported = false;
    let mut ended_at: Option<u64> = None;
    core.bus_mut().set_now(0);
    core.poll(0);
    loop {
        if opts.max_wall.is_some_and(|w| wall0.elapsed() >= w) {
            break;
        }
        // A (re)activated model: the stream starts at its first sample.
        let seq = core.active_seq();
        if seq != seen_seq {
            seen_seq = seq;
            stream = match active_image(&mut core).map(|img| stream_for(&img, &opts, rate)) {
                Some(Ok(s)) => s,
                Some(Err(e)) => {
                    eprintln!("controller: no EMG stream for the active model: {e:#}");
                    Stream::idle()
                }
                None => Stream::idle(),
            };
            ended_at = None;
            events.emit(serde_json::json!({
                "event": "activated", "t_us": now, "seq": seq,
                "crc": core.active_model_crc(), "stream_samples": stream.samples.len(),
                "prelude_samples": stream.prelude,
            }));
            if opts.lockstep {
                wait_touch(&mut core, opts.lockstep_timeout, now);
            }
        }
        if !opts.lockstep || !stream.running() || core.state() == NodeState::Updating {
            let due = wall0 + Duration::from_micros(now);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        n += 1;
        now = myogrip_shared::emg::sample_time_us(rate, n);
        let mut sample = stream.next(&mut rng);
        if stream.pos == stream.prelude + 1 && stream.prelude > 0 {
            events.emit(serde_json::json!({"event": "emg_step", "t_us": now, "sample": n}));
        }
        if let Some((ch, from)) = opts.injections.flat_channel
            && stream.running()
            && stream.ticks >= from
            && let Some(x) = sample.get_mut(ch)
        {
            if !flat_reported {
                flat_reported = true;
                events.emit(serde_json::json!({"event": "flat_start", "t_us": now, "channel": ch}));
            }
            *x = 0;
        }
        core.bus_mut().set_now(now);
        let ticked = core.on_sample(&sample[..usize::from(config.adc_channels)], now);
        if ticked && stream.running() {
            stream.ticks += 1;
            if let Some((at, ms)) = opts.injections.bus_off
                && stream.ticks == at
            {
                core.bus_mut().inject_bus_off(now, ms * 1000);
                events.emit(serde_json::json!({"event": "bus_off", "t_us": now, "ms": ms}));
                bus_off_reported = true;
            }
        }
        core.poll(now);
        if bus_off_reported && !core.bus_mut().off() {
            bus_off_reported = false;
            events.emit(serde_json::json!({"event": "bus_on", "t_us": now}));
        }
        for frame in core.bus_mut().take_sent() {
            if let Ok(Message::ControllerFault(f)) = protocol::decode(&frame) {
                events.emit(serde_json::json!({
                    "event": "fault_frame", "t_us": now, "tick": stream.ticks,
                    "reason": format!("{:?}", f.reason), "detail": f.detail,
                    "value": f.value, "state": state_name(f.state),
                }));
            }
        }
        if core.state() != state {
            state = core.state();
            events.emit(serde_json::json!({
                "event": "state", "t_us": now, "tick": stream.ticks, "state": state_name(state),
            }));
        }
        if ticked {
            if opts.lockstep && !core.bus_mut().off() {
                wait_touch(&mut core, opts.lockstep_timeout, now);
                core.poll(now);
            }
            if let Some(store) = &mut store {
                store.sync(core.flash())?;
            }
            if !stream.samples.is_empty() && stream.ticks >= stream.episode_ticks {
                let end = *ended_at.get_or_insert(stream.ticks);
                stream.ticks += 1;
                if opts
                    .exit_after_episode
                    .is_some_and(|extra| stream.ticks >= end + extra)
                {
                    break;
                }
            }
        }
    }
    if let Some(log) = &mut core.bus_mut().log {
        log.flush();
    }
    Ok(core.state())
}

/// Lock-step: waits for the hand's `Touch` frame (the end of its report), queuing every
/// frame for the core.
fn wait_touch<L: CanLink>(core: &mut Core<L>, timeout: Duration, now: u64) {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return;
        }
        let Some(frame) = core.bus_mut().wait_frame(left) else {
            if core.bus_mut().off() {
                return;
            }
            continue;
        };
        if let Ok(msg) = protocol::decode(&frame) {
            match msg {
                Message::Touch(_) => return,
                // A flasher's frame: answer it now (the core's flash work is inside poll).
                Message::TransferBegin(_)
                | Message::TransferData(_)
                | Message::TransferEnd(_)
                | Message::TransferAbortFromFlasher(_) => core.poll(now),
                _ => {}
            }
        }
    }
}
