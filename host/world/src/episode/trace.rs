//! The record of an episode, step by step: what [`run`](super::run) writes, the success
//! rule judges and [`trace_csv`](super::trace_csv) stores.
use myogrip_shared::joints::JOINT_COUNT;

use crate::emg_data::Motion;
use crate::world::Sensors;

/// One step as it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// 1-based.
    pub step: u32,
    pub motion: Motion,
    /// The base height commanded (m above the start pose).
    pub base_height_m: f32,
    /// The joint targets sent, centidegrees (what JointTargets frames carry).
    pub targets_centideg: [i16; JOINT_COUNT],
    /// The sensors after the step.
    pub sensors: Sensors,
    /// This step's fitness term.
    pub fitness: f64,
}

/// The record of an episode: the sensors before step 1, then every step.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub initial: Sensors,
    pub steps: Vec<StepRecord>,
}
