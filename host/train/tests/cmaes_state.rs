//! CMA-ES bookkeeping: checkpoints resume bit for bit, the thread count does not change
//! a run, the ask/tell contract, stop criteria and errors.

use myogrip_train::cmaes::{
    Cma, CmaCheckpoint, CmaConfig, CmaError, ParallelEvaluator, StopReason, Variant,
    evaluate_parallel,
};

fn ellipsoid(x: &[f64]) -> f64 {
    let n = x.len();
    x.iter()
        .enumerate()
        .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
        .sum()
}

fn config(variant: Variant, seed: u64) -> CmaConfig {
    CmaConfig {
        variant,
        // Decompose every third generation so that checkpoints fall inside a lazy gap.
        eigen_gap: Some(3),
        ..CmaConfig::new(0.5, seed)
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A fingerprint of everything a generation exposes.
fn snapshot(cma: &mut Cma) -> (Vec<u64>, u64, Vec<Vec<u64>>) {
    let mean = bits(cma.mean());
    let sigma = cma.sigma().to_bits();
    let pop = cma.ask().iter().map(|x| bits(x)).collect();
    (mean, sigma, pop)
}

fn step(cma: &mut Cma) {
    let fitness: Vec<f64> = cma.ask().iter().map(|x| ellipsoid(x)).collect();
    cma.tell(&fitness).unwrap();
}

fn check_resume(variant: Variant, between_ask_and_tell: bool) {
    let mut original = Cma::new(&[1.0; 8], config(variant, 7)).unwrap();
    for _ in 0..13 {
        step(&mut original);
    }
    if between_ask_and_tell {
        original.ask();
    }
    let bytes = original.to_checkpoint().to_bytes().unwrap();
    let mut resumed = Cma::from_checkpoint(CmaCheckpoint::from_bytes(&bytes).unwrap()).unwrap();
    // A checkpoint is the state before the next ask, pending population or not.
    assert_eq!(resumed.to_checkpoint(), original.to_checkpoint());
    for generation in 0..20 {
        assert_eq!(
            snapshot(&mut original),
            snapshot(&mut resumed),
            "{variant:?}: diverged {generation} generations after the resume"
        );
        step(&mut original);
        step(&mut resumed);
    }
    assert_eq!(original.evaluations(), resumed.evaluations());
    assert_eq!(
        original.best().unwrap().1.to_bits(),
        resumed.best().unwrap().1.to_bits()
    );
}

#[test]
fn full_checkpoint_resumes_bit_identically() {
    check_resume(Variant::Full, false);
}

#[test]
fn full_checkpoint_between_ask_and_tell_resumes_with_the_same_population() {
    check_resume(Variant::Full, true);
}

#[test]
fn separable_checkpoint_resumes_bit_identically() {
    check_resume(Variant::Separable, false);
    check_resume(Variant::Separable, true);
}

#[test]
fn checkpoint_rejects_inconsistent_lengths_and_versions() {
    let cma = Cma::new(&[0.0; 4], config(Variant::Full, 1)).unwrap();
    let mut cp = cma.to_checkpoint();
    cp.covariance.pop();
    assert!(matches!(
        Cma::from_checkpoint(cp),
        Err(CmaError::Checkpoint(_))
    ));
    let mut cp = cma.to_checkpoint();
    cp.version += 1;
    assert!(matches!(
        Cma::from_checkpoint(cp),
        Err(CmaError::Checkpoint(_))
    ));
    assert!(CmaCheckpoint::from_bytes(&[1, 2, 3]).is_err());
}

/// The trainer's loop: parallel evaluation, serial update.
fn run_with_threads(threads: usize, variant: Variant) -> (Vec<u64>, u64) {
    let evaluator = ParallelEvaluator::new(threads).unwrap();
    assert_eq!(evaluator.threads(), threads);
    let mut cma = Cma::new(
        &[1.0; 12],
        CmaConfig {
            lambda: Some(20),
            ..config(variant, 3)
        },
    )
    .unwrap();
    for _ in 0..25 {
        let fitness = evaluator.evaluate(cma.ask(), ellipsoid);
        cma.tell(&fitness).unwrap();
    }
    (bits(cma.mean()), cma.sigma().to_bits())
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    for variant in [Variant::Full, Variant::Separable] {
        assert_eq!(run_with_threads(1, variant), run_with_threads(2, variant));
    }
}

#[test]
fn parallel_results_are_in_population_order() {
    let population: Vec<Vec<f64>> = (0..37).map(|i| vec![i as f64, 1.0]).collect();
    let fitness = evaluate_parallel(&population, 2, |x| {
        // Uneven work so that threads finish out of order.
        std::thread::sleep(std::time::Duration::from_micros((37 - x[0] as u64) * 50));
        x[0] * 10.0
    })
    .unwrap();
    let expected: Vec<f64> = (0..37).map(|i| i as f64 * 10.0).collect();
    assert_eq!(fitness, expected);
    let evaluator = ParallelEvaluator::new(2).unwrap();
    assert_eq!(
        evaluator.map(&[5, 6, 7], |i, v| i * 100 + v),
        vec![5, 106, 207]
    );
}

#[test]
fn different_seeds_give_different_populations() {
    let mut a = Cma::new(&[0.0; 5], config(Variant::Full, 1)).unwrap();
    let mut b = Cma::new(&[0.0; 5], config(Variant::Full, 2)).unwrap();
    assert_ne!(snapshot(&mut a).2, snapshot(&mut b).2);
}

#[test]
fn ask_twice_returns_the_same_population_and_tell_checks_it() {
    let mut cma = Cma::new(&[0.0; 5], config(Variant::Full, 1)).unwrap();
    assert!(matches!(cma.tell(&[0.0; 8]), Err(CmaError::TellWithoutAsk)));
    let first = cma.ask().to_vec();
    assert_eq!(first.len(), cma.params().lambda);
    assert_eq!(cma.ask(), first.as_slice());
    assert!(matches!(
        cma.tell(&[0.0; 3]),
        Err(CmaError::FitnessCount {
            expected: 8,
            got: 3
        })
    ));
    // A wrong-length tell leaves the population pending.
    assert_eq!(cma.ask(), first.as_slice());
    let mut fitness = vec![1.0; 8];
    fitness[5] = f64::NAN;
    fitness[2] = 0.5;
    cma.tell(&fitness).unwrap();
    assert_eq!(cma.generation(), 1);
    assert_eq!(cma.evaluations(), 8);
    let (best_x, best_f) = cma.best().unwrap();
    assert_eq!((best_x, best_f), (first[2].as_slice(), 0.5));
    assert_ne!(cma.ask(), first.as_slice());
}

#[test]
fn invalid_configurations_are_rejected() {
    assert!(matches!(
        Cma::new(&[], CmaConfig::new(0.5, 1)),
        Err(CmaError::NoDimensions)
    ));
    assert!(matches!(
        Cma::new(&[0.0; 3], CmaConfig::new(0.0, 1)),
        Err(CmaError::BadSigma(_))
    ));
    assert!(matches!(
        Cma::new(&[0.0, f64::NAN], CmaConfig::new(0.5, 1)),
        Err(CmaError::BadMean(1))
    ));
    assert!(matches!(
        Cma::new(
            &[0.0; 3],
            CmaConfig {
                lambda: Some(1),
                ..CmaConfig::new(0.5, 1)
            }
        ),
        Err(CmaError::PopulationTooSmall(1))
    ));
}

#[test]
fn stop_criteria_fire() {
    let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
    let run = |cfg: CmaConfig| {
        let mut cma = Cma::new(&[1.0; 6], cfg).unwrap();
        while cma.stop().is_none() && cma.generation() < 5000 {
            let fitness: Vec<f64> = cma.ask().iter().map(|x| sphere(x)).collect();
            cma.tell(&fitness).unwrap();
        }
        (cma.stop(), cma)
    };
    let mut cfg = CmaConfig::new(0.5, 4);
    cfg.stop.target_fitness = Some(1e-6);
    let (reason, cma) = run(cfg.clone());
    assert_eq!(reason, Some(StopReason::TargetFitness));
    assert!(cma.best().unwrap().1 <= 1e-6);

    cfg.stop.target_fitness = None;
    cfg.stop.max_evaluations = Some(100);
    let (reason, cma) = run(cfg.clone());
    assert_eq!(reason, Some(StopReason::MaxEvaluations));
    assert_eq!(cma.evaluations(), 108); // 12 generations of λ = 4 + ⌊3 ln 6⌋ = 9

    cfg.stop.max_evaluations = None;
    cfg.stop.tol_fun = None;
    let (reason, cma) = run(cfg.clone());
    assert_eq!(reason, Some(StopReason::TolX));
    // Every coordinate's step is below 1e-11, so x ≈ 0 to about that precision.
    assert!(cma.best().unwrap().1 < 1e-16);

    cfg.stop.tol_fun = Some(1e-11);
    let (reason, cma) = run(cfg);
    assert_eq!(reason, Some(StopReason::TolFun));
    assert!(cma.best().unwrap().1 < 1e-10);
}

#[test]
fn a_degenerate_landscape_stops_instead_of_breaking() {
    // Only the first coordinate matters: the others drift freely while σ shrinks
    // along the first; some criterion (tolfun, tolx or conditioning) must end it.
    let mut cma = Cma::new(&[1.0; 4], CmaConfig::new(0.5, 9)).unwrap();
    while cma.stop().is_none() && cma.generation() < 20_000 {
        let fitness: Vec<f64> = cma.ask().iter().map(|x| x[0].abs()).collect();
        cma.tell(&fitness).unwrap();
    }
    assert!(
        cma.stop().is_some(),
        "ran 20,000 generations without stopping"
    );
    assert!(cma.mean().iter().all(|v| v.is_finite()));
}
