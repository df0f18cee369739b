//! Pinned wire formats: every frame kind as hand-written bytes, both directions, and
//! every way a frame can be malformed.

mod protocol_examples;

use embedded_can::{ExtendedId, Frame, StandardId};
use myogrip_shared::protocol::*;
use protocol_examples::{DOCUMENTED_DLC, examples};

#[test]
fn pinned_examples_decode_and_encode_exactly() {
    for ex in examples() {
        let frame = RawFrame::standard(ex.id, ex.bytes).expect("valid frame");
        assert_eq!(
            decode(&frame),
            Ok(ex.message),
            "decode {:#05x} {:02x?}",
            ex.id,
            ex.bytes
        );
        let encoded = encode_raw(&ex.message);
        assert_eq!(encoded, frame, "encode {:?}", ex.message);
        let generic: RawFrame = encode(&ex.message).expect("RawFrame accepts base frames");
        assert_eq!(generic, frame);
        assert_eq!(ex.message.id(), ex.id);
    }
}

#[test]
fn examples_cover_every_id_and_the_code_agrees_with_the_documented_dlcs() {
    let examples = examples();
    for (id, dlc) in DOCUMENTED_DLC {
        assert!(
            examples.iter().any(|e| e.id == id),
            "no example for {id:#05x}"
        );
        assert_eq!(frame_layout(id).map(|l| l.dlc), Some(dlc), "{id:#05x}");
    }
    assert_eq!(FRAMES.len(), DOCUMENTED_DLC.len());
    for ex in &examples {
        let (_, dlc) = DOCUMENTED_DLC
            .iter()
            .find(|(id, _)| *id == ex.id)
            .expect("documented");
        assert_eq!(ex.bytes.len(), usize::from(*dlc));
    }
}

#[test]
fn extended_and_remote_frames_are_refused() {
    // A known base ID sent as an extended ID is still refused.
    let ext = RawFrame::extended(0x020, &[0; 8]).expect("frame");
    assert_eq!(decode(&ext), Err(DecodeError::ExtendedId { id: 0x020 }));
    let ext = RawFrame::new(ExtendedId::MAX, &[]).expect("frame");
    assert_eq!(
        decode(&ext),
        Err(DecodeError::ExtendedId { id: 0x1FFF_FFFF })
    );
    let rtr = RawFrame::new_remote(StandardId::new(0x020).expect("id"), 8).expect("frame");
    assert_eq!(decode(&rtr), Err(DecodeError::RemoteFrame { id: 0x020 }));
    let rtr = RawFrame::new_remote(StandardId::new(0x7FF).expect("id"), 0).expect("frame");
    assert_eq!(decode(&rtr), Err(DecodeError::RemoteFrame { id: 0x7FF }));
}

#[test]
fn unknown_ids_are_refused() {
    for id in [
        0x000, 0x00F, 0x012, 0x022, 0x104, 0x107, 0x109, 0x114, 0x582, 0x604, 0x7FF,
    ] {
        let frame = RawFrame::standard(id, &[0; 8]).expect("frame");
        assert_eq!(decode(&frame), Err(DecodeError::UnknownId { id }));
    }
}

#[test]
fn wrong_lengths_are_refused_for_every_id() {
    for (id, dlc) in DOCUMENTED_DLC {
        for len in (0..=8u8).filter(|&n| n != dlc) {
            let data = [0x01u8; 8];
            let frame = RawFrame::standard(id, &data[..usize::from(len)]).expect("frame");
            assert_eq!(
                decode(&frame),
                Err(DecodeError::WrongLength {
                    id,
                    expected: dlc,
                    found: len
                }),
                "{id:#05x} len {len}"
            );
        }
        // Longer than any CAN frame (a broken frame type): still an error.
        assert_eq!(
            decode_standard(id, &[0; 9]),
            Err(DecodeError::WrongLength {
                id,
                expected: dlc,
                found: 9
            })
        );
    }
    assert_eq!(
        decode_standard(0x020, &[0; 300]),
        Err(DecodeError::WrongLength {
            id: 0x020,
            expected: 8,
            found: 255
        })
    );
}

fn bad(id: u16, bytes: &[u8]) -> Result<Message, DecodeError> {
    decode(&RawFrame::standard(id, bytes).expect("frame"))
}

