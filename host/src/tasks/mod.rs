//! The paper's tasks (docs/method.md §4.4, §6.6, §6.9, §6.12): fitness terms, the base trajectory,
//! the episode runner over any [`World`](crate::episode::world::World), an individual's fitness,
//! and the success rule.
//!
//! - **Environment 1** (open/close learning): no object, EMG sequence 1, the base held at
//!   the start pose ([`trajectory::ENV1_BASE_HEIGHT_M`]), per step f1 (Eq. 10).
//! - **Environment 2** (pickup, Cuboid0 and Sphere2 in training): EMG sequence 2, the base
//!   trajectory of docs/method.md §6.6 ([`trajectory::base_height_m`]), per step
//!   f2 = f2-1 + f2-2 (Eq. 11–13, docs/method.md §6.9).
//! - **Fitness** of an individual per generation: Σ over the steps of the environment-1
//!   episode of f1 + Σ over training objects Σ over the steps of its environment-2 episode
//!   of f2 ([`individual_fitness`]).
//! - **Train what you ship**: an individual is CMA-ES's f64 vector, quantised by `shared`
//!   into a model file's i16 weights ([`Controller`]) and run by `shared`'s fixed-point
//!   `NetworkQ`; its outputs become joint targets through `shared`'s Eq. 19 in i16
//!   centidegrees, exactly what the CAN JointTargets frames carry.
//! - **Order within a step**: EMG features of step `t` and touch `c(t − 1)` in, network
//!   step, targets, `world.step`, fitness on the sensors after the step ([`run_episode`]).
pub mod controller;
pub mod episode;
pub mod fitness;
pub mod success;
pub mod trace_csv;
pub mod trajectory;

pub use controller::{Controller, weights_f32};
pub use episode::{
    Episode, Fitness, ResetWorld, StepRecord, TaskError, Trace, individual_fitness, run_episode,
};
pub use success::{Outcome, judge};
pub use trajectory::base_height_m;

/// The two environments of paper §2.4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Env {
    /// Open/close learning, no object.
    One,
    /// Pickup of one object.
    Two,
}
