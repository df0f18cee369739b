//! Cross-module tests: validation, a hand-computed example, saturation, the fixed network's
//! accuracy against the f32 reference, and quantisation.

use super::*;
use crate::fixed::{ACT_ONE, act_to_f32};
use crate::joints::TOUCH_COUNT;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const MAX_TOPOLOGY: Topology = Topology {
    inputs: MAX_INPUTS as u8,
    hidden: MAX_HIDDEN as u8,
    outputs: MAX_OUTPUTS as u8,
    wiring: Wiring::Full,
};

fn random_weights(rng: &mut ChaCha8Rng, topology: &Topology, sigma: f32) -> Vec<f32> {
    let normal = Normal::new(0.0, sigma).unwrap();
    (0..topology.param_count())
        .map(|_| normal.sample(rng))
        .collect()
}

/// Quantised bytes and shifts, plus the dequantised f32 weights.
fn quantized(topology: &Topology, weights: &[f32]) -> (Vec<u8>, u8, u8, Vec<f32>) {
    let mut bytes = vec![0u8; 2 * weights.len()];
    let q = quantize(topology, weights, &mut bytes).unwrap();
    let (hidden_shift, output_shift) = (q.hidden_shift, q.output_shift);
    let mut dequantized = vec![0.0; weights.len()];
    let q = QuantWeights {
        hidden_shift,
        output_shift,
        bytes: &bytes,
    };
    dequantize(topology, &q, &mut dequantized).unwrap();
    (bytes, hidden_shift, output_shift, dequantized)
}

fn random_activation(rng: &mut ChaCha8Rng) -> i16 {
    rng.random_range(-ACT_ONE..=ACT_ONE)
}

/// EMG features anywhere in [-1, 1], then touch bits 0 or 1.
fn random_inputs(rng: &mut ChaCha8Rng, topology: &Topology) -> Vec<i16> {
    let emg = topology.inputs as usize - TOUCH_COUNT;
    (0..topology.inputs as usize)
        .map(|i| {
            if i < emg {
                random_activation(rng)
            } else {
                ACT_ONE * i16::from(rng.random_bool(0.5))
            }
        })
        .collect()
}

fn to_f32(values: &[i16]) -> Vec<f32> {
    values.iter().map(|&q| act_to_f32(q)).collect()
}

fn max_abs_diff(fixed: &[i16], float: &[f32]) -> f32 {
    assert_eq!(fixed.len(), float.len());
    fixed
        .iter()
        .zip(float)
        .map(|(&q, &f)| (act_to_f32(q) - f).abs())
        .fold(0.0, f32::max)
}

#[test]
fn construction_validates_topology_length_and_shifts() {
    let t = Topology::DEFAULT;
    let bytes = vec![0u8; 2 * t.param_count()];
    let ok = QuantWeights {
        hidden_shift: 3,
        output_shift: MAX_WEIGHT_SHIFT,
        bytes: &bytes,
    };
    assert!(NetworkQ::new(t, ok).is_ok());
    let short = QuantWeights {
        bytes: &bytes[1..],
        ..ok
    };
    assert_eq!(
        NetworkQ::new(t, short).unwrap_err(),
        NetworkError::WeightLengthMismatch {
            expected: 3332,
            actual: 3331
        }
    );
    let long_bytes = vec![0u8; 2 * t.param_count() + 2];
    let long = QuantWeights {
        bytes: &long_bytes,
        ..ok
    };
    assert_eq!(
        NetworkQ::new(t, long).unwrap_err(),
        NetworkError::WeightLengthMismatch {
            expected: 3332,
            actual: 3334
        }
    );
    let bad_hidden = QuantWeights {
        hidden_shift: MAX_WEIGHT_SHIFT + 1,
        ..ok
    };
    assert_eq!(
        NetworkQ::new(t, bad_hidden).unwrap_err(),
        NetworkError::ShiftOutOfRange {
            layer: Layer::Hidden,
            shift: 25
        }
    );
    let bad_output = QuantWeights {
        output_shift: 255,
        ..ok
    };
    assert_eq!(
        NetworkQ::new(t, bad_output).unwrap_err(),
        NetworkError::ShiftOutOfRange {
            layer: Layer::Output,
            shift: 255
        }
    );
    let too_big = Topology {
        hidden: MAX_HIDDEN as u8 + 1,
        ..t
    };
    let big_bytes = vec![0u8; 2 * too_big.param_count()];
    let big = QuantWeights {
        bytes: &big_bytes,
        ..ok
    };
    assert_eq!(
        NetworkQ::new(too_big, big).unwrap_err(),
        NetworkError::TopologyOutOfRange(too_big)
    );

    let floats = vec![0.0f32; t.param_count()];
    assert!(NetworkF32::new(t, &floats).is_ok());
    assert_eq!(
        NetworkF32::new(t, &floats[1..]).unwrap_err(),
        NetworkError::WeightLengthMismatch {
            expected: 1666,
            actual: 1665
        }
    );
    let mut nan = floats.clone();
    nan[1000] = f32::NAN;
    assert_eq!(
        NetworkF32::new(t, &nan).unwrap_err(),
        NetworkError::NonFiniteWeight { index: 1000 }
    );
}

