//! The receiving side of the protocol's model transfer (docs/protocol.md), into the
//! inactive A/B slot, and the verify-and-commit step it shares with
//! [`Controller::provision`](super::Controller::provision).

use myogrip_shared::model::verify::Verification;
use myogrip_shared::model::{Header, Model, ModelError};
use myogrip_shared::protocol::{
    ACK_TIMEOUT_MS, AbortReason, AckStatus, BUSY_ACK_INTERVAL_MS, DETAIL_NONE, FaultReason,
    IDLE_TIMEOUT_MS, MAX_RESENT_SEGMENTS, Message, ModelSlot, SEGMENT_BYTES, TRANSFER_DEADLINE_MS,
    TransferAbort, TransferAck, TransferBegin, TransferData, TransferEnd, image_crc32,
    segment_count,
};

use super::slots::{self, BLOCK_BYTES, COMMIT_OFFSET, HEADER_OFFSET, IMAGE_OFFSET, SlotHeader};
use super::{
    BusHealth, CanBus, Controller, MAX_ACTIVE_IMAGE_BYTES, ModelFlash, SlotId, SlotStatus,
    Watchdog, compat, safety, signing,
};

/// Segments the flasher may send per ack: 16 segments are one 96-byte stage, so a window
/// ends with one flash write; a lost segment costs at most one window resent (go-back-N).
pub const TRANSFER_WINDOW: u8 = 16;
/// Image bytes collected before one flash write: a multiple of the segment size (6) and
/// of every write size up to 32.
const STAGE_BYTES: usize = 96;
const _: () = assert!(STAGE_BYTES == SEGMENT_BYTES * TRANSFER_WINDOW as usize);
const _: () = assert!(STAGE_BYTES.is_multiple_of(BLOCK_BYTES));

/// A refusal: what the abort frame says.
type Refusal = (AbortReason, u8, u32);

/// The service: its state and when it last aborted.
#[derive(Clone)]
pub(super) struct Transfer {
    state: State,
    /// `NotInTransfer` is not repeated within an ack timeout of the last abort, so the
    /// in-flight rest of a window after an abort does not flood the bus.
    last_abort_us: Option<u64>,
    /// The last poll erased flash: the CPU may have stalled, so the timers that measure
    /// silence restart at the next poll instead of counting the stall as silence.
    stalled: bool,
}

// No allocator to box the large variant in: the check's state lives here, and fw bench
// counts it in the controller's RAM.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
enum State {
    Idle,
    Receiving(Receiving),
    /// Every segment is stored and the image read back into the model buffer, its CRC,
    /// decoder and compatibility checked: its signature is checked a step per poll
    /// (`check_work`), and End gets no answer until `Complete` or the abort.
    Verifying(Verifying),
    /// The last transfer completed: a repeated End gets the same Complete.
    Completed {
        size: u32,
        crc: u32,
        segments: u32,
        computed: u32,
    },
}

#[derive(Clone)]
struct Receiving {
    slot: SlotId,
    /// The slot is erased up to (excluding) this flash offset, one unit per poll;
    /// segments are taken once it reaches `erase_end`.
    erase_at: u32,
    erase_end: u32,
    size: u32,
    crc: u32,
    segments: u32,
    next_seq: u32,
    /// Segments up to (excluding) this one are granted.
    window_end: u32,
    /// A gap at the current `next_seq` was answered already.
    gap_acked: bool,
    header_checked: bool,
    stage: [u8; STAGE_BYTES],
    stage_len: usize,
    /// Image bytes already written to flash (a multiple of the stage).
    written: u32,
    /// When the transfer last moved on (the idle timeout) and when it began (its deadline).
    last_us: u64,
    began_us: u64,
    last_busy_ack_us: u64,
    /// Segments that arrived again or early (duplicates, gaps).
    resent: u32,
}

#[derive(Clone)]
struct Verifying {
    slot: SlotId,
    size: u32,
    crc: u32,
    segments: u32,
    check: Verification,
}

impl Transfer {
    pub(super) const IDLE: Transfer = Transfer {
        state: State::Idle,
        last_abort_us: None,
        stalled: false,
    };

    /// A transfer is in progress: receiving, or checking what it received.
    pub(super) fn receiving(&self) -> bool {
        matches!(self.state, State::Receiving(_) | State::Verifying(_))
    }
}

