//! The paper's data layout (docs/method.md §6.3): segments, the dataset split, order within a
//! motion, both time bases, cycling notes, calibration and the synthetic participants.
use myogrip_shared::emg::{
    CalibrationStatistic, FeatureExtractor, FeatureParams, MAX_CHANNELS, PAPER_EMGMAX,
    tick_sample_index,
};
use myogrip_shared::model::TimeBase;
use myogrip_shared::units::MilliHertz;
use myogrip_world::emg_data::layout::dataset_ranges;
use myogrip_world::emg_data::synthetic::{self, Participant, SyntheticOptions, traits};
use myogrip_world::emg_data::{
    Dataset, EmgInputs, EmgRecording, Motion, MotionBlock, SEQUENCE_STEPS, Segment, Sequence, Unit,
    calibrate, prepare, segments, step_motions,
};

const PERIOD_US: u32 = 10_000;

fn seg(motion: Motion, steps: usize) -> Segment {
    Segment { motion, steps }
}

#[test]
fn sequence_segments_are_the_spec_decisions() {
    use Motion::{Grasp as G, Open as O};
    assert_eq!(
        segments(Sequence::One),
        [
            seg(G, 300),
            seg(O, 300),
            seg(G, 200),
            seg(O, 200),
            seg(G, 100),
            seg(O, 100)
        ]
    );
    assert_eq!(segments(Sequence::Two), [seg(G, 750), seg(O, 450)]);
    for sequence in [Sequence::One, Sequence::Two] {
        let motions = step_motions(sequence);
        assert_eq!(motions.len(), SEQUENCE_STEPS);
        assert_eq!(SEQUENCE_STEPS, 1200);
    }
    let two = step_motions(Sequence::Two);
    assert!(two[..750].iter().all(|&m| m == G) && two[750..].iter().all(|&m| m == O));
    let one = step_motions(Sequence::One);
    // Switch points (0-based index of the first step of each segment): 300, 600, 800, 1000, 1100.
    for (i, pair) in one.windows(2).enumerate() {
        let switch = [299, 599, 799, 999, 1099].contains(&i);
        assert_eq!(pair[0] != pair[1], switch, "index {i}");
    }
    assert_eq!(one[0], G);
}

/// The paper's layout, 16 blocks × 1000 samples alternating from grasp, with sample `n`
/// of channel 0 equal to `n mod 30000` so positions can be read back.
fn indexed_recording() -> EmgRecording {
    let blocks = (0..16)
        .map(|i| MotionBlock {
            motion: if i % 2 == 0 {
                Motion::Grasp
            } else {
                Motion::Open
            },
            start: i * 1000,
            len: 1000,
        })
        .collect();
    EmgRecording {
        rate: MilliHertz::new(2_667_683),
        channels: 1,
        samples: (0..16_000)
            .map(|n| {
                let mut row = [0i16; MAX_CHANNELS];
                row[0] = n as i16;
                row
            })
            .collect(),
        blocks,
        source: "indexed".into(),
        full_scale: PAPER_EMGMAX,
    }
}

#[test]
fn dataset_split_is_the_papers_in_order_halves() {
    let rec = indexed_recording();
    // Grasp blocks start at 0, 2000, …, 14000; dataset 1 holds the first four.
    let r = |d, m| dataset_ranges(&rec, 5, d, m);
    assert_eq!(
        r(Dataset::One, Motion::Grasp),
        [0..1000, 2000..3000, 4000..5000, 6000..7000]
    );
    assert_eq!(
        r(Dataset::One, Motion::Open),
        [1000..2000, 3000..4000, 5000..6000, 7000..8000]
    );
    assert_eq!(
        r(Dataset::Two, Motion::Grasp),
        [8000..9000, 10000..11000, 12000..13000, 14000..15000]
    );
    assert_eq!(
        r(Dataset::Two, Motion::Open),
        [9000..10000, 11000..12000, 13000..14000, 15000..16000]
    );
    // Dataset 1 is exactly frames 1–1600 (samples 0..8000), dataset 2 frames 1601–3200.
    let mut d1: Vec<_> = [Motion::Grasp, Motion::Open]
        .into_iter()
        .flat_map(|m| r(Dataset::One, m))
        .collect();
    d1.sort_by_key(|x| x.start);
    assert!(d1.windows(2).all(|w| w[0].end == w[1].start));
    assert_eq!((d1[0].start, d1[7].end), (0, 8000));
}

