//! The built-in synthetic participants A–F (docs/method.md §6.3: the paper's recordings are
//! not public). Deterministic from (participant, seed); raw `i16` samples at 2667.683 Hz in
//! the 14-bit range, in the paper's layout.
//!
//! # The model
//! Surface EMG is the sum of many motor-unit action potential trains: to a good
//! approximation Gaussian noise whose spectrum is band-limited (≈ 20–450 Hz) and whose
//! amplitude follows the muscle's activation. Per sample `n` (time `t = n/fs`):
//!
//! - **Sources.** Three muscle groups under the paper's electrodes (§3.2.1): `FD` finger
//!   flexors (palmaris longus, FCU, FDS: ch1), `ED` extensors (extensor digitorum, ECRB: ch2),
//!   `FP` wrist flexor / pronator (FCR, pronator teres: ch3). Each has its own carrier
//!   `z_s(t)`: white Gaussian noise through a 2nd-order Butterworth high-pass at 20 Hz and a
//!   2nd-order Butterworth low-pass at 450 Hz, scaled to unit variance by the cascade's
//!   impulse-response energy (computed, not fitted), after a 4096-sample warm-up.
//! - **Activation.** Each block of the recording is one motion; its target activation per
//!   source (fraction of maximal contraction) is the participant's `grasp` or `open` row:
//!   flexor-dominant grasp, extensor-dominant open, with co-contraction of the antagonist.
//!   The activation `a_s` follows the target with first-order muscle dynamics (time constant
//!   40 ms rising, 70 ms falling, from a rest tone of 0.02 at the start), so a block begins
//!   with the transition from the previous motion. It is modulated by `1 + φ·u_s(t)`
//!   (clamped at 0), `u_s` unit-variance Gaussian noise low-passed at 2 Hz (force
//!   fluctuation, φ per participant).
//! - **Fatigue and drift.** Every channel's amplitude is scaled by
//!   `(1 − fatigue·n/N)·(1 + 0.05·sin(2π t/7 s + ψ))`: a slow linear decline over the
//!   recording and a slow wander (electrode contact, posture).
//! - **Channels.** `emg_c = G·g_c·drift·Σ_s M[c][s]·a_s·z_s + σ_n·w_c + h·sin(2π·50 Hz·t + ψ_c)`:
//!   `G` the participant's gain (RMS counts at full activation), `g_c` per-channel gain
//!   (skin, electrode), `M` the channel mix with cross-talk (the same carriers reach
//!   several electrodes, so channels are correlated as real cross-talk is), `σ_n` white
//!   amplifier noise, `h` the residual mains hum left by the hardware notch (the software
//!   50 Hz high-pass attenuates it by a further 3 dB at 50 Hz and more below). No DC: the
//!   hardware band-pass (1–1000 Hz, Table 1d) removes it. Rounded and clamped to the
//!   14-bit range `-8192..=8191`.
//! - **Participants.** A–E have three electrodes, F (a child with a forearm deficiency) two,
//!   flexor and extensor, placed close together on a small residual limb: lower gain, more
//!   cross-talk, weaker separation. The traits are fixed per participant (the table in
//!   [`traits`]); the seed only draws the noise (carriers, fluctuation, amplifier noise,
//!   phases), so "several noise seeds" means the same person measured again.
//! - **Layout.** [`PAPER_BLOCKS`] blocks of [`PAPER_BLOCK_FRAMES`] iEMG frames (×
//!   TEMG = 5 samples), alternating, grasp first: the paper's 3200 frames per channel. The
//!   block length is an option, e.g. for realtime sequences without cycling.
use std::f64::consts::TAU;

use anyhow::bail;
use myogrip_shared::emg::{MAX_CHANNELS, PAPER_EMGMAX, PAPER_RATE, PAPER_TEMG};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal, StandardUniform};

use super::{EmgRecording, Motion, MotionBlock};

/// iEMG frames per measured block (paper §3.2.1: "200 iEMGs").
pub const PAPER_BLOCK_FRAMES: usize = 200;
/// Blocks per recording: 3200 frames / 200.
pub const PAPER_BLOCKS: usize = 16;
/// The 14-bit ADC's range.
pub const ADC_MIN: i16 = -8192;
pub const ADC_MAX: i16 = 8191;

const SOURCES: usize = 3;
const REST_ACTIVATION: f64 = 0.02;
const TAU_RISE_S: f64 = 0.040;
const TAU_FALL_S: f64 = 0.070;
const FLUCTUATION_HZ: f64 = 2.0;
const CARRIER_LOW_HZ: f64 = 20.0;
const CARRIER_HIGH_HZ: f64 = 450.0;
const WARM_UP: usize = 4096;
const DRIFT_DEPTH: f64 = 0.05;
const DRIFT_PERIOD_S: f64 = 7.0;
const MAINS_HZ: f64 = 50.0;

