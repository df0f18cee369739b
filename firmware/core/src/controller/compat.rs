//! What this device can run: a decoded model against the [`DeviceConfig`].

use myogrip_shared::emg::TickSchedule;
use myogrip_shared::model::{JointTable, Model, TimeBase};
use myogrip_shared::units::MilliHertz;

/// The device the controller runs on, fixed by its board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DeviceConfig {
    /// EMG channels the ADC converts per sample (a model may use the first few).
    pub adc_channels: u8,
    /// The ADC's achieved sampling rate (not the nominal one).
    pub rate: MilliHertz,
    /// Shortest control period the MCU can honour (a tick must finish well inside it).
    pub min_control_period_us: u32,
    /// Joint-target rate limit, cdeg/s ([`super::safety::MAX_TARGET_RATE_CDEG_PER_S`] by
    /// default; `u32::MAX` disables it, which only replay tests do).
    pub max_target_rate_cdeg_per_s: u32,
    /// The largest |sample| the ADC delivers, counts: the saturation monitor's rail, and
    /// the `emgmax` a model must have.
    pub adc_full_scale: u16,
    /// The lowest high-pass cut-off a model may use, Hz: the flat-electrode monitor
    /// relies on the high-pass to remove an electrode's DC offset.
    pub min_highpass_hz: u16,
}

/// A model's sampling rate may differ from the device's by this much (parts per million).
/// The network ticks on the model's sample indices, so a rate off by ε only stretches real
/// time by ε: 0.1 % is 10 µs of a 10 ms tick and shifts the 50 Hz high-pass by 0.05 Hz,
/// while covering any timer divider rounding of an MCU clock (a few ppm) and crystals.
pub const RATE_TOLERANCE_PPM: u32 = 1_000;

/// Lowest high-pass cut-off of the default configuration: 10 Hz, a time constant of 16 ms.
/// An electrode that comes off at a DC offset then reads as flat once the offset has
/// decayed below the flat threshold: 37 counts in about 50 ms, the ADC's full scale in
/// about 150 ms. Off (0 Hz), it would never read flat.
pub const MIN_HIGHPASS_HZ: u16 = 10;

/// Shortest control period of the default configuration: 2 ms, 8× the Cortex-M4's tick
/// budget (4000 instructions ≈ 50 µs at 80 MHz) plus the sample interrupts in between.
pub const DEFAULT_MIN_CONTROL_PERIOD_US: u32 = 2_000;

impl DeviceConfig {
    /// The paper's front end: 3 channels at 2667.683 Hz, default limits.
    pub const PAPER: DeviceConfig = DeviceConfig {
        adc_channels: 3,
        rate: myogrip_shared::emg::PAPER_RATE,
        min_control_period_us: DEFAULT_MIN_CONTROL_PERIOD_US,
        max_target_rate_cdeg_per_s: super::safety::MAX_TARGET_RATE_CDEG_PER_S,
        adc_full_scale: myogrip_shared::emg::PAPER_EMGMAX,
        min_highpass_hz: MIN_HIGHPASS_HZ,
    };
}

/// Why a valid model cannot run here: the protocol's sub-code, one definition in `shared`.
pub use myogrip_shared::protocol::Incompatibility;

/// Checks a decoded (hence valid) model against the device, in the order of the variants.
pub fn check(model: &Model<'_>, config: &DeviceConfig) -> Result<(), Incompatibility> {
    if model.time_base == TimeBase::Paper {
        return Err(Incompatibility::PaperTimeBase);
    }
    let f = &model.features;
    if f.channels > config.adc_channels {
        return Err(Incompatibility::TooManyChannels);
    }
    // |model − device| · 10⁶ ≤ tol · device, exact in u64.
    let (model_mhz, device_mhz) = (f.rate.get(), config.rate.get());
    let diff = u64::from(model_mhz.abs_diff(device_mhz));
    if diff * 1_000_000 > u64::from(RATE_TOLERANCE_PPM) * u64::from(device_mhz) {
        return Err(Incompatibility::RateMismatch);
    }
    // temg / rate ≤ period ⇔ temg · 10⁹ ≤ period_us · rate_mhz.
    let window = u64::from(f.temg) * 1_000_000_000;
    if window > u64::from(model.control_period_us) * u64::from(model_mhz) {
        return Err(Incompatibility::WindowLongerThanTick);
    }
    if model.control_period_us < config.min_control_period_us {
        return Err(Incompatibility::ControlPeriodTooShort);
    }
    if model.joints != JointTable::DEFAULT {
        return Err(Incompatibility::JointTableMismatch);
    }
    if TickSchedule::new(f.rate, model.control_period_us).is_err() {
        return Err(Incompatibility::Schedule);
    }
    if f.emgmax != config.adc_full_scale {
        return Err(Incompatibility::EmgmaxMismatch);
    }
    if f.highpass_hz < config.min_highpass_hz {
        return Err(Incompatibility::HighpassTooLow);
    }
    Ok(())
}