enum DataOutcome {
    Stored,
    Duplicate,
    /// A segment past `next_seq`: dropped, answered once with the missing `next_seq`.
    Gap(Option<TransferAck>),
    Ack(TransferAck),
    Refuse(Refusal),
}

impl Receiving {
    fn erasing(&self) -> bool {
        self.erase_at < self.erase_end
    }

    /// The answer to `Begin`: "wait" (window 0) while the slot is being erased.
    fn ready(&self) -> TransferAck {
        let window = if self.erasing() {
            0
        } else {
            self.progress().window
        };
        TransferAck {
            status: AckStatus::Ready,
            window,
            next_seq: 0,
            crc32: self.crc,
        }
    }

    fn progress(&self) -> TransferAck {
        let window = self.window_end.saturating_sub(self.next_seq);
        TransferAck {
            status: AckStatus::Progress,
            window: u8::try_from(window).unwrap_or(u8::MAX),
            next_seq: seq_u16(self.next_seq),
            crc32: self.crc,
        }
    }

    fn grant(&mut self) {
        self.window_end = self
            .next_seq
            .saturating_add(u32::from(TRANSFER_WINDOW))
            .min(self.segments);
    }

    fn data<F: ModelFlash>(&mut self, d: &TransferData, flash: &mut F, base: u32) -> DataOutcome {
        let seq = u32::from(d.seq);
        if seq >= self.segments {
            return DataOutcome::Refuse((AbortReason::OutOfOrder, DETAIL_NONE, seq));
        }
        if self.erasing() {
            return DataOutcome::Gap(Some(self.ready()));
        }
        if seq < self.next_seq {
            return DataOutcome::Duplicate;
        }
        if seq >= self.window_end {
            return DataOutcome::Refuse((AbortReason::OutOfOrder, DETAIL_NONE, seq));
        }
        if seq > self.next_seq {
            if self.gap_acked {
                return DataOutcome::Gap(None);
            }
            self.gap_acked = true;
            self.grant();
            return DataOutcome::Gap(Some(self.progress()));
        }
        // seq < segments, so 6·seq < size.
        let offset = seq * SEGMENT_BYTES as u32;
        let n = (self.size - offset).min(SEGMENT_BYTES as u32) as usize;
        for &byte in d.bytes.iter().take(n) {
            if let Some(slot) = self.stage.get_mut(self.stage_len) {
                *slot = byte;
                self.stage_len += 1;
            }
        }
        if self.stage_len == STAGE_BYTES
            && let Err(at) = self.write_stage(flash, base, false)
        {
            return DataOutcome::Refuse((AbortReason::FlashWriteFailed, DETAIL_NONE, at));
        }
        self.next_seq += 1;
        self.gap_acked = false;
        if !self.header_checked && self.written == 0 && self.stage_len >= HEADER_BYTES {
            self.header_checked = true;
            if let Err(refusal) = check_header(
                self.stage.get(..HEADER_BYTES).unwrap_or_default(),
                self.size,
            ) {
                return DataOutcome::Refuse(refusal);
            }
        }
        if self.next_seq == self.window_end {
            self.grant();
            return DataOutcome::Ack(self.progress());
        }
        DataOutcome::Stored
    }

    /// Writes the stage at its place in the image (padded with `0xFF` to the write size
    /// when `last`); returns the slot offset on failure. Not inlined: two callers, a cold
    /// path (as for the frame senders below, one copy each saves flash).
    #[inline(never)]
    fn write_stage<F: ModelFlash>(
        &mut self,
        flash: &mut F,
        base: u32,
        last: bool,
    ) -> Result<(), u32> {
        let at = IMAGE_OFFSET + self.written;
        let len = if last {
            self.stage_len.div_ceil(F::WRITE_SIZE) * F::WRITE_SIZE
        } else {
            self.stage_len
        };
        if len > 0 {
            let bytes = self.stage.get(..len).ok_or(at)?;
            flash.write(base + at, bytes).map_err(|_| at)?;
        }
        // stage_len ≤ 96.
        self.written += self.stage_len as u32;
        self.stage = [0xFF; STAGE_BYTES];
        self.stage_len = 0;
        Ok(())
    }
}

const HEADER_BYTES: usize = myogrip_shared::model::HEADER_LEN;