#[test]
fn undefined_enum_values_are_refused_with_the_signal_named() {
    let bad_value = |id, signal, raw| Err(DecodeError::BadValue { id, signal, raw });
    // Fault reason 0x05 is not defined; state 5 is not defined.
    assert_eq!(
        bad(0x010, &[0x05, 0, 1, 0, 0, 0]),
        bad_value(0x010, "Reason", 5)
    );
    assert_eq!(
        bad(0x011, &[0xFF, 0, 1, 0, 0, 0]),
        bad_value(0x011, "Reason", 0xFF)
    );
    assert_eq!(
        bad(0x010, &[0x01, 0, 5, 0, 0, 0]),
        bad_value(0x010, "State", 5)
    );
    // Heartbeats: state 9, slot 3.
    assert_eq!(
        bad(0x020, &[9, 0, 1, 1, 0, 0, 0, 0]),
        bad_value(0x020, "State", 9)
    );
    assert_eq!(
        bad(0x020, &[1, 0, 3, 1, 0, 0, 0, 0]),
        bad_value(0x020, "ActiveSlot", 3)
    );
    assert_eq!(bad(0x021, &[0x80, 0, 1]), bad_value(0x021, "State", 0x80));
    // Ack status 0 and 4.
    assert_eq!(
        bad(0x580, &[0, 1, 0, 0, 0, 0, 0, 0]),
        bad_value(0x580, "Status", 0)
    );
    assert_eq!(
        bad(0x580, &[4, 1, 0, 0, 0, 0, 0, 0]),
        bad_value(0x580, "Status", 4)
    );
    // Abort reason 0 and one past the last defined, both directions.
    assert_eq!(
        bad(0x581, &[0, 0, 0, 0, 0, 0, 0, 0]),
        bad_value(0x581, "Reason", 0)
    );
    let past = AbortReason::VALUES.iter().map(|v| v.0).max().unwrap() + 1;
    assert_eq!(
        bad(0x603, &[past, 0, 0, 0, 0, 0, 0, 0]),
        bad_value(0x603, "Reason", past.into())
    );
}

#[test]
fn reserved_touch_bits_are_refused() {
    let reserved = |raw| {
        Err(DecodeError::BadValue {
            id: 0x108,
            signal: "Reserved",
            raw,
        })
    };
    // Bit 5 of byte 0 is the first reserved bit: raw field value (bits 5..7) = 1.
    assert_eq!(bad(0x108, &[0x20, 0, 0]), reserved(1));
    assert_eq!(bad(0x108, &[0xFF, 0, 0]), reserved(7));
    // Bits 5..7 of byte 1.
    assert_eq!(bad(0x108, &[0x1F, 0x80, 0]), reserved(4));
}

#[test]
fn every_enum_value_round_trips_through_its_frame() {
    for &reason in FaultReason::ALL {
        for &state in NodeState::ALL {
            let m = Message::HandFault(Fault {
                reason,
                detail: 1,
                state,
                counter: 2,
                value: 3,
            });
            assert_eq!(decode(&encode_raw(&m)), Ok(m));
        }
    }
    for &slot in ModelSlot::ALL {
        let m = Message::ControllerHeartbeat(ControllerHeartbeat {
            state: NodeState::Operational,
            counter: 0,
            active_slot: slot,
            protocol_version: PROTOCOL_VERSION,
            model_crc32: 1,
        });
        assert_eq!(decode(&encode_raw(&m)), Ok(m));
    }
    for &status in AckStatus::ALL {
        let m = Message::TransferAck(TransferAck {
            status,
            window: 1,
            next_seq: 2,
            crc32: 3,
        });
        assert_eq!(decode(&encode_raw(&m)), Ok(m));
    }
    for &reason in AbortReason::ALL {
        let a = TransferAbort {
            reason,
            detail: 1,
            next_seq: 2,
            value: 3,
        };
        for m in [
            Message::TransferAbortFromController(a),
            Message::TransferAbortFromFlasher(a),
        ] {
            assert_eq!(decode(&encode_raw(&m)), Ok(m));
        }
    }
    // from_u8 refuses exactly the undefined values.
    for raw in 0..=u8::MAX {
        assert_eq!(
            FaultReason::from_u8(raw).is_some(),
            FaultReason::VALUES.iter().any(|v| v.0 == raw)
        );
        assert_eq!(AbortReason::from_u8(raw).is_some(), (1..=16).contains(&raw));
        assert_eq!(AckStatus::from_u8(raw).is_some(), (1..=3).contains(&raw));
        assert_eq!(NodeState::from_u8(raw).is_some(), raw <= 4);
        assert_eq!(ModelSlot::from_u8(raw).is_some(), raw <= 2);
    }
}

#[test]
fn joint_helpers_follow_the_joint_order() {
    let all: [i16; 16] = core::array::from_fn(|j| j as i16 * 100 - 300);
    let frames = JointAngles::split(&all);
    for (g, frame) in frames.iter().enumerate() {
        assert_eq!(usize::from(frame.group.index()), g);
        assert_eq!(frame.centideg(), core::array::from_fn(|k| all[4 * g + k]));
        assert_eq!(Message::JointTargets(*frame).id(), 0x100 + g as u16);
        assert_eq!(Message::JointStates(*frame).id(), 0x110 + g as u16);
    }
    let mut back = [0i16; 16];
    for frame in &frames {
        frame.write_into(&mut back);
    }
    assert_eq!(back, all);
    assert_eq!(JointGroup::new(4), None);
}
