//! The flasher's side of the model transfer (docs/protocol.md) as a sans-IO state machine:
//! give it the image; it yields the frames to send ([`Sender::poll`]), consumes the
//! controller's acks and aborts ([`Sender::on_message`]) and the ack timeout
//! ([`Sender::on_timeout`]), and ends in a [`SendOutcome`]. No clock, no bus, no alloc: the
//! on-target tests, the host tests and `myogrip flash` drive the same code.
//!
//! Go-back-N: after `Begin` the sender sends the granted window from the acknowledged
//! `next_seq`, then waits. Every `Progress` ack moves the window to its `next_seq` (forward
//! after a stored window, back to the first missing segment after a gap); a window of 0
//! means "wait" (the controller is busy) and is not a timeout. When every segment is
//! acknowledged it sends `End` and waits for `Complete`. After a "wait" the controller may
//! be stalled in flash work for up to [`LONGEST_FLASH_STALL_MS`]
//! ([`Sender::stall_allowance_ms`]: add it to the ack timeout). A timeout resends what is
//! unacknowledged (`Begin`, the window, or `End`); after [`MAX_RETRIES`] resends of the same
//! thing it gives up with [`SendOutcome::TimedOut`] and yields one `Abort(Timeout)` frame.
//!
//! Replies that cannot belong to this transfer are ignored: acks carrying another CRC
//! (`Ready`/`Progress` echo the announced CRC), a `Complete` before `End` was sent, and
//! `NotInTransfer` before the controller answered `Begin` (the tail of an earlier
//! transfer's window still on the bus).

use super::message::Message;
use super::transfer::{
    LONGEST_FLASH_STALL_MS, MAX_IMAGE_BYTES, MAX_RETRIES, image_crc32, segment, segment_count,
};
use super::types::{
    AbortReason, AckStatus, DETAIL_NONE, TransferAbort, TransferBegin, TransferEnd,
};

/// Why a sender cannot be built for an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SenderError {
    /// More bytes than the protocol can number ([`MAX_IMAGE_BYTES`]).
    TooLarge {
        /// The image's length, bytes.
        size: usize,
    },
}

/// How a transfer ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SendOutcome {
    /// The controller stored, verified and activated the image; `crc` is the CRC-32C it
    /// computed (equal to the image's unless the bus corrupted it undetected).
    Complete {
        /// The CRC-32C the controller computed over the stored image.
        crc: u32,
    },
    /// The controller refused: its reason, detail and value.
    Aborted(TransferAbort),
    /// No answer after [`MAX_RETRIES`] resends.
    TimedOut,
    /// [`Sender::cancel`] was called.
    Cancelled,
}

/// How far the transfer is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SendProgress {
    /// Segments the controller acknowledged as stored.
    pub acked_segments: u32,
    /// Segments of the whole image ([`segment_count`]).
    pub segments: u32,
    /// Image bytes acknowledged (at most `size`).
    pub acked_bytes: u32,
    /// The image's length, bytes.
    pub size: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// `Begin` is to be sent.
    SendBegin,
    /// `Begin` sent, waiting for `Ready`.
    AwaitReady,
    /// Sending segments `next..window_end`.
    Window,
    /// The window is out; waiting for an ack.
    AwaitAck,
    /// `End` is to be sent.
    SendEnd,
    /// `End` sent, waiting for `Complete`.
    AwaitComplete,
    /// One last frame (an abort) to send, then done.
    SendAbort(TransferAbort),
    Done(SendOutcome),
}

/// The go-back-N sender of one image.
#[derive(Clone, Debug)]
pub struct Sender<'a> {
    image: &'a [u8],
    size: u32,
    crc: u32,
    segments: u32,
    phase: Phase,
    /// Everything before it is acknowledged.
    acked: u32,
    /// The next segment to send.
    next: u32,
    /// Segments before it are granted.
    window_end: u32,
    retries: u8,
    end_sent: bool,
    /// The last ack said "wait" (window 0): the controller may be stalled in flash work.
    told_to_wait: bool,
    outcome_after_abort: SendOutcome,
}

