//! When a run should stop (Hansen's tutorial, appendix B.3, and pycma's defaults).

use serde::{Deserialize, Serialize};

/// Termination thresholds; `None` switches a criterion off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopCriteria {
    /// Stop when the best fitness reaches this value (minimisation).
    pub target_fitness: Option<f64>,
    /// Stop after this many evaluations.
    pub max_evaluations: Option<u64>,
    /// Stop when the best fitness of the last 10 + ⌈30 n / λ⌉ generations and all
    /// fitness values of the current one lie within this range.
    pub tol_fun: Option<f64>,
    /// Stop when σ·max(|pc_i|, √C_ii) is below this for every coordinate.
    pub tol_x: Option<f64>,
    /// Stop when the condition number of C exceeds this.
    pub max_condition: Option<f64>,
}

impl Default for StopCriteria {
    fn default() -> Self {
        Self {
            target_fitness: None,
            max_evaluations: None,
            tol_fun: Some(1e-11),
            tol_x: Some(1e-11),
            max_condition: Some(1e14),
        }
    }
}

/// Why [`super::Cma::stop`] says to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    TargetFitness,
    MaxEvaluations,
    TolFun,
    TolX,
    Condition,
    /// C lost positive definiteness or the eigendecomposition failed; the state is
    /// the last good one.
    NumericalFailure,
}
