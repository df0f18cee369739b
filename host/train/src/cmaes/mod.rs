//! CMA-ES (minimisation) with an ask/tell interface, Hansen's default parameters, lazy
//! eigendecomposition, a separable variant and bit-exact checkpoints.
//!
//! One generation: [`Cma::ask`] samples λ candidates x_k = m + σ·B·D·z_k with z_k drawn
//! from a seeded ChaCha8 stream in a fixed order (individual, then coordinate); the
//! caller evaluates them (in parallel with [`ParallelEvaluator`] if it likes, results in
//! population order) and passes the fitness values to [`Cma::tell`], which updates m,
//! the paths, C and σ as in Hansen's tutorial (2016). All sums run in a fixed order on
//! one thread, so a seed fixes every bit of the run whatever the evaluation threads.

mod checkpoint;
mod covariance;
mod parallel;
mod params;
mod stop;

use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

pub use checkpoint::{CHECKPOINT_VERSION, CmaCheckpoint, RngState};
pub use parallel::{ParallelEvaluator, evaluate_parallel};
pub use params::{StrategyParams, default_lambda};
pub use stop::{StopCriteria, StopReason};

use covariance::{Covariance, CovarianceUpdate};

/// Which covariance model to adapt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Variant {
    /// Full n × n covariance, O(n²) per sample plus an O(n³) eigendecomposition every
    /// [`StrategyParams::eigen_gap`] generations.
    Full,
    /// sep-CMA-ES: diagonal covariance, O(n) per sample, learning rates × (n + 2)/3.
    Separable,
}

/// Everything that, with the initial mean, determines a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CmaConfig {
    pub variant: Variant,
    /// λ; `None` for Hansen's default 4 + ⌊3 ln n⌋.
    pub lambda: Option<usize>,
    pub sigma0: f64,
    pub seed: u64,
    /// Negative weights for the worst λ − μ (active CMA, Table 1's default).
    pub active: bool,
    /// Generations between eigendecompositions; `None` for the tutorial's lazy gap.
    pub eigen_gap: Option<u64>,
    pub stop: StopCriteria,
}

