//! decode(encode(m)) == m for valid models of every shape, and encode refuses what
//! decode would refuse.

mod model_support;

use myogrip_shared::emg::{FeatureParams, MAX_CHANNELS};
use myogrip_shared::model::{
    EncodeError, JointTable, MAX_CONTROL_PERIOD_US, MAX_MODEL_BYTES, MIN_CONTROL_PERIOD_US, Model,
    ModelError, TimeBase, WeightFormat,
};
use myogrip_shared::network::{JointRangeCentideg, MAX_HIDDEN, MAX_WEIGHT_SHIFT, Topology, Wiring};
use myogrip_shared::units::MilliHertz;
use proptest::prelude::*;

/// Everything a valid model is made of, owned (the model borrows the weights).
#[derive(Debug, Clone)]
struct Parts {
    channels: u8,
    hidden: u8,
    wiring: Wiring,
    iemgmax: Vec<f32>,
    period: u32,
    time_base: TimeBase,
    joints: JointTable,
    shifts: (u8, u8),
    weights: Vec<u8>,
}

impl Parts {
    fn model(&self) -> Model<'_> {
        let mut features = FeatureParams::paper_default(self.channels);
        features.iemgmax[..self.iemgmax.len()].copy_from_slice(&self.iemgmax);
        Model {
            topology: Topology {
                hidden: self.hidden,
                wiring: self.wiring,
                ..Topology::for_channels(self.channels)
            },
            features,
            control_period_us: self.period,
            time_base: self.time_base,
            joints: self.joints,
            weight_format: WeightFormat::I16Pow2 {
                hidden_shift: self.shifts.0,
                output_shift: self.shifts.1,
            },
            weights: &self.weights,
        }
    }
}

fn joint_range() -> impl Strategy<Value = JointRangeCentideg> {
    (i16::MIN..i16::MAX).prop_flat_map(|min| {
        ((min + 1)..=i16::MAX).prop_map(move |max| JointRangeCentideg { min, max })
    })
}

fn joint_table() -> impl Strategy<Value = JointTable> {
    proptest::collection::vec(joint_range(), 16).prop_map(|ranges| {
        let mut table = JointTable::DEFAULT;
        table.0.copy_from_slice(&ranges);
        table
    })
}

fn parts() -> impl Strategy<Value = Parts> {
    (
        1u8..=MAX_CHANNELS as u8,
        1u8..=MAX_HIDDEN as u8,
        proptest::sample::select(Wiring::ALL.to_vec()),
    )
        .prop_flat_map(|(channels, hidden, wiring)| {
            let topology = Topology {
                hidden,
                wiring,
                ..Topology::for_channels(channels)
            };
            (
                proptest::collection::vec(-0.999f32..=1.0, usize::from(channels)),
                MIN_CONTROL_PERIOD_US..=MAX_CONTROL_PERIOD_US,
                prop_oneof![Just(TimeBase::Realtime), Just(TimeBase::Paper)],
                joint_table(),
                (0..=MAX_WEIGHT_SHIFT, 0..=MAX_WEIGHT_SHIFT),
                proptest::collection::vec(any::<u8>(), 2 * topology.param_count()),
            )
                .prop_map(
                    move |(iemgmax, period, time_base, joints, shifts, weights)| Parts {
                        channels,
                        hidden,
                        wiring,
                        iemgmax,
                        period,
                        time_base,
                        joints,
                        shifts,
                        weights,
                    },
                )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn decode_of_encode_is_identity(parts in parts()) {
        let model = parts.model();
        let mut buf = vec![0u8; MAX_MODEL_BYTES];
        let n = model.encode(&mut buf).unwrap();
        prop_assert_eq!(Some(n), model.encoded_len());
        let decoded = Model::decode(&buf[..n]).unwrap();
        prop_assert_eq!(decoded, model);
        // One byte short a buffer is refused, and nothing partial is claimed.
        let mut small = vec![0u8; n - 1];
        prop_assert_eq!(
            model.encode(&mut small),
            Err(EncodeError::BufferTooSmall { need: n, have: n - 1 })
        );
    }
}

#[test]
fn encode_refuses_invalid_models_and_writes_nothing() {
    let parts = Parts {
        channels: 3,
        hidden: 30,
        wiring: Wiring::Full,
        iemgmax: vec![1.0; 3],
        period: 10_000,
        time_base: TimeBase::Realtime,
        joints: JointTable::DEFAULT,
        shifts: (12, 12),
        weights: vec![0; 2 * Topology::DEFAULT.param_count()],
    };
    let mut bad = parts.model();
    bad.control_period_us = 0;
    let mut buf = vec![0xAAu8; MAX_MODEL_BYTES];
    assert!(matches!(
        bad.encode(&mut buf),
        Err(EncodeError::Invalid(ModelError::ControlPeriodOutOfRange {
            found: 0,
            ..
        }))
    ));
    assert!(buf.iter().all(|&b| b == 0xAA));
    assert!(parts.model().encode(&mut buf).is_ok());
}

/// MAX_BODY_BYTES is only a bound if every non-weight field fits MAX_BODY_OVERHEAD even at
/// its longest encoding (5-byte u32 varints, 3-byte u16/i16 varints, the largest weights).
#[test]
fn body_overhead_bound_holds_for_the_longest_fields() {
    use myogrip_shared::model::{MAX_BODY_BYTES, MAX_BODY_OVERHEAD, MAX_WEIGHT_BYTES};
    use myogrip_shared::network::{MAX_INPUTS, MAX_OUTPUTS};
    let weights = vec![0u8; MAX_WEIGHT_BYTES];
    let worst = Model {
        topology: Topology {
            inputs: MAX_INPUTS as u8,
            hidden: MAX_HIDDEN as u8,
            outputs: MAX_OUTPUTS as u8,
            wiring: Wiring::Full,
        },
        features: FeatureParams {
            rate: MilliHertz::new(u32::MAX),
            temg: u16::MAX,
            channels: u8::MAX,
            highpass_hz: u16::MAX,
            emgmax: u16::MAX,
            iemgmax: [f32::MAX; MAX_CHANNELS],
        },
        control_period_us: u32::MAX,
        time_base: TimeBase::Paper,
        joints: JointTable(
            [JointRangeCentideg {
                min: i16::MIN,
                max: i16::MIN,
            }; 16],
        ),
        weight_format: WeightFormat::I16Pow2 {
            hidden_shift: u8::MAX,
            output_shift: u8::MAX,
        },
        weights: &weights,
    };
    let body = worst.encoded_len().unwrap() - 16 - myogrip_shared::model::SIGNATURE_BLOCK_LEN;
    println!(
        "worst-case body {body} bytes, of which {} not weights",
        body - MAX_WEIGHT_BYTES
    );
    assert!(body - MAX_WEIGHT_BYTES <= MAX_BODY_OVERHEAD);
    assert!(body <= MAX_BODY_BYTES);
    assert_eq!(MAX_WEIGHT_BYTES, 2 * (64 * (13 + 64 + 1) + 16 * (64 + 1)));
    assert_eq!(
        myogrip_shared::model::MAX_MODEL_BYTES,
        12 + 256 + 12_064 + 4 + 80
    );
}