#[test]
fn step_and_set_state_reject_wrong_lengths() {
    let t = Topology::DEFAULT;
    let bytes = vec![0u8; 2 * t.param_count()];
    let q = QuantWeights {
        hidden_shift: 0,
        output_shift: 0,
        bytes: &bytes,
    };
    let mut net = NetworkQ::new(t, q).unwrap();
    assert_eq!(
        net.step(&[0; 7]).unwrap_err(),
        NetworkError::InputLengthMismatch {
            expected: 8,
            actual: 7
        }
    );
    let mismatch = NetworkError::StateLengthMismatch {
        hidden: 30,
        outputs: 16,
    };
    assert_eq!(net.set_state(&[0; 29], &[0; 16]).unwrap_err(), mismatch);
    assert_eq!(net.set_state(&[0; 30], &[0; 17]).unwrap_err(), mismatch);
    let floats = vec![0.0f32; t.param_count()];
    let mut reference = NetworkF32::new(t, &floats).unwrap();
    assert_eq!(
        reference.step(&[0.0; 9]).unwrap_err(),
        NetworkError::InputLengthMismatch {
            expected: 8,
            actual: 9
        }
    );
    assert_eq!(
        reference.set_state(&[0.0; 30], &[0.0; 15]).unwrap_err(),
        mismatch
    );
}

/// Two steps of a 2-2-1 network, with the expected values written out from Eq. 4 by hand
/// (libm f64 tanh, each state rounded to Q2.14 as the fixed network stores it). Pins the
/// weight layout, the recurrence on the previous hidden states, the output layer's use of
/// this step's hidden states, the bias, and the own-state term.
#[test]
fn two_steps_match_a_hand_computed_example() {
    let t = Topology {
        inputs: 2,
        hidden: 2,
        outputs: 1,
        wiring: Wiring::Full,
    };
    #[rustfmt::skip]
    let weights = [
        // hidden rows: in0, in1, h0(t-1), h1(t-1), bias
        0.5, -0.25, 0.75, 0.0, -0.6875,
        -1.0, 0.5, 0.25, -0.5, 0.5625,
        // output row: h0(t), h1(t), bias
        1.0, -0.75, 0.1875,
    ];
    let mut bytes = [0u8; 26];
    let q = quantize(&t, &weights, &mut bytes).unwrap();
    // Hidden extremes -1 and 0.75 fit at shift 15 (-32768, 24576); the output's 1.0 needs 14.
    assert_eq!((q.hidden_shift, q.output_shift), (15, 14));
    let mut net = NetworkQ::new(t, q).unwrap();
    let mut reference_weights = [0.0; 13];
    dequantize(&t, &q, &mut reference_weights).unwrap();
    assert_eq!(
        reference_weights, weights,
        "every weight is exact at these shifts"
    );

    // Each state is tanh rounded to Q2.14. The biases were picked so that every exact value
    // is ≥ 0.3 LSB from a rounding tie: the tanh table's ≤ 2^-16 (0.25 LSB) cannot flip it.
    let r = |x: f64| -> f64 {
        let scaled = libm::tanh(x) * 16384.0;
        assert!(
            (scaled - libm::floor(scaled) - 0.5).abs() >= 0.3,
            "{scaled} is near a tie"
        );
        libm::round(scaled) / 16384.0
    };
    // Step 1 from rest, inputs (0.5, 1).
    let h0 = r(0.0 + 0.5 * 0.5 - 0.25 * 1.0 - 0.6875);
    let h1 = r(0.0 - 1.0 * 0.5 + 0.5 * 1.0 + 0.5625);
    let o = r(0.0 + h0 - 0.75 * h1 + 0.1875);
    let out = net.step(&[8192, ACT_ONE]).unwrap();
    assert_eq!(f64::from(out[0]) / 16384.0, o);
    let (hidden, _) = net.state();
    assert_eq!(to_f32(hidden), [h0 as f32, h1 as f32]);
    // Step 2, inputs (-0.25, 0): hidden neurons see h(t-1), their own state and the bias;
    // the output sees this step's hidden states and its own state.
    let h0_2 = r(h0 + 0.5 * -0.25 - 0.25 * 0.0 + 0.75 * h0 + 0.0 * h1 - 0.6875);
    let h1_2 = r(h1 - 1.0 * -0.25 + 0.5 * 0.0 + 0.25 * h0 - 0.5 * h1 + 0.5625);
    let o_2 = r(o + h0_2 - 0.75 * h1_2 + 0.1875);
    let out = net.step(&[-4096, 0]).unwrap();
    assert_eq!(f64::from(out[0]) / 16384.0, o_2);
    let (hidden, _) = net.state();
    assert_eq!(to_f32(hidden), [h0_2 as f32, h1_2 as f32]);

    net.reset();
    assert_eq!(net.state(), (&[0i16; 2][..], &[0i16][..]));
}

