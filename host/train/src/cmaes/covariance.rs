//! The covariance matrix C = B D² Bᵀ: full (lazy eigendecomposition) or diagonal.
//!
//! Every product runs sequentially (`Par::Seq`) so that the bits depend only on the
//! inputs, never on a thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

use super::CmaError;

pub(crate) enum Covariance {
    Full(FullCovariance),
    Diagonal(DiagonalCovariance),
}

pub(crate) struct FullCovariance {
    /// n × n; only the lower triangle is read.
    pub(crate) c: Mat<f64>,
    /// Eigenvectors of C at the last decomposition, one per column.
    pub(crate) b: Mat<f64>,
    /// Square roots of the eigenvalues, matching the columns of `b`.
    pub(crate) d: Vec<f64>,
}

pub(crate) struct DiagonalCovariance {
    pub(crate) c: Vec<f64>,
    pub(crate) d: Vec<f64>,
}

/// One generation's update of C, applied as
/// C ← decay·C + c1·pc·pcᵀ + Σ_k rank_mu[k]·y_k·y_kᵀ.
pub(crate) struct CovarianceUpdate<'a> {
    pub decay: f64,
    pub c_1: f64,
    pub p_c: &'a [f64],
    /// (column of `y`, cμ·w°) pairs in rank order; zero weights are left out.
    pub rank_mu: &'a [(usize, f64)],
    pub y: &'a Mat<f64>,
}

impl Covariance {
    pub(crate) fn identity(dim: usize, full: bool) -> Self {
        if full {
            Self::Full(FullCovariance {
                c: Mat::identity(dim, dim),
                b: Mat::identity(dim, dim),
                d: vec![1.0; dim],
            })
        } else {
            Self::Diagonal(DiagonalCovariance {
                c: vec![1.0; dim],
                d: vec![1.0; dim],
            })
        }
    }

    /// Y = B D Z (columns are individuals).
    pub(crate) fn transform(&self, z: &Mat<f64>) -> Mat<f64> {
        match self {
            Self::Full(full) => {
                let dz = Mat::from_fn(z.nrows(), z.ncols(), |i, k| full.d[i] * z[(i, k)]);
                let mut y = Mat::zeros(z.nrows(), z.ncols());
                matmul(&mut y, Accum::Replace, &full.b, &dz, 1.0, Par::Seq);
                y
            }
            Self::Diagonal(diag) => {
                Mat::from_fn(z.nrows(), z.ncols(), |i, k| diag.d[i] * z[(i, k)])
            }
        }
    }

    /// C^{-1/2}·⟨y⟩_w = B·⟨z⟩_w, since ⟨y⟩_w = B D ⟨z⟩_w for the B, D that sampled it.
    pub(crate) fn whiten_from_z(&self, z_mean: &[f64]) -> Vec<f64> {
        match self {
            Self::Full(full) => {
                let n = z_mean.len();
                let mut out = vec![0.0; n];
                for (j, &zj) in z_mean.iter().enumerate() {
                    let col = full.b.col_as_slice(j);
                    for (o, &bij) in out.iter_mut().zip(col) {
                        *o += bij * zj;
                    }
                }
                out
            }
            Self::Diagonal(_) => z_mean.to_vec(),
        }
    }

    pub(crate) fn update(&mut self, u: &CovarianceUpdate<'_>) {
        match self {
            Self::Full(full) => full.update(u),
            Self::Diagonal(diag) => diag.update(u),
        }
    }

    /// Recomputes D (and B). The diagonal variant does it every generation.
    pub(crate) fn decompose(&mut self) -> Result<(), CmaError> {
        match self {
            Self::Full(full) => full.decompose(),
            Self::Diagonal(diag) => {
                if diag.c.iter().any(|&c| !(c > 0.0 && c.is_finite())) {
                    return Err(CmaError::NotPositiveDefinite);
                }
                for (d, &c) in diag.d.iter_mut().zip(&diag.c) {
                    *d = c.sqrt();
                }
                Ok(())
            }
        }
    }

    /// C_ii.
    pub(crate) fn diagonal(&self, i: usize) -> f64 {
        match self {
            Self::Full(full) => full.c[(i, i)],
            Self::Diagonal(diag) => diag.c[i],
        }
    }

    /// The axis scales D at the last decomposition.
    pub(crate) fn axis_scales(&self) -> &[f64] {
        match self {
            Self::Full(full) => &full.d,
            Self::Diagonal(diag) => &diag.d,
        }
    }

    /// Condition number of C at the last decomposition, max(D)² / min(D)².
    pub(crate) fn condition(&self) -> f64 {
        let d = self.axis_scales();
        let max = d.iter().copied().fold(0.0, f64::max);
        let min = d.iter().copied().fold(f64::INFINITY, f64::min);
        (max / min).powi(2)
    }
}

impl FullCovariance {
    fn update(&mut self, u: &CovarianceUpdate<'_>) {
        let n = self.c.nrows();
        for j in 0..n {
            for c in self.c.col_as_slice_mut(j) {
                *c *= u.decay;
            }
        }
        // All rank-one terms as one product: C += L·Rᵀ with L = [c1·pc, cμw°_k·y_k],
        // R = [pc, y_k]. The decomposition reads only the lower triangle.
        let terms = u.rank_mu.len() + 1;
        let mut left = Mat::zeros(n, terms);
        let mut right = Mat::zeros(n, terms);
        for i in 0..n {
            left[(i, 0)] = u.c_1 * u.p_c[i];
            right[(i, 0)] = u.p_c[i];
        }
        for (t, &(k, weight)) in u.rank_mu.iter().enumerate() {
            let y = u.y.col_as_slice(k);
            for i in 0..n {
                left[(i, t + 1)] = weight * y[i];
                right[(i, t + 1)] = y[i];
            }
        }
        matmul(
            &mut self.c,
            Accum::Add,
            &left,
            right.transpose(),
            1.0,
            Par::Seq,
        );
    }

    fn decompose(&mut self) -> Result<(), CmaError> {
        let n = self.c.nrows();
        let mut s = faer::diag::Diag::<f64>::zeros(n);
        let mut u = Mat::<f64>::zeros(n, n);
        let scratch = evd::self_adjoint_evd_scratch::<f64>(
            n,
            ComputeEigenvectors::Yes,
            Par::Seq,
            Default::default(),
        );
        evd::self_adjoint_evd(
            self.c.as_ref(),
            s.as_mut(),
            Some(u.as_mut()),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        )
        .map_err(|_| CmaError::EigendecompositionFailed)?;
        let eigenvalues = s.column_vector();
        if (0..n).any(|i| !(eigenvalues[i] > 0.0 && eigenvalues[i].is_finite())) {
            return Err(CmaError::NotPositiveDefinite);
        }
        for (i, d) in self.d.iter_mut().enumerate() {
            *d = eigenvalues[i].sqrt();
        }
        self.b = u;
        Ok(())
    }
}

impl DiagonalCovariance {
    fn update(&mut self, u: &CovarianceUpdate<'_>) {
        for (i, c) in self.c.iter_mut().enumerate() {
            let mut rank_mu = 0.0;
            for &(k, weight) in u.rank_mu {
                let y = u.y[(i, k)];
                rank_mu += weight * y * y;
            }
            *c = u.decay * *c + u.c_1 * u.p_c[i] * u.p_c[i] + rank_mu;
        }
    }
}