#[test]
fn uneven_blocks_split_on_whole_windows() {
    // Grasp: 23 samples = 4 windows (+3 unused) → 2 + 2 windows; open: 7 = 1 window → 0 + 1.
    let rec = EmgRecording {
        rate: MilliHertz::new(1_000_000),
        channels: 1,
        samples: vec![[0; MAX_CHANNELS]; 30],
        blocks: vec![
            MotionBlock {
                motion: Motion::Grasp,
                start: 0,
                len: 23,
            },
            MotionBlock {
                motion: Motion::Open,
                start: 23,
                len: 7,
            },
        ],
        source: "uneven".into(),
        full_scale: PAPER_EMGMAX,
    };
    let spans = |d, m| -> Vec<(usize, usize)> {
        dataset_ranges(&rec, 5, d, m)
            .into_iter()
            .map(|r| (r.start, r.end))
            .collect()
    };
    assert_eq!(spans(Dataset::One, Motion::Grasp), [(0, 10)]);
    assert_eq!(spans(Dataset::Two, Motion::Grasp), [(10, 20)]);
    assert_eq!(spans(Dataset::One, Motion::Open), []);
    assert_eq!(spans(Dataset::Two, Motion::Open), [(23, 28)]);
    let mut params = FeatureParams::paper_default(1);
    params.rate = MilliHertz::new(1_000_000);
    let err = EmgInputs::build(
        &rec,
        &params,
        Dataset::One,
        Sequence::Two,
        TimeBase::Paper,
        PERIOD_US,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("open EMG holds 7 samples"), "{err}");
    assert!(err.contains("at least 10 samples"), "{err}");
}

/// The index of the recorded frame (0..3200) that the `i`-th frame of `motion` in `dataset`
/// is: motion frames of one dataset come from 4 blocks of 200, every other block.
fn recorded_frame(dataset: Dataset, motion: Motion, i: usize) -> usize {
    let i = i % 800;
    let base = if dataset == Dataset::Two { 1600 } else { 0 };
    let open = if motion == Motion::Open { 200 } else { 0 };
    base + 400 * (i / 200) + open + i % 200
}

fn participant_a() -> (EmgRecording, FeatureParams) {
    let rec = synthetic::recording(Participant::A, 1);
    let params = calibrate(
        &rec,
        &FeatureParams::paper_default(3),
        Dataset::One,
        CalibrationStatistic::Max,
    )
    .unwrap();
    (rec, params)
}

#[test]
fn paper_time_base_consumes_recorded_frames_in_order() {
    let (rec, params) = participant_a();
    // The frames as measured: one extractor over the recording in recorded order.
    let mut ex = FeatureExtractor::new(&params).unwrap();
    let frames: Vec<Vec<i16>> = rec
        .samples
        .iter()
        .filter_map(|s| ex.push(&s[..3]).map(<[i16]>::to_vec))
        .collect();
    assert_eq!(frames.len(), 3200);
    for (dataset, sequence) in [
        (Dataset::One, Sequence::One),
        (Dataset::Two, Sequence::One),
        (Dataset::Two, Sequence::Two),
    ] {
        let inputs =
            EmgInputs::build(&rec, &params, dataset, sequence, TimeBase::Paper, PERIOD_US).unwrap();
        assert_eq!(inputs.steps(), 1200);
        assert!(inputs.notes().is_empty(), "{:?}", inputs.notes());
        // Per motion, the i-th step of that motion uses the i-th frame of the motion.
        let mut used = [0usize; 2];
        for step in 0..1200 {
            let motion = inputs.motion(step).unwrap();
            let frame = recorded_frame(dataset, motion, used[motion.index()]);
            used[motion.index()] += 1;
            assert_eq!(
                inputs.features(step),
                &frames[frame][..],
                "{dataset:?} step {}",
                step + 1
            );
            assert_eq!(inputs.sources()[step] as usize, frame * 5);
        }
        let expected = match sequence {
            Sequence::One => [600, 600],
            Sequence::Two => [750, 450],
        };
        assert_eq!(used, expected);
    }
}

