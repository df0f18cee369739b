//! The evaluation of docs/method.md §6.12: a model's closed-loop pickup of each object, on the
//! held-out dataset's sequence 2, at one or more object positions, judged by the success rule.
//!
//! Per object the result reports how many positions were tried and succeeded; `success`
//! is "any position succeeded" (paper Table 4: an object counts as grasped if any of its
//! positions succeeds), and `lifted`, `released`, `max_height_m` describe the first
//! successful position, or, when none succeeded, the one that raised the object highest.
use anyhow::{Context, anyhow};

use rayon::prelude::*;
use serde::Serialize;

use myogrip_shared::network::NetworkQ;
use myogrip_world::agent::QuantizedAgent;
use myogrip_world::emg_data::EmgInputs;
use myogrip_world::episode::{Controller, Outcome, Trace, run_episode};
use myogrip_world::grasp::{GraspReport, HoldRecorder, classify_hold};
use myogrip_world::physics::objects::ObjectSpec;
use myogrip_world::physics::poses::{PoseRecorder, Poses};
use myogrip_world::physics::{HandWorld, WorldConfig};
use myogrip_world::schedule::Env;

/// One object's result (the `--json` schema of `myogrip eval`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectResult {
    pub name: String,
    pub lifted: bool,
    pub released: bool,
    pub success: bool,
    pub max_height_m: f32,
    pub positions_tried: u32,
    pub positions_succeeded: u32,
    /// Positions where the object stayed off the floor through the hold (lifted).
    pub positions_lifted: u32,
    /// Positions succeeded by the paper's release rule (no open-hand bound; Table 3).
    pub positions_succeeded_paper_rule: u32,
}

/// One episode: the object, its position and what happened.
#[derive(Clone, Debug)]
pub struct Pickup {
    pub object: String,
    pub position: u32,
    pub outcome: Outcome,
    pub trace: Trace,
    /// The hold's grasp in the three taxonomies (docs/taxonomy.md), when asked for.
    pub grasp: Option<GraspReport>,
}

/// What the summaries read of a flown episode: a [`Pickup`], or its verdict as it came back
/// from the rank that flew it.
pub trait Judged {
    fn object(&self) -> &str;
    fn position(&self) -> u32;
    fn outcome(&self) -> &Outcome;
    fn grasp(&self) -> Option<&GraspReport>;
}

impl Judged for Pickup {
    fn object(&self) -> &str {
        &self.object
    }
    fn position(&self) -> u32 {
        self.position
    }
    fn outcome(&self) -> &Outcome {
        &self.outcome
    }
    fn grasp(&self) -> Option<&GraspReport> {
        self.grasp.as_ref()
    }
}

/// What an evaluation flies: it makes a fresh controller for each episode (each worker
/// thread its own).
pub trait MakeController: Sync {
    type Controller<'a>: Controller
    where
        Self: 'a;

    fn controller(&self) -> anyhow::Result<Self::Controller<'_>>;
}

/// A trained agent flies its fixed-point network.
impl MakeController for QuantizedAgent {
    type Controller<'a> = NetworkQ<'a>;

    fn controller(&self) -> anyhow::Result<NetworkQ<'_>> {
        self.network()
            .map_err(|e| anyhow!("the model's network: {e:?}"))
    }
}

/// What an evaluation records of each episode beyond its trace.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recording {
    /// The hold window's contacts, classified ([`Pickup::grasp`]).
    pub grasp: bool,
    /// Every body's pose after every step, for a replay.
    pub poses: bool,
}

/// One pickup episode of `controller` at `position` of `object`, recorded.
pub fn pickup<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    object: &ObjectSpec,
    position: u32,
) -> anyhow::Result<Pickup> {
    Ok(recorded_pickup(controller, emg, cfg, object, position, Recording::default())?.0)
}

/// [`pickup`] that also records the hold window's contacts and classifies its grasp.
pub fn grasp_pickup<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    object: &ObjectSpec,
    position: u32,
) -> anyhow::Result<Pickup> {
    let what = Recording {
        grasp: true,
        poses: false,
    };
    Ok(recorded_pickup(controller, emg, cfg, object, position, what)?.0)
}

