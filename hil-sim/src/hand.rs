//! The simulated hand as CAN nodes: 16 joint motors (4 nodes, one per JointTargets frame)
//! and 5 fingertip touch sensors, speaking `shared`'s protocol, backed by the trainer's
//! [`HandWorld`] (its `step` runs Eq. 20 on the targets received).
//!
//! # Timing contract (docs/sil.md)
//! - **Targets**: motor node `g` takes the four targets of `JointTargets` frame `g`
//!   (0x100 + g); a lost frame leaves that node's targets as they were.
//! - **Tick**: in lock-step the hand advances one control period (10 ms) when the
//!   controller's tick is complete, i.e. when frame 0x103 (the last of the four the
//!   controller queues per tick) arrives; in real time every 10 ms of wall clock, with the
//!   latest targets.
//! - **Reports** after every tick: `JointStates` 0x110–0x113 (measured angles, cdeg) then
//!   `Touch` 0x108 (last, so a lock-step controller knows the report is complete).
//! - **Episode**: step 1 is the first tick after the controller announced a freshly
//!   activated model, which it does with a heartbeat: (a) the one it sends at once when a
//!   flashed model switches in (at its safe moment: fresh feature extractor, tick schedule
//!   from 0, network at rest), whose model CRC differs from the last, or (b) its first
//!   heartbeat after a boot (counter 0) carrying a model CRC. On that announcement the hand resets its world to the state it was built
//!   in and reports it (the touch of "step 0", the trainer's `c(0)`). Steps 1..=N (1200)
//!   then step the world with `base_height_m(env, step)` (environment 2 with an object,
//!   environment 1 without); afterwards the hand holds (reports, no physics) until the next
//!   announcement.
//! - **Heartbeat** every 10 ticks in lock-step (100 ms of bus time) and at least every
//!   100 ms of wall clock; the controller's heartbeat is watched (30 ticks / 300 ms).
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use embedded_can::Frame;
use myogrip_can::link::{CanLink, LinkError};
use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::protocol::{
    self, DETAIL_NONE, Fault, FaultReason, HandHeartbeat, JointAngles, Message, Node, NodeState,
    PROTOCOL_VERSION, RawFrame, Touch, TouchMask, id,
};
use myogrip_world::emg_data::{Motion, Sequence, step_motions};
use myogrip_world::episode::fitness::{env1_step, env2_step};
use myogrip_world::episode::{StepRecord, Trace};
use myogrip_world::physics::{HandWorld, WorldConfig, objects};
use myogrip_world::schedule::{Env, base_height_m};
use myogrip_world::world::{Sensors, World};

use crate::buslog::BusLog;

/// Steps per episode: the paper's schedule.
pub use myogrip_world::schedule::EPISODE_STEPS;
/// Ticks between heartbeats in lock-step: 100 ms at the 10 ms control period.
pub const HEARTBEAT_TICKS: u32 = 10;
/// Ticks without a controller heartbeat before the hand reports it lost (300 ms).
pub const CONTROLLER_HEARTBEAT_TIMEOUT_TICKS: u32 = 30;
/// The control period the hand steps with (docs/method.md §6.1).
pub const PERIOD: Duration = Duration::from_millis(10);

/// How the hand is paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pacing {
    /// One control period per complete set of target frames (deterministic).
    Lockstep,
    /// One control period per 10 ms of wall clock.
    Realtime,
}

/// What the hand simulates and which faults it injects.
#[derive(Clone, Debug)]
pub struct HandOptions {
    /// An object from the built-in set (environment 2); none: environment 1.
    pub object: Option<String>,
    pub position: u32,
    pub steps: u32,
    /// Fraction of received JointTargets frames dropped (seeded), 0..1.
    pub drop_targets: f64,
    pub seed: u64,
    /// From this episode step on the motor nodes stop reporting joint states.
    pub silence_motors_at: Option<u32>,
}

impl Default for HandOptions {
    fn default() -> Self {
        HandOptions {
            object: None,
            position: 0,
            steps: EPISODE_STEPS,
            drop_targets: 0.0,
            seed: 1,
            silence_motors_at: None,
        }
    }
}