impl CmaConfig {
    /// Full active CMA with default λ and stop criteria.
    pub fn new(sigma0: f64, seed: u64) -> Self {
        Self {
            variant: Variant::Full,
            lambda: None,
            sigma0,
            seed,
            active: true,
            eigen_gap: None,
            stop: StopCriteria::default(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CmaError {
    #[error("CMA-ES needs at least one dimension")]
    NoDimensions,
    #[error("population size λ = {0} is too small (need λ ≥ 2)")]
    PopulationTooSmall(usize),
    #[error("initial step size σ0 = {0} must be positive and finite")]
    BadSigma(f64),
    #[error("initial mean has a non-finite coordinate at index {0}")]
    BadMean(usize),
    #[error("tell() got {got} fitness values for a population of {expected}")]
    FitnessCount { expected: usize, got: usize },
    #[error("tell() called without a population from ask()")]
    TellWithoutAsk,
    #[error("the covariance matrix is no longer positive definite")]
    NotPositiveDefinite,
    #[error("the eigendecomposition of the covariance matrix did not converge")]
    EigendecompositionFailed,
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("thread pool: {0}")]
    ThreadPool(String),
}

/// The population of one generation, kept between ask and tell.
struct Population {
    /// n × λ standard normal samples.
    z: Mat<f64>,
    /// n × λ, y_k = B·D·z_k.
    y: Mat<f64>,
    x: Vec<Vec<f64>>,
}

pub struct Cma {
    config: CmaConfig,
    params: StrategyParams,
    mean: Vec<f64>,
    sigma: f64,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    cov: Covariance,
    generation: u64,
    evaluations: u64,
    last_eigen_generation: u64,
    best: Option<(Vec<f64>, f64)>,
    /// Best fitness of each generation, newest last, as long as tol_fun looks back.
    best_history: Vec<f64>,
    /// max − min of the last generation's fitness values.
    last_range: f64,
    failed: bool,
    rng: ChaCha8Rng,
    /// The stream position before the pending population was drawn, so that a
    /// checkpoint taken between ask and tell resumes with the same population.
    rng_word_pos_at_ask: u128,
    population: Option<Population>,
}

impl Cma {
    pub fn new(mean0: &[f64], config: CmaConfig) -> Result<Self, CmaError> {
        let dim = mean0.len();
        if dim == 0 {
            return Err(CmaError::NoDimensions);
        }
        if let Some(i) = mean0.iter().position(|v| !v.is_finite()) {
            return Err(CmaError::BadMean(i));
        }
        if !(config.sigma0 > 0.0 && config.sigma0.is_finite()) {
            return Err(CmaError::BadSigma(config.sigma0));
        }
        let lambda = config.lambda.unwrap_or_else(|| default_lambda(dim));
        if lambda < 2 {
            return Err(CmaError::PopulationTooSmall(lambda));
        }
        let params =
            StrategyParams::new(dim, lambda, config.variant, config.active, config.eigen_gap);
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        Ok(Self {
            sigma: config.sigma0,
            cov: Covariance::identity(dim, config.variant == Variant::Full),
            config,
            params,
            mean: mean0.to_vec(),
            p_sigma: vec![0.0; dim],
            p_c: vec![0.0; dim],
            generation: 0,
            evaluations: 0,
            last_eigen_generation: 0,
            best: None,
            best_history: Vec::new(),
            last_range: f64::INFINITY,
            failed: false,
            rng_word_pos_at_ask: rng.get_word_pos(),
            rng,
            population: None,
        })
    }

    /// The λ candidates of this generation. Calling it again before [`Cma::tell`]
    /// returns the same candidates.
    pub fn ask(&mut self) -> &[Vec<f64>] {
        let population = match self.population.take() {
            Some(population) => population,
            None => self.sample(),
        };
        &self.population.insert(population).x
    }

    fn sample(&mut self) -> Population {
        let (n, lambda) = (self.params.dim, self.params.lambda);
        self.rng_word_pos_at_ask = self.rng.get_word_pos();
        let mut z = Mat::<f64>::zeros(n, lambda);
        for k in 0..lambda {
            for v in z.col_as_slice_mut(k) {
                *v = StandardNormal.sample(&mut self.rng);
            }
        }
        let y = self.cov.transform(&z);
        let x = (0..lambda)
            .map(|k| {
                let yk = y.col_as_slice(k);
                self.mean
                    .iter()
                    .zip(yk)
                    .map(|(m, yi)| m + self.sigma * yi)
                    .collect()
            })
            .collect();
        Population { z, y, x }
    }

    /// Updates the distribution from the fitness of the asked population (lower is
    /// better; NaN ranks last). On a numerical failure the state stays as it was after
    /// the mean and σ update and [`Cma::stop`] reports [`StopReason::NumericalFailure`].
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaError> {
        let lambda = self.params.lambda;
        if fitness.len() != lambda {
            return Err(CmaError::FitnessCount {
                expected: lambda,
                got: fitness.len(),
            });
        }
        let population = self.population.take().ok_or(CmaError::TellWithoutAsk)?;
        let result = self.update(&population, fitness);
        if result.is_err() {
            self.failed = true;
        }
        result
    }

    fn update(&mut self, pop: &Population, fitness: &[f64]) -> Result<(), CmaError> {
        let p = &self.params;
        let n = p.dim;
        let rank_key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
        let mut order: Vec<usize> = (0..p.lambda).collect();
        order.sort_by(|&a, &b| {
            rank_key(fitness[a])
                .total_cmp(&rank_key(fitness[b]))
                .then(a.cmp(&b))
        });

        self.evaluations += p.lambda as u64;
        let best_k = order[0];
        let best_f = rank_key(fitness[best_k]);
        if self.best.as_ref().is_none_or(|(_, f)| best_f < *f) {
            self.best = Some((pop.x[best_k].clone(), best_f));
        }
        self.last_range = rank_key(fitness[order[p.lambda - 1]]) - best_f;
        self.best_history.push(best_f);
        let keep = 10 + (30 * n).div_ceil(p.lambda);
        if self.best_history.len() > keep {
            self.best_history.remove(0);
        }

        // Weighted means of the μ best steps, summed best first.
        let mut y_w = vec![0.0; n];
        let mut z_w = vec![0.0; n];
        for (&k, &w) in order.iter().zip(&p.weights).take(p.mu) {
            let (yk, zk) = (pop.y.col_as_slice(k), pop.z.col_as_slice(k));
            for i in 0..n {
                y_w[i] += w * yk[i];
                z_w[i] += w * zk[i];
            }
        }
        for (m, y) in self.mean.iter_mut().zip(&y_w) {
            *m += self.sigma * y;
        }

        let whitened = self.cov.whiten_from_z(&z_w);
        let c_s = p.c_sigma;
        let ps_gain = (c_s * (2.0 - c_s) * p.mu_eff).sqrt();
        for (ps, w) in self.p_sigma.iter_mut().zip(&whitened) {
            *ps = (1.0 - c_s) * *ps + ps_gain * w;
        }
        let ps_norm = norm(&self.p_sigma);
        // The path's length corrected for its initialisation at zero; generation + 1
        // updates have gone into it.
        let ps_bias = (1.0 - (1.0 - c_s).powf(2.0 * (self.generation as f64 + 1.0))).sqrt();
        let h_sigma = ps_norm / ps_bias < (1.4 + 2.0 / (n as f64 + 1.0)) * p.chi_n;

        let c_c = p.c_c;
        let pc_gain = if h_sigma {
            (c_c * (2.0 - c_c) * p.mu_eff).sqrt()
        } else {
            0.0
        };
        for (pc, y) in self.p_c.iter_mut().zip(&y_w) {
            *pc = (1.0 - c_c) * *pc + pc_gain * y;
        }

        // w°: negative weights rescaled by n / ‖C^{-1/2} y‖² = n / ‖z‖².
        let rank_mu: Vec<(usize, f64)> = order
            .iter()
            .zip(&p.weights)
            .filter(|&(_, &w)| w != 0.0)
            .map(|(&k, &w)| {
                let w0 = if w >= 0.0 {
                    w
                } else {
                    w * n as f64 / norm_sq(pop.z.col_as_slice(k))
                };
                (k, p.c_mu * w0)
            })
            .collect();
        let stall = if h_sigma { 0.0 } else { c_c * (2.0 - c_c) };
        let decay = 1.0 + p.c_1 * stall - p.c_1 - p.c_mu * p.weight_sum();
        self.cov.update(&CovarianceUpdate {
            decay,
            c_1: p.c_1,
            p_c: &self.p_c,
            rank_mu: &rank_mu,
            y: &pop.y,
        });

        self.sigma *= ((c_s / p.d_sigma) * (ps_norm / p.chi_n - 1.0)).exp();
        self.generation += 1;
        if self.generation - self.last_eigen_generation >= p.eigen_gap {
            self.cov.decompose()?;
            self.last_eigen_generation = self.generation;
        }
        Ok(())
    }

    /// Why to stop now, if at all (checked in a fixed order).
    pub fn stop(&self) -> Option<StopReason> {
        let s = &self.config.stop;
        if self.failed {
            return Some(StopReason::NumericalFailure);
        }
        if let (Some(target), Some((_, best))) = (s.target_fitness, &self.best)
            && *best <= target
        {
            return Some(StopReason::TargetFitness);
        }
        if s.max_evaluations.is_some_and(|max| self.evaluations >= max) {
            return Some(StopReason::MaxEvaluations);
        }
        if let Some(tol) = s.tol_fun {
            let keep = 10 + (30 * self.params.dim).div_ceil(self.params.lambda);
            if self.best_history.len() >= keep {
                let max = self.best_history.iter().copied().fold(f64::MIN, f64::max);
                let min = self.best_history.iter().copied().fold(f64::MAX, f64::min);
                if max - min < tol && self.last_range < tol {
                    return Some(StopReason::TolFun);
                }
            }
        }
        if let Some(tol) = s.tol_x
            && self.generation > 0
            && (0..self.params.dim)
                .all(|i| self.sigma * self.p_c[i].abs().max(self.cov.diagonal(i).sqrt()) < tol)
        {
            return Some(StopReason::TolX);
        }
        if s.max_condition
            .is_some_and(|max| self.cov.condition() > max)
        {
            return Some(StopReason::Condition);
        }
        None
    }

    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Completed generations (tells).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The best candidate told so far and its fitness.
    pub fn best(&self) -> Option<(&[f64], f64)> {
        self.best.as_ref().map(|(x, f)| (x.as_slice(), *f))
    }

    pub fn params(&self) -> &StrategyParams {
        &self.params
    }

    pub fn config(&self) -> &CmaConfig {
        &self.config
    }

    /// Condition number of C at the last eigendecomposition.
    pub fn condition(&self) -> f64 {
        self.cov.condition()
    }

    /// Generations whose tell ended with an eigendecomposition are multiples of
    /// this, counted from the last one; exposed for overhead accounting.
    pub fn last_eigen_generation(&self) -> u64 {
        self.last_eigen_generation
    }
}

fn norm_sq(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

fn norm(v: &[f64]) -> f64 {
    norm_sq(v).sqrt()
}
