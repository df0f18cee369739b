//! A flasher with fault injection, for the transfer tests on the host and under QEMU (one
//! copy, no std, no alloc): `shared`'s go-back-N [`Sender`] — the one `myogrip flash`
//! uses — driven against a [`Controller`] on a [`SimBus`], where `fault(seq, attempt)`
//! decides the fate of every data segment and a frame budget models a power cut.

use myogrip_shared::protocol::{
    ACK_TIMEOUT_MS, Message, SEGMENT_BYTES, SendOutcome, Sender, TransferAbort, TransferData,
    decode, image_crc32,
};

use super::SimBus;
use crate::controller::{Controller, MAX_ACTIVE_IMAGE_BYTES, ModelFlash, Watchdog};

/// Attempts are counted per segment of an image the controller can hold; segments past
/// that (images it refuses at `Begin`) read as attempt `u8::MAX`.
const COUNTED_SEGMENTS: usize = MAX_ACTIVE_IMAGE_BYTES.div_ceil(SEGMENT_BYTES);
/// Sender rounds before the flasher gives up: far more than any test's faults need.
const MAX_ROUNDS: usize = 100_000;
/// Polls of the controller, 1 ms apart, that the flasher waits for an answer before its
/// ack timeout: more than the signature check takes (fw bench: ≈ 40 steps).
const WAIT_POLLS: usize = 96;

/// What the flasher does with one data segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Seg {
    Send,
    Drop,
    Duplicate,
    /// Flip bits of the payload (the announced CRC stays the good image's).
    Corrupt,
    /// Hold it back and send it after the next segment.
    Swap,
}

/// How a transfer ended, seen from the flasher.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Outcome {
    Complete {
        crc: u32,
    },
    /// The controller refused it, or the flasher cancelled it (its own abort).
    Aborted(TransferAbort),
    /// The flasher stopped: frame budget spent (the power cut), retries exhausted.
    Stopped,
}

/// The flasher; set the public fields before [`Flasher::run`].
pub struct Flasher<'a> {
    pub image: &'a [u8],
    /// The CRC announced in `Begin` (tests announce a wrong one on purpose).
    pub announced_crc: u32,
    /// After this many frames the flasher goes silent: the power cut.
    pub frame_budget: usize,
    pub frames_sent: usize,
    /// Cancel (as a user would) once this many segments were acknowledged.
    pub abort_at: Option<u32>,
}

impl<'a> Flasher<'a> {
    pub fn new(image: &'a [u8]) -> Self {
        Flasher {
            image,
            announced_crc: image_crc32(image),
            frame_budget: usize::MAX,
            frames_sent: 0,
            abort_at: None,
        }
    }

    /// Sends the image to `dev`, advancing `now` (µs) as the exchange takes bus time.
    pub fn run<F: ModelFlash, W: Watchdog>(
        &mut self,
        dev: &mut Controller<SimBus, F, W>,
        now: &mut u64,
        mut fault: impl FnMut(u16, u32) -> Seg,
    ) -> Outcome {
        let Ok(mut sender) = Sender::with_crc(self.image, self.announced_crc) else {
            return Outcome::Stopped;
        };
        let mut attempts = [0u8; COUNTED_SEGMENTS];
        let mut held: Option<TransferData> = None;
        let mut cancel: Option<TransferAbort> = None;
        for _ in 0..MAX_ROUNDS {
            if cancel.is_none()
                && self
                    .abort_at
                    .is_some_and(|at| sender.progress().acked_segments >= at)
            {
                sender.cancel();
            }
            while let Some(msg) = sender.poll() {
                let ok = match msg {
                    Message::TransferData(seg) => {
                        let attempt = attempts.get_mut(usize::from(seg.seq));
                        let n = attempt.as_deref().copied().unwrap_or(u8::MAX);
                        if let Some(a) = attempt {
                            *a = a.saturating_add(1);
                        }
                        let action = fault(seg.seq, u32::from(n));
                        self.send_segment(dev, seg, action, &mut held)
                    }
                    other => {
                        if let Message::TransferAbortFromFlasher(a) = other {
                            cancel = Some(a);
                        }
                        self.flush_held(dev, &mut held) && self.send(dev, other)
                    }
                };
                if !ok {
                    return Outcome::Stopped;
                }
            }
            if !self.flush_held(dev, &mut held) {
                return Outcome::Stopped;
            }
            match sender.outcome() {
                Some(SendOutcome::Complete { crc }) => return Outcome::Complete { crc },
                Some(SendOutcome::Aborted(a)) => return Outcome::Aborted(a),
                Some(SendOutcome::Cancelled) => {
                    // Let the controller see the abort before the caller looks at it.
                    self.exchange(dev, now, &mut sender);
                    return cancel.map_or(Outcome::Stopped, Outcome::Aborted);
                }
                Some(SendOutcome::TimedOut) => return Outcome::Stopped,
                None => {}
            }
            if self.exchange(dev, now, &mut sender) == 0 {
                // No ack: the flasher's ack timeout, then the unacknowledged part again.
                *now += u64::from(ACK_TIMEOUT_MS) * 1000;
                sender.on_timeout();
            }
        }
        Outcome::Stopped
    }

