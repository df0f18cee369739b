//! Safety that holds whatever a model outputs: every limit is a named constant with its
//! reason, plus the two pure functions the tick applies to targets (clamp, rate limit) and
//! the debounce that turns a per-tick condition into a fault.

use myogrip_shared::joints::JOINT_COUNT;
use myogrip_shared::network::JOINT_RANGES_CENTIDEG;

// The target limits are shared with the trainer, which applies them to every individual:
// what is trained is what the firmware sends.
pub use myogrip_shared::limits::{
    MAX_TARGET_RATE_CDEG_PER_S, clamp_targets, rate_limit, step_per_tick,
};

/// A channel whose latest iEMG frame averages below this many ADC counts of |emg| is flat.
/// 2 counts (≈ 0.6 mV at ±2.5 V / 14 bit) is the ADC's own quantisation noise: a skin
/// electrode, even over a relaxed muscle, delivers more; an electrode off or a broken lead
/// delivers less.
pub const EMG_FLAT_MEAN_ABS_COUNTS: u32 = 2;
/// Flat for this long → hold posture + `EmgFlat`. 20 ms (two 10 ms ticks, two whole iEMG
/// windows) below the ADC's own noise cannot come from a live electrode — the quietest
/// synthetic participant rests at ≈ 5 counts mean |emg| — and holding the posture is
/// harmless if it was a glitch, while a hand acting on a dead channel is not: with the
/// filter's settling and the next tick, the fault frame is out within 50 ms of the lead
/// going quiet.
pub const EMG_FLAT_MS: u32 = 20;
/// A raw sample within this many counts of full scale (`emgmax`) is at the rail. 64 counts
/// (0.8 % of 8192) allows for the front end's offset when its output saturates.
pub const EMG_RAIL_MARGIN_COUNTS: u16 = 64;
/// At the rail at every tick for this long → hold posture + `EmgSaturated`. A strong but
/// alive contraction clips only now and then; 200 ms of continuous clipping (20 checks in
/// a row) is a saturated amplifier or a shorted lead.
pub const EMG_SATURATED_MS: u32 = 200;
/// An EMG fault clears after the channel looks good for this long. 500 ms: an intermittent
/// electrode toggles faster than that, so control does not stutter on and off.
pub const EMG_RECOVERY_MS: u32 = 500;

/// Joint-state and touch frames come every tick; after this many ticks without one (and at
/// least [`PEER_TIMEOUT_MIN_MS`]) the hand has stopped reporting → hold the last measured
/// posture + `JointStateTimeout` / `TouchTimeout`. One or two frames lost to a busy bus are
/// normal, five in a row are not.
pub const PEER_TIMEOUT_TICKS: u32 = 5;
/// Lower bound of the joint-state / touch timeout: 50 ms. At the motor law's top speed
/// (2 s⁻¹ × 145° = 290°/s) a joint moves at most 14.5° in that time.
pub const PEER_TIMEOUT_MIN_MS: u32 = 50;
/// The hand's heartbeat is lost after the protocol's three periods (300 ms) → hold the
/// last measured posture + `HeartbeatLost` (detail: Hand).
pub const HAND_HEARTBEAT_TIMEOUT_MS: u32 = myogrip_shared::protocol::HEARTBEAT_TIMEOUT_MS as u32;

/// The watchdog is fed (from `poll`) only if a control tick ran within this many control
/// periods: both the sample path (which ticks) and the poll path (which feeds) must be
/// alive. Three periods tolerate one late tick without feeding a stalled loop.
pub const WATCHDOG_MAX_TICK_GAP_TICKS: u32 = 3;

/// A stored update runs only once no fingertip has touched anything (nor reported a
/// fault) for this long and no fault is active: no object is held, so the switch cannot
/// drop one, and no grasp is under way. The download itself is not a hold: the running
/// model controls the hand until the switch.
pub const SWITCH_QUIET_MS: u32 = 1_000;
/// While an update waits for that moment, an `UpdatePending` frame says so this often.
pub const UPDATE_PENDING_REPORT_MS: u32 = 1_000;
/// A new model runs on trial for this long of healthy operation (ticks on time, no
/// network step, bus or hand fault, the hand heard from) before it is confirmed: 500
/// control ticks, long enough to see the network's outputs settle and the hand follow.
pub const TRIAL_MS: u32 = 5_000;

