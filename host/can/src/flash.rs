//! The host side of a model transfer (docs/protocol.md): sends an image with `shared`'s
//! go-back-N sender over any [`CanLink`], waits for the heartbeat naming the new model, and
//! puts the controller's refusals into words. `myogrip flash` and the SIL tests use it.
use std::time::{Duration, Instant};

use anyhow::bail;
use myogrip_shared::protocol::{
    self, AbortReason, DETAIL_NONE, FaultReason, Incompatibility, Message, ModelSlot, SendOutcome,
    SendProgress, Sender, TransferAbort,
};

use crate::link::{CanLink, LinkError};

/// Runs one transfer of `image` over `link`: frames out as the sender yields them,
/// replies in, a resend after `ack_timeout` without a reply (plus the controller's longest
/// flash stall after it said "wait"). `progress` sees every change.
pub fn send<L: CanLink>(
    link: &mut L,
    image: &[u8],
    ack_timeout: Duration,
    progress: &mut dyn FnMut(SendProgress),
) -> anyhow::Result<SendOutcome> {
    let mut sender = Sender::new(image).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    loop {
        while let Some(msg) = sender.poll() {
            let frame = protocol::encode_raw(&msg);
            match link.send(&frame) {
                Ok(()) => {}
                Err(LinkError::Down) => bail!("the CAN interface is down"),
                Err(e) => return Err(e.into()),
            }
        }
        if let Some(outcome) = sender.outcome() {
            return Ok(outcome);
        }
        // Wait for a reply; other traffic (targets, heartbeats) does not count. After a
        // "wait" the controller may be stalled erasing flash.
        let stall = Duration::from_millis(u64::from(sender.stall_allowance_ms()));
        let deadline = Instant::now() + ack_timeout + stall;
        let mut answered = false;
        while !answered {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            let Some(frame) = link.recv(left)? else {
                break;
            };
            if let Ok(msg) = protocol::decode(&frame)
                && sender.on_message(&msg)
            {
                answered = true;
                progress(sender.progress());
            }
        }
        if !answered {
            sender.on_timeout();
        }
    }
}

/// Where a stored update stands when [`confirm`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Switched {
    /// A heartbeat names the new model: it runs (on trial until the controller confirms
    /// it after a healthy period).
    Running,
    /// The controller keeps it pending (`UpdatePending`): it switches at the next safe
    /// moment, once no fingertip has touched anything for a second.
    Pending,
}

/// Waits for a controller heartbeat whose model CRC is `crc` (the update is live), at most
/// `wait`; an update still pending then is [`Switched::Pending`]. A `ModelReverted` frame
/// (the new model's trial failed) is an error.
pub fn confirm<L: CanLink>(link: &mut L, crc: u32, wait: Duration) -> anyhow::Result<Switched> {
    let deadline = Instant::now() + wait;
    let mut last = None;
    let mut pending = false;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            if pending {
                return Ok(Switched::Pending);
            }
            bail!(
                "the controller acknowledged the model but no heartbeat names it within {} ms \
                 (last heartbeat: {last:?})",
                wait.as_millis()
            );
        }
        let Some(frame) = link.recv(left)? else {
            continue;
        };
        match protocol::decode(&frame) {
            Ok(Message::ControllerHeartbeat(hb)) => {
                if hb.model_crc32 == crc {
                    return Ok(Switched::Running);
                }
                last = Some(hb);
            }
            Ok(Message::ControllerFault(f)) if f.reason == FaultReason::UpdatePending => {
                pending = true;
            }
            Ok(Message::ControllerFault(f)) if f.reason == FaultReason::ModelReverted => bail!(
                "the new model's trial failed: the controller went back to its previous model \
                 (slot {} reverted)",
                ModelSlot::from_u8(f.detail).map_or("?", slot_name)
            ),
            _ => {}
        }
    }
}

fn slot_name(slot: ModelSlot) -> &'static str {
    match slot {
        ModelSlot::A => "A",
        ModelSlot::B => "B",
        _ => "?",
    }
}

/// The controller's reason in words: the abort reason, its detail and value.
pub fn describe_abort(a: &TransferAbort) -> String {
    let text = match a.reason {
        AbortReason::SizeTooLarge => format!(
            "SizeTooLarge: the image is larger than the controller's slot ({} bytes)",
            a.value
        ),
        AbortReason::EmptyImage => "EmptyImage: the image is empty".to_owned(),
        AbortReason::CrcMismatch => format!(
            "CrcMismatch: the received image has CRC-32C {:08x}, not the announced one",
            a.value
        ),
        AbortReason::EndMismatch => "EndMismatch: End named another size or CRC".to_owned(),
        AbortReason::OutOfOrder => format!(
            "OutOfOrder: segment {} is outside the image or the window",
            a.value
        ),
        AbortReason::Timeout => "Timeout: the controller heard nothing for too long".to_owned(),
        AbortReason::FlashWriteFailed => {
            format!(
                "FlashWriteFailed: flash write failed at slot offset {}",
                a.value
            )
        }
        AbortReason::ModelInvalid => format!(
            "ModelInvalid: the controller's model decoder refused it ({})",
            model_error_name(a.detail)
        ),
        AbortReason::Incompatible => format!(
            "Incompatible: a valid model this controller cannot run ({})",
            incompatibility_name(a.detail)
        ),
        AbortReason::Busy => "Busy: the controller cannot take a model now".to_owned(),
        AbortReason::NotInTransfer => "NotInTransfer: no transfer in progress".to_owned(),
        AbortReason::Cancelled => "Cancelled".to_owned(),
        AbortReason::Unsigned if a.detail != DETAIL_NONE => format!(
            "Unsigned: format version {} has no signature (upgrade and sign it)",
            a.detail
        ),
        AbortReason::Unsigned => {
            "Unsigned: the model is not signed (`myogrip sign --key …`)".to_owned()
        }
        AbortReason::WrongKey => {
            "WrongKey: signed by another key than the one this controller trusts".to_owned()
        }
        AbortReason::BadSignature => {
            "BadSignature: the signature does not verify (forged or changed)".to_owned()
        }
        AbortReason::Rollback => format!(
            "Rollback: its counter is not above the running model's ({}, low 32 bits)",
            a.value
        ),
    };
    format!(
        "{text} [reason 0x{:02x}, detail {}]",
        a.reason.to_u8(),
        a.detail
    )
}