#[test]
fn realtime_steps_see_the_extractor_at_the_tick_sample() {
    let (rec, params) = participant_a();
    let inputs = EmgInputs::build(
        &rec,
        &params,
        Dataset::Two,
        Sequence::Two,
        TimeBase::Realtime,
        PERIOD_US,
    )
    .unwrap();
    let sources = inputs.sources();
    let n = |k: u64| tick_sample_index(params.rate, PERIOD_US, k) as usize;
    assert_eq!(sources.len(), n(1200));
    // Order within a motion: the j-th sample of a motion is the j-th (cyclically) of its
    // dataset-2 blocks: block b of the motion starts at 8000 + 2000·b (+1000 for open).
    let mut taken = [0usize; 2];
    for k in 1..=1200u64 {
        let motion = inputs.motion(k as usize - 1).unwrap();
        for (offset, &src) in sources[n(k - 1)..n(k)].iter().enumerate() {
            let j = taken[motion.index()] % 4000;
            let open = if motion == Motion::Open { 1000 } else { 0 };
            let expected = 8000 + 2000 * (j / 1000) + open + j % 1000;
            assert_eq!(src as usize, expected, "step {k}, sample {offset}");
            taken[motion.index()] += 1;
        }
    }
    // n(750) = ceil(750 · 26.67683) = ceil(20007.62) = 20008 grasp samples;
    // n(1200) = ceil(32012.196) = 32013, so 12005 open samples.
    assert_eq!(taken, [20008, 12005]);
    // The features: a fresh extractor over the played stream, read at each tick's sample.
    let mut ex = FeatureExtractor::new(&params).unwrap();
    let mut k = 1;
    for (p, &src) in sources.iter().enumerate() {
        ex.push(&rec.samples[src as usize][..3]);
        if p + 1 == n(k) {
            assert_eq!(
                inputs.features(k as usize - 1),
                ex.latest_frame(),
                "step {k}"
            );
            k += 1;
        }
    }
    assert_eq!(k, 1201);
    // Both motions were cycled, and the note says so with the numbers.
    let notes = inputs.notes();
    assert_eq!(notes.len(), 2);
    assert_eq!(
        (notes[0].motion, notes[0].needed, notes[0].available),
        (Motion::Grasp, 20008, 4000)
    );
    assert_eq!(
        (notes[1].motion, notes[1].needed, notes[1].available),
        (Motion::Open, 12005, 4000)
    );
    assert_eq!(notes[0].unit, Unit::Samples);
    let text = notes[0].to_string();
    assert!(text.contains("needs 20008 samples of grasp EMG"), "{text}");
    assert!(
        text.contains("holds 4000") && text.contains("4 block(s)") && text.contains("5.00 times"),
        "{text}"
    );
}

#[test]
fn prepare_calibrates_on_the_training_dataset_only() {
    let rec = synthetic::recording(Participant::C, 3);
    let base = FeatureParams::paper_default(3);
    let prepared = prepare(
        &rec,
        &base,
        Dataset::Two,
        CalibrationStatistic::Max,
        TimeBase::Paper,
        PERIOD_US,
    )
    .unwrap();
    assert_eq!(
        prepared.params,
        calibrate(&rec, &base, Dataset::Two, CalibrationStatistic::Max).unwrap()
    );
    assert_ne!(
        prepared.params,
        calibrate(&rec, &base, Dataset::One, CalibrationStatistic::Max).unwrap()
    );
    assert_eq!(
        (prepared.env1.dataset(), prepared.env1.sequence()),
        (Dataset::Two, Sequence::One)
    );
    assert_eq!(
        (prepared.env2.dataset(), prepared.env2.sequence()),
        (Dataset::Two, Sequence::Two)
    );
    assert_eq!(
        (
            prepared.heldout_env2.dataset(),
            prepared.heldout_env2.sequence()
        ),
        (Dataset::One, Sequence::Two)
    );
    assert_eq!(prepared.notes().count(), 0);
    // The loudest training frame maps to (almost exactly) 1.0 on every channel: iemgmax
    // is the training maximum (the f32 calibration vs the fixed chain: a few LSB).
    let mut ex = FeatureExtractor::new(&prepared.params).unwrap();
    let mut max = [i16::MIN; 3];
    for s in &rec.samples[8000..] {
        if let Some(frame) = ex.push(&s[..3]) {
            for c in 0..3 {
                max[c] = max[c].max(frame[c]);
            }
        }
    }
    for &m in &max {
        assert!((16_370..=16_384).contains(&m), "{max:?}");
    }
    for &v in &prepared.params.iemgmax[..3] {
        assert!(v > -1.0 && v < 0.0, "{v}");
    }
}

