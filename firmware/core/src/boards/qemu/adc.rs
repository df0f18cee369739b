//! The EMG ADC of the QEMU board: plays an EMG recording stored in the image
//! ([`super::EMG_VECTOR`]: `shared/vectors/emg.csv` in binary form), one row per conversion.
use crate::controller::ports::EmgAdc;

use super::EmgRows;
use myogrip_shared::emg::MAX_CHANNELS;

/// Why the recording cannot be played.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub enum AdcError {
    /// The ADC converts another number of channels than the recording has columns.
    ChannelMismatch { columns: u8, channels: u8 },
}

/// Plays `rows` once; after its last row no new sample is ready.
pub struct VectorAdc {
    rows: EmgRows,
    channels: usize,
    /// Byte offset of the next row.
    next: usize,
    error: Option<AdcError>,
}

impl VectorAdc {
    /// `channels` per conversion (clamped to 1..=MAX_CHANNELS); a recording with another
    /// number of columns plays nothing and reports [`AdcError::ChannelMismatch`].
    pub fn new(rows: EmgRows, channels: usize) -> VectorAdc {
        let channels = channels.clamp(1, MAX_CHANNELS);
        let error = (rows.columns != channels).then(|| AdcError::ChannelMismatch {
            columns: u8::try_from(rows.columns).unwrap_or(u8::MAX),
            channels: channels as u8, // ≤ MAX_CHANNELS
        });
        VectorAdc {
            rows,
            channels,
            next: 0,
            error,
        }
    }

    /// Back to the first row.
    pub fn rewind(&mut self) {
        self.next = 0;
    }

    /// Why the recording was not played, if it was not.
    pub fn error(&self) -> Option<AdcError> {
        self.error
    }
}

impl EmgAdc for VectorAdc {
    fn channels(&self) -> usize {
        self.channels
    }

    fn read(&mut self, out: &mut [i16]) -> bool {
        if self.error.is_some() {
            return false;
        }
        let end = self.next + 2 * self.channels;
        let Some(row) = self.rows.counts.get(self.next..end) else {
            return false;
        };
        for (dst, count) in out.iter_mut().zip(row.chunks_exact(2)) {
            *dst = i16::from_le_bytes([count[0], count[1]]);
        }
        self.next = end;
        true
    }
}