/// A built-in synthetic participant (paper §3.2.1: A–E able-bodied adults, F a child).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Participant {
    A,
    B,
    C,
    D,
    E,
    F,
}

impl Participant {
    pub const ALL: [Participant; 6] = [
        Participant::A,
        Participant::B,
        Participant::C,
        Participant::D,
        Participant::E,
        Participant::F,
    ];

    pub fn letter(self) -> char {
        ['A', 'B', 'C', 'D', 'E', 'F'][self as usize]
    }

    /// `A`..`F` (either case).
    pub fn parse(text: &str) -> anyhow::Result<Participant> {
        let upper = text.trim().to_ascii_uppercase();
        match Participant::ALL
            .iter()
            .find(|p| upper == p.letter().to_string())
        {
            Some(&p) => Ok(p),
            None => bail!("participant {text:?}: the built-in participants are A to F"),
        }
    }

    /// EMG channels: 3 for A–E, 2 for F (docs/method.md §5).
    pub fn channels(self) -> u8 {
        traits(self).channels
    }
}

/// Layout and options of a generated recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyntheticOptions {
    /// iEMG frames (of TEMG = 5 samples) per block.
    pub block_frames: usize,
    /// Blocks, alternating grasp / open, grasp first.
    pub blocks: usize,
    /// Include the residual 50 Hz hum.
    pub hum: bool,
}

impl Default for SyntheticOptions {
    /// The paper's layout: 16 blocks of 200 frames, with hum.
    fn default() -> Self {
        SyntheticOptions {
            block_frames: PAPER_BLOCK_FRAMES,
            blocks: PAPER_BLOCKS,
            hum: true,
        }
    }
}

/// A participant's fixed traits (see the module docs for each symbol).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traits {
    pub channels: u8,
    /// `G`: RMS counts of a channel at full activation through mix weight 1.
    pub gain: f64,
    /// `g_c` per channel.
    pub channel_gain: [f64; SOURCES],
    /// `M[channel][source]`, sources FD, ED, FP.
    pub mix: [[f64; SOURCES]; SOURCES],
    /// Target activation per source while grasping / opening.
    pub grasp: [f64; SOURCES],
    pub open: [f64; SOURCES],
    /// `φ`: depth of the force fluctuation.
    pub fluctuation: f64,
    /// Fractional amplitude lost over the recording.
    pub fatigue: f64,
    /// `σ_n`: amplifier noise, RMS counts.
    pub noise_rms: f64,
    /// `h`: residual hum amplitude, counts.
    pub hum_counts: f64,
}

/// The participants' traits. Chosen by hand to span plausible subjects: A typical; B strong
/// with more cross-talk; C weak signals (more relative noise); D noisy electrodes and more
/// hum; E strong co-contraction (less separable motions); F a child's residual limb.
pub fn traits(participant: Participant) -> Traits {
    match participant {
        Participant::A => Traits {
            channels: 3,
            gain: 2400.0,
            channel_gain: [1.0, 0.85, 0.7],
            mix: [[1.0, 0.12, 0.30], [0.18, 1.0, 0.08], [0.40, 0.15, 1.0]],
            grasp: [0.55, 0.12, 0.35],
            open: [0.10, 0.50, 0.15],
            fluctuation: 0.15,
            fatigue: 0.08,
            noise_rms: 8.0,
            hum_counts: 6.0,
        },
        Participant::B => Traits {
            channels: 3,
            gain: 3000.0,
            channel_gain: [0.9, 1.0, 0.8],
            mix: [[1.0, 0.22, 0.40], [0.28, 1.0, 0.15], [0.50, 0.25, 1.0]],
            grasp: [0.60, 0.15, 0.40],
            open: [0.12, 0.55, 0.20],
            fluctuation: 0.12,
            fatigue: 0.10,
            noise_rms: 7.0,
            hum_counts: 5.0,
        },
        Participant::C => Traits {
            channels: 3,
            gain: 1300.0,
            channel_gain: [1.0, 1.1, 0.9],
            mix: [[1.0, 0.10, 0.25], [0.15, 1.0, 0.10], [0.35, 0.12, 1.0]],
            grasp: [0.50, 0.10, 0.30],
            open: [0.08, 0.45, 0.12],
            fluctuation: 0.18,
            fatigue: 0.06,
            noise_rms: 9.0,
            hum_counts: 6.0,
        },
        Participant::D => Traits {
            channels: 3,
            gain: 2000.0,
            channel_gain: [0.8, 0.9, 1.0],
            mix: [[1.0, 0.15, 0.35], [0.20, 1.0, 0.12], [0.45, 0.18, 1.0]],
            grasp: [0.55, 0.14, 0.38],
            open: [0.12, 0.50, 0.18],
            fluctuation: 0.20,
            fatigue: 0.12,
            noise_rms: 18.0,
            hum_counts: 20.0,
        },
        Participant::E => Traits {
            channels: 3,
            gain: 2200.0,
            channel_gain: [1.0, 0.9, 0.85],
            mix: [[1.0, 0.18, 0.35], [0.22, 1.0, 0.12], [0.45, 0.20, 1.0]],
            grasp: [0.50, 0.25, 0.35],
            open: [0.22, 0.45, 0.22],
            fluctuation: 0.15,
            fatigue: 0.09,
            noise_rms: 8.0,
            hum_counts: 6.0,
        },
        Participant::F => Traits {
            channels: 2,
            gain: 1100.0,
            channel_gain: [1.0, 0.9, 0.0],
            mix: [[1.0, 0.30, 0.45], [0.35, 1.0, 0.10], [0.0, 0.0, 0.0]],
            grasp: [0.45, 0.18, 0.30],
            open: [0.15, 0.40, 0.12],
            fluctuation: 0.20,
            fatigue: 0.12,
            noise_rms: 10.0,
            hum_counts: 8.0,
        },
    }
}