#[test]
fn participants_are_deterministic_and_have_their_channels() {
    for p in Participant::ALL {
        let expected = if p == Participant::F { 2 } else { 3 };
        assert_eq!(p.channels(), expected);
        let options = SyntheticOptions {
            block_frames: 20,
            blocks: 4,
            hum: true,
        };
        let rec = synthetic::recording_with(p, 9, &options);
        rec.validate().unwrap();
        assert_eq!(rec.channels, expected);
        assert_eq!(rec.rate, MilliHertz::new(2_667_683));
        assert_eq!(rec.samples.len(), 400);
        assert_eq!(rec, synthetic::recording_with(p, 9, &options));
        assert_ne!(
            rec.samples,
            synthetic::recording_with(p, 10, &options).samples
        );
        assert_eq!(
            Participant::parse(&p.letter().to_ascii_lowercase().to_string()).unwrap(),
            p
        );
    }
    assert!(Participant::parse("G").is_err());
    let a = synthetic::recording(Participant::A, 1);
    assert_ne!(a.samples, synthetic::recording(Participant::B, 1).samples);
    // The paper's layout: 16 alternating blocks of 200 frames × 5 samples, grasp first.
    assert_eq!(a.samples.len(), 16_000);
    for (i, b) in a.blocks.iter().enumerate() {
        let motion = if i % 2 == 0 {
            Motion::Grasp
        } else {
            Motion::Open
        };
        assert_eq!(
            *b,
            MotionBlock {
                motion,
                start: 1000 * i,
                len: 1000
            }
        );
    }
}

fn mean_abs(rec: &EmgRecording, motion: Motion, channel: usize) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for b in rec.blocks.iter().filter(|b| b.motion == motion) {
        for s in &rec.samples[b.start..b.start + b.len] {
            sum += f64::from(s[channel]).abs();
            n += 1;
        }
    }
    sum / f64::from(n)
}

#[test]
fn synthetic_emg_is_flexor_grasp_extensor_open_with_cross_talk() {
    for p in Participant::ALL {
        let rec = synthetic::recording(p, 5);
        // 14-bit range, channels past the participant's are 0.
        for s in &rec.samples {
            assert!(s.iter().all(|&v| (-8192..=8191).contains(&v)));
        }
        rec.validate().unwrap();
        let flexor = mean_abs(&rec, Motion::Grasp, 0) / mean_abs(&rec, Motion::Open, 0);
        let extensor = mean_abs(&rec, Motion::Open, 1) / mean_abs(&rec, Motion::Grasp, 1);
        // Measured (seed 5): flexor 2.44 2.14 2.75 2.22 1.67 1.76, extensor 2.29 1.90 2.10
        // 2.27 1.35 1.56 for A–F; E co-contracts most (its traits), so it separates least.
        assert!(flexor > 1.5, "{p:?} flexor grasp/open {flexor}");
        assert!(extensor > 1.3, "{p:?} extensor open/grasp {extensor}");
    }
    // Cross-talk: ch1 and ch3 of A share the flexor carriers, so they correlate in grasp.
    let rec = synthetic::recording(Participant::A, 5);
    let block = rec.blocks[0];
    let xs = &rec.samples[block.start + 200..block.start + block.len];
    let dot = |a: usize, b: usize| {
        xs.iter()
            .map(|s| f64::from(s[a]) * f64::from(s[b]))
            .sum::<f64>()
    };
    let corr = dot(0, 2) / (dot(0, 0) * dot(2, 2)).sqrt();
    assert!(corr > 0.3, "correlation ch1–ch3 {corr}");
    // The hum option adds a 50 Hz sine of the participant's amplitude, nothing else.
    let options = |hum| SyntheticOptions {
        block_frames: 40,
        blocks: 2,
        hum,
    };
    let with = synthetic::recording_with(Participant::D, 2, &options(true));
    let without = synthetic::recording_with(Participant::D, 2, &options(false));
    let h = traits(Participant::D).hum_counts;
    let diff: Vec<f64> = with
        .samples
        .iter()
        .zip(&without.samples)
        .map(|(a, b)| f64::from(a[0]) - f64::from(b[0]))
        .collect();
    let peak = diff.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    assert!(peak <= h + 1.0 && peak >= h - 1.0, "hum peak {peak} vs {h}");
}