/// Two steps of a 2-2-1 layered network, without and with biases, written out from Eq. 4
/// by hand: a hidden neuron sees this step's inputs and its own previous state only (no
/// other hidden state), the output this step's hidden states and its own state. The file
/// layout, the packed layout and the f32 reference all give these values.
#[test]
fn layered_steps_match_a_hand_computed_example() {
    let r = |x: f64| -> f64 {
        let scaled = libm::tanh(x) * 16384.0;
        assert!(
            (scaled - libm::floor(scaled) - 0.5).abs() >= 0.3,
            "{scaled} is near a tie"
        );
        libm::round(scaled) / 16384.0
    };
    #[rustfmt::skip]
    let cases: [(Wiring, &[f32], [f64; 3]); 2] = [
        // hidden rows: in0, in1; output row: h0, h1.
        (Wiring::Layered, &[-0.125, -0.75, 0.875, 0.375, 0.75, 0.75], [0.0; 3]),
        // hidden rows: in0, in1, bias; output row: h0, h1, bias.
        (Wiring::LayeredBias,
         &[-0.125, -0.75, -0.6875, 0.875, 0.375, 0.5625, 0.75, 0.75, 0.1875],
         [-0.6875, 0.5625, 0.1875]),
    ];
    for (wiring, weights, [b0, b1, bo]) in cases {
        let t = Topology {
            inputs: 2,
            hidden: 2,
            outputs: 1,
            wiring,
        };
        assert_eq!(t.param_count(), weights.len());
        let mut bytes = vec![0u8; 2 * weights.len()];
        let q = quantize(&t, weights, &mut bytes).unwrap();
        let mut net = NetworkQ::new(t, q).unwrap();
        let mut packed_weights = vec![[0i16; PACK_LANES]; PackedNet::groups(t)];
        let packed = PackedNet::pack(t, q, &mut packed_weights).unwrap();
        let mut state = NetState::new();
        let mut reference = NetworkF32::new(t, weights).unwrap();

        let (x1, x2) = ([0.5, 1.0], [-0.25, 0.0]);
        let h0 = r(-0.125 * x1[0] - 0.75 * x1[1] + b0);
        let h1 = r(0.875 * x1[0] + 0.375 * x1[1] + b1);
        let o = r(0.75 * h0 + 0.75 * h1 + bo);
        let h0_2 = r(h0 - 0.125 * x2[0] - 0.75 * x2[1] + b0);
        let h1_2 = r(h1 + 0.875 * x2[0] + 0.375 * x2[1] + b1);
        let o_2 = r(o + 0.75 * h0_2 + 0.75 * h1_2 + bo);
        for ((inputs, floats), (hidden, output)) in [([8192, ACT_ONE], x1), ([-4096, 0], x2)]
            .into_iter()
            .zip([([h0, h1], o), ([h0_2, h1_2], o_2)])
        {
            let out = net.step(&inputs).unwrap();
            assert_eq!(f64::from(out[0]) / 16384.0, output, "{wiring:?}");
            let expected_hidden = [hidden[0] as f32, hidden[1] as f32];
            assert_eq!(to_f32(net.state().0), expected_hidden, "{wiring:?}");
            let got = packed.step(&packed_weights, &mut state, &inputs).unwrap();
            assert_eq!(f64::from(got[0]) / 16384.0, output, "{wiring:?} packed");
            let f = reference.step(&floats.map(|x| x as f32)).unwrap();
            assert!((f64::from(f[0]) - output).abs() < 1e-4, "{wiring:?} f32");
        }
    }
}

