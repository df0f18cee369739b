//! One SIL episode on the in-process bus (no CAN needed): the hand and the firmware core in
//! two threads, lock-step — the closed loop of the VM's SIL tests, bit for bit, for
//! in-process tests (`tests/closed_loop.rs`) and measurements
//! (`examples/lossy_pickups.rs`).
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use myogrip_can::link::{CanLink, MemoryBus};
use myogrip_world::emg_data::{Dataset, EmgRecording};
use myogrip_world::episode::Trace;

use crate::controller::{self, ControllerOptions, Injections};
use crate::hand::{self, Hand, HandOptions, Outputs, Pacing, RunLimits};

/// From starting the hand's thread to its boot heartbeat (it builds its rapier world
/// first).
const HAND_READY_WAIT: Duration = Duration::from_secs(30);

/// Flies `image` (a model file) trained on `trained_on` of `recording` through one
/// episode of `hand` (object, steps, frame loss…), giving up after `wall`; returns the
/// hand's trace.
pub fn episode(
    image: &[u8],
    recording: &EmgRecording,
    trained_on: Dataset,
    hand: HandOptions,
    wall: Duration,
) -> Result<Trace> {
    let bus = MemoryBus::new();
    let mut hand_link = bus.node();
    let ctrl_link = bus.node();
    // Listens for the hand's first frame (its boot heartbeat), the readiness handshake.
    let mut probe = bus.node();
    let steps = hand.steps;
    let mut hand = Hand::new(hand)?;
    let hand_thread = std::thread::spawn(move || {
        let limits = RunLimits {
            episodes: Some(1),
            wall: Some(wall),
        };
        let mut outputs = Outputs {
            trace: None,
            log: None,
            json: false,
        };
        hand::run(
            &mut hand_link,
            &mut hand,
            Pacing::Lockstep,
            &limits,
            &mut outputs,
        )
    });
    // The controller boots only after the hand's boot heartbeat is on the bus, so the
    // controller's queue always begins with it, as on vcan0 where the hand starts first.
    let ready = probe
        .recv(HAND_READY_WAIT)
        .map_err(|e| anyhow!("the in-memory bus failed: {e:?}"))?;
    ready.context("the hand sent no boot heartbeat")?;
    drop(probe);
    let opts = ControllerOptions {
        recording: recording.clone(),
        trained_on,
        lockstep: true,
        lockstep_timeout: Duration::from_secs(2),
        model: Some(image.to_vec()),
        store: None,
        injections: Injections::default(),
        episode_ticks: u64::from(steps),
        exit_after_episode: Some(3),
        max_wall: Some(wall),
        log: None,
        events: None,
    };
    let ctrl_thread = std::thread::spawn(move || controller::run(ctrl_link, opts));
    // The controller first: when it stops early (a refused model: unsigned, another key,
    // an old format) its error is the answer, while the hand would wait out `wall` for
    // frames that never come (its thread is left to do so).
    ctrl_thread
        .join()
        .map_err(|_| anyhow!("the controller thread panicked"))?
        .context("the controller stopped")?;
    let traces = hand_thread
        .join()
        .map_err(|_| anyhow!("the hand thread panicked"))??;
    traces
        .into_iter()
        .next()
        .context("the hand finished no episode")
}