/// A participant's recording in the paper's layout.
pub fn recording(participant: Participant, seed: u64) -> EmgRecording {
    recording_with(participant, seed, &SyntheticOptions::default())
}

/// A participant's recording with the given layout (`blocks` 0 gives an empty recording).
pub fn recording_with(
    participant: Participant,
    seed: u64,
    options: &SyntheticOptions,
) -> EmgRecording {
    let traits = traits(participant);
    let block_len = options.block_frames * usize::from(PAPER_TEMG);
    let blocks: Vec<MotionBlock> = (0..options.blocks)
        .map(|i| MotionBlock {
            motion: if i % 2 == 0 {
                Motion::Grasp
            } else {
                Motion::Open
            },
            start: i * block_len,
            len: block_len,
        })
        .collect();
    let samples = generate(&traits, &blocks, options.hum, rng(participant, seed));
    EmgRecording {
        rate: PAPER_RATE,
        channels: traits.channels,
        samples,
        blocks,
        source: format!(
            "synthetic participant {}, seed {seed}",
            participant.letter()
        ),
        full_scale: PAPER_EMGMAX,
    }
}

/// ChaCha8 keyed by the seed, the participant and the generator's name.
fn rng(participant: Participant, seed: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8] = participant.letter() as u8;
    key[16..].copy_from_slice(b"myogrip-emg-gen1");
    ChaCha8Rng::from_seed(key)
}

fn generate(
    traits: &Traits,
    blocks: &[MotionBlock],
    hum: bool,
    mut rng: ChaCha8Rng,
) -> Vec<[i16; MAX_CHANNELS]> {
    let fs = PAPER_RATE.hz();
    let dt = 1.0 / fs;
    let total: usize = blocks.iter().map(|b| b.len).sum();
    let channels = usize::from(traits.channels);
    // Phases first, then every Gaussian draw from the same stream, in a fixed order.
    let mut phase = || -> f64 {
        let u: f64 = StandardUniform.sample(&mut rng);
        TAU * u
    };
    let drift_phase = phase();
    let hum_phase: [f64; SOURCES] = [phase(), phase(), phase()];
    let mut normal = move || -> f64 { StandardNormal.sample(&mut rng) };

    let mut carriers = [Carrier::new(fs); SOURCES];
    let fluct_alpha = 1.0 - (-TAU * FLUCTUATION_HZ * dt).exp();
    // Stationary std of the one-pole low-pass of unit white noise: sqrt(α/(2−α)).
    let fluct_std = (fluct_alpha / (2.0 - fluct_alpha)).sqrt();
    let mut fluct = [0.0f64; SOURCES];
    for _ in 0..WARM_UP {
        for s in 0..SOURCES {
            carriers[s].next(normal());
            fluct[s] += fluct_alpha * (normal() - fluct[s]);
        }
    }
    let rise = 1.0 - (-dt / TAU_RISE_S).exp();
    let fall = 1.0 - (-dt / TAU_FALL_S).exp();
    let mut activation = [REST_ACTIVATION; SOURCES];
    let mut out = Vec::with_capacity(total);
    for block in blocks {
        let target = match block.motion {
            Motion::Grasp => traits.grasp,
            Motion::Open => traits.open,
        };
        for n in block.start..block.start + block.len {
            let t = n as f64 * dt;
            let mut source = [0.0f64; SOURCES];
            for s in 0..SOURCES {
                let rate = if target[s] > activation[s] {
                    rise
                } else {
                    fall
                };
                activation[s] += (target[s] - activation[s]) * rate;
                fluct[s] += fluct_alpha * (normal() - fluct[s]);
                let level =
                    activation[s] * (1.0 + traits.fluctuation * fluct[s] / fluct_std).max(0.0);
                source[s] = level * carriers[s].next(normal());
            }
            let drift = (1.0 - traits.fatigue * n as f64 / total.max(1) as f64)
                * (1.0 + DRIFT_DEPTH * (TAU * t / DRIFT_PERIOD_S + drift_phase).sin());
            let mut row = [0i16; MAX_CHANNELS];
            for (c, value) in row.iter_mut().enumerate().take(channels) {
                let muscle: f64 = (0..SOURCES).map(|s| traits.mix[c][s] * source[s]).sum();
                let mut x = traits.gain * traits.channel_gain[c] * drift * muscle
                    + traits.noise_rms * normal();
                if hum {
                    x += traits.hum_counts * (TAU * MAINS_HZ * t + hum_phase[c]).sin();
                }
                // Clamped into the 14-bit range first, so the cast is exact.
                *value = x.round().clamp(f64::from(ADC_MIN), f64::from(ADC_MAX)) as i16;
            }
            out.push(row);
        }
    }
    out
}

