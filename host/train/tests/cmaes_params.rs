//! Hansen's default constants (tutorial 2016, Table 1; sep-CMA × (n + 2)/3).
//!
//! Expected values were computed independently with a few lines of Python straight from
//! Table 1's formulas (not from this crate). μ_eff, c1, cc and the positive weights also
//! equal pycma 4.6.0's `es.sp` for the same n and λ; pycma's cμ and cσ differ from the
//! tutorial's (it adds 0.25 inside cμ and uses n + μ_eff + 3 in cσ), so those are not
//! compared with it.

use myogrip_train::cmaes::{StrategyParams, Variant, default_lambda};

fn close(actual: f64, expected: f64) {
    assert!(
        (actual - expected).abs() <= 1e-12 * expected.abs().max(1e-300),
        "{actual} != {expected}"
    );
}

#[test]
fn default_population_sizes() {
    // 4 + ⌊3 ln n⌋
    assert_eq!(default_lambda(1), 4);
    assert_eq!(default_lambda(10), 10);
    assert_eq!(default_lambda(40), 15);
    assert_eq!(default_lambda(1666), 26);
}

#[test]
fn full_n10_lambda10() {
    let p = StrategyParams::new(10, 10, Variant::Full, true, None);
    assert_eq!(p.mu, 5);
    assert_eq!(p.weights.len(), 10);
    close(p.mu_eff, 3.1672992814107026);
    close(p.c_1, 0.015283824524751714);
    close(p.c_mu, 0.02015428276120838);
    close(p.c_sigma, 0.2844285879463675);
    close(p.d_sigma, 1.2844285879463675);
    close(p.c_c, 0.29499038303562225);
    close(p.chi_n, 3.0847265651690123);
    close(p.weights[0], 0.45627264690340597);
    close(p.weights[4], 0.025509591835974777);
    close(p.weights[9], -0.5862218287788354);
    let positive: f64 = p.weights[..5].iter().sum();
    close(positive, 1.0);
    // α⁻_μ = 1 + c1/cμ is the binding cap here: it makes c1 + cμ Σw = 0 (no decay).
    close(p.weights[5..].iter().sum::<f64>(), -1.7583412769304299);
    assert!((p.c_1 + p.c_mu * p.weight_sum()).abs() < 1e-15);
    assert_eq!(p.eigen_gap, 1);
}

#[test]
fn full_at_the_trainers_size() {
    let p = StrategyParams::new(1666, 50, Variant::Full, true, None);
    assert_eq!(p.mu, 25);
    close(p.mu_eff, 13.951320940285155);
    close(p.c_1, 7.194495010731562e-7);
    close(p.c_mu, 8.642681863457178e-6);
    close(p.c_sigma, 0.009466932808114326);
    close(p.d_sigma, 1.0094669328081143);
    close(p.c_c, 0.0024001999658618644);
    close(p.chi_n, 40.81053901472206);
    close(p.weights[49], -0.07672040832479347);
    // ⌊1 / (10 n (c1 + cμ))⌋ = ⌊6.39⌋
    assert_eq!(p.eigen_gap, 6);
    assert_eq!(
        StrategyParams::new(1666, 50, Variant::Full, true, Some(20)).eigen_gap,
        20
    );
}

#[test]
fn separable_rates_are_boosted_and_capped_for_positive_definiteness() {
    let full = StrategyParams::new(1666, 50, Variant::Full, true, None);
    let sep = StrategyParams::new(1666, 50, Variant::Separable, true, None);
    close(sep.c_1, 0.00040001392259667485);
    close(sep.c_mu, 0.004805331116082191);
    close(sep.c_1 / full.c_1, 1668.0 / 3.0);
    // Here α⁻_posdef = (1 − c1 − cμ)/(n cμ) binds.
    close(sep.weights[25..].iter().sum::<f64>(), -0.12426108103853556);
    close(sep.weights[49], -0.008800752941185114);
    assert_eq!(sep.eigen_gap, 1);
    assert_eq!(
        (sep.c_sigma, sep.d_sigma, sep.c_c),
        (full.c_sigma, full.d_sigma, full.c_c)
    );
}

#[test]
fn passive_weights_are_zero() {
    let p = StrategyParams::new(10, 10, Variant::Full, false, None);
    assert!(p.weights[5..].iter().all(|&w| w == 0.0));
    close(p.weight_sum(), 1.0);
}
