//! The fixed chain against the f32 reference, end to end.

use super::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Runs both chains over `signal` (one `[i16; 3]` per sample) and returns the largest
/// |fixed − round(f32 · 2¹⁴)| of the features in Q2.14 LSBs, per channel, plus the largest
/// filtered-sample difference in counts.
fn compare(params: &FeatureParams, signal: &[[i16; 3]]) -> ([i32; 3], f32, usize) {
    let mut fixed = FeatureExtractor::new(params).unwrap();
    let mut reference = FeatureExtractorF32::new(params).unwrap();
    let mut worst = [0i32; 3];
    let mut worst_filtered = 0f32;
    let mut frames = 0;
    for sample in signal {
        let a = fixed.push(sample).map(|f| [f[0], f[1], f[2]]);
        let b = reference.push_counts(sample).map(|f| [f[0], f[1], f[2]]);
        for ch in 0..3 {
            let y_fixed = fixed.latest_filtered()[ch] as f32 / 4096.0;
            worst_filtered = worst_filtered.max((y_fixed - reference.latest_filtered()[ch]).abs());
        }
        assert_eq!(a.is_some(), b.is_some());
        if let (Some(a), Some(b)) = (a, b) {
            frames += 1;
            for ch in 0..3 {
                assert!((-16384..=16384).contains(&a[ch]));
                let r = libm::roundf(b[ch] * 16384.0) as i32;
                worst[ch] = worst[ch].max((i32::from(a[ch]) - r).abs());
            }
        }
    }
    (worst, worst_filtered, frames)
}

/// Q2.14 LSBs per count of window sum for a channel: d x / d iemg = 4 / (emgmax·TEMG·(1 +
/// iemgmax)), times 2¹⁴.
fn lsb_per_count(params: &FeatureParams, ch: usize) -> f64 {
    4.0 * 16384.0
        / (f64::from(params.emgmax)
            * f64::from(params.temg)
            * (1.0 + f64::from(params.iemgmax[ch])))
}

/// L1 norm of the impulse response of the feedback part 1/A(z) of the high-pass: the gain
/// from a per-sample rounding error to the output (≈ 85 at 50 Hz / 2667.683 Hz, growing as
/// (rate/fc)²; 1 with the filter off).
fn feedback_gain(params: &FeatureParams) -> f64 {
    let Some(c) = HighpassCoeffsF32::design(params.rate, params.highpass_hz).unwrap() else {
        return 1.0;
    };
    let (a1, a2) = (f64::from(c.a1), f64::from(c.a2));
    let (mut y1, mut y2, mut sum) = (0.0f64, 0.0f64, 0.0f64);
    for n in 0..200_000 {
        let y = if n == 0 { 1.0 } else { 0.0 } - a1 * y1 - a2 * y2;
        sum += y.abs();
        (y2, y1) = (y1, y);
    }
    sum
}

/// Largest difference of a filtered sample between the chains, in counts: the feedback gain
/// times the per-sample rounding of both, 2⁻¹³ counts (Q12) for the fixed filter plus about
/// 3 · 2⁻²⁴ of a 20 000-count output for f32, rounded up to 6·10⁻⁴.
fn filtered_bound(params: &FeatureParams) -> f32 {
    (feedback_gain(params) * 6e-4) as f32
}

/// The bound asserted on a feature: the window sum may differ by TEMG · (1/32 count of Q4
/// rounding + the filtered-sample bound), converted to LSBs, plus 1 LSB for the two final
/// roundings.
fn bound(params: &FeatureParams, ch: usize) -> i32 {
    let sum_err = f64::from(params.temg) * (1.0 / 32.0 + f64::from(filtered_bound(params)));
    (sum_err * lsb_per_count(params, ch)).ceil() as i32 + 1
}

fn params() -> FeatureParams {
    let mut p = FeatureParams::paper_default(3);
    p.iemgmax[0] = 1.0;
    p.iemgmax[1] = 0.0;
    p.iemgmax[2] = -0.8;
    p
}

