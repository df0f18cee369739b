//! The streaming feature chain: one sample per channel in, a feature frame every TEMG
//! samples out. [`FeatureExtractor`] is what the firmware runs; [`FeatureExtractorF32`] is
//! its f32 reference.

use core::ops::Deref;

use super::highpass::{
    Filtered, HighpassCoeffsF32, HighpassF32, HighpassMemory, HighpassQ30, HighpassTaps,
};
use super::iemg::{
    FeatureScaler, FrameScaler, iemg_add_f32, iemg_term_of_magnitude, normalise_f32, scale_f32,
};
use super::{FeatureParams, FeatureParamsError, MAX_CHANNELS};

/// One value per channel in use, returned by value (it is computed when asked for); reads
/// as a slice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerChannel<T> {
    values: [T; MAX_CHANNELS],
    len: usize,
}

impl<T> Deref for PerChannel<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        self.values.get(..self.len).unwrap_or(&self.values)
    }
}

/// The fixed-point chain: high-pass (Q12) → window sum (Q4, `u32`) → Eq. 23/25 (Q2.14).
///
/// Per sample and channel: one biquad step and one add ([`FeatureExtractor::push_sums`]).
/// Per frame and channel: one multiply, shift and clamp ([`FeatureExtractor::update_frame`]).
/// A `sample` shorter than the channel count reads the missing channels as 0; extra entries
/// are ignored.
#[derive(Clone, Debug)]
pub struct FeatureExtractor {
    channels: usize,
    /// Samples per window (TEMG), `u32` like `countdown`.
    temg: u32,
    /// Samples left in the open window, 1..=temg (`u32`: one instruction less to count
    /// down than a `u16` on Cortex-M).
    countdown: u32,
    /// A window has completed since the start or the last reset.
    framed: bool,
    /// One coefficient set for every channel (`None`: the high-pass is off).
    taps: Option<HighpassTaps>,
    filters: [HighpassMemory; MAX_CHANNELS],
    /// The open window's sums, Q4 counts.
    running: [u32; MAX_CHANNELS],
    /// The latest complete window's sums, Q4 counts.
    sums: [u32; MAX_CHANNELS],
    /// Eq. 23 (`latest_iemg_nm`).
    scaler: FrameScaler,
    /// Eq. 23 + 25, the frame.
    features: FeatureScaler,
    frame: [i16; MAX_CHANNELS],
}

impl FeatureExtractor {
    /// Validates `params` and precomputes the filter and the per-channel multipliers.
    pub fn new(params: &FeatureParams) -> Result<Self, FeatureParamsError> {
        params.validate()?;
        let coeffs = HighpassQ30::design(params.rate, params.highpass_hz)?;
        let scaler = FrameScaler::new(params);
        Ok(FeatureExtractor {
            channels: params.used_channels(),
            temg: u32::from(params.temg),
            countdown: u32::from(params.temg),
            framed: false,
            taps: coeffs.as_ref().map(HighpassTaps::new),
            filters: [HighpassMemory::ZERO; MAX_CHANNELS],
            running: [0; MAX_CHANNELS],
            sums: [0; MAX_CHANNELS],
            scaler,
            features: FeatureScaler::new(&scaler),
            frame: [0; MAX_CHANNELS],
        })
    }

    /// Pushes one sample per channel (ADC counts); returns the new feature frame (Q2.14,
    /// one per channel) on every TEMG-th sample ([`FeatureExtractor::push_sums`], then
    /// [`FeatureExtractor::update_frame`]).
    #[inline]
    pub fn push(&mut self, sample: &[i16]) -> Option<&[i16]> {
        if self.push_sums(sample) {
            Some(self.update_frame())
        } else {
            None
        }
    }

    /// The per-sample part of [`FeatureExtractor::push`]: filters the sample and adds it to
    /// the open window; on every TEMG-th sample the window's sums become the latest
    /// ([`FeatureExtractor::latest_iemg_sums`]) and `true` is returned. The frame is not
    /// scaled here: [`FeatureExtractor::update_frame`] does that when it is needed (the
    /// firmware: once per control tick, out of the sample interrupt).
    #[inline]
    pub fn push_sums(&mut self, sample: &[i16]) -> bool {
        match sample.get(..self.channels) {
            Some(sample) => self.add_sample(sample),
            None => self.add_short_sample(sample),
        }
        self.countdown -= 1;
        if self.countdown != 0 {
            return false;
        }
        self.countdown = self.temg;
        self.framed = true;
        // Whole arrays (a few multi-word moves), not a loop over the channels.
        self.sums = self.running;
        self.running = [0; MAX_CHANNELS];
        true
    }