    /// One frame to the controller; false once the budget is spent.
    fn send<F: ModelFlash, W: Watchdog>(
        &mut self,
        dev: &mut Controller<SimBus, F, W>,
        msg: Message,
    ) -> bool {
        if self.frames_sent >= self.frame_budget {
            return false;
        }
        self.frames_sent += 1;
        dev.bus_mut().push_message(&msg)
    }

    /// Sends a held-back segment, if any.
    fn flush_held<F: ModelFlash, W: Watchdog>(
        &mut self,
        dev: &mut Controller<SimBus, F, W>,
        held: &mut Option<TransferData>,
    ) -> bool {
        match held.take() {
            Some(h) => self.send(dev, Message::TransferData(h)),
            None => true,
        }
    }

    /// Polls the device a few times (1 ms apart) and hands its transfer replies to
    /// `sender` in order; returns how many there were. Other frames it sent are dropped.
    fn exchange<F: ModelFlash, W: Watchdog>(
        &mut self,
        dev: &mut Controller<SimBus, F, W>,
        now: &mut u64,
        sender: &mut Sender,
    ) -> usize {
        let mut replies = 0;
        // A few polls; then, while nothing answers, more of them (a real flasher waits
        // its ack timeout, and the controller polls all along: its signature check after
        // End takes some tens of polls).
        for round in 0..4 + WAIT_POLLS {
            if round >= 4 && replies > 0 {
                break;
            }
            *now += 1_000;
            dev.poll(*now);
            while let Some(frame) = dev.bus_mut().pop_sent() {
                if let Ok(m @ (Message::TransferAck(_) | Message::TransferAbortFromController(_))) =
                    decode(&frame)
                {
                    replies += 1;
                    sender.on_message(&m);
                }
            }
        }
        replies
    }

    /// One data segment through the fault injector; false when the budget ran out.
    fn send_segment<F: ModelFlash, W: Watchdog>(
        &mut self,
        dev: &mut Controller<SimBus, F, W>,
        mut seg: TransferData,
        action: Seg,
        held: &mut Option<TransferData>,
    ) -> bool {
        let ok = match action {
            Seg::Send => self.send(dev, Message::TransferData(seg)),
            Seg::Drop => true,
            Seg::Duplicate => {
                self.send(dev, Message::TransferData(seg))
                    && self.send(dev, Message::TransferData(seg))
            }
            Seg::Corrupt => {
                seg.bytes[0] ^= 0x5A;
                self.send(dev, Message::TransferData(seg))
            }
            Seg::Swap => {
                *held = Some(seg);
                return true;
            }
        };
        // A held-back segment follows the next one.
        ok && self.flush_held(dev, held)
    }
}