impl<'a> Sender<'a> {
    /// A sender announcing the image's own CRC-32C.
    pub fn new(image: &'a [u8]) -> Result<Sender<'a>, SenderError> {
        Sender::with_crc(image, image_crc32(image))
    }

    /// A sender announcing `crc` (tests announce a wrong one on purpose).
    pub fn with_crc(image: &'a [u8], crc: u32) -> Result<Sender<'a>, SenderError> {
        let size = u32::try_from(image.len())
            .ok()
            .filter(|&s| s <= MAX_IMAGE_BYTES)
            .ok_or(SenderError::TooLarge { size: image.len() })?;
        Ok(Sender {
            image,
            size,
            crc,
            segments: segment_count(size),
            phase: Phase::SendBegin,
            acked: 0,
            next: 0,
            window_end: 0,
            retries: 0,
            end_sent: false,
            told_to_wait: false,
            outcome_after_abort: SendOutcome::Cancelled,
        })
    }

    /// What to wait for a reply beyond the ack timeout ([`ACK_TIMEOUT_MS`]) before
    /// [`Sender::on_timeout`], ms: [`LONGEST_FLASH_STALL_MS`] after the controller said
    /// "wait", else 0.
    pub fn stall_allowance_ms(&self) -> u16 {
        if self.told_to_wait {
            LONGEST_FLASH_STALL_MS
        } else {
            0
        }
    }

    /// The announced CRC-32C.
    pub fn crc(&self) -> u32 {
        self.crc
    }

    /// The next frame to send now; `None` while waiting for a reply (arm the ack timeout,
    /// [`super::ACK_TIMEOUT_MS`]) or when finished ([`Sender::outcome`]).
    pub fn poll(&mut self) -> Option<Message> {
        match self.phase {
            Phase::SendBegin => {
                self.phase = Phase::AwaitReady;
                Some(Message::TransferBegin(TransferBegin {
                    size: self.size,
                    crc32: self.crc,
                }))
            }
            Phase::Window => {
                if self.next >= self.window_end {
                    self.phase = Phase::AwaitAck;
                    return None;
                }
                let seq = u16::try_from(self.next).unwrap_or(u16::MAX);
                self.next = self.next.saturating_add(1);
                if self.next >= self.window_end {
                    self.phase = Phase::AwaitAck;
                }
                segment(self.image, seq).map(Message::TransferData)
            }
            Phase::SendEnd => {
                self.phase = Phase::AwaitComplete;
                self.end_sent = true;
                Some(Message::TransferEnd(TransferEnd {
                    size: self.size,
                    crc32: self.crc,
                }))
            }
            Phase::SendAbort(abort) => {
                self.phase = Phase::Done(self.outcome_after_abort);
                Some(Message::TransferAbortFromFlasher(abort))
            }
            Phase::AwaitReady | Phase::AwaitAck | Phase::AwaitComplete | Phase::Done(_) => None,
        }
    }

    /// True while the sender waits for the controller (no frame to send, not finished).
    pub fn waiting(&self) -> bool {
        matches!(
            self.phase,
            Phase::AwaitReady | Phase::AwaitAck | Phase::AwaitComplete
        )
    }

    /// A received message; anything but an ack or a controller abort is ignored.
    /// Returns true if it changed the transfer.
    pub fn on_message(&mut self, msg: &Message) -> bool {
        if matches!(self.phase, Phase::Done(_) | Phase::SendAbort(_)) {
            return false;
        }
        match *msg {
            Message::TransferAck(ack) => match ack.status {
                AckStatus::Ready | AckStatus::Progress => {
                    if ack.crc32 != self.crc || self.phase == Phase::SendBegin {
                        return false;
                    }
                    self.retries = 0;
                    self.told_to_wait = ack.window == 0;
                    let next = u32::from(ack.next_seq).min(self.segments);
                    self.acked = next;
                    self.next = next;
                    self.window_end = next
                        .saturating_add(u32::from(ack.window))
                        .min(self.segments);
                    self.phase = if next >= self.segments {
                        Phase::SendEnd
                    } else if ack.window == 0 {
                        Phase::AwaitAck
                    } else {
                        Phase::Window
                    };
                    true
                }
                AckStatus::Complete => {
                    if !self.end_sent {
                        return false;
                    }
                    self.acked = self.segments;
                    self.phase = Phase::Done(SendOutcome::Complete { crc: ack.crc32 });
                    true
                }
            },
            Message::TransferAbortFromController(abort) => {
                let stale = abort.reason == AbortReason::NotInTransfer
                    && matches!(self.phase, Phase::SendBegin | Phase::AwaitReady);
                if stale {
                    return false;
                }
                self.phase = Phase::Done(SendOutcome::Aborted(abort));
                true
            }
            _ => false,
        }
    }

    /// The ack timeout passed without a reply: resend what is unacknowledged, or give up.
    pub fn on_timeout(&mut self) {
        if !self.waiting() {
            return;
        }
        if self.retries >= MAX_RETRIES {
            self.outcome_after_abort = SendOutcome::TimedOut;
            self.phase = Phase::SendAbort(self.abort(AbortReason::Timeout));
            return;
        }
        self.retries += 1;
        self.phase = match self.phase {
            Phase::AwaitReady => Phase::SendBegin,
            Phase::AwaitComplete => Phase::SendEnd,
            _ => {
                self.next = self.acked;
                if self.window_end <= self.acked {
                    // A "wait" ack that was never followed up: ask again with End if all
                    // is stored, else resend one segment to provoke an ack.
                    self.window_end = self.acked.saturating_add(1).min(self.segments);
                }
                if self.acked >= self.segments {
                    Phase::SendEnd
                } else {
                    Phase::Window
                }
            }
        };
    }

    /// Gives up (the user cancelled): the next [`Sender::poll`] yields `Abort(Cancelled)`.
    pub fn cancel(&mut self) {
        if matches!(self.phase, Phase::Done(_)) {
            return;
        }
        self.outcome_after_abort = SendOutcome::Cancelled;
        self.phase = Phase::SendAbort(self.abort(AbortReason::Cancelled));
    }

    fn abort(&self, reason: AbortReason) -> TransferAbort {
        TransferAbort {
            reason,
            detail: DETAIL_NONE,
            next_seq: u16::try_from(self.acked).unwrap_or(u16::MAX),
            value: 0,
        }
    }

    /// The result, once finished.
    pub fn outcome(&self) -> Option<SendOutcome> {
        match self.phase {
            Phase::Done(o) => Some(o),
            _ => None,
        }
    }

    /// How far the transfer is, by the controller's acks.
    pub fn progress(&self) -> SendProgress {
        let bytes = u64::from(self.acked) * super::SEGMENT_BYTES as u64;
        SendProgress {
            acked_segments: self.acked,
            segments: self.segments,
            acked_bytes: u32::try_from(bytes).unwrap_or(u32::MAX).min(self.size),
            size: self.size,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::TransferAck;

    fn ack(status: AckStatus, window: u8, next_seq: u16, crc32: u32) -> Message {
        Message::TransferAck(TransferAck {
            status,
            window,
            next_seq,
            crc32,
        })
    }

    fn drain(s: &mut Sender<'_>) -> Vec<Message> {
        core::iter::from_fn(|| s.poll()).collect()
    }

    fn seqs(frames: &[Message]) -> Vec<u16> {
        frames
            .iter()
            .filter_map(|m| match m {
                Message::TransferData(d) => Some(d.seq),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn sends_windows_then_end_and_completes() {
        let image: Vec<u8> = (0..100u8).collect(); // 17 segments
        let mut s = Sender::new(&image).unwrap();
        let crc = s.crc();
        assert_eq!(
            drain(&mut s),
            vec![Message::TransferBegin(TransferBegin {
                size: 100,
                crc32: crc
            })]
        );
        assert!(s.waiting());
        assert!(s.on_message(&ack(AckStatus::Ready, 16, 0, crc)));
        assert_eq!(seqs(&drain(&mut s)), (0..16).collect::<Vec<_>>());
        assert!(s.on_message(&ack(AckStatus::Progress, 1, 16, crc)));
        assert_eq!(seqs(&drain(&mut s)), vec![16]);
        assert_eq!(s.progress().acked_segments, 16);
        assert!(s.on_message(&ack(AckStatus::Progress, 0, 17, crc)));
        assert_eq!(
            drain(&mut s),
            vec![Message::TransferEnd(TransferEnd {
                size: 100,
                crc32: crc
            })]
        );
        assert!(s.on_message(&ack(AckStatus::Complete, 0, 17, crc)));
        assert_eq!(s.outcome(), Some(SendOutcome::Complete { crc }));
        assert_eq!(s.progress().acked_bytes, 100);
    }

    #[test]
    fn a_gap_ack_goes_back_and_a_timeout_resends_the_window() {
        let image = [7u8; 60]; // 10 segments
        let mut s = Sender::new(&image).unwrap();
        let crc = s.crc();
        drain(&mut s);
        s.on_message(&ack(AckStatus::Ready, 8, 0, crc));
        assert_eq!(seqs(&drain(&mut s)), (0..8).collect::<Vec<_>>());
        // Segment 3 was lost: the controller asks from 3 with a fresh window.
        s.on_message(&ack(AckStatus::Progress, 8, 3, crc));
        assert_eq!(seqs(&drain(&mut s)), (3..10).collect::<Vec<_>>());
        // No answer: the same window again, from the last acknowledged segment.
        s.on_timeout();
        assert_eq!(seqs(&drain(&mut s)), (3..10).collect::<Vec<_>>());
    }

    #[test]
    fn foreign_and_stale_replies_are_ignored() {
        let image = [1u8; 12];
        let mut s = Sender::new(&image).unwrap();
        let crc = s.crc();
        drain(&mut s);
        let stale = Message::TransferAbortFromController(TransferAbort {
            reason: AbortReason::NotInTransfer,
            detail: DETAIL_NONE,
            next_seq: 0,
            value: 0,
        });
        assert!(!s.on_message(&stale));
        assert!(!s.on_message(&ack(AckStatus::Ready, 16, 0, crc ^ 1)));
        assert!(!s.on_message(&ack(AckStatus::Complete, 0, 2, crc)));
        assert_eq!(s.outcome(), None);
        assert!(s.waiting());
    }

    #[test]
    fn an_abort_ends_the_transfer_with_the_controllers_reason() {
        let image = [1u8; 12];
        let mut s = Sender::new(&image).unwrap();
        drain(&mut s);
        let refusal = TransferAbort {
            reason: AbortReason::ModelInvalid,
            detail: 3,
            next_seq: 2,
            value: 0,
        };
        assert!(s.on_message(&Message::TransferAbortFromController(refusal)));
        assert_eq!(s.outcome(), Some(SendOutcome::Aborted(refusal)));
        assert_eq!(s.poll(), None);
    }

    #[test]
    fn gives_up_after_the_retries_with_one_abort_frame() {
        let image = [1u8; 12];
        let mut s = Sender::new(&image).unwrap();
        let mut begins = 0;
        for _ in 0..=MAX_RETRIES {
            begins += drain(&mut s).len();
            s.on_timeout();
        }
        assert_eq!(begins, usize::from(MAX_RETRIES) + 1);
        match drain(&mut s).as_slice() {
            [Message::TransferAbortFromFlasher(a)] => assert_eq!(a.reason, AbortReason::Timeout),
            other => panic!("{other:?}"),
        }
        assert_eq!(s.outcome(), Some(SendOutcome::TimedOut));
    }

    #[test]
    fn cancel_yields_one_abort() {
        let image = [1u8; 12];
        let mut s = Sender::new(&image).unwrap();
        drain(&mut s);
        s.cancel();
        match drain(&mut s).as_slice() {
            [Message::TransferAbortFromFlasher(a)] => {
                assert_eq!(a.reason, AbortReason::Cancelled)
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(s.outcome(), Some(SendOutcome::Cancelled));
    }

    #[test]
    fn refuses_images_the_protocol_cannot_number() {
        let big = vec![0u8; MAX_IMAGE_BYTES as usize + 1];
        assert!(matches!(
            Sender::new(&big),
            Err(SenderError::TooLarge { .. })
        ));
    }
}