    /// Filters one sample of exactly the channel count into the open window.
    #[inline(always)]
    fn add_sample(&mut self, sample: &[i16]) {
        let channels = self.filters.iter_mut().zip(&mut self.running).zip(sample);
        // At most TEMG_MAX · (2²¹ + 1) < 2²⁸ in a sum: no overflow.
        match &self.taps {
            Some(taps) => {
                for ((filter, sum), &x) in channels {
                    *sum += iemg_term_of_magnitude(taps.step(filter, x).magnitude);
                }
            }
            None => {
                for ((filter, sum), &x) in channels {
                    *sum += iemg_term_of_magnitude(filter.pass(x).magnitude);
                }
            }
        }
    }

    /// [`FeatureExtractor::add_sample`] for a sample shorter than the channel count, the
    /// missing channels read as 0: out of line and compact, as the sample path does not take
    /// it.
    #[cold]
    #[inline(never)]
    fn add_short_sample(&mut self, sample: &[i16]) {
        let taps = self.taps.as_ref();
        for ch in 0..self.channels {
            let x = sample.get(ch).copied().unwrap_or(0);
            if let (Some(filter), Some(sum)) = (self.filters.get_mut(ch), self.running.get_mut(ch))
            {
                *sum += iemg_term_of_magnitude(filter_one(taps, filter, x).magnitude);
            }
        }
    }

    /// Scales the latest window sums into the feature frame (Eq. 23 and 25) and returns it.
    /// Before the first window the frame stays all 0.
    #[inline]
    pub fn update_frame(&mut self) -> &[i16] {
        if self.framed {
            for (ch, (value, &sum)) in self.frame.iter_mut().zip(&self.sums).enumerate() {
                *value = self.features.feature(ch, sum);
            }
        }
        &self.frame[..self.channels]
    }

    /// Channels in use.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The latest filtered sample per channel, Q12 counts.
    pub fn latest_filtered(&self) -> PerChannel<i32> {
        let mut values = [0; MAX_CHANNELS];
        for (value, filter) in values.iter_mut().zip(&self.filters) {
            *value = filter.last_output();
        }
        PerChannel {
            values,
            len: self.channels,
        }
    }

    /// The raw iEMG sum of the latest frame per channel, Q4 counts (divide by 16 for counts).
    pub fn latest_iemg_sums(&self) -> &[u32] {
        &self.sums[..self.channels]
    }

    /// `iemg_nm` (Eq. 23) of the latest frame per channel, Q2.14, all 0 before the first
    /// frame (computed from the sums when asked for: the firmware never reads it).
    pub fn latest_iemg_nm(&self) -> PerChannel<i16> {
        let mut values = [0; MAX_CHANNELS];
        if self.framed {
            for (value, &sum) in values.iter_mut().zip(self.latest_iemg_sums()) {
                *value = self.scaler.iemg_nm(sum);
            }
        }
        PerChannel {
            values,
            len: self.channels,
        }
    }

    /// The feature frame of the latest window as of the last [`FeatureExtractor::push`] or
    /// [`FeatureExtractor::update_frame`], Q2.14 (all 0 before the first frame).
    pub fn latest_frame(&self) -> &[i16] {
        &self.frame[..self.channels]
    }

    /// Forgets all history (filters, the open window, the latest frame).
    pub fn reset(&mut self) {
        self.countdown = self.temg;
        self.framed = false;
        self.filters = [HighpassMemory::ZERO; MAX_CHANNELS];
        self.running = [0; MAX_CHANNELS];
        self.sums = [0; MAX_CHANNELS];
        self.frame = [0; MAX_CHANNELS];
    }
}

/// One channel's step, out of line (for [`FeatureExtractor::add_short_sample`]).
#[inline(never)]
fn filter_one(taps: Option<&HighpassTaps>, filter: &mut HighpassMemory, x: i16) -> Filtered {
    filter.process(taps, x)
}

