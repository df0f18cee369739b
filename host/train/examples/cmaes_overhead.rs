//! CMA-ES cost per generation at the trainer's size (n = 1666, λ = 50), excluding the
//! fitness evaluations: `cargo run --release --example cmaes_overhead -p myogrip-train`.
//!
//! Prints one JSON line. `*_ms` are this thread's CPU time (from
//! /proc/thread-self/schedstat, so other processes on a busy machine do not inflate
//! them); `*_wall_ms` are wall-clock. Full CMA is amortised over whole lazy gaps, i.e.
//! it includes its eigendecompositions. Optional arguments: `[n] [lambda] [gaps]`.

use std::time::Instant;

use myogrip_train::cmaes::{Cma, CmaConfig, Variant};

/// This thread's CPU time in nanoseconds (Linux), or wall time if unavailable.
fn cpu_ns(fallback: Instant) -> u128 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| fallback.elapsed().as_nanos())
}

struct Timing {
    cpu_ms: Vec<f64>,
    wall_ms: Vec<f64>,
    eigen: Vec<bool>,
}

fn time_generations(variant: Variant, n: usize, lambda: usize, generations: u64) -> Timing {
    let config = CmaConfig {
        variant,
        lambda: Some(lambda),
        ..CmaConfig::new(0.5, 1)
    };
    let mut cma = Cma::new(&vec![0.0; n], config).expect("valid configuration");
    let start = Instant::now();
    let mut t = Timing {
        cpu_ms: Vec::new(),
        wall_ms: Vec::new(),
        eigen: Vec::new(),
    };
    for _ in 0..generations {
        // The evaluation (a cheap stand-in for the episodes) is not timed.
        let fitness: Vec<f64> = {
            let population = cma.ask();
            population
                .iter()
                .map(|x| x.iter().map(|v| v * v).sum())
                .collect()
        };
        // One generation's optimiser work: this tell and the next ask's sampling.
        let (c0, w0) = (cpu_ns(start), Instant::now());
        cma.tell(&fitness).expect("tell");
        cma.ask();
        let (c1, w1) = (cpu_ns(start), Instant::now());
        t.cpu_ms.push((c1 - c0) as f64 / 1e6);
        t.wall_ms.push((w1 - w0).as_secs_f64() * 1e3);
        t.eigen
            .push(cma.last_eigen_generation() == cma.generation());
    }
    t
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = v.fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

fn round(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(1666);
    let lambda = args.get(1).copied().unwrap_or(50);
    let gaps = args.get(2).copied().unwrap_or(3) as u64;

    let gap = {
        let cfg = CmaConfig {
            lambda: Some(lambda),
            ..CmaConfig::new(0.5, 1)
        };
        Cma::new(&vec![0.0; n], cfg)
            .expect("valid")
            .params()
            .eigen_gap
    };
    let full = time_generations(Variant::Full, n, lambda, gap * gaps);
    let sep = time_generations(Variant::Separable, n, lambda, 200);

    let with_eigen = |v: &[f64], e: bool| {
        mean(
            v.iter()
                .zip(&full.eigen)
                .filter(|&(_, &x)| x == e)
                .map(|(t, _)| *t),
        )
    };
    let full_plain = with_eigen(&full.cpu_ms, false);
    let full_eigen_gen = with_eigen(&full.cpu_ms, true);
    let line = serde_json::json!({
        "n": n,
        "lambda": lambda,
        "eigen_gap": gap,
        "full_generations": full.cpu_ms.len(),
        "full_ms_per_gen": round(mean(full.cpu_ms.iter().copied())),
        "full_ms_per_gen_without_eigen": round(full_plain),
        "full_eigen_ms": round(full_eigen_gen - full_plain),
        "full_wall_ms_per_gen": round(mean(full.wall_ms.iter().copied())),
        "sep_ms_per_gen": round(mean(sep.cpu_ms.iter().copied())),
        "sep_wall_ms_per_gen": round(mean(sep.wall_ms.iter().copied())),
    });
    println!("{line}");
}