/// The hand's state machine (no I/O: frames in, frames out).
pub struct Hand {
    world: HandWorld,
    env: Env,
    motions: Vec<Motion>,
    opts: HandOptions,
    targets: [i16; JOINT_COUNT],
    step: u32,
    running: bool,
    trace: Option<Trace>,
    ticks: u32,
    ticks_since_heartbeat: u32,
    ticks_since_controller: u32,
    controller_lost: bool,
    /// The model CRC of the controller's last heartbeat.
    model_crc: u32,
    touch_counter: u8,
    heartbeat_counter: u8,
    fault_counter: u8,
    rng: u64,
    /// Target frames dropped by the injector.
    pub dropped: u64,
    /// Target frames received.
    pub received: u64,
}

impl Hand {
    pub fn new(opts: HandOptions) -> anyhow::Result<Hand> {
        let set = objects::builtin();
        let spec = match &opts.object {
            Some(name) => Some(set.get(name).with_context(|| {
                let names: Vec<&str> = set.iter().map(|o| o.name.as_str()).collect();
                format!("no object `{name}` (objects: {})", names.join(", "))
            })?),
            None => None,
        };
        if !(0.0..1.0).contains(&opts.drop_targets) {
            bail!("frame loss {} is not in [0, 1)", opts.drop_targets);
        }
        let world = HandWorld::new(&WorldConfig::default(), spec, opts.position);
        let (env, sequence) = match spec {
            Some(_) => (Env::Two, Sequence::Two),
            None => (Env::One, Sequence::One),
        };
        Ok(Hand {
            world,
            env,
            motions: step_motions(sequence),
            rng: opts.seed,
            opts,
            targets: [0; JOINT_COUNT],
            step: 0,
            running: false,
            trace: None,
            ticks: 0,
            ticks_since_heartbeat: 0,
            ticks_since_controller: 0,
            controller_lost: false,
            model_crc: 0,
            touch_counter: 0,
            heartbeat_counter: 0,
            fault_counter: 0,
            dropped: 0,
            received: 0,
        })
    }

    /// The environment this hand runs.
    pub fn env(&self) -> Env {
        self.env
    }

    /// The episode step last simulated (0 before step 1).
    pub fn step(&self) -> u32 {
        self.step
    }

    pub fn running(&self) -> bool {
        self.running
    }

    /// One received frame. `lockstep` decides whether frame 0x103 ends a tick. Returns a
    /// finished episode's trace.
    pub fn on_frame(
        &mut self,
        frame: &RawFrame,
        lockstep: bool,
        out: &mut Vec<RawFrame>,
    ) -> Option<Trace> {
        let Ok(msg) = protocol::decode(frame) else {
            return None;
        };
        match msg {
            Message::JointTargets(angles) => {
                self.received += 1;
                // Seeded loss: the motor node of this group never sees the frame.
                let lost = self.opts.drop_targets > 0.0
                    && crate::uniform(&mut self.rng) < self.opts.drop_targets;
                if lost {
                    self.dropped += 1;
                } else {
                    angles.write_into(&mut self.targets);
                }
                if lockstep && angles.group.index() == 3 {
                    return self.tick(out);
                }
            }
            Message::ControllerHeartbeat(hb) => {
                self.ticks_since_controller = 0;
                if self.controller_lost {
                    self.controller_lost = false;
                    self.fault(FaultReason::Cleared, DETAIL_NONE, 0, out);
                }
                // A model starts to run (at boot, or an update switched in, which the
                // controller's heartbeat reports at once): a new episode.
                let switched = hb.model_crc32 != self.model_crc;
                self.model_crc = hb.model_crc32;
                if hb.model_crc32 != 0 && (hb.counter == 0 || switched) {
                    self.start_episode(out);
                }
            }
            _ => {}
        }
        None
    }

    /// Real time: one control period of wall clock passed.
    pub fn on_period(&mut self, out: &mut Vec<RawFrame>) -> Option<Trace> {
        self.tick(out)
    }

    /// Resets the world and starts counting steps from 1 at the next tick.
    fn start_episode(&mut self, out: &mut Vec<RawFrame>) {
        self.world.reset();
        self.step = 0;
        self.running = true;
        self.targets = [0; JOINT_COUNT];
        self.trace = Some(Trace {
            initial: self.world.sensors(),
            steps: Vec::with_capacity(self.opts.steps as usize),
        });
        let sensors = self.world.sensors();
        self.report(&sensors, out);
    }

