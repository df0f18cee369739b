//! myogrip training: CMA-ES ([`cmaes`]), a training run ([`run`]: settings, the fitness
//! pool, checkpoints, outputs), the evaluation of a model ([`evaluate`]) and the paper's
//! reproduction ([`reproduce`]: Table 3, Fig. 4). Built on `myogrip-world`; the CLI is above.
//!
//! Within the crate: `cmaes` depends on nothing here; `evaluate` on nothing here; `run` on
//! `cmaes`; `reproduce` on `run` and `evaluate`.
#![forbid(unsafe_code)]
pub mod cmaes;
pub mod evaluate;
pub mod reproduce;
pub mod run;
