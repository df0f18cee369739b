//! Properties: every message survives encode → decode, and decode survives anything.

mod protocol_examples;

use embedded_can::{ExtendedId, Frame, Id, StandardId};
use myogrip_shared::protocol::*;
use proptest::prelude::*;
use protocol_examples::DOCUMENTED_DLC;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn pick<T: Copy + core::fmt::Debug + 'static>(all: &'static [T]) -> impl Strategy<Value = T> {
    prop::sample::select(all)
}

fn fault() -> impl Strategy<Value = Fault> {
    (
        pick(FaultReason::ALL),
        any::<u8>(),
        pick(NodeState::ALL),
        any::<u8>(),
        any::<u16>(),
    )
        .prop_map(|(reason, detail, state, counter, value)| Fault {
            reason,
            detail,
            state,
            counter,
            value,
        })
}

fn angles() -> impl Strategy<Value = JointAngles> {
    (0..JOINT_GROUPS as u8, any::<[i16; 4]>()).prop_map(|(g, centideg)| {
        JointAngles::from_centideg(JointGroup::new(g).expect("in range"), centideg)
    })
}

fn mask() -> impl Strategy<Value = TouchMask> {
    (0..=TouchMask::VALID_BITS).prop_map(|b| TouchMask::from_bits(b).expect("valid bits"))
}

fn abort() -> impl Strategy<Value = TransferAbort> {
    (
        pick(AbortReason::ALL),
        any::<u8>(),
        any::<u16>(),
        any::<u32>(),
    )
        .prop_map(|(reason, detail, next_seq, value)| TransferAbort {
            reason,
            detail,
            next_seq,
            value,
        })
}

fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        fault().prop_map(Message::ControllerFault),
        fault().prop_map(Message::HandFault),
        (
            pick(NodeState::ALL),
            any::<u8>(),
            pick(ModelSlot::ALL),
            any::<u8>(),
            any::<u32>()
        )
            .prop_map(
                |(state, counter, active_slot, protocol_version, model_crc32)| {
                    Message::ControllerHeartbeat(ControllerHeartbeat {
                        state,
                        counter,
                        active_slot,
                        protocol_version,
                        model_crc32,
                    })
                }
            ),
        (pick(NodeState::ALL), any::<u8>(), any::<u8>()).prop_map(
            |(state, counter, protocol_version)| {
                Message::HandHeartbeat(HandHeartbeat {
                    state,
                    counter,
                    protocol_version,
                })
            }
        ),
        angles().prop_map(Message::JointTargets),
        angles().prop_map(Message::JointStates),
        (mask(), mask(), any::<u8>()).prop_map(|(touched, faulty, counter)| Message::Touch(
            Touch {
                touched,
                faulty,
                counter
            }
        )),
        (any::<u32>(), any::<u32>())
            .prop_map(|(size, crc32)| Message::TransferBegin(TransferBegin { size, crc32 })),
        (any::<u16>(), any::<[u8; 6]>())
            .prop_map(|(seq, bytes)| Message::TransferData(TransferData { seq, bytes })),
        (any::<u32>(), any::<u32>())
            .prop_map(|(size, crc32)| Message::TransferEnd(TransferEnd { size, crc32 })),
        abort().prop_map(Message::TransferAbortFromFlasher),
        (
            pick(AckStatus::ALL),
            any::<u8>(),
            any::<u16>(),
            any::<u32>()
        )
            .prop_map(|(status, window, next_seq, crc32)| {
                Message::TransferAck(TransferAck {
                    status,
                    window,
                    next_seq,
                    crc32,
                })
            }),
        abort().prop_map(Message::TransferAbortFromController),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn decode_inverts_encode(m in message()) {
        let frame = encode_raw(&m);
        prop_assert!(frame.is_standard() && frame.is_data_frame());
        prop_assert_eq!(frame.id(), Id::Standard(StandardId::new(m.id()).expect("11-bit")));
        prop_assert_eq!(Some(frame.dlc()), frame_layout(m.id()).map(|l| usize::from(l.dlc)));
        // The encoder's constant (ID, DLC) are the message's layout's.
        prop_assert_eq!(m.id_dlc(), (m.layout().id, m.layout().dlc));
        prop_assert_eq!(decode(&frame), Ok(m));
    }
}