/// Builds a network whose every weight is `pattern(i)`.
fn filled(topology: Topology, pattern: impl Fn(usize) -> i16) -> Vec<u8> {
    (0..topology.param_count())
        .flat_map(|i| pattern(i).to_le_bytes())
        .collect()
}

#[test]
fn extreme_weights_inputs_and_states_stay_in_range_without_panicking() {
    type Pattern = (&'static str, fn(usize) -> i16);
    let patterns: [Pattern; 4] = [
        ("all +32767", |_| 32767),
        ("all -32767", |_| -32767),
        ("all -32768", |_| i16::MIN),
        ("alternating", |i| if i % 2 == 0 { 32767 } else { i16::MIN }),
    ];
    let input_sets: [fn(usize) -> i16; 4] = [
        |_| i16::MAX,
        |_| i16::MIN,
        |i| if i % 2 == 0 { i16::MAX } else { i16::MIN },
        |_| 0,
    ];
    for topology in [Topology::DEFAULT, MAX_TOPOLOGY] {
        for shift in [0, MAX_WEIGHT_SHIFT] {
            for (name, pattern) in patterns {
                let bytes = filled(topology, pattern);
                let q = QuantWeights {
                    hidden_shift: shift,
                    output_shift: shift,
                    bytes: &bytes,
                };
                let mut net = NetworkQ::new(topology, q).unwrap();
                for inputs in input_sets {
                    let inputs: Vec<i16> = (0..topology.inputs as usize).map(inputs).collect();
                    for start in [i16::MIN, i16::MAX] {
                        let hidden = vec![start; topology.hidden as usize];
                        let outputs = vec![start; topology.outputs as usize];
                        net.set_state(&hidden, &outputs).unwrap();
                        for _ in 0..3 {
                            net.step(&inputs).unwrap();
                            let (h, o) = net.state();
                            assert!(
                                h.iter().chain(o).all(|y| (-ACT_ONE..=ACT_ONE).contains(y)),
                                "{name}, shift {shift}"
                            );
                        }
                    }
                }
            }
        }
    }
    // With every weight at +32767 (shift 0: w ≈ 32767) and positive inputs, everything
    // saturates at exactly +1.
    let t = Topology::DEFAULT;
    let bytes = filled(t, |_| 32767);
    let mut net = NetworkQ::new(
        t,
        QuantWeights {
            hidden_shift: 0,
            output_shift: 0,
            bytes: &bytes,
        },
    )
    .unwrap();
    let out = net.step(&[ACT_ONE; 8]).unwrap();
    assert_eq!(out, [ACT_ONE; 16]);
    assert_eq!(net.state().0, [ACT_ONE; 30]);
}

#[test]
fn extreme_f32_weights_stay_finite() {
    let t = MAX_TOPOLOGY;
    for w in [f32::MAX, -f32::MAX, 3.0e4] {
        let weights = vec![w; t.param_count()];
        let mut net = NetworkF32::new(t, &weights).unwrap();
        for _ in 0..3 {
            let out = net.step(&[1.0; MAX_INPUTS]).unwrap();
            assert!(out.iter().all(|y| (-1.0..=1.0).contains(y)), "{w}");
        }
    }
}

/// Per-σ maxima of |fixed − f32| over single steps from random states.
#[derive(Default, Debug)]
struct StepErrors {
    hidden: f32,
    outputs: f32,
    hidden_vs_unquantized: f32,
    outputs_vs_unquantized: f32,
}

/// The acceptance test: from the same state, one fixed-point step differs from the
/// f32 step on the same (dequantised) weights by ≤ 2^-10 in every hidden and output state.
/// Against the original, unquantised weights the difference also contains the weight
/// rounding (≤ 2^-(shift+1) per weight); that bound is looser (asserted: 2^-6).
#[test]
fn one_step_matches_f32_within_2_pow_minus_10() {
    const NETWORKS: usize = 20;
    const STATES_PER_NETWORK: usize = 100;
    let t = Topology::DEFAULT;
    let mut rng = ChaCha8Rng::seed_from_u64(0x4d59_4f47);
    for sigma in [0.5, 1.0, 2.0] {
        let mut errors = StepErrors::default();
        for _ in 0..NETWORKS {
            let weights = random_weights(&mut rng, &t, sigma);
            let (bytes, hidden_shift, output_shift, dequantized) = quantized(&t, &weights);
            let q = QuantWeights {
                hidden_shift,
                output_shift,
                bytes: &bytes,
            };
            let mut fixed = NetworkQ::new(t, q).unwrap();
            let mut reference = NetworkF32::new(t, &dequantized).unwrap();
            let mut unquantized = NetworkF32::new(t, &weights).unwrap();
            for _ in 0..STATES_PER_NETWORK {
                let hidden: Vec<i16> = (0..t.hidden).map(|_| random_activation(&mut rng)).collect();
                let outputs: Vec<i16> = (0..t.outputs)
                    .map(|_| random_activation(&mut rng))
                    .collect();
                let inputs = random_inputs(&mut rng, &t);
                fixed.set_state(&hidden, &outputs).unwrap();
                reference
                    .set_state(&to_f32(&hidden), &to_f32(&outputs))
                    .unwrap();
                unquantized
                    .set_state(&to_f32(&hidden), &to_f32(&outputs))
                    .unwrap();
                fixed.step(&inputs).unwrap();
                reference.step(&to_f32(&inputs)).unwrap();
                unquantized.step(&to_f32(&inputs)).unwrap();
                let (fh, fo) = fixed.state();
                let (rh, ro) = reference.state();
                let (uh, uo) = unquantized.state();
                errors.hidden = errors.hidden.max(max_abs_diff(fh, rh));
                errors.outputs = errors.outputs.max(max_abs_diff(fo, ro));
                errors.hidden_vs_unquantized =
                    errors.hidden_vs_unquantized.max(max_abs_diff(fh, uh));
                errors.outputs_vs_unquantized =
                    errors.outputs_vs_unquantized.max(max_abs_diff(fo, uo));
            }
        }
        println!(
            "sigma {sigma}: {} steps, max |fixed - f32(dequantised)| hidden {:.3e} outputs {:.3e}; \
             vs unquantised hidden {:.3e} outputs {:.3e}",
            NETWORKS * STATES_PER_NETWORK,
            errors.hidden,
            errors.outputs,
            errors.hidden_vs_unquantized,
            errors.outputs_vs_unquantized
        );
        let bound = 1.0 / 1024.0;
        assert!(
            errors.hidden <= bound && errors.outputs <= bound,
            "sigma {sigma}: {errors:?}"
        );
        let loose = 1.0 / 64.0;
        assert!(
            errors.hidden_vs_unquantized <= loose && errors.outputs_vs_unquantized <= loose,
            "sigma {sigma}: {errors:?}"
        );
    }
}

/// 1000 steps from rest with random inputs.
///
/// Asserted: along the fixed network's own trajectory, every step stays within 2^-10 of
/// the f32 step from the same state (the reference is re-synchronised to the fixed state
/// before each step), so the arithmetic error does not grow with time or with saturation.
///
/// Measured, not bounded: the free-running trajectories of fixed and f32 do diverge.
/// Eq. 4 gives every neuron a self-coupling of exactly 1 (`y(t) = tanh(y(t-1) + …)`), the
/// critical value: near 0 a neuron is a neutral integrator and small loops of positive
/// feedback are pitchforks whose branch is picked by noise. With random N(0, σ²) weights the
/// f32 network itself diverges from a copy started 2^-15 (one Q2.14 rounding) away, within
/// tens of steps; the test prints both divergences side by side so this stays visible.
#[test]
fn thousand_steps_from_rest_shadow_the_f32_dynamics() {
    const NETWORKS: usize = 3;
    const STEPS: usize = 1000;
    let t = Topology::DEFAULT;
    let mut rng = ChaCha8Rng::seed_from_u64(0x5354_4550);
    for sigma in [0.5, 1.0, 2.0] {
        let mut max_synced = 0.0f32;
        let mut free_running = Vec::new();
        let mut perturbed_f32 = Vec::new();
        for _ in 0..NETWORKS {
            let weights = random_weights(&mut rng, &t, sigma);
            let (bytes, hidden_shift, output_shift, dequantized) = quantized(&t, &weights);
            let q = QuantWeights {
                hidden_shift,
                output_shift,
                bytes: &bytes,
            };
            let mut fixed = NetworkQ::new(t, q).unwrap();
            let mut synced = NetworkF32::new(t, &dequantized).unwrap();
            let mut free = NetworkF32::new(t, &dequantized).unwrap();
            let mut perturbed = NetworkF32::new(t, &dequantized).unwrap();
            let mut start = vec![0.0; t.hidden as usize];
            start[0] = 1.0 / 32768.0;
            perturbed.set_state(&start, &[0.0; 16]).unwrap();
            let (mut fixed_diverged, mut f32_diverged) = (None, None);
            for step in 1..=STEPS {
                let inputs = random_inputs(&mut rng, &t);
                let float_inputs = to_f32(&inputs);
                let (h, o) = fixed.state();
                synced.set_state(&to_f32(h), &to_f32(o)).unwrap();
                fixed.step(&inputs).unwrap();
                synced.step(&float_inputs).unwrap();
                free.step(&float_inputs).unwrap();
                perturbed.step(&float_inputs).unwrap();
                let (fh, fo) = fixed.state();
                let (sh, so) = synced.state();
                max_synced = max_synced.max(max_abs_diff(fh, sh).max(max_abs_diff(fo, so)));
                let (rh, ro) = free.state();
                if fixed_diverged.is_none() && max_abs_diff(fh, rh).max(max_abs_diff(fo, ro)) > 0.1
                {
                    fixed_diverged = Some(step);
                }
                let (ph, po) = perturbed.state();
                let gap = ph
                    .iter()
                    .chain(po)
                    .zip(rh.iter().chain(ro))
                    .map(|(a, b)| (a - b).abs());
                if f32_diverged.is_none() && gap.fold(0.0, f32::max) > 0.1 {
                    f32_diverged = Some(step);
                }
            }
            // The explanation above, checked: where the fixed network drifts away, so does
            // the f32 network from a start one rounding away.
            assert!(
                fixed_diverged.is_none() || f32_diverged.is_some(),
                "sigma {sigma}"
            );
            free_running.push(fixed_diverged);
            perturbed_f32.push(f32_diverged);
        }
        println!(
            "sigma {sigma}: re-synchronised max {max_synced:.3e} over {STEPS} steps x {NETWORKS}; \
             first step with a gap > 0.1: fixed vs f32 {free_running:?}, f32 vs f32 + 2^-15 {perturbed_f32:?}"
        );
        assert!(max_synced <= 1.0 / 1024.0, "sigma {sigma}: {max_synced:e}");
    }
}

#[test]
fn quantize_round_trip_is_within_half_an_lsb_and_the_shift_is_maximal() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5155_414e);
    for scale in [1e-9f32, 1e-4, 0.01, 0.5, 1.0, 2.0, 100.0, 5.0e3] {
        let normal = Normal::new(0.0, scale).unwrap();
        let weights: Vec<f32> = (0..500).map(|_| normal.sample(&mut rng)).collect();
        let mut bytes = vec![0u8; 1000];
        let shift = quantize_layer(&weights, &mut bytes).unwrap();
        let mut back = vec![0.0f32; 500];
        dequantize_layer(&bytes, shift, &mut back).unwrap();
        let half_lsb = libm::pow(2.0, -f64::from(shift) - 1.0);
        for (&w, &d) in weights.iter().zip(&back) {
            assert!(
                (f64::from(w) - f64::from(d)).abs() <= half_lsb,
                "scale {scale}: {w} -> {d}"
            );
        }
        // Maximal: one more bit of resolution would overflow i16 for some weight.
        if shift < MAX_WEIGHT_SHIFT {
            let finer = libm::pow(2.0, f64::from(shift) + 1.0);
            assert!(weights.iter().any(|&w| {
                let q = libm::round(f64::from(w) * finer);
                !(-32768.0..=32767.0).contains(&q)
            }));
        } else {
            assert!(scale < 1e-3, "only tiny weights reach the cap");
        }
    }
    // Hand-computed bytes: 0.5 and -1.0 fit at shift 15 as 16384 (0x4000), -32768 (0x8000);
    // 0.25 at shift 15 is 8192 (0x2000).
    let mut bytes = [0u8; 6];
    assert_eq!(quantize_layer(&[0.5, -1.0, 0.25], &mut bytes), Ok(15));
    assert_eq!(bytes, [0x00, 0x40, 0x00, 0x80, 0x00, 0x20]);
    // +1.0 needs 16384 at shift 14; ties round away from zero (1.5 · 2^-14 → 2).
    let tie = 1.5 / 16384.0;
    assert_eq!(quantize_layer(&[1.0, tie, -tie], &mut bytes), Ok(14));
    assert_eq!(bytes, [0x00, 0x40, 0x02, 0x00, 0xFE, 0xFF]);
    // All zeros take the finest shift.
    assert_eq!(quantize_layer(&[0.0; 3], &mut bytes), Ok(MAX_WEIGHT_SHIFT));
    assert_eq!(bytes, [0; 6]);
}

