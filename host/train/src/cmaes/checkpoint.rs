//! The complete optimiser state, so that a resumed run continues bit for bit.
//!
//! A checkpoint is the state before the next [`Cma::ask`]: one taken between ask and
//! tell rewinds the random stream so that the resumed run asks the same population.
//! [`CmaCheckpoint::to_bytes`] is postcard (f64 as 8 little-endian bytes, so exact);
//! JSON would not round-trip every f64 without serde_json's `float_roundtrip`.
//! Size: the full variant stores C and B, 2·n² f64 (≈ 44 MB at n = 1666); the
//! separable one O(n).

use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::covariance::{Covariance, DiagonalCovariance, FullCovariance};
use super::{Cma, CmaConfig, CmaError, StrategyParams, Variant};

/// Bumped whenever the layout of [`CmaCheckpoint`] changes.
pub const CHECKPOINT_VERSION: u32 = 1;

/// A ChaCha8 stream position: seed, stream and 32-bit word offset (as two halves,
/// since not every serde format carries u128).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    pub word_pos_high: u64,
    pub word_pos_low: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CmaCheckpoint {
    pub version: u32,
    pub config: CmaConfig,
    pub mean: Vec<f64>,
    pub sigma: f64,
    pub p_sigma: Vec<f64>,
    pub p_c: Vec<f64>,
    /// C: n values (separable) or n² column-major (full).
    pub covariance: Vec<f64>,
    /// B, n² column-major (full only; empty for separable).
    pub eigenvectors: Vec<f64>,
    /// D, n values.
    pub axis_scales: Vec<f64>,
    pub generation: u64,
    pub evaluations: u64,
    pub last_eigen_generation: u64,
    pub best: Option<(Vec<f64>, f64)>,
    pub best_history: Vec<f64>,
    pub last_range: f64,
    pub failed: bool,
    pub rng: RngState,
}

impl CmaCheckpoint {
    pub fn to_bytes(&self) -> Result<Vec<u8>, CmaError> {
        postcard::to_stdvec(self).map_err(|e| CmaError::Checkpoint(e.to_string()))
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self, CmaError> {
        postcard::from_bytes(bytes).map_err(|e| CmaError::Checkpoint(e.to_string()))
    }
}

fn mat_to_vec(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| m.col_as_slice(j).iter().copied())
        .collect()
}

fn vec_to_mat(v: &[f64], n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| v[j * n + i])
}

fn bad(what: &str) -> CmaError {
    CmaError::Checkpoint(format!("{what} has the wrong length"))
}

impl Cma {
    pub fn to_checkpoint(&self) -> CmaCheckpoint {
        let word_pos = if self.population.is_some() {
            self.rng_word_pos_at_ask
        } else {
            self.rng.get_word_pos()
        };
        let (covariance, eigenvectors, axis_scales) = match &self.cov {
            Covariance::Full(full) => (mat_to_vec(&full.c), mat_to_vec(&full.b), full.d.clone()),
            Covariance::Diagonal(diag) => (diag.c.clone(), Vec::new(), diag.d.clone()),
        };
        CmaCheckpoint {
            version: CHECKPOINT_VERSION,
            config: self.config.clone(),
            mean: self.mean.clone(),
            sigma: self.sigma,
            p_sigma: self.p_sigma.clone(),
            p_c: self.p_c.clone(),
            covariance,
            eigenvectors,
            axis_scales,
            generation: self.generation,
            evaluations: self.evaluations,
            last_eigen_generation: self.last_eigen_generation,
            best: self.best.clone(),
            best_history: self.best_history.clone(),
            last_range: self.last_range,
            failed: self.failed,
            rng: RngState {
                seed: self.rng.get_seed(),
                stream: self.rng.get_stream(),
                word_pos_high: (word_pos >> 64) as u64,
                word_pos_low: word_pos as u64,
            },
        }
    }

    pub fn from_checkpoint(cp: CmaCheckpoint) -> Result<Self, CmaError> {
        if cp.version != CHECKPOINT_VERSION {
            return Err(CmaError::Checkpoint(format!(
                "version {} (this build reads {CHECKPOINT_VERSION})",
                cp.version
            )));
        }
        // Validates the configuration the same way a fresh run does.
        let fresh = Cma::new(&cp.mean, cp.config.clone())?;
        let n = cp.mean.len();
        for (what, len) in [
            ("p_sigma", cp.p_sigma.len()),
            ("p_c", cp.p_c.len()),
            ("axis_scales", cp.axis_scales.len()),
        ] {
            if len != n {
                return Err(bad(what));
            }
        }
        if let Some((x, _)) = &cp.best
            && x.len() != n
        {
            return Err(bad("best"));
        }
        let cov = match cp.config.variant {
            Variant::Full => {
                if cp.covariance.len() != n * n {
                    return Err(bad("covariance"));
                }
                if cp.eigenvectors.len() != n * n {
                    return Err(bad("eigenvectors"));
                }
                Covariance::Full(FullCovariance {
                    c: vec_to_mat(&cp.covariance, n),
                    b: vec_to_mat(&cp.eigenvectors, n),
                    d: cp.axis_scales,
                })
            }
            Variant::Separable => {
                if cp.covariance.len() != n {
                    return Err(bad("covariance"));
                }
                Covariance::Diagonal(DiagonalCovariance {
                    c: cp.covariance,
                    d: cp.axis_scales,
                })
            }
        };
        let mut rng = ChaCha8Rng::from_seed(cp.rng.seed);
        rng.set_stream(cp.rng.stream);
        rng.set_word_pos(
            (u128::from(cp.rng.word_pos_high) << 64) | u128::from(cp.rng.word_pos_low),
        );
        let params: StrategyParams = fresh.params;
        Ok(Cma {
            config: cp.config,
            params,
            mean: cp.mean,
            sigma: cp.sigma,
            p_sigma: cp.p_sigma,
            p_c: cp.p_c,
            cov,
            generation: cp.generation,
            evaluations: cp.evaluations,
            last_eigen_generation: cp.last_eigen_generation,
            best: cp.best,
            best_history: cp.best_history,
            last_range: cp.last_range,
            failed: cp.failed,
            rng_word_pos_at_ask: rng.get_word_pos(),
            rng,
            population: None,
        })
    }
}