/// The error an independent reading of the documentation predicts, or `None` when the
/// frame passes the framing checks (then only `Ok` or `BadValue` are possible).
fn expected_framing_error(frame: &RawFrame) -> Option<DecodeError> {
    let id = match frame.id() {
        Id::Extended(id) => return Some(DecodeError::ExtendedId { id: id.as_raw() }),
        Id::Standard(id) => id.as_raw(),
    };
    if frame.is_remote_frame() {
        return Some(DecodeError::RemoteFrame { id });
    }
    let Some(&(_, dlc)) = DOCUMENTED_DLC.iter().find(|(known, _)| *known == id) else {
        return Some(DecodeError::UnknownId { id });
    };
    let found = frame.data().len() as u8;
    (found != dlc).then_some(DecodeError::WrongLength {
        id,
        expected: dlc,
        found,
    })
}

/// Frames that can carry an undefined enum value or set reserved bits.
const IDS_WITH_CHECKED_FIELDS: [u16; 8] = [0x010, 0x011, 0x020, 0x021, 0x108, 0x580, 0x581, 0x603];

#[test]
fn decode_never_panics_and_classifies_every_malformed_frame() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d79_6f67);
    let mut counts = [0usize; 6];
    for _ in 0..200_000 {
        let mut data = [0u8; 8];
        rng.fill(&mut data[..]);
        // Half the frames on a protocol ID with its own DLC, so that they get past the
        // framing checks and exercise the field checks.
        let known = rng.random_bool(0.5);
        let (id, len) = if known {
            let (id, dlc) = DOCUMENTED_DLC[rng.random_range(0..DOCUMENTED_DLC.len())];
            let len = if rng.random_bool(0.9) {
                dlc
            } else {
                rng.random_range(0..=8)
            };
            (id, len)
        } else {
            (rng.random_range(0..=0x7FF), rng.random_range(0..=8))
        };
        let payload = &data[..usize::from(len)];
        let frame = match rng.random_range(0..20) {
            0 => RawFrame::new(
                ExtendedId::new(rng.random_range(0..=ExtendedId::MAX.as_raw())).expect("29-bit"),
                payload,
            ),
            1 => RawFrame::new_remote(StandardId::new(id).expect("11-bit"), usize::from(len)),
            _ => RawFrame::standard(id, payload),
        }
        .expect("valid frame");

        let result = decode(&frame);
        match (expected_framing_error(&frame), result) {
            (Some(expected), got) => {
                assert_eq!(got, Err(expected), "{frame:?}");
                counts[0] += 1;
            }
            (None, Ok(m)) => {
                // Every accepted frame is the canonical encoding of what it decodes to.
                assert_eq!(encode_raw(&m), frame);
                counts[1] += 1;
            }
            (None, Err(DecodeError::BadValue { id, signal, .. })) => {
                assert!(IDS_WITH_CHECKED_FIELDS.contains(&id), "{frame:?}");
                let layout = frame_layout(id).expect("known");
                let enumerated = layout
                    .signals
                    .iter()
                    .any(|s| s.name == signal && !s.values.is_empty());
                assert!(
                    enumerated || (id == 0x108 && signal == "Reserved"),
                    "{signal} in {frame:?}"
                );
                counts[2] += 1;
            }
            (None, Err(other)) => panic!("{other:?} for {frame:?}"),
        }
    }
    // The loop reached every outcome often.
    assert!(counts[..3].iter().all(|&n| n > 10_000), "{counts:?}");
}
