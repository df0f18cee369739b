//! Malformed, unknown and foreign frames are counted per kind and ignored; a seeded storm
//! of random frames never panics and never replaces the model.
mod support;

use myogrip_shared::protocol::{
    ControllerHeartbeat, Message, ModelSlot, NodeState, PROTOCOL_VERSION, RawFrame, frame_layout,
    image_crc32,
};
use support::*;

#[test]
fn each_kind_of_bad_frame_is_counted_and_ignored() {
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&vector_model()).unwrap();
    let mut hand = Hand::default();
    hand.touch_mask = 0b10101;
    run(&mut dev, &mut hand, 1, 300, noise(1, 500));
    let before = *dev.counters();
    let touch_before = *dev.measured();
    let frames = [
        // Extended ID with the touch frame's number.
        RawFrame::extended(0x108, &[0x1F, 0, 0]).unwrap(),
        // Remote frame.
        remote(0x108, 3),
        // Unknown IDs.
        raw(0x555, &[1, 2, 3]),
        raw(0x7FF, &[]),
        // Wrong lengths: touch with 2 bytes, joint states with 7.
        raw(0x108, &[0x1F, 0]),
        raw(0x110, &[0; 7]),
        // Undefined values: touch reserved bit, heartbeat state 9.
        raw(0x108, &[0x20, 0, 0]),
        raw(0x021, &[9, 0, 1]),
    ];
    for frame in frames {
        assert!(dev.bus_mut().push_frame(frame));
    }
    // A well-formed frame with the controller's own ID (someone else using it).
    let own = Message::ControllerHeartbeat(ControllerHeartbeat {
        state: NodeState::Operational,
        counter: 0,
        active_slot: ModelSlot::A,
        protocol_version: PROTOCOL_VERSION,
        model_crc32: 0,
    });
    push(&mut dev, own);
    dev.poll(sample_time_us(301));
    let r = dev.counters().rx_rejected;
    let b = before.rx_rejected;
    assert_eq!(r.extended_id - b.extended_id, 1);
    assert_eq!(r.remote - b.remote, 1);
    assert_eq!(r.unknown_id - b.unknown_id, 2);
    assert_eq!(r.wrong_length - b.wrong_length, 2);
    assert_eq!(r.bad_value - b.bad_value, 2);
    assert_eq!(r.foreign_sender - b.foreign_sender, 1);
    assert_eq!(dev.counters().rx_frames, before.rx_frames);
    // Nothing changed: same posture, still operational.
    assert_eq!(*dev.measured(), touch_before);
    assert_eq!(dev.state(), NodeState::Operational);
}

#[test]
fn a_seeded_random_frame_storm_never_panics() {
    let model = vector_model();
    let mut dev = boot(Flash::new(), 0);
    dev.provision(&model).unwrap();
    let mut rng = 0x5EED_u64;
    let mut emg = noise(2, 2000);
    let mut pushed = 0u64;
    let protocol_ids: [u16; 21] = [
        0x010, 0x011, 0x020, 0x021, 0x100, 0x101, 0x102, 0x103, 0x108, 0x110, 0x111, 0x112, 0x113,
        0x580, 0x581, 0x600, 0x601, 0x602, 0x603, 0x000, 0x7FF,
    ];
    let mut n = 0u64;
    for _ in 0..3_000 {
        // A burst of up to 40 frames, then a few samples and a poll.
        let burst = splitmix(&mut rng) % 41;
        for _ in 0..burst {
            let r = splitmix(&mut rng);
            let id = if r & 1 == 0 {
                protocol_ids[(r >> 8) as usize % protocol_ids.len()]
            } else {
                ((r >> 8) & 0x7FF) as u16
            };
            // Protocol IDs get their own length three times in four, so that many frames
            // decode and reach the handlers (transfer frames included).
            let dlc = match frame_layout(id) {
                Some(layout) if !(r >> 16).is_multiple_of(4) => usize::from(layout.dlc),
                _ => ((r >> 20) % 9) as usize,
            };
            let mut data: Vec<u8> = (0..dlc).map(|_| splitmix(&mut rng) as u8).collect();
            // Transfers of sizes the controller accepts, and segments near their start.
            if id == 0x600 && dlc == 8 && r >> 60 != 0 {
                data[..4].copy_from_slice(&((r >> 24) as u32 % 4096).to_le_bytes());
            }
            if id == 0x601 && dlc == 8 && r >> 60 != 0 {
                data[..2].copy_from_slice(&((r >> 24) as u16 % 20).to_le_bytes());
            }
            let frame = match (r >> 40) % 16 {
                0 => RawFrame::extended((r >> 8) as u32 & 0x1FFF_FFFF, &data).unwrap(),
                1 => remote(id, dlc),
                _ => raw(id, &data),
            };
            if dev.bus_mut().push_frame(frame) {
                pushed += 1;
            }
        }
        for _ in 0..(splitmix(&mut rng) % 30) {
            n += 1;
            dev.on_sample(&emg(n), sample_time_us(n));
        }
        dev.poll(sample_time_us(n) + 10);
        let _ = sent(&mut dev);
    }
    // Drain what is left.
    for _ in 0..8 {
        dev.poll(sample_time_us(n) + 20);
    }
    let c = dev.counters();
    assert_eq!(
        u64::from(c.rx_frames) + u64::from(c.rx_rejected.total()),
        pushed
    );
    assert!(c.rx_rejected.total() > 10_000, "{c:?}");
    assert!(c.rx_frames > 5_000, "{c:?}");
    assert!(c.transfers_aborted > 10, "{c:?}");
    // Random data cannot forge a valid model and its CRC: the model is the same.
    assert_eq!(dev.active_model_crc(), image_crc32(&model));
    assert_eq!(dev.flash().double_writes(), 0);
}