/// The STM32F446 board's independent watchdog (IWDG): its nominal timeout, 4 s. It is
/// clocked by the LSI, 32 kHz nominal but 17–47 kHz over parts and temperature
/// (datasheet), so the timeout is as short as [`IWDG_MIN_TIMEOUT_MS`].
pub const IWDG_TIMEOUT_MS: u32 = 4_000;
/// The IWDG's shortest real timeout: 4 s × 32/47 = 2.72 s.
pub const IWDG_MIN_TIMEOUT_MS: u32 = IWDG_TIMEOUT_MS * 32_000 / 47_000;
/// Work besides one flash stall between two feeds, at most (at boot: installing the
/// default model is an erase plus ≈ 60 ms of programming).
pub const WATCHDOG_MARGIN_MS: u32 = 500;
/// The longest time between two feeds the firmware allows itself: one flash stall
/// (the protocol's [`LONGEST_FLASH_STALL_MS`](myogrip_shared::protocol::LONGEST_FLASH_STALL_MS))
/// plus the margin, below the IWDG's shortest timeout.
pub const WATCHDOG_BUDGET_MS: u32 =
    myogrip_shared::protocol::LONGEST_FLASH_STALL_MS as u32 + WATCHDOG_MARGIN_MS;
const _: () = assert!(WATCHDOG_BUDGET_MS < IWDG_MIN_TIMEOUT_MS);

/// The posture sent without a valid model (docs/method.md §6.6: all joints at 0° is the open flat
/// hand), each joint's 0° clamped into its range.
pub const OPEN_POSTURE_CDEG: [i16; JOINT_COUNT] = {
    let mut out = [0i16; JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        let r = JOINT_RANGES_CENTIDEG[i];
        out[i] = if r.min > 0 {
            r.min
        } else if r.max < 0 {
            r.max
        } else {
            0
        };
        i += 1;
    }
    out
};

/// Ticks covering `ms` at `period_us`, rounded up, at least 1.
pub fn ticks_for_ms(ms: u32, period_us: u32) -> u32 {
    let us = u64::from(ms) * 1000;
    let ticks = us.div_ceil(u64::from(period_us.max(1)));
    u32::try_from(ticks).unwrap_or(u32::MAX).max(1)
}

/// A condition checked once per tick becomes a fault after `trip` bad ticks in a row and
/// clears after `clear` good ticks in a row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Debounce {
    bad: u32,
    good: u32,
    active: bool,
}

impl Debounce {
    /// Feeds one tick; returns whether the fault is active after it.
    #[inline]
    pub fn update(&mut self, bad_now: bool, trip: u32, clear: u32) -> bool {
        if bad_now {
            self.bad = self.bad.saturating_add(1);
            self.good = 0;
            if self.bad >= trip {
                self.active = true;
            }
        } else {
            self.good = self.good.saturating_add(1);
            self.bad = 0;
            if self.good >= clear {
                self.active = false;
            }
        }
        self.active
    }

    pub fn active(&self) -> bool {
        self.active
    }

    /// Consecutive bad ticks so far.
    pub fn bad_ticks(&self) -> u32 {
        self.bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_posture_is_zero_for_this_hand() {
        // Every joint of the table spans 0° (joints.rs test), so open = all zero.
        assert_eq!(OPEN_POSTURE_CDEG, [0; JOINT_COUNT]);
    }

    #[test]
    fn debounce_trips_and_clears_on_runs() {
        let mut d = Debounce::default();
        assert!(!d.update(true, 3, 2));
        assert!(!d.update(true, 3, 2));
        assert!(d.update(true, 3, 2));
        assert!(d.update(false, 3, 2));
        assert!(d.update(true, 3, 2));
        assert!(d.update(false, 3, 2));
        assert!(!d.update(false, 3, 2));
        assert_eq!(ticks_for_ms(200, 10_000), 20);
        assert_eq!(ticks_for_ms(200, 30_000), 7);
        assert_eq!(ticks_for_ms(0, 10_000), 1);
    }
}
