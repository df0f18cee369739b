//! The Wilcoxon signed-rank test, two-sided, as `scipy.stats.wilcoxon(x, y)` computes it
//! by default (`zero_method="wilcox"`, no continuity correction). Written here because the
//! host has no statistics dependency and the test is 60 lines.
use serde::Serialize;

/// How the p-value was found.
pub const VARIANT: &str =
    "signed-rank, two-sided, exact when n<=25 without ties else normal approximation";

/// Largest n for which the exact null distribution is used (without ties).
pub const EXACT_MAX_N: usize = 25;

/// A test's result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Wilcoxon {
    /// Pairs with a non-zero difference.
    pub n: usize,
    /// min(W+, W−).
    pub statistic: f64,
    /// Two-sided; NaN (JSON null) when every difference is zero.
    pub p: f64,
    /// Whether `p` is exact (else the normal approximation with tie correction).
    pub exact: bool,
}

/// The test on pairs `(x[i], y[i])`. Panics if the lengths differ.
pub fn signed_rank(x: &[f64], y: &[f64]) -> Wilcoxon {
    assert_eq!(x.len(), y.len(), "paired samples of equal length");
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| a - b)
        .filter(|&d| d != 0.0)
        .collect();
    let n = d.len();
    let (ranks, ties) = average_ranks(&d.iter().map(|v| v.abs()).collect::<Vec<_>>());
    let w_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v > 0.0)
        // A fold from +0: an empty f64 `sum()` is −0, which would print as "-0".
        .fold(0.0, |acc, (_, r)| acc + r);
    let total = (n * (n + 1)) as f64 / 2.0;
    let statistic = w_plus.min(total - w_plus);
    if n == 0 {
        return Wilcoxon {
            n,
            statistic,
            p: f64::NAN,
            exact: false,
        };
    }
    let exact = n <= EXACT_MAX_N && ties.is_empty();
    let p = if exact {
        // No ties: the ranks are 1..=n and the statistic an integer.
        (2.0 * exact_cdf(n, statistic as usize)).min(1.0)
    } else {
        let mean = total / 2.0;
        let tie_term: f64 = ties.iter().map(|&t| (t * t * t - t) as f64).sum::<f64>() / 48.0;
        let var = (n * (n + 1) * (2 * n + 1)) as f64 / 24.0 - tie_term;
        let z = (statistic - mean) / var.sqrt();
        (2.0 * normal_sf(z.abs())).min(1.0)
    };
    Wilcoxon {
        n,
        statistic,
        p,
        exact,
    }
}

/// Ranks 1..=n of `v` (ties get their average rank) and the size of every tie group.
fn average_ranks(v: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut ranks = vec![0.0; v.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && v[order[j]] == v[order[i]] {
            j += 1;
        }
        // Positions i..j (0-based) share ranks i+1..=j.
        let rank = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = rank;
        }
        if j - i > 1 {
            ties.push(j - i);
        }
        i = j;
    }
    (ranks, ties)
}

/// P(W ≤ w) under the null for n untied ranks: subsets of {1..n} by their sum, counted by
/// dynamic programming (exact in f64 up to 2^53 subsets).
fn exact_cdf(n: usize, w: usize) -> f64 {
    let max = n * (n + 1) / 2;
    let mut count = vec![0.0f64; max + 1];
    count[0] = 1.0;
    for r in 1..=n {
        for s in (r..=max).rev() {
            count[s] += count[s - r];
        }
    }
    let below: f64 = count[..=w.min(max)].iter().sum();
    below / 2f64.powi(n as i32)
}