/// The model header of the first 12 bytes, and the length it announces against the
/// transfer's size: an older format version is refused as unsigned at once (it has no
/// signature), anything else the header says as the decoder would.
fn check_header(head: &[u8], size: u32) -> Result<(), Refusal> {
    if let Some(version) = signing::older_version(head) {
        return Err((AbortReason::Unsigned, version as u8, 0));
    }
    Header::parse(head)
        .and_then(|h| h.check_len(usize::try_from(size).unwrap_or(usize::MAX)))
        .map_err(|e: ModelError| (AbortReason::ModelInvalid, e.code(), 0))
}

/// Erases `from..to` one erase unit at a time (each a separate flash operation, as on
/// the hardware); returns the slot-relative offset of a unit that failed.
fn erase_units<F: ModelFlash>(flash: &mut F, from: u32, to: u32) -> Result<(), u32> {
    let mut at = from;
    while at < to {
        let end = next_unit_end(at, to, F::ERASE_SIZE);
        erase_unit(flash, at, end).map_err(|()| at - from)?;
        at = end;
    }
    Ok(())
}

fn next_unit_end(at: u32, to: u32, unit: usize) -> u32 {
    let unit = u32::try_from(unit).unwrap_or(u32::MAX).max(1);
    at.saturating_add(unit).min(to)
}

/// Erases one unit unless it reads blank already (a repeated or restarted `Begin` on a
/// slot that nothing was written to costs a read, not a sector erase); true if it erased.
#[inline(never)]
fn erase_unit<F: ModelFlash>(flash: &mut F, from: u32, to: u32) -> Result<bool, ()> {
    let mut chunk = [0u8; 32];
    let mut at = from;
    let mut blank = true;
    while blank && at < to {
        let n = (to - at).min(chunk.len() as u32) as usize;
        let len = n.div_ceil(F::READ_SIZE) * F::READ_SIZE;
        let bytes = chunk.get_mut(..len.min(32)).ok_or(())?;
        if flash.read(at, bytes).is_err() {
            blank = false;
        }
        blank &= bytes.iter().take(n).all(|&b| b == 0xFF);
        at += n as u32;
    }
    if blank {
        return Ok(false);
    }
    flash.erase(from, to).map_err(|_| ())?;
    Ok(true)
}