/// 2nd-order Butterworth section, direct form I, f64 (config-time host code).
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl Biquad {
    /// Bilinear transform with pre-warping, Q = 1/√2.
    fn butterworth(fs: f64, fc: f64, high_pass: bool) -> Biquad {
        let k = (std::f64::consts::PI * fc / fs).tan();
        let q_inv = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + k * q_inv + k * k);
        let b = if high_pass {
            [norm, -2.0 * norm, norm]
        } else {
            let b0 = k * k * norm;
            [b0, 2.0 * b0, b0]
        };
        let a = [2.0 * (k * k - 1.0) * norm, (1.0 - k * q_inv + k * k) * norm];
        Biquad {
            b,
            a,
            x: [0.0; 2],
            y: [0.0; 2],
        }
    }

    fn next(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// Unit-variance Gaussian noise band-limited to 20–450 Hz.
#[derive(Clone, Copy, Debug)]
struct Carrier {
    high_pass: Biquad,
    low_pass: Biquad,
    scale: f64,
}

impl Carrier {
    fn new(fs: f64) -> Carrier {
        let mut carrier = Carrier {
            high_pass: Biquad::butterworth(fs, CARRIER_LOW_HZ, true),
            low_pass: Biquad::butterworth(fs, CARRIER_HIGH_HZ, false),
            scale: 1.0,
        };
        // Output variance for unit white input = Σ h[n]² (the impulse response's energy);
        // 8192 samples: the slowest pole (20 Hz) has decayed by far more than 10⁻¹⁰.
        let mut probe = carrier;
        let energy: f64 = (0..8192)
            .map(|n| probe.next(if n == 0 { 1.0 } else { 0.0 }).powi(2))
            .sum();
        carrier.scale = 1.0 / energy.sqrt();
        carrier
    }

    fn next(&mut self, white: f64) -> f64 {
        self.scale * self.low_pass.next(self.high_pass.next(white))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carrier_has_unit_variance_and_its_band() {
        let fs = PAPER_RATE.hz();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut carrier = Carrier::new(fs);
        let n = 200_000;
        let xs: Vec<f64> = (0..n)
            .map(|_| carrier.next(StandardNormal.sample(&mut rng)))
            .collect();
        let var = xs[WARM_UP..].iter().map(|x| x * x).sum::<f64>() / (n - WARM_UP) as f64;
        assert!((var - 1.0).abs() < 0.03, "variance {var}");
        // Power at 5 Hz and 1000 Hz is far below the pass band's (single-bin DFT).
        let power = |f: f64| {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, x) in xs.iter().enumerate() {
                let w = TAU * f * i as f64 / fs;
                re += x * w.cos();
                im += x * w.sin();
            }
            (re * re + im * im) / n as f64
        };
        let pass = (power(100.0) + power(150.0) + power(200.0)) / 3.0;
        assert!(power(3.0) < pass / 20.0, "{} vs {pass}", power(3.0));
        assert!(power(1100.0) < pass / 5.0, "{} vs {pass}", power(1100.0));
    }

    #[test]
    fn butterworth_gain_is_minus_3_db_at_cutoff() {
        let fs = 2667.683;
        for high_pass in [true, false] {
            let fc = if high_pass { 20.0 } else { 450.0 };
            let mut f = Biquad::butterworth(fs, fc, high_pass);
            // Steady-state amplitude of a sine at fc.
            let n = 40_000;
            let peak = (0..n)
                .map(|i| f.next((TAU * fc * i as f64 / fs).sin()))
                .skip(n / 2)
                .fold(0.0f64, |m, y| m.max(y.abs()));
            assert!(
                (peak - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01,
                "{peak}"
            );
        }
    }
}
