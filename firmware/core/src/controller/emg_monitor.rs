//! The EMG monitor: flat and saturated detection per channel, checked once per tick on the
//! window sums and the raw sample, debounced with the times of [`safety`].

use myogrip_shared::emg::MAX_CHANNELS;

use super::safety::{self, Debounce};
use super::{ActiveFault, FaultSet};

/// Flat and saturated detection per channel, checked once per tick.
#[derive(Clone, Copy, Debug)]
pub(super) struct EmgMonitor {
    /// A frame's iEMG sum (Q4 counts) below this is flat.
    flat_below_q4: u32,
    /// |raw sample| at or above this is at the rail.
    rail_counts: i32,
    flat_trip: u32,
    saturated_trip: u32,
    clear: u32,
    pub(super) flat: [Debounce; MAX_CHANNELS],
    pub(super) saturated: [Debounce; MAX_CHANNELS],
}

impl EmgMonitor {
    /// `full_scale`: the device's ADC full scale (not the model's `emgmax`, which the
    /// compatibility check requires to equal it).
    pub(super) fn new(temg: u16, full_scale: u16, period_us: u32) -> EmgMonitor {
        // ≤ 2 · 64 · 16: no overflow.
        let flat_below_q4 = safety::EMG_FLAT_MEAN_ABS_COUNTS * u32::from(temg) * 16;
        let rail_counts = i32::from(full_scale) - i32::from(safety::EMG_RAIL_MARGIN_COUNTS);
        EmgMonitor {
            flat_below_q4,
            rail_counts,
            flat_trip: safety::ticks_for_ms(safety::EMG_FLAT_MS, period_us),
            saturated_trip: safety::ticks_for_ms(safety::EMG_SATURATED_MS, period_us),
            clear: safety::ticks_for_ms(safety::EMG_RECOVERY_MS, period_us),
            flat: [Debounce::default(); MAX_CHANNELS],
            saturated: [Debounce::default(); MAX_CHANNELS],
        }
    }

    /// Updates every channel; writes the EMG bits of `faults`.
    #[inline]
    pub(super) fn check(&mut self, sums: &[u32], raw: &[i16], faults: &mut FaultSet) {
        // Copied out first: the loop writes the debouncers, so LLVM would reload them.
        let (flat_below, rail) = (self.flat_below_q4, self.rail_counts);
        let (flat_trip, saturated_trip, clear) = (self.flat_trip, self.saturated_trip, self.clear);
        let debouncers = self.flat.iter_mut().zip(self.saturated.iter_mut());
        // At most MAX_CHANNELS = 8 channels: `ch` fits u8.
        for (ch, ((flat, saturated), &sum)) in (0u8..).zip(debouncers.zip(sums)) {
            let x = i32::from(raw.get(usize::from(ch)).copied().unwrap_or(0));
            let at_rail = x.abs() >= rail;
            // A channel stuck at a rail is quiet after the high-pass too: it is reported
            // as saturated, not as flat.
            let quiet = sum < flat_below && !at_rail;
            let flat = flat.update(quiet, flat_trip, clear);
            let sat = saturated.update(at_rail, saturated_trip, clear);
            faults.set(ActiveFault::EmgFlat(ch), flat);
            faults.set(ActiveFault::EmgSaturated(ch), sat);
        }
    }
}
