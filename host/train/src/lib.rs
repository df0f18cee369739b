//! myogrip training: CMA-ES ([`cmaes`]), a training run ([`run`]: settings, the fitness
//! pool, checkpoints, outputs), the evaluation of a controller ([`evaluate`]), the paper's
//! conventional method ([`conventional`]) and the paper's reproduction ([`reproduce`]:
//! Tables 3 and 4, Fig. 4). Built on `myogrip-world`; the CLI is above.
//!
//! Within the crate: `cmaes` depends on nothing here; `evaluate` on nothing here;
//! `conventional` on `evaluate`; `run` on `cmaes`; `reproduce` on `run`, `evaluate` and
//! `conventional`.
#![forbid(unsafe_code)]
pub mod cluster;
pub mod cmaes;
pub mod conventional;
pub mod evaluate;
pub mod reproduce;
pub mod run;