/// The f32 reference chain: f32 high-pass, f32 sums, f32 Eq. 23 and 25. Samples are in any
/// unit consistent with `emgmax` (ADC counts for a model's parameters).
#[derive(Clone, Debug)]
pub struct FeatureExtractorF32 {
    channels: usize,
    temg: u16,
    count: u16,
    emgmax: f32,
    iemgmax: [f32; MAX_CHANNELS],
    filters: [HighpassF32; MAX_CHANNELS],
    running: [f32; MAX_CHANNELS],
    filtered: [f32; MAX_CHANNELS],
    sums: [f32; MAX_CHANNELS],
    iemg_nm: [f32; MAX_CHANNELS],
    frame: [f32; MAX_CHANNELS],
}

impl FeatureExtractorF32 {
    /// Validates `params` and designs the f32 filter.
    pub fn new(params: &FeatureParams) -> Result<Self, FeatureParamsError> {
        params.validate()?;
        let coeffs = HighpassCoeffsF32::design(params.rate, params.highpass_hz)?;
        Ok(FeatureExtractorF32 {
            channels: params.used_channels(),
            temg: params.temg,
            count: 0,
            emgmax: f32::from(params.emgmax),
            iemgmax: params.iemgmax,
            filters: [HighpassF32::new(coeffs); MAX_CHANNELS],
            running: [0.0; MAX_CHANNELS],
            filtered: [0.0; MAX_CHANNELS],
            sums: [0.0; MAX_CHANNELS],
            iemg_nm: [0.0; MAX_CHANNELS],
            frame: [0.0; MAX_CHANNELS],
        })
    }

    /// Pushes one sample per channel; returns the new feature frame on every TEMG-th sample.
    /// Missing channels read as 0.
    pub fn push(&mut self, sample: &[f32]) -> Option<&[f32]> {
        for ch in 0..self.channels {
            let x = sample.get(ch).copied().unwrap_or(0.0);
            let y = self.filters[ch].process(x);
            self.filtered[ch] = y;
            self.running[ch] = iemg_add_f32(self.running[ch], y);
        }
        self.count += 1;
        if self.count < self.temg {
            return None;
        }
        self.count = 0;
        let temg = f32::from(self.temg);
        for ch in 0..self.channels {
            let sum = self.running[ch];
            self.running[ch] = 0.0;
            self.sums[ch] = sum;
            let nm = normalise_f32(sum, self.emgmax, temg);
            self.iemg_nm[ch] = nm;
            self.frame[ch] = scale_f32(nm, self.iemgmax[ch]);
        }
        Some(&self.frame[..self.channels])
    }

    /// [`FeatureExtractorF32::push`] for ADC counts.
    pub fn push_counts(&mut self, sample: &[i16]) -> Option<&[f32]> {
        let mut as_f32 = [0.0; MAX_CHANNELS];
        for (dst, &src) in as_f32.iter_mut().zip(sample.iter()) {
            *dst = f32::from(src);
        }
        self.push(&as_f32)
    }

    /// Channels in use.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The latest filtered sample per channel.
    pub fn latest_filtered(&self) -> &[f32] {
        &self.filtered[..self.channels]
    }

    /// The raw iEMG sum of the latest frame per channel.
    pub fn latest_iemg_sums(&self) -> &[f32] {
        &self.sums[..self.channels]
    }

    /// `iemg_nm` (Eq. 23) of the latest frame per channel.
    pub fn latest_iemg_nm(&self) -> &[f32] {
        &self.iemg_nm[..self.channels]
    }

    /// The latest feature frame (all 0 before the first frame).
    pub fn latest_frame(&self) -> &[f32] {
        &self.frame[..self.channels]
    }

    /// Forgets all history.
    pub fn reset(&mut self) {
        for filter in &mut self.filters {
            filter.reset();
        }
        self.count = 0;
        self.running = [0.0; MAX_CHANNELS];
        self.filtered = [0.0; MAX_CHANNELS];
        self.sums = [0.0; MAX_CHANNELS];
        self.iemg_nm = [0.0; MAX_CHANNELS];
        self.frame = [0.0; MAX_CHANNELS];
    }
}