/// `shared::model::ModelError::code` values.
pub fn model_error_name(code: u8) -> &'static str {
    match code {
        1 => "bad magic: not a model file",
        2 => "unsupported format version",
        3 => "unsupported flags",
        4 => "too large",
        5 => "truncated",
        6 => "trailing bytes",
        7 => "file CRC mismatch: corrupt",
        8 => "body does not decode",
        9 => "non-finite value",
        10 => "invalid feature parameters",
        11 => "shape mismatch",
        12 => "invalid network",
        13 => "control period out of range",
        14 => "invalid joint table",
        _ => "unknown decoder reason",
    }
}

/// The words of an incompatibility sub-code (`shared::protocol::Incompatibility`, the one
/// the firmware sends).
pub fn incompatibility_name(code: u8) -> &'static str {
    Incompatibility::from_code(code).map_or("unknown incompatibility", Incompatibility::description)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::MemoryBus;
    use myogrip_shared::protocol::{AckStatus, TransferAck, image_crc32};

    /// A stand-in receiver on the other end of a memory bus: acks every window of 16 and
    /// completes on End, or refuses at segment `refuse_at`.
    fn fake_controller(
        mut link: crate::link::MemoryLink,
        refuse_at: Option<u16>,
    ) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut image = Vec::new();
            let mut crc = 0;
            let mut size = 0usize;
            let mut next = 0u16;
            let reply = |link: &mut crate::link::MemoryLink, m: Message| {
                link.send(&protocol::encode_raw(&m)).unwrap();
            };
            while let Ok(Some(frame)) = link.recv(Duration::from_secs(2)) {
                match protocol::decode(&frame) {
                    Ok(Message::TransferBegin(b)) => {
                        crc = b.crc32;
                        size = b.size as usize;
                        let ack = TransferAck {
                            status: AckStatus::Ready,
                            window: 16,
                            next_seq: 0,
                            crc32: crc,
                        };
                        reply(&mut link, Message::TransferAck(ack));
                    }
                    Ok(Message::TransferData(d)) if d.seq == next => {
                        if refuse_at == Some(d.seq) {
                            let a = TransferAbort {
                                reason: AbortReason::ModelInvalid,
                                detail: 5,
                                next_seq: next,
                                value: 0,
                            };
                            reply(&mut link, Message::TransferAbortFromController(a));
                            return image;
                        }
                        image.extend_from_slice(&d.bytes);
                        next += 1;
                        let segments = size.div_ceil(6) as u16;
                        if next.is_multiple_of(16) || next == segments {
                            let ack = TransferAck {
                                status: AckStatus::Progress,
                                window: 16.min(segments - next) as u8,
                                next_seq: next,
                                crc32: crc,
                            };
                            reply(&mut link, Message::TransferAck(ack));
                        }
                    }
                    Ok(Message::TransferEnd(_)) => {
                        image.truncate(size);
                        let ack = TransferAck {
                            status: AckStatus::Complete,
                            window: 0,
                            next_seq: next,
                            crc32: image_crc32(&image),
                        };
                        reply(&mut link, Message::TransferAck(ack));
                        return image;
                    }
                    _ => {}
                }
            }
            image
        })
    }

    #[test]
    fn sends_an_image_over_a_bus_and_reports_progress() {
        let bus = MemoryBus::new();
        let mut flasher = bus.node();
        let controller = fake_controller(bus.node(), None);
        let image: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut seen = Vec::new();
        let outcome = send(&mut flasher, &image, Duration::from_millis(500), &mut |p| {
            seen.push(p.acked_bytes)
        })
        .unwrap();
        assert_eq!(
            outcome,
            SendOutcome::Complete {
                crc: image_crc32(&image)
            }
        );
        assert_eq!(controller.join().unwrap(), image);
        assert!(seen.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(seen.last(), Some(&1000));
    }

    #[test]
    fn a_refusal_is_the_outcome_and_reads_as_words() {
        let bus = MemoryBus::new();
        let mut flasher = bus.node();
        let controller = fake_controller(bus.node(), Some(2));
        let image = vec![1u8; 100];
        let outcome = send(
            &mut flasher,
            &image,
            Duration::from_millis(500),
            &mut |_| {},
        )
        .unwrap();
        controller.join().unwrap();
        let SendOutcome::Aborted(a) = outcome else {
            panic!("{outcome:?}");
        };
        let text = describe_abort(&a);
        assert!(
            text.contains("ModelInvalid") && text.contains("truncated"),
            "{text}"
        );
    }

    #[test]
    fn silence_times_out_after_the_retries() {
        let bus = MemoryBus::new();
        let mut flasher = bus.node();
        let _nobody = bus.node();
        let outcome = send(
            &mut flasher,
            &[1, 2, 3],
            Duration::from_millis(5),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(outcome, SendOutcome::TimedOut);
    }
}