#[test]
fn quantize_rejects_non_finite_huge_and_wrong_lengths() {
    let mut bytes = [0u8; 6];
    assert_eq!(
        quantize_layer(&[1.0, 2.0], &mut bytes),
        Err(NetworkError::WeightLengthMismatch {
            expected: 4,
            actual: 6
        })
    );
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            quantize_layer(&[0.0, 1.0, bad], &mut bytes),
            Err(NetworkError::NonFiniteWeight { index: 2 })
        );
    }
    assert_eq!(quantize_layer(&[0.0, 32767.4, -32768.4], &mut bytes), Ok(0));
    assert_eq!(
        quantize_layer(&[0.0, 1.0, 32767.5], &mut bytes),
        Err(NetworkError::WeightOutOfRange { index: 2 })
    );
    assert_eq!(
        quantize_layer(&[-1.0e30, 0.0, 0.0], &mut bytes),
        Err(NetworkError::WeightOutOfRange { index: 0 })
    );
    let mut floats = [0.0f32; 2];
    assert_eq!(
        dequantize_layer(&bytes, 0, &mut floats),
        Err(NetworkError::WeightLengthMismatch {
            expected: 4,
            actual: 6
        })
    );

    // Whole-model helpers: indices are within the whole weight vector.
    let t = Topology {
        inputs: 1,
        hidden: 1,
        outputs: 1,
        wiring: Wiring::Full,
    }; // 3 hidden + 2 output weights
    let mut model = [0u8; 10];
    let mut weights = [0.0f32; 5];
    weights[4] = f32::NAN;
    assert_eq!(
        quantize(&t, &weights, &mut model).unwrap_err(),
        NetworkError::NonFiniteWeight { index: 4 }
    );
    weights[4] = 1.0e6;
    assert_eq!(
        quantize(&t, &weights, &mut model).unwrap_err(),
        NetworkError::WeightOutOfRange { index: 4 }
    );
    assert_eq!(
        quantize(&t, &weights[..4], &mut model).unwrap_err(),
        NetworkError::WeightLengthMismatch {
            expected: 5,
            actual: 4
        }
    );
    let q = QuantWeights {
        hidden_shift: 0,
        output_shift: MAX_WEIGHT_SHIFT + 1,
        bytes: &model,
    };
    assert_eq!(
        dequantize(&t, &q, &mut weights).unwrap_err(),
        NetworkError::ShiftOutOfRange {
            layer: Layer::Output,
            shift: MAX_WEIGHT_SHIFT + 1
        }
    );
}