    fn tick(&mut self, out: &mut Vec<RawFrame>) -> Option<Trace> {
        self.ticks = self.ticks.wrapping_add(1);
        let mut finished = None;
        if self.running && self.step < self.opts.steps {
            self.step += 1;
            let step = self.step;
            let base = base_height_m(self.env, step as usize);
            let sensors = self.world.step(&self.targets, base);
            let motion = self
                .motions
                .get(step as usize - 1)
                .copied()
                .unwrap_or(Motion::Open);
            let fitness = match self.env {
                Env::One => env1_step(motion, &sensors),
                Env::Two => env2_step(motion, &sensors),
            };
            if let Some(trace) = &mut self.trace {
                trace.steps.push(StepRecord {
                    step,
                    motion,
                    base_height_m: base,
                    targets_centideg: self.targets,
                    sensors,
                    fitness,
                });
            }
            if step == self.opts.steps {
                self.running = false;
                finished = self.trace.clone();
            }
        }
        let sensors = self.world.sensors();
        self.report(&sensors, out);
        self.ticks_since_heartbeat += 1;
        if self.ticks_since_heartbeat >= HEARTBEAT_TICKS {
            self.heartbeat(out);
        }
        self.ticks_since_controller = self.ticks_since_controller.saturating_add(1);
        if self.ticks_since_controller > CONTROLLER_HEARTBEAT_TIMEOUT_TICKS && !self.controller_lost
        {
            self.controller_lost = true;
            let ms = u16::try_from(self.ticks_since_controller * 10).unwrap_or(u16::MAX);
            self.fault(
                FaultReason::HeartbeatLost,
                Node::Controller.to_u8(),
                ms,
                out,
            );
        }
        finished
    }

    fn motors_silent(&self) -> bool {
        self.running && self.opts.silence_motors_at.is_some_and(|s| self.step >= s)
    }

    /// Joint states (unless the motors are silenced), then touch.
    fn report(&mut self, sensors: &Sensors, out: &mut Vec<RawFrame>) {
        if !self.motors_silent() {
            let cdeg: [i16; JOINT_COUNT] = std::array::from_fn(|i| {
                let c = (f64::from(sensors.joint_angles_deg[i]) * 100.0).round();
                c.clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
            });
            for group in JointAngles::split(&cdeg) {
                out.push(protocol::encode_raw(&Message::JointStates(group)));
            }
        }
        let touch = Touch {
            touched: TouchMask::from_array(sensors.touch),
            faulty: TouchMask::EMPTY,
            counter: self.touch_counter,
        };
        self.touch_counter = self.touch_counter.wrapping_add(1);
        out.push(protocol::encode_raw(&Message::Touch(touch)));
    }

    /// The hand's heartbeat.
    pub fn heartbeat(&mut self, out: &mut Vec<RawFrame>) {
        self.ticks_since_heartbeat = 0;
        let state = if self.controller_lost {
            NodeState::SafeHold
        } else {
            NodeState::Operational
        };
        let hb = HandHeartbeat {
            state,
            counter: self.heartbeat_counter,
            protocol_version: PROTOCOL_VERSION,
        };
        self.heartbeat_counter = self.heartbeat_counter.wrapping_add(1);
        out.push(protocol::encode_raw(&Message::HandHeartbeat(hb)));
    }

    fn fault(&mut self, reason: FaultReason, detail: u8, value: u16, out: &mut Vec<RawFrame>) {
        let state = if self.controller_lost {
            NodeState::SafeHold
        } else {
            NodeState::Operational
        };
        let f = Fault {
            reason,
            detail,
            state,
            counter: self.fault_counter,
            value,
        };
        self.fault_counter = self.fault_counter.wrapping_add(1);
        out.push(protocol::encode_raw(&Message::HandFault(f)));
    }
}

/// Whether the hand sends frames with this ID (a replay skips them).
pub fn sent_by_hand(raw_id: u32) -> bool {
    let id = u16::try_from(raw_id).unwrap_or(u16::MAX);
    id == id::HAND_FAULT
        || id == id::HAND_HEARTBEAT
        || id == id::TOUCH
        || (id::JOINT_STATES_BASE..id::JOINT_STATES_BASE + 4).contains(&id)
}