/// Synthetic surface EMG in ADC counts: Gaussian noise shaped by a one-pole low-pass
/// (≈ 150 Hz corner), bursts of contraction (σ 1500 counts) between rests (σ 20), plus the
/// junk the high-pass is there for: 300 counts DC, 400 counts of 2 Hz motion artefact,
/// 60 counts of 50 Hz hum; clipped to the 14-bit range.
fn emg_like(seed: u64, samples: usize) -> std::vec::Vec<[i16; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0f64, 1.0).unwrap();
    let fs = 2667.683;
    let alpha = 1.0 - (-2.0 * core::f64::consts::PI * 150.0 / fs).exp();
    let mut shaped = [0.0f64; 3];
    let gain = [1.0, 0.6, 0.25];
    (0..samples)
        .map(|n| {
            let t = n as f64 / fs;
            let contracting = (t * 2.0) as u64 % 2 == 1; // 0.5 s blocks
            let sigma = if contracting { 1500.0 } else { 20.0 };
            let mut out = [0i16; 3];
            for ch in 0..3 {
                let white = normal.sample(&mut rng) * sigma / alpha.sqrt() * gain[ch];
                shaped[ch] += alpha * (white - shaped[ch]);
                let junk = 300.0
                    + 400.0 * (2.0 * core::f64::consts::PI * 2.0 * t).sin()
                    + 60.0 * (2.0 * core::f64::consts::PI * 50.0 * t).sin();
                out[ch] = (shaped[ch] + junk).round().clamp(-8192.0, 8191.0) as i16;
            }
            out
        })
        .collect()
}

#[test]
fn fixed_tracks_f32_on_emg_like_signals() {
    let p = params();
    let signal = emg_like(7, 40_000);
    let (worst, worst_filtered, frames) = compare(&p, &signal);
    assert_eq!(frames, 8000);
    std::eprintln!(
        "EMG-like: max error {worst:?} LSB (bound {:?}), filtered {worst_filtered} counts \
         (bound {}), feedback gain {}",
        [bound(&p, 0), bound(&p, 1), bound(&p, 2)],
        filtered_bound(&p),
        feedback_gain(&p)
    );
    for (ch, &w) in worst.iter().enumerate() {
        assert!(w <= bound(&p, ch), "ch {ch}: {w} > {}", bound(&p, ch));
    }
    assert!(worst_filtered < filtered_bound(&p), "{worst_filtered}");
}

#[test]
fn fixed_tracks_f32_on_random_signals() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut p = params();
    let mut worst_all = [0i32; 3];
    for (round, highpass) in [50u16, 0, 20].into_iter().enumerate() {
        p.highpass_hz = highpass;
        // Random amplitude per 100-sample block, so that windows span quiet and full scale.
        let mut amp = 0i16;
        let signal: std::vec::Vec<[i16; 3]> = (0..20_000)
            .map(|n| {
                if n % 100 == 0 {
                    amp = [8191, 2000, 300, 20][rng.random_range(0..4usize)];
                }
                let mut s = [0i16; 3];
                for v in &mut s {
                    *v = rng.random_range(-amp..=amp).max(-8192);
                }
                s
            })
            .collect();
        let (worst, worst_filtered, frames) = compare(&p, &signal);
        assert_eq!(frames, 4000, "round {round}");
        for ch in 0..3 {
            assert!(
                worst[ch] <= bound(&p, ch),
                "hp {highpass} ch {ch}: {}",
                worst[ch]
            );
            worst_all[ch] = worst_all[ch].max(worst[ch]);
        }
        std::eprintln!(
            "random, high-pass {highpass} Hz: max error {worst:?} LSB (bound {:?}), filtered \
             {worst_filtered} counts (bound {})",
            [bound(&p, 0), bound(&p, 1), bound(&p, 2)],
            filtered_bound(&p)
        );
        assert!(
            worst_filtered < filtered_bound(&p),
            "hp {highpass}: {worst_filtered}"
        );
    }
    assert!(
        worst_all.iter().any(|&w| w > 0),
        "the comparison must see rounding"
    );
}

