//! Limits on joint targets that hold whatever a model outputs. The firmware applies them to
//! every tick's targets and the trainer applies the same functions to every individual, so
//! the targets a model was trained with are the targets it sends on the bus.
use crate::joints::JOINT_COUNT;
use crate::network::{JOINT_RANGES_CENTIDEG, JointRangeCentideg, targets_centideg};

/// Fastest a joint target may move, centidegrees per second (1000°/s, 10° per 10 ms tick).
/// The motor law (Eq. 20, ωv = 2 s⁻¹) follows a target with a 0.5 s time constant, so
/// a target sweeping the widest range (135°) in 0.135 s changes a trained grasp little,
/// while a model chattering between extremes every tick is cut to ±10° of target motion.
pub const MAX_TARGET_RATE_CDEG_PER_S: u32 = 100_000;

/// Every target into its joint's range (shared's joint table).
#[inline]
pub fn clamp_targets(targets: &mut [i16; JOINT_COUNT]) {
    for (t, &(low, high)) in targets.iter_mut().zip(&BOUNDS) {
        // `clamp` with `low ≤ high` (BOUNDS): max then min, without clamp's check.
        *t = (*t).max(low).min(high);
    }
}

/// `(low, high)` of a range given either way round.
const fn bounds(range: JointRangeCentideg) -> (i16, i16) {
    if range.min <= range.max {
        (range.min, range.max)
    } else {
        (range.max, range.min)
    }
}

/// [`bounds`] of every joint, worked out at compile time rather than per tick.
const BOUNDS: [(i16, i16); JOINT_COUNT] = {
    let mut out = [(0, 0); JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        out[i] = bounds(JOINT_RANGES_CENTIDEG[i]);
        i += 1;
    }
    out
};

/// Moves each of `previous` toward `wanted` by at most `max_step` centidegrees, then into
/// the joint's range. Exact i32 arithmetic: `|wanted − previous| ≤ 65535`.
#[inline]
pub fn rate_limit(
    previous: &[i16; JOINT_COUNT],
    wanted: &[i16; JOINT_COUNT],
    max_step: u16,
) -> [i16; JOINT_COUNT] {
    let step = i32::from(max_step);
    let mut out = [0i16; JOINT_COUNT];
    for i in 0..JOINT_COUNT {
        let (p, w) = (i32::from(previous[i]), i32::from(wanted[i]));
        // `clamp`s whose bounds are in order (`-step ≤ step`, BOUNDS) as max then min,
        // without clamp's check.
        let moved = p + (w - p).max(-step).min(step);
        let (low, high) = BOUNDS[i];
        // Between p and w, both i16: fits.
        out[i] = moved.max(i32::from(low)).min(i32::from(high)) as i16;
    }
    out
}

/// What a tick sends for network outputs `outputs` (Q2.14): their Eq. 19 targets
/// ([`targets_centideg`]), rate-limited from `previous` by `max_step` ([`rate_limit`]).
#[inline]
pub fn limited_targets(
    previous: &[i16; JOINT_COUNT],
    outputs: &[i16; JOINT_COUNT],
    max_step: u16,
) -> [i16; JOINT_COUNT] {
    rate_limit(previous, &targets_centideg(outputs), max_step)
}

/// The per-tick target step for a rate in cdeg/s at a control period: `rate · period`,
/// rounded down, saturated to `u16` (a step of 65535 is no limit at all).
pub fn step_per_tick(rate_cdeg_per_s: u32, period_us: u32) -> u16 {
    let step = u64::from(rate_cdeg_per_s) * u64::from(period_us) / 1_000_000;
    u16::try_from(step).unwrap_or(u16::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_each_range_in_order() {
        for (b, r) in BOUNDS.iter().zip(&JOINT_RANGES_CENTIDEG) {
            assert_eq!(*b, (r.min.min(r.max), r.max.max(r.min)));
        }
        let reversed = JointRangeCentideg { min: 5, max: -5 };
        assert_eq!(bounds(reversed), (-5, 5));
    }

    #[test]
    fn rate_limit_moves_at_most_the_step_and_stays_in_range() {
        let prev = [0i16; JOINT_COUNT];
        let wanted = [i16::MAX; JOINT_COUNT];
        let out = rate_limit(&prev, &wanted, 1000);
        assert!(out.iter().all(|&t| t == 1000));
        let out = rate_limit(&prev, &[i16::MIN; JOINT_COUNT], u16::MAX);
        for (t, r) in out.iter().zip(&JOINT_RANGES_CENTIDEG) {
            assert_eq!(*t, r.min);
        }
        assert_eq!(step_per_tick(MAX_TARGET_RATE_CDEG_PER_S, 10_000), 1000);
        assert_eq!(step_per_tick(u32::MAX, 100_000), u16::MAX);
    }
}