/// [`pickup`] with what `what` asks for: the grasp in [`Pickup::grasp`], the poses
/// returned beside it. The recorders wrap the world and change no step: the episode is
/// the same, bit for bit.
pub fn recorded_pickup<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    object: &ObjectSpec,
    position: u32,
    what: Recording,
) -> anyhow::Result<(Pickup, Option<Poses>)> {
    let mut world = HandWorld::new(cfg, Some(object), position);
    let mut flown = controller.controller()?;
    let (episode, hold, poses) = match (what.grasp, what.poses) {
        (false, false) => (
            run_episode(&mut world, &mut flown, emg, Env::Two, true)?,
            None,
            None,
        ),
        (true, false) => {
            let mut recorder = HoldRecorder::new(&mut world);
            let episode = run_episode(&mut recorder, &mut flown, emg, Env::Two, true)?;
            (episode, Some(recorder.into_record()), None)
        }
        (false, true) => {
            let mut recorder = PoseRecorder::new(&mut world, Some(object));
            let episode = run_episode(&mut recorder, &mut flown, emg, Env::Two, true)?;
            (episode, None, Some(recorder.into_poses()))
        }
        (true, true) => {
            let mut hold = HoldRecorder::new(&mut world);
            let mut recorder = PoseRecorder::new(&mut hold, Some(object));
            let episode = run_episode(&mut recorder, &mut flown, emg, Env::Two, true)?;
            let poses = recorder.into_poses();
            (episode, Some(hold.into_record()), Some(poses))
        }
    };
    let grasp = hold
        .map(|record| {
            classify_hold(&record, object)
                .with_context(|| format!("{} at position {position}", object.name))
        })
        .transpose()?;
    let trace = episode
        .trace
        .context("internal: a recorded episode has a trace")?;
    let pickup = Pickup {
        object: object.name.clone(),
        position,
        outcome: trace.outcome(),
        trace,
        grasp,
    };
    Ok((pickup, poses))
}

/// Every object at positions `0..positions`, in parallel; episodes in (object, position)
/// order.
pub fn pickups<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    objects: &[&ObjectSpec],
    positions: u32,
) -> anyhow::Result<Vec<Pickup>> {
    let what = Recording::default();
    let episodes = recorded_pickups(controller, emg, cfg, objects, positions, what)?;
    Ok(episodes.into_iter().map(|(p, _)| p).collect())
}

/// [`pickups`] with each episode's grasp ([`grasp_pickup`]).
pub fn grasp_pickups<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    objects: &[&ObjectSpec],
    positions: u32,
) -> anyhow::Result<Vec<Pickup>> {
    let what = Recording {
        grasp: true,
        poses: false,
    };
    let episodes = recorded_pickups(controller, emg, cfg, objects, positions, what)?;
    Ok(episodes.into_iter().map(|(p, _)| p).collect())
}

/// [`pickups`] recording what `what` asks for ([`recorded_pickup`]).
pub fn recorded_pickups<M: MakeController>(
    controller: &M,
    emg: &EmgInputs,
    cfg: &WorldConfig,
    objects: &[&ObjectSpec],
    positions: u32,
    what: Recording,
) -> anyhow::Result<Vec<(Pickup, Option<Poses>)>> {
    let jobs: Vec<(&ObjectSpec, u32)> = objects
        .iter()
        .flat_map(|o| (0..positions).map(move |p| (*o, p)))
        .collect();
    jobs.par_iter()
        .map(|(o, p)| recorded_pickup(controller, emg, cfg, o, *p, what))
        .collect()
}

/// Summarises the episodes of each object (in first-seen order).
pub fn summarise<E: Judged>(episodes: &[E]) -> Vec<ObjectResult> {
    let mut names: Vec<&str> = Vec::new();
    for e in episodes {
        if !names.contains(&e.object()) {
            names.push(e.object());
        }
    }
    names
        .into_iter()
        .map(|name| {
            let mine: Vec<&E> = episodes.iter().filter(|e| e.object() == name).collect();
            let count = |rule: fn(&Outcome) -> bool| {
                mine.iter().filter(|e| rule(e.outcome())).count() as u32
            };
            let succeeded = count(|o| o.success);
            let shown = mine
                .iter()
                .find(|e| e.outcome().success)
                .or_else(|| {
                    mine.iter().max_by(|a, b| {
                        a.outcome()
                            .max_height_m
                            .total_cmp(&b.outcome().max_height_m)
                    })
                })
                .expect("every name comes from an episode")
                .outcome();
            ObjectResult {
                name: name.to_string(),
                lifted: shown.lifted,
                released: shown.released,
                success: succeeded > 0,
                max_height_m: shown.max_height_m,
                positions_tried: mine.len() as u32,
                positions_succeeded: succeeded,
                positions_lifted: count(|o| o.lifted),
                positions_succeeded_paper_rule: count(|o| o.success_paper_rule),
            }
        })
        .collect()
}