/// The packed layout (the firmware's) against the file layout, bit for bit: random shapes
/// (odd and even row lengths, both maxima), raw i16 weights over the full range, random
/// shifts, states set anywhere in i16, 20 steps each, and reset in between.
#[test]
fn packed_steps_equal_file_steps_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut shapes = vec![Topology::DEFAULT, MAX_TOPOLOGY, Topology::for_channels(2)];
    for wiring in Wiring::ALL {
        shapes.push(Topology {
            wiring,
            ..Topology::PAPER
        });
        shapes.push(Topology {
            wiring,
            ..MAX_TOPOLOGY
        });
    }
    for _ in 0..60 {
        shapes.push(Topology {
            inputs: rng.random_range(1..=MAX_INPUTS as u8),
            hidden: rng.random_range(1..=MAX_HIDDEN as u8),
            outputs: rng.random_range(1..=MAX_OUTPUTS as u8),
            wiring: Wiring::ALL[rng.random_range(0..Wiring::ALL.len())],
        });
    }
    for topology in shapes {
        let bytes: Vec<u8> = (0..2 * topology.param_count())
            .map(|_| rng.random())
            .collect();
        let q = QuantWeights {
            hidden_shift: rng.random_range(0..=MAX_WEIGHT_SHIFT),
            output_shift: rng.random_range(0..=MAX_WEIGHT_SHIFT),
            bytes: &bytes,
        };
        let mut file = NetworkQ::new(topology, q).unwrap();
        let mut packed_weights = vec![[0i16; PACK_LANES]; PackedNet::groups(topology)];
        let packed = PackedNet::pack(topology, q, &mut packed_weights).unwrap();
        let mut state = NetState::new();
        let (h, o) = (topology.hidden as usize, topology.outputs as usize);
        let hidden: Vec<i16> = (0..h).map(|_| rng.random()).collect();
        let outputs: Vec<i16> = (0..o).map(|_| rng.random()).collect();
        file.set_state(&hidden, &outputs).unwrap();
        state.set(topology, &hidden, &outputs).unwrap();
        assert_eq!(state.get(topology), file.state());
        for step in 0..20 {
            if step == 10 {
                file.reset();
                state = NetState::new();
            }
            let inputs: Vec<i16> = (0..topology.inputs as usize)
                .map(|_| {
                    if step % 3 == 0 {
                        rng.random()
                    } else {
                        random_activation(&mut rng)
                    }
                })
                .collect();
            let expected = file.step(&inputs).unwrap().to_vec();
            let got = packed.step(&packed_weights, &mut state, &inputs).unwrap();
            assert_eq!(got, &expected[..], "{topology:?} step {step}");
            assert_eq!(
                state.get(topology),
                file.state(),
                "{topology:?} step {step}"
            );
        }
    }
}

#[test]
fn packed_rejects_short_buffers_and_wrong_inputs() {
    let t = Topology::DEFAULT;
    let bytes = vec![0u8; 2 * t.param_count()];
    let q = QuantWeights {
        hidden_shift: 0,
        output_shift: 0,
        bytes: &bytes,
    };
    let groups = PackedNet::groups(t);
    // 30 rows of 40 and 16 rows of 32 weights.
    assert_eq!(groups * PACK_LANES, 30 * 40 + 16 * 32);
    let mut short = vec![[0i16; PACK_LANES]; groups - 1];
    assert!(PackedNet::pack(t, q, &mut short).is_err());
    let mut weights = vec![[0i16; PACK_LANES]; groups];
    let packed = PackedNet::pack(t, q, &mut weights).unwrap();
    let mut state = NetState::new();
    assert!(
        packed
            .step(&weights[..groups - 1], &mut state, &[0; 8])
            .is_err()
    );
    assert!(packed.step(&weights, &mut state, &[0; 7]).is_err());
    assert!(state.set(t, &[0; 29], &[0; 16]).is_err());
    assert_eq!(packed.step(&weights, &mut state, &[0; 8]).unwrap(), [0; 16]);
}
