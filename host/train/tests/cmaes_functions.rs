//! CMA-ES against pycma, Hansen's reference implementation, on the classic problems:
//! the median number of evaluations to reach f < 1e-8 over a few seeds must be at most
//! twice pycma's median on the same problem, λ, x0 and σ0.
//!
//! The PYCMA_* constants were measured once with `python3 bench/pycma/measure.py`
//! (pycma 4.6.0, numpy 2.4.6, default options — active CMA on — plus
//! `CMA_diagonal=True` for the separable rows; median of seeds 1–11), on 2026-12-12 (machine date).
//! The problem definitions there and here must stay identical.

use myogrip_train::cmaes::{Cma, CmaConfig, Variant};

const TARGET: f64 = 1e-8;

// Median evaluations of pycma to f < 1e-8 (see the header).
const PYCMA_SPHERE_10: u64 = 1360;
const PYCMA_ELLIPSOID_10: u64 = 3970;
const PYCMA_ROSENBROCK_10: u64 = 5190;
const PYCMA_ELLIPSOID_20: u64 = 12564;
const PYCMA_ROSENBROCK_20: u64 = 15984;
const PYCMA_SPHERE_40: u64 = 4800;
const PYCMA_SEP_SPHERE_40: u64 = 4260;
const PYCMA_SEP_ELLIPSOID_40: u64 = 9570;
const PYCMA_SEP_ELLIPSOID_100_L50: u64 = 33400;

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// Condition 1e6: f = Σ 10^(6 i/(n−1)) x_i².
fn ellipsoid(x: &[f64]) -> f64 {
    let n = x.len();
    x.iter()
        .enumerate()
        .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
        .sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

struct Problem {
    f: fn(&[f64]) -> f64,
    n: usize,
    lambda: Option<usize>,
    variant: Variant,
    x0: f64,
    sigma0: f64,
    pycma_median: u64,
    seeds: u64,
}

/// Evaluations until the best fitness is below the target, `None` if the run stopped
/// first or used up the allowance of 2× pycma (past which it fails the check anyway).
fn evaluations_to_target(p: &Problem, seed: u64) -> Option<u64> {
    let config = CmaConfig {
        variant: p.variant,
        lambda: p.lambda,
        ..CmaConfig::new(p.sigma0, seed)
    };
    let mut cma = Cma::new(&vec![p.x0; p.n], config).unwrap();
    while cma.evaluations() < 2 * p.pycma_median {
        let fitness: Vec<f64> = cma.ask().iter().map(|x| (p.f)(x)).collect();
        cma.tell(&fitness).unwrap();
        if cma.best().is_some_and(|(_, f)| f < TARGET) {
            return Some(cma.evaluations());
        }
        if cma.stop().is_some() {
            return None;
        }
    }
    None
}

fn check(name: &str, p: Problem) {
    let mut counts: Vec<u64> = (1..=p.seeds)
        .map(|seed| evaluations_to_target(&p, seed).unwrap_or(u64::MAX))
        .collect();
    counts.sort_unstable();
    let median = counts[counts.len() / 2];
    println!(
        "{name}: median {median} evaluations (pycma {}), runs {counts:?}",
        p.pycma_median
    );
    assert!(
        median <= 2 * p.pycma_median,
        "{name}: median {median} evaluations > 2 × pycma's {} (runs {counts:?})",
        p.pycma_median
    );
}

fn full(f: fn(&[f64]) -> f64, n: usize, x0: f64, pycma_median: u64, seeds: u64) -> Problem {
    Problem {
        f,
        n,
        lambda: None,
        variant: Variant::Full,
        x0,
        sigma0: 0.5,
        pycma_median,
        seeds,
    }
}

#[test]
fn sphere_10() {
    check("sphere n=10", full(sphere, 10, 1.0, PYCMA_SPHERE_10, 5));
}

#[test]
fn ellipsoid_10() {
    check(
        "ellipsoid n=10",
        full(ellipsoid, 10, 1.0, PYCMA_ELLIPSOID_10, 5),
    );
}

#[test]
fn rosenbrock_10() {
    check(
        "rosenbrock n=10",
        full(rosenbrock, 10, 0.0, PYCMA_ROSENBROCK_10, 5),
    );
}

// Full CMA at n = 40 decomposes C every generation, and faer's eigensolver is
// instantiated in this (unoptimised) crate: ≈ 12 ms per generation in the dev profile.
// So the harder full problems run at n = 20, and n = 40 only on the sphere.
#[test]
fn ellipsoid_20() {
    check(
        "ellipsoid n=20",
        full(ellipsoid, 20, 1.0, PYCMA_ELLIPSOID_20, 3),
    );
}

#[test]
fn rosenbrock_20() {
    check(
        "rosenbrock n=20",
        full(rosenbrock, 20, 0.0, PYCMA_ROSENBROCK_20, 3),
    );
}

#[test]
fn sphere_40() {
    check("sphere n=40", full(sphere, 40, 1.0, PYCMA_SPHERE_40, 3));
}

#[test]
fn separable_sphere_40() {
    let p = Problem {
        variant: Variant::Separable,
        ..full(sphere, 40, 1.0, PYCMA_SEP_SPHERE_40, 3)
    };
    check("sep sphere n=40", p);
}

#[test]
fn separable_ellipsoid_40() {
    let p = Problem {
        variant: Variant::Separable,
        ..full(ellipsoid, 40, 1.0, PYCMA_SEP_ELLIPSOID_40, 3)
    };
    check("sep ellipsoid n=40", p);
}

#[test]
fn separable_ellipsoid_100_with_the_products_population() {
    let p = Problem {
        variant: Variant::Separable,
        lambda: Some(50),
        ..full(ellipsoid, 100, 1.0, PYCMA_SEP_ELLIPSOID_100_L50, 3)
    };
    check("sep ellipsoid n=100 λ=50", p);
}