/// How the run loop ends.
#[derive(Clone, Debug, Default)]
pub struct RunLimits {
    /// Stop after this many finished episodes.
    pub episodes: Option<u32>,
    /// Stop after this much wall time.
    pub wall: Option<Duration>,
}

/// Where finished episodes go.
pub struct Outputs {
    pub trace: Option<PathBuf>,
    pub log: Option<BusLog>,
    /// Print one JSON line per finished episode on stdout.
    pub json: bool,
}

/// Runs the hand on `link` until the limits say stop; returns the finished episodes.
pub fn run<L: CanLink>(
    link: &mut L,
    hand: &mut Hand,
    pacing: Pacing,
    limits: &RunLimits,
    outputs: &mut Outputs,
) -> anyhow::Result<Vec<Trace>> {
    let start = Instant::now();
    let mut next_period = start + PERIOD;
    let mut last_heartbeat = start;
    let mut out = Vec::new();
    let mut traces = Vec::new();
    let lockstep = pacing == Pacing::Lockstep;
    hand.heartbeat(&mut out);
    loop {
        if limits.wall.is_some_and(|w| start.elapsed() >= w) {
            return Ok(traces);
        }
        let timeout = match pacing {
            Pacing::Lockstep => Duration::from_millis(20),
            Pacing::Realtime => next_period.saturating_duration_since(Instant::now()),
        };
        let mut finished = None;
        let flushed = out.is_empty();
        if flushed {
            match link.recv(timeout) {
                Ok(Some(frame)) => {
                    if let Some(log) = &mut outputs.log {
                        log.frame(crate::wall_us(), &frame);
                    }
                    finished = hand.on_frame(&frame, lockstep, &mut out);
                }
                Ok(None) => {}
                Err(LinkError::Down) => std::thread::sleep(Duration::from_millis(1)),
                Err(e) => return Err(e.into()),
            }
        }
        let now = Instant::now();
        if pacing == Pacing::Realtime && now >= next_period {
            finished = finished.or(hand.on_period(&mut out));
            next_period += PERIOD;
            if next_period < now {
                next_period = now + PERIOD;
            }
        }
        if now.duration_since(last_heartbeat) >= Duration::from_millis(100) {
            last_heartbeat = now;
            hand.heartbeat(&mut out);
        }
        for frame in out.drain(..) {
            match link.send(&frame) {
                Ok(()) | Err(LinkError::Down) => {}
                Err(e) => return Err(e.into()),
            }
            if let Some(log) = &mut outputs.log {
                log.frame(crate::wall_us(), &frame);
            }
        }
        if let Some(trace) = finished {
            finish(&trace, hand, outputs)?;
            traces.push(trace);
            if limits.episodes.is_some_and(|n| traces.len() >= n as usize) {
                return Ok(traces);
            }
        }
    }
}

fn finish(trace: &Trace, hand: &Hand, outputs: &mut Outputs) -> anyhow::Result<()> {
    if let Some(path) = &outputs.trace {
        myogrip_world::episode::trace_csv::write_file(path, trace)?;
    }
    if let Some(log) = &mut outputs.log {
        log.flush();
    }
    if outputs.json {
        let o = trace.outcome();
        println!(
            "{}",
            serde_json::json!({
                "episode_steps": trace.steps.len(),
                "lifted": o.lifted,
                "released": o.released,
                "success": o.success,
                "max_height_m": o.max_height_m,
                "target_frames": hand.received,
                "target_frames_dropped": hand.dropped,
            })
        );
    }
    Ok(())
}

/// Replays a candump log through the hand in lock-step, offline: every frame the hand did
/// not send itself is handed to it in order (what the hand sends is discarded). Returns
/// the episodes the log drove to the end.
pub fn replay(text: &str, hand: &mut Hand) -> anyhow::Result<Vec<Trace>> {
    let mut out = Vec::new();
    let mut traces = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let parsed = myogrip_can::candump::parse_line(line, n as u32 + 1)?;
        if sent_by_hand(parsed.frame.raw_id()) || parsed.frame.is_extended() {
            continue;
        }
        if let Some(trace) = hand.on_frame(&parsed.frame, true, &mut out) {
            traces.push(trace);
        }
        out.clear();
    }
    Ok(traces)
}