#[test]
fn frames_come_every_temg_samples_with_channels_independent() {
    let mut p = FeatureParams::paper_default(2);
    p.highpass_hz = 0;
    p.temg = 4;
    let mut ex = FeatureExtractor::new(&p).unwrap();
    assert_eq!(ex.channels(), 2);
    let mut frames = std::vec::Vec::new();
    for n in 0..12 {
        // Channel 0: |x| = 4096 always (half scale); channel 1 silent, then full scale.
        let x1 = if n < 8 {
            0
        } else {
            8192i32.min(i16::MAX as i32) as i16
        };
        let x0 = if n % 2 == 0 { 4096 } else { -4096 };
        if let Some(f) = ex.push(&[x0, x1, 1234]) {
            frames.push([f[0], f[1]]);
            assert_eq!(f.len(), 2);
        }
    }
    assert_eq!(frames, [[0, -16384], [0, -16384], [0, 16384]]);
    assert_eq!(ex.latest_iemg_sums(), &[4 * 4096 * 16, 4 * 8192 * 16]);
    assert_eq!(&*ex.latest_iemg_nm(), &[0, 16384]);
    assert_eq!(ex.latest_frame(), &[0, 16384]);
    // A short sample reads the missing channel as 0.
    for _ in 0..4 {
        ex.push(&[100]);
    }
    assert_eq!(ex.latest_iemg_sums()[1], 0);
    ex.reset();
    assert_eq!(ex.latest_frame(), &[0, 0]);
    assert!(ex.push(&[1, 1]).is_none());
}

#[test]
fn extractors_reject_invalid_params() {
    let mut p = FeatureParams::paper_default(3);
    p.temg = 0;
    assert_eq!(
        FeatureExtractor::new(&p).err(),
        Some(FeatureParamsError::TemgOutOfRange { temg: 0 })
    );
    p.temg = 5;
    p.highpass_hz = 2000;
    assert_eq!(
        FeatureExtractorF32::new(&p).err(),
        Some(FeatureParamsError::HighpassNotBelowNyquist { highpass_hz: 2000 })
    );
}

#[test]
fn extreme_i16_input_saturates_features_without_panicking() {
    let mut p = FeatureParams::paper_default(MAX_CHANNELS as u8);
    p.temg = TEMG_MAX;
    p.emgmax = 1;
    for v in p.iemgmax.iter_mut() {
        *v = -0.999_999;
    }
    for highpass in [0, 50] {
        p.highpass_hz = highpass;
        let mut ex = FeatureExtractor::new(&p).unwrap();
        let mut frames = 0;
        for n in 0..10_000 {
            let x = if (n / 7) % 2 == 0 { i16::MAX } else { i16::MIN };
            if let Some(f) = ex.push(&[x; MAX_CHANNELS]) {
                frames += 1;
                assert!(f.iter().all(|&v| v == 16384));
            }
        }
        assert_eq!(frames, 10_000 / 64);
        assert!(ex.latest_iemg_nm().iter().all(|&v| v == i16::MAX));
    }
}

#[test]
fn push_sums_then_update_frame_is_push() {
    // The firmware's split (sums per sample, scaling per tick) gives push's frames.
    let mut p = FeatureParams::paper_default(3);
    p.iemgmax = [0.4, -0.7, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut whole = FeatureExtractor::new(&p).unwrap();
    let mut split = FeatureExtractor::new(&p).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // Before any window: every latest value is 0, and scaling keeps the frame 0.
    assert_eq!(split.update_frame(), &[0, 0, 0]);
    assert_eq!(&*split.latest_iemg_nm(), &[0, 0, 0]);
    assert_eq!(split.latest_iemg_sums(), &[0, 0, 0]);
    assert_eq!(&*split.latest_filtered(), &[0, 0, 0]);
    let mut windows = 0;
    for n in 0..5_000 {
        let sample: [i16; 3] = [rng.random(), rng.random_range(-300..300), 0];
        let frame = whole.push(&sample).map(<[i16]>::to_vec);
        let window = split.push_sums(&sample);
        assert_eq!(window, frame.is_some(), "sample {n}");
        assert_eq!(&*split.latest_filtered(), &*whole.latest_filtered());
        if n % 27 == 0 || window {
            assert_eq!(split.latest_iemg_sums(), whole.latest_iemg_sums());
            assert_eq!(split.latest_iemg_nm(), whole.latest_iemg_nm());
            // Scaling when asked, not at the window: the same frame.
            assert_eq!(split.update_frame(), whole.latest_frame(), "sample {n}");
        }
        if let Some(frame) = frame {
            windows += 1;
            assert_eq!(frame, whole.latest_frame());
        }
    }
    assert_eq!(windows, 1000);
    split.reset();
    assert_eq!(split.update_frame(), &[0, 0, 0]);
    assert_eq!(&*split.latest_iemg_nm(), &[0, 0, 0]);
    assert_eq!(&*split.latest_filtered(), &[0, 0, 0]);
}