fn seq_u16(seq: u32) -> u16 {
    u16::try_from(seq).unwrap_or(u16::MAX)
}

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    /// Largest image this controller accepts.
    pub fn max_image_len(&self) -> u32 {
        let buf = MAX_ACTIVE_IMAGE_BYTES as u32;
        self.geometry.map_or(0, |g| g.max_image().min(buf))
    }

    fn inactive_slot(&self) -> SlotId {
        self.active.as_ref().map_or(SlotId::A, |a| a.slot.other())
    }

    #[inline(never)]
    fn send_ack(&mut self, ack: TransferAck) {
        self.queue(&Message::TransferAck(ack));
    }

    /// Ends any transfer with an abort frame.
    #[inline(never)]
    fn refuse(&mut self, (reason, detail, value): Refusal, now_us: u64) {
        let next_seq = match &self.transfer.state {
            State::Receiving(r) => seq_u16(r.next_seq),
            State::Verifying(v) => seq_u16(v.segments),
            _ => 0,
        };
        if self.transfer.receiving() {
            self.counters.transfers_aborted = self.counters.transfers_aborted.saturating_add(1);
        }
        self.transfer.state = State::Idle;
        self.transfer.last_abort_us = Some(now_us);
        let abort = TransferAbort {
            reason,
            detail,
            next_seq,
            value,
        };
        self.queue(&Message::TransferAbortFromController(abort));
    }

    fn not_in_transfer(&mut self, now_us: u64) {
        let quiet = u64::from(ACK_TIMEOUT_MS) * 1000;
        let recent = self
            .transfer
            .last_abort_us
            .is_some_and(|t| now_us.saturating_sub(t) < quiet);
        if !recent {
            self.refuse((AbortReason::NotInTransfer, DETAIL_NONE, 0), now_us);
        }
    }

    pub(super) fn on_transfer_begin(&mut self, b: TransferBegin, now_us: u64) {
        // The same Begin again before any segment was stored (its ack was lost or is still
        // on its way): the same answer, no second erase.
        if let State::Receiving(r) = &self.transfer.state
            && r.size == b.size
            && r.crc == b.crc32
            && r.next_seq == 0
        {
            let ack = r.ready();
            return self.send_ack(ack);
        }
        let max = self.max_image_len();
        if b.size == 0 {
            return self.refuse((AbortReason::EmptyImage, DETAIL_NONE, 0), now_us);
        }
        if b.size > max {
            return self.refuse((AbortReason::SizeTooLarge, DETAIL_NONE, max), now_us);
        }
        let Some(geometry) = self.geometry else {
            return self.refuse((AbortReason::SizeTooLarge, DETAIL_NONE, 0), now_us);
        };
        if self.trial.is_some() {
            // The inactive slot holds the only confirmed model.
            return self.refuse((AbortReason::Busy, DETAIL_NONE, 0), now_us);
        }
        let slot = self.inactive_slot();
        let base = geometry.base(slot);
        let end = base + geometry.erase_len(b.size, F::ERASE_SIZE);
        // The slot is about to change: whatever boot found in it (or an update waiting in it)
        // is gone.
        self.pending = None;
        self.boot
            .set(slot, SlotStatus::Invalid(slots::SlotError::Uncommitted));
        let segments = segment_count(b.size);
        // Erased later, one unit per poll (`transfer_work`), after this "wait" has gone out.
        let mut rx = Receiving {
            slot,
            erase_at: base,
            erase_end: end,
            size: b.size,
            crc: b.crc32,
            segments,
            next_seq: 0,
            window_end: 0,
            gap_acked: false,
            header_checked: false,
            stage: [0xFF; STAGE_BYTES],
            stage_len: 0,
            written: 0,
            last_us: now_us,
            began_us: now_us,
            last_busy_ack_us: now_us,
            resent: 0,
        };
        rx.grant();
        let ack = rx.ready();
        self.transfer.state = State::Receiving(rx);
        self.send_ack(ack);
    }

    /// The transfer's flash work of one poll, after the poll's frames went out: at most
    /// one erase unit (on the STM32F446 one sector, up to
    /// [`LONGEST_FLASH_STALL_MS`](myogrip_shared::protocol::LONGEST_FLASH_STALL_MS) with
    /// the CPU stalled); then `Ready` with the window, or the "wait" again every
    /// [`BUSY_ACK_INTERVAL_MS`]. Returns whether it queued a frame.
    #[inline(never)]
    pub(super) fn transfer_work(&mut self, now_us: u64) -> bool {
        let State::Receiving(r) = &mut self.transfer.state else {
            return false;
        };
        if !r.erasing() {
            return false;
        }
        let base = self.geometry.map_or(0, |g| g.base(r.slot));
        // Blank units cost a read each; the first unit that needs erasing ends the poll.
        while r.erasing() && !self.transfer.stalled {
            let at = r.erase_at;
            let end = next_unit_end(at, r.erase_end, F::ERASE_SIZE);
            match erase_unit(&mut self.flash, at, end) {
                Ok(erased) => self.transfer.stalled = erased,
                Err(()) => {
                    let refusal = (AbortReason::FlashWriteFailed, DETAIL_NONE, at - base);
                    self.refuse(refusal, now_us);
                    return true;
                }
            }
            r.erase_at = end;
        }
        let busy = u64::from(BUSY_ACK_INTERVAL_MS) * 1000;
        if r.erasing() && now_us.saturating_sub(r.last_busy_ack_us) < busy {
            return false;
        }
        r.last_busy_ack_us = now_us;
        r.last_us = now_us;
        let ack = r.ready();
        self.send_ack(ack);
        true
    }

    /// At the start of a poll after flash work: the timers that measure silence (the
    /// transfer's, the hand's) start again now, since the stall was ours, not theirs.
    #[inline(never)]
    pub(super) fn after_stall(&mut self, now_us: u64) {
        if !core::mem::take(&mut self.transfer.stalled) {
            return;
        }
        if let State::Receiving(r) = &mut self.transfer.state {
            r.last_us = now_us;
        }
        self.last_touch_us = now_us;
        self.last_heartbeat_us = now_us;
        self.last_joint_state_us = [now_us; myogrip_shared::protocol::JOINT_GROUPS];
    }

    pub(super) fn on_transfer_data(&mut self, d: TransferData, now_us: u64) {
        let base = match (&self.transfer.state, self.geometry) {
            (State::Receiving(r), Some(g)) => g.base(r.slot),
            _ => return self.not_in_transfer(now_us),
        };
        let State::Receiving(r) = &mut self.transfer.state else {
            return;
        };
        let outcome = r.data(&d, &mut self.flash, base);
        match outcome {
            DataOutcome::Stored | DataOutcome::Ack(_) => r.last_us = now_us,
            DataOutcome::Duplicate | DataOutcome::Gap(_) => r.resent = r.resent.saturating_add(1),
            DataOutcome::Refuse(_) => {}
        }
        let resent = r.resent;
        let c = &mut self.counters;
        match outcome {
            DataOutcome::Stored => {}
            DataOutcome::Duplicate => c.segments_duplicate = c.segments_duplicate.saturating_add(1),
            DataOutcome::Gap(ack) => {
                c.segments_gap = c.segments_gap.saturating_add(1);
                if let Some(ack) = ack {
                    self.send_ack(ack);
                }
            }
            DataOutcome::Ack(ack) => self.send_ack(ack),
            DataOutcome::Refuse(refusal) => return self.refuse(refusal, now_us),
        }
        if resent > MAX_RESENT_SEGMENTS {
            self.refuse((AbortReason::OutOfOrder, DETAIL_NONE, resent), now_us);
        }
    }

    pub(super) fn on_transfer_end(&mut self, e: TransferEnd, now_us: u64) {
        let (slot, size, crc, segments) = match &mut self.transfer.state {
            State::Completed {
                size,
                crc,
                segments,
                computed,
            } if *size == e.size && *crc == e.crc32 => {
                let ack = TransferAck {
                    status: AckStatus::Complete,
                    window: 0,
                    next_seq: seq_u16(*segments),
                    crc32: *computed,
                };
                return self.send_ack(ack);
            }
            // Checking the signature: `Complete` or the abort follows from `check_work`.
            State::Verifying(_) => return,
            State::Receiving(r) => {
                if r.erasing() {
                    let ack = r.ready();
                    return self.send_ack(ack);
                }
                if e.size != r.size || e.crc32 != r.crc {
                    let refusal = (AbortReason::EndMismatch, DETAIL_NONE, 0);
                    return self.refuse(refusal, now_us);
                }
                if r.next_seq < r.segments {
                    // Segments are missing: ask for them again.
                    r.grant();
                    let ack = r.progress();
                    return self.send_ack(ack);
                }
                let base = self.geometry.map_or(0, |g| g.base(r.slot));
                if let Err(at) = r.write_stage(&mut self.flash, base, true) {
                    let refusal = (AbortReason::FlashWriteFailed, DETAIL_NONE, at);
                    return self.refuse(refusal, now_us);
                }
                (r.slot, r.size, r.crc, r.segments)
            }
            _ => return self.not_in_transfer(now_us),
        };
        match self.check_image(slot, size, Some(crc)) {
            Ok(Some(check)) => {
                self.transfer.state = State::Verifying(Verifying {
                    slot,
                    size,
                    crc,
                    segments,
                    check,
                });
            }
            Ok(None) => self.finish_transfer(slot, size, crc, segments, now_us),
            Err(refusal) => self.refuse(refusal, now_us),
        }
    }

    /// One step of the signature check (one poll's work, ≤ 150 000 instructions: fw bench);
    /// at its end the commit or the abort (queued: the poll's flush sends it).
    #[inline(never)]
    pub(super) fn check_work(&mut self, now_us: u64) {
        let State::Verifying(v) = &mut self.transfer.state else {
            return;
        };
        let image = self.buf.get(..v.size as usize).unwrap_or_default();
        let Some(key) = self.trusted.as_ref() else {
            let refusal = (AbortReason::WrongKey, DETAIL_NONE, 0);
            return self.refuse(refusal, now_us);
        };
        match v.check.step(image, key) {
            None => {}
            Some(Err(e)) => self.refuse((signing::abort_reason(e), DETAIL_NONE, 0), now_us),
            Some(Ok(())) => {
                let (slot, size, crc, segments) = (v.slot, v.size, v.crc, v.segments);
                self.finish_transfer(slot, size, crc, segments, now_us);
            }
        }
    }

    /// A received image that passed every check but the counter: the rollback check, then
    /// the commit, `Complete` (or the abort).
    fn finish_transfer(&mut self, slot: SlotId, size: u32, crc: u32, segments: u32, now_us: u64) {
        match self.commit_image(slot, size, crc, Switch::WhenSafe) {
            Ok(computed) => {
                self.counters.transfers_completed =
                    self.counters.transfers_completed.saturating_add(1);
                self.transfer.state = State::Completed {
                    size,
                    crc,
                    segments,
                    computed,
                };
                self.send_ack(TransferAck {
                    status: AckStatus::Complete,
                    window: 0,
                    next_seq: seq_u16(segments),
                    crc32: computed,
                });
            }
            Err(refusal) => self.refuse(refusal, now_us),
        }
    }

    pub(super) fn on_transfer_cancel(&mut self) {
        if self.transfer.receiving() {
            self.counters.transfers_cancelled = self.counters.transfers_cancelled.saturating_add(1);
        }
        self.transfer.state = State::Idle;
    }

    /// The idle timeout and the deadline: each an abort with `Timeout` naming its limit.
    pub(super) fn transfer_timeout(&mut self, now_us: u64) {
        let State::Receiving(r) = &self.transfer.state else {
            return;
        };
        let idle = u64::from(IDLE_TIMEOUT_MS) * 1000;
        let deadline = u64::from(TRANSFER_DEADLINE_MS) * 1000;
        let limit_ms = if now_us.saturating_sub(r.began_us) > deadline {
            TRANSFER_DEADLINE_MS
        } else if now_us.saturating_sub(r.last_us) > idle {
            u32::from(IDLE_TIMEOUT_MS)
        } else {
            return;
        };
        self.refuse((AbortReason::Timeout, DETAIL_NONE, limit_ms), now_us);
    }

    pub(super) fn install(&mut self, image: &[u8]) -> Result<ModelSlot, TransferAbort> {
        let refusal = |(reason, detail, value): Refusal| TransferAbort {
            reason,
            detail,
            next_seq: 0,
            value,
        };
        let size = u32::try_from(image.len()).unwrap_or(u32::MAX);
        let max = self.max_image_len();
        if size == 0 {
            return Err(refusal((AbortReason::EmptyImage, DETAIL_NONE, 0)));
        }
        if size > max {
            return Err(refusal((AbortReason::SizeTooLarge, DETAIL_NONE, max)));
        }
        if self.transfer.receiving() || self.trial.is_some() {
            return Err(refusal((AbortReason::Busy, DETAIL_NONE, 0)));
        }
        let Some(geometry) = self.geometry else {
            return Err(refusal((AbortReason::SizeTooLarge, DETAIL_NONE, 0)));
        };
        let slot = self.inactive_slot();
        let base = geometry.base(slot);
        let failed = |at: u32| refusal((AbortReason::FlashWriteFailed, DETAIL_NONE, at));
        self.pending = None;
        self.boot
            .set(slot, SlotStatus::Invalid(slots::SlotError::Uncommitted));
        erase_units(
            &mut self.flash,
            base,
            base + geometry.erase_len(size, F::ERASE_SIZE),
        )
        .map_err(failed)?;
        let mut at = IMAGE_OFFSET;
        for chunk in image.chunks(STAGE_BYTES) {
            let mut stage = [0xFF; STAGE_BYTES];
            for (dst, src) in stage.iter_mut().zip(chunk) {
                *dst = *src;
            }
            let len = chunk.len().div_ceil(F::WRITE_SIZE) * F::WRITE_SIZE;
            let bytes = stage.get(..len).ok_or_else(|| failed(at))?;
            self.flash.write(base + at, bytes).map_err(|_| failed(at))?;
            at += chunk.len() as u32;
        }
        // At once: nothing ticks while a board installs its model.
        let check = self.check_image(slot, size, None).map_err(refusal)?;
        if let (Some(mut check), Some(key)) = (check, self.trusted.as_ref()) {
            let image = self.buf.get(..image.len()).unwrap_or_default();
            let outcome = loop {
                if let Some(outcome) = check.step(image, key) {
                    break outcome;
                }
            };
            outcome.map_err(|e| refusal((signing::abort_reason(e), DETAIL_NONE, 0)))?;
        }
        let computed = image_crc32(self.buf.get(..image.len()).unwrap_or_default());
        self.commit_image(slot, size, computed, Switch::Confirmed)
            .map_err(refusal)?;
        Ok(slot.wire())
    }

    /// Reads the written image back into the model buffer and checks CRC (against
    /// `announced` if given), an older version (unsigned), decoder and compatibility, then
    /// starts the signature check (`None`: nothing to check, a development build's
    /// unsigned model). A refusal changes nothing that runs: the running model works from
    /// its packed weights and state, never from the buffer, and activation writes those
    /// last.
    fn check_image(
        &mut self,
        slot: SlotId,
        size: u32,
        announced: Option<u32>,
    ) -> Result<Option<Verification>, Refusal> {
        let failed = |at: u32| (AbortReason::FlashWriteFailed, DETAIL_NONE, at);
        let geometry = self.geometry.ok_or(failed(0))?;
        let base = geometry.base(slot);
        let len = usize::try_from(size).map_err(|_| failed(IMAGE_OFFSET))?;
        let padded = len.div_ceil(F::READ_SIZE) * F::READ_SIZE;
        let dst = self.buf.get_mut(..padded).ok_or(failed(IMAGE_OFFSET))?;
        self.flash
            .read(base + IMAGE_OFFSET, dst)
            .map_err(|_| failed(IMAGE_OFFSET))?;
        let image = self.buf.get(..len).unwrap_or_default();
        let computed = image_crc32(image);
        if announced.is_some_and(|crc| crc != computed) {
            return Err((AbortReason::CrcMismatch, DETAIL_NONE, computed));
        }
        if let Some(version) = signing::older_version(image) {
            return Err((AbortReason::Unsigned, version as u8, 0));
        }
        let model = Model::decode(image).map_err(|e| (AbortReason::ModelInvalid, e.code(), 0))?;
        compat::check(&model, &self.config)
            .map_err(|i| (AbortReason::Incompatible, i.code(), 0))?;
        signing::start(image, self.trusted.as_ref())
            .map_err(|e| (signing::abort_reason(e), DETAIL_NONE, 0))
    }

    /// The running model's counter: an update must be above it (0 without a model).
    fn rollback_floor(&self) -> u64 {
        self.active.as_ref().map_or(0, |a| a.counter)
    }

    /// Commits the checked and verified image in the buffer: the rollback check, then the
    /// slot header, then the commit mark, and the switch as `switch` says. The floor is the
    /// running model's counter, so it rises only once the new slot runs: a power cut at
    /// any write leaves the old slot, which the floor never refuses.
    fn commit_image(
        &mut self,
        slot: SlotId,
        size: u32,
        computed: u32,
        switch: Switch,
    ) -> Result<u32, Refusal> {
        let failed = |at: u32| (AbortReason::FlashWriteFailed, DETAIL_NONE, at);
        let geometry = self.geometry.ok_or(failed(0))?;
        let base = geometry.base(slot);
        let len = usize::try_from(size).map_err(|_| failed(IMAGE_OFFSET))?;
        let floor = self.rollback_floor();
        let counter = signing::counter(self.buf.get(..len).unwrap_or_default());
        if counter <= floor && !(cfg!(feature = "allow-unsigned") && counter == 0) {
            return Err((AbortReason::Rollback, DETAIL_NONE, floor as u32));
        }
        let seq = self.max_seq.wrapping_add(1);
        let header = SlotHeader {
            seq,
            len: size,
            image_crc: computed,
        };
        slots::write_block(&mut self.flash, base + HEADER_OFFSET, &header.to_block())
            .map_err(|_| failed(HEADER_OFFSET))?;
        slots::write_block(
            &mut self.flash,
            base + COMMIT_OFFSET,
            &slots::commit_block(),
        )
        .map_err(|_| failed(COMMIT_OFFSET))?;
        self.max_seq = seq;
        let committed = Committed {
            slot,
            seq,
            image_crc: computed,
            len,
        };
        if switch == Switch::WhenSafe && self.active.is_some() {
            // The running model goes on; `switch_when_safe` makes the change.
            self.boot.set(slot, SlotStatus::Pending { seq });
            self.pending = Some(Pending {
                committed,
                reported_us: None,
            });
            return Ok(computed);
        }
        // Nothing runs yet (or the board installs its own model): at once, and confirmed,
        // since no confirmed model is there to go back to; a trial that could only revert
        // to no model would lose the device's only model to a hiccup of the hand.
        let result = self
            .write_marks(committed, true)
            .and_then(|()| self.activate_committed(committed));
        match result {
            Ok(()) => Ok(computed),
            Err(SlotStatus::ModelInvalid(e)) => Err((AbortReason::ModelInvalid, e.code(), 0)),
            Err(SlotStatus::Incompatible(i)) => Err((AbortReason::Incompatible, i.code(), 0)),
            Err(_) => Err(failed(slots::trailer_offset(size))),
        }
    }

    /// The trial mark, and the confirm mark too when `confirmed`.
    fn write_marks(&mut self, c: Committed, confirmed: bool) -> Result<(), SlotStatus> {
        let geometry = self
            .geometry
            .ok_or(SlotStatus::Invalid(slots::SlotError::WriteFailed))?;
        let len = u32::try_from(c.len).unwrap_or(u32::MAX);
        slots::write_mark(&mut self.flash, &geometry, c.slot, len, false)
            .map_err(SlotStatus::Invalid)?;
        if confirmed {
            slots::write_mark(&mut self.flash, &geometry, c.slot, len, true)
                .map_err(SlotStatus::Invalid)?;
        }
        Ok(())
    }

    /// Makes the committed image in the buffer the running model, and says so in the boot
    /// report (the slot it replaces becomes the standby).
    fn activate_committed(&mut self, c: Committed) -> Result<(), SlotStatus> {
        let previous = self.active.as_ref().map(|a| (a.slot, a.seq));
        if let Err(status) = self.activate_buffer(c.slot, c.seq, c.image_crc, c.len) {
            self.boot.set(c.slot, status);
            return Err(status);
        }
        self.boot.set(c.slot, SlotStatus::Active { seq: c.seq });
        if let Some((old, old_seq)) = previous.filter(|(old, _)| *old != c.slot) {
            self.boot.set(old, SlotStatus::Standby { seq: old_seq });
        }
        Ok(())
    }

    /// A stored and committed update waits for a safe moment ([`safety::SWITCH_QUIET_MS`]
    /// without fingertip contact, and no fault); until then the running model controls
    /// the hand and an `UpdatePending` frame says so every
    /// [`safety::UPDATE_PENDING_REPORT_MS`].
    #[inline(never)]
    pub(super) fn switch_when_safe(&mut self, now_us: u64) {
        let Some(p) = self.pending.as_mut() else {
            return;
        };
        let quiet = u64::from(safety::SWITCH_QUIET_MS) * 1000;
        let safe = self.faults.is_empty() && now_us.saturating_sub(self.last_contact_us) >= quiet;
        let every = u64::from(safety::UPDATE_PENDING_REPORT_MS) * 1000;
        // Reported at least once, so the switch is never in the poll that stored the image
        // (that poll's flash work is long enough).
        let first = p.reported_us.is_none();
        if first
            || (!safe
                && p.reported_us
                    .is_some_and(|t| now_us.saturating_sub(t) >= every))
        {
            p.reported_us = Some(now_us);
            let slot = p.committed.slot.wire().to_u8();
            self.fault_frame(FaultReason::UpdatePending, slot, 0);
        }
        let Some(p) = self.pending.as_ref() else {
            return;
        };
        let committed = p.committed;
        if first || !safe {
            return;
        }
        self.pending = None;
        // The trial mark first, so that a reset from here on reverts. Verified before it was
        // committed, so activation cannot fail short of a bug; if anything fails, the
        // running model stays and the boot report names the reason.
        if let Err(status) = self.write_marks(committed, false) {
            return self.boot.set(committed.slot, status);
        }
        if self.activate_committed(committed).is_ok() {
            self.start_trial(now_us);
            self.boot
                .set(committed.slot, SlotStatus::Trial { seq: committed.seq });
        }
    }
}

/// When a verified update becomes the running model.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Switch {
    /// At once, confirmed: the board installs its built-in model.
    Confirmed,
    /// On trial, at the next safe moment ([`Controller::switch_when_safe`]); at once and
    /// confirmed if no model runs.
    WhenSafe,
}

/// A committed image in the model buffer.
#[derive(Clone, Copy)]
struct Committed {
    slot: SlotId,
    seq: u32,
    image_crc: u32,
    len: usize,
}

/// An update that is stored and committed and waits to run.
#[derive(Clone, Copy)]
pub(super) struct Pending {
    committed: Committed,
    /// When `UpdatePending` was last sent.
    reported_us: Option<u64>,
}

impl Pending {
    pub(super) fn slot(&self) -> SlotId {
        self.committed.slot
    }
}