/// The standard normal's upper tail, P(Z > z) for z ≥ 0, through the regularised incomplete
/// gamma function: P(Z > z) = Q(1/2, z²/2) / 2. Series below z²/2 = 1.5, continued
/// fraction above (Numerical Recipes §6.2); relative error near 1e-15.
fn normal_sf(z: f64) -> f64 {
    const EPS: f64 = 1e-16;
    const TINY: f64 = 1e-300;
    let x = z * z / 2.0;
    if x == 0.0 {
        return 0.5;
    }
    // e^{−x} x^{a} / Γ(a) with a = 1/2.
    let front = (-x).exp() * x.sqrt() / std::f64::consts::PI.sqrt();
    let q = if x < 1.5 {
        let (mut ap, mut term, mut sum) = (0.5f64, 2.0f64, 2.0f64);
        for _ in 0..500 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        1.0 - sum * front
    } else {
        let mut b = x + 0.5;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - 0.5);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let step = d * c;
            h *= step;
            if (step - 1.0).abs() < EPS {
                break;
            }
        }
        front * h
    };
    q / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
    }

    #[test]
    fn the_normal_tail_matches_known_values() {
        // Φ̄(1.959963984540054) = 0.025; Φ̄(1) and Φ̄(3) from the erfc tables.
        close(normal_sf(1.959963984540054), 0.025);
        close(normal_sf(1.0), 0.15865525393145707);
        close(normal_sf(3.0), 0.0013498980316301035);
        close(normal_sf(0.5), 0.3085375387259869);
        assert_eq!(normal_sf(0.0), 0.5);
    }

    #[test]
    fn the_exact_distribution_sums_to_one_and_is_symmetric() {
        for n in [1, 5, 12, 25] {
            let max = n * (n + 1) / 2;
            assert_eq!(exact_cdf(n, max), 1.0);
            for w in 0..max {
                close(exact_cdf(n, w), 1.0 - exact_cdf(n, max - w - 1));
            }
        }
        // n = 12, W = 0: only the empty subset.
        assert_eq!(exact_cdf(12, 0), 1.0 / 4096.0);
    }

    // Reference values: scipy 1.17.1, `scipy.stats.wilcoxon(x, y)` with its defaults
    // (zero_method="wilcox", correction=False, method="auto") unless a `method=` is named;
    // script in the comment of each case.
    #[test]
    fn matches_scipy_exact_n12_without_ties() {
        let x = [
            412.5, 388.1, 455.0, 401.7, 398.2, 470.3, 420.9, 433.3, 390.4, 446.6, 405.8, 415.1,
        ];
        let y = [
            120.2, 140.8, 98.5, 132.1, 401.0, 150.9, 110.3, 125.7, 395.0, 101.4, 138.6, 129.9,
        ];
        // scipy: statistic 3.0, p 0.00244140625 (method auto → exact).
        let w = signed_rank(&x, &y);
        assert_eq!((w.n, w.exact), (12, true));
        close(w.statistic, 3.0);
        close(w.p, 0.00244140625);
    }

    #[test]
    fn matches_scipy_normal_approximation_with_ties() {
        let x = [
            10.0, 12.0, 15.0, 11.0, 9.0, 14.0, 13.0, 10.0, 16.0, 12.0, 11.0, 15.0, 9.0, 13.0, 14.0,
            12.0,
        ];
        let y = [
            8.0, 14.0, 12.0, 11.5, 11.0, 10.0, 15.0, 7.0, 13.0, 14.0, 9.0, 12.0, 12.0, 10.0, 17.0,
            9.0,
        ];
        // scipy: statistic 42.0, p 0.17006696145390487 (auto → asymptotic: ties, n > 13).
        let w = signed_rank(&x, &y);
        assert_eq!((w.n, w.exact), (16, false));
        close(w.statistic, 42.0);
        close(w.p, 0.17006696145390487);
    }

    #[test]
    fn matches_scipy_with_a_zero_difference_dropped() {
        let x = [5.1, 3.2, 7.7, 6.0, 4.4, 8.8, 2.9, 6.6, 5.5, 7.1, 3.8, 4.9];
        let y = [4.0, 3.9, 5.2, 6.0, 2.1, 6.5, 3.3, 4.0, 2.6, 4.2, 4.4, 1.4];
        // scipy: statistic 6.0, p 0.013671875 with method="exact" (on the 11 non-zero
        // differences); the default (a permutation test over 2^12 sign flips) gives the same.
        let w = signed_rank(&x, &y);
        assert_eq!((w.n, w.exact), (11, true));
        close(w.statistic, 6.0);
        close(w.p, 0.013671875);
    }

    #[test]
    fn matches_scipy_normal_approximation_with_a_zero_and_ties() {
        let x = [
            3.0, 5.0, 2.0, 8.0, 6.0, 4.0, 7.0, 5.0, 9.0, 1.0, 4.0, 6.0, 3.0, 8.0, 2.0, 7.0, 5.0,
            6.0, 4.0, 3.0,
        ];
        let y = [
            1.0, 5.0, 4.0, 5.0, 2.0, 6.0, 3.0, 1.0, 6.0, 2.0, 1.0, 1.0, 5.0, 4.0, 6.0, 2.0, 3.0,
            2.0, 7.0, 0.0,
        ];
        // scipy: statistic 36.5, p 0.017668723479420778 (auto → asymptotic).
        let w = signed_rank(&x, &y);
        assert_eq!((w.n, w.exact), (19, false));
        close(w.statistic, 36.5);
        close(w.p, 0.017668723479420778);
    }

    #[test]
    fn matches_scipy_normal_approximation_above_n25() {
        // x[i] = (i² mod 37) + 0.01 i, y[i] = ((7i + 3) mod 41) + 0.003 i, i = 0..30.
        let x: Vec<f64> = (0..30)
            .map(|i| ((i * i) % 37) as f64 + 0.01 * i as f64)
            .collect();
        let y: Vec<f64> = (0..30)
            .map(|i| ((7 * i + 3) % 41) as f64 + 0.003 * i as f64)
            .collect();
        // scipy: statistic 218.0, p 0.7655192919016102 with method="asymptotic" (scipy's
        // auto would use the exact distribution up to n = 50: 0.7765688337385654).
        let w = signed_rank(&x, &y);
        assert_eq!((w.n, w.exact), (30, false));
        close(w.statistic, 218.0);
        close(w.p, 0.7655192919016102);
    }

    #[test]
    fn all_zero_differences_have_no_p() {
        let w = signed_rank(&[1.0, 2.0], &[1.0, 2.0]);
        assert_eq!((w.n, w.statistic), (0, 0.0));
        assert!(w.p.is_nan());
        // All negative: W+ = 0 exactly (not −0), p = 2 · 1/2 capped at 1.
        let w = signed_rank(&[1.0], &[2.0]);
        assert_eq!(w.statistic.to_bits(), 0.0f64.to_bits());
        assert_eq!(w.p, 1.0);
    }

    #[test]
    fn ties_get_average_ranks() {
        let (ranks, ties) = average_ranks(&[3.0, 1.0, 3.0, 2.0, 3.0]);
        assert_eq!(ranks, [4.0, 1.0, 4.0, 2.0, 4.0]);
        assert_eq!(ties, [3]);
    }
}
