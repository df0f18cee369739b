//! Hansen's default strategy parameters.
//!
//! Full CMA: N. Hansen, "The CMA Evolution Strategy: A Tutorial" (2016), Table 1,
//! including the negative ("active") weights. Separable CMA: R. Ros and N. Hansen,
//! "A Simple Modification in CMA-ES Achieving Linear Time and Space Complexity" (2008):
//! the same constants with the covariance learning rates multiplied by (n + 2) / 3.

use serde::{Deserialize, Serialize};

use super::Variant;

/// The constants of one run, derived from `dim`, `lambda`, the variant and `active`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrategyParams {
    pub dim: usize,
    /// λ: offspring per generation.
    pub lambda: usize,
    /// μ = ⌊λ/2⌋: parents, the individuals with positive weights.
    pub mu: usize,
    /// λ weights in rank order (best first): μ positive ones summing to 1, then the
    /// negative ones of active CMA (all zero when `active` is off).
    pub weights: Vec<f64>,
    /// μ_eff = (Σ w⁺)² / Σ (w⁺)², the variance-effective selection mass.
    pub mu_eff: f64,
    pub c_sigma: f64,
    pub d_sigma: f64,
    pub c_c: f64,
    pub c_1: f64,
    pub c_mu: f64,
    /// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21n²)).
    pub chi_n: f64,
    /// Generations between eigendecompositions of C (1 for the separable variant).
    pub eigen_gap: u64,
}

/// Hansen's default population size, 4 + ⌊3 ln n⌋.
pub fn default_lambda(dim: usize) -> usize {
    // dim ≥ 1, so ln(dim) ≥ 0 and the floor is a small non-negative integer.
    4 + (3.0 * (dim as f64).ln()).floor() as usize
}

impl StrategyParams {
    /// `eigen_gap`: `None` for the tutorial's lazy gap
    /// max(1, ⌊1 / (10 n (c1 + cμ))⌋); the separable variant always uses 1.
    /// Requires `dim ≥ 1` and `lambda ≥ 2` (checked by the caller).
    pub fn new(
        dim: usize,
        lambda: usize,
        variant: Variant,
        active: bool,
        eigen_gap: Option<u64>,
    ) -> Self {
        let n = dim as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=lambda)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let (pos, neg) = raw.split_at(mu);
        let pos_sum: f64 = pos.iter().sum();
        let mu_eff = pos_sum * pos_sum / pos.iter().map(|w| w * w).sum::<f64>();
        let neg_abs_sum: f64 = neg.iter().map(|w| w.abs()).sum();
        let neg_sq_sum: f64 = neg.iter().map(|w| w * w).sum();
        let mu_eff_neg = if neg_sq_sum > 0.0 {
            neg_abs_sum * neg_abs_sum / neg_sq_sum
        } else {
            0.0
        };

        let alpha_cov = 2.0;
        let mut c_1 = alpha_cov / ((n + 1.3).powi(2) + mu_eff);
        let mut c_mu = (1.0 - c_1).min(
            alpha_cov * (mu_eff - 2.0 + 1.0 / mu_eff)
                / ((n + 2.0).powi(2) + alpha_cov * mu_eff / 2.0),
        );
        if variant == Variant::Separable {
            let boost = (n + 2.0) / 3.0;
            c_1 = (c_1 * boost).min(1.0);
            c_mu = (c_mu * boost).min(1.0 - c_1);
        }

        let mut weights: Vec<f64> = pos.iter().map(|w| w / pos_sum).collect();
        // The negative weights are capped so that C stays positive definite
        // (α⁻_posdef) and the update stays unbiased (α⁻_μ, α⁻_μeff).
        let alpha_mu_neg = 1.0 + c_1 / c_mu;
        let alpha_mu_eff_neg = 1.0 + 2.0 * mu_eff_neg / (mu_eff + 2.0);
        let alpha_posdef_neg = (1.0 - c_1 - c_mu) / (n * c_mu);
        let neg_scale = alpha_mu_neg.min(alpha_mu_eff_neg).min(alpha_posdef_neg);
        weights.extend(neg.iter().map(|&w| {
            if active && neg_abs_sum > 0.0 && c_mu > 0.0 {
                neg_scale * w / neg_abs_sum
            } else {
                0.0
            }
        }));

        let c_sigma = (mu_eff + 2.0) / (n + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / n) / (n + 4.0 + 2.0 * mu_eff / n);
        let chi_n = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        let eigen_gap = match variant {
            Variant::Separable => 1,
            Variant::Full => eigen_gap.unwrap_or_else(|| {
                // Finite and ≥ 0: c_1 > 0 for every n.
                ((1.0 / (10.0 * n * (c_1 + c_mu))).floor() as u64).max(1)
            }),
        }
        .max(1);

        Self {
            dim,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            eigen_gap,
        }
    }

    /// Σ of all λ weights (1 without active CMA, less with it): the decay of C.
    pub fn weight_sum(&self) -> f64 {
        self.weights.iter().sum()
    }
}
