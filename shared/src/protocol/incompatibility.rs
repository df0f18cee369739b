//! Why a valid model cannot run on a device: the `detail` sub-code of the transfer abort
//! `Incompatible` and of the fault `ModelIncompatible` (docs/protocol.md). The firmware
//! decides it (its `compat::check`); the flasher names it to the user.

/// A reason a valid model is refused; the wire sub-code is [`Incompatibility::code`].
/// The codes are part of the protocol: a code is never reused for another reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Incompatibility {
    /// Trained in the `paper` time base (one recorded frame per step), which no device can
    /// replay in real time (docs/method.md §6.2).
    PaperTimeBase = 1,
    /// The model uses more EMG channels than the ADC converts.
    TooManyChannels = 2,
    /// The model's sampling rate differs from the ADC's by more than the device's
    /// tolerance.
    RateMismatch = 3,
    /// A TEMG window lasts longer than a control period, so ticks would see the same
    /// feature frame twice (the `realtime` base feeds the latest complete frame per tick).
    WindowLongerThanTick = 4,
    /// The control period is shorter than this device can honour.
    ControlPeriodTooShort = 5,
    /// The model was made for another hand (its joint table differs from this one's).
    JointTableMismatch = 6,
    /// The image is larger than the controller's model buffer.
    ImageTooLarge = 7,
    /// The tick schedule refuses the rate and period.
    Schedule = 8,
    /// The model's `emgmax` differs from the ADC's full scale: its features would be
    /// scaled for another front end.
    EmgmaxMismatch = 9,
    /// The model's high-pass is off or below the device's minimum, so an electrode that
    /// came off at a DC offset would not read as flat.
    HighpassTooLow = 10,
}

impl Incompatibility {
    /// Every reason, in code order.
    pub const ALL: [Incompatibility; 10] = [
        Self::PaperTimeBase,
        Self::TooManyChannels,
        Self::RateMismatch,
        Self::WindowLongerThanTick,
        Self::ControlPeriodTooShort,
        Self::JointTableMismatch,
        Self::ImageTooLarge,
        Self::Schedule,
        Self::EmgmaxMismatch,
        Self::HighpassTooLow,
    ];

    /// The wire sub-code.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The reason of a wire sub-code; `None` for a code this version does not know.
    pub fn from_code(code: u8) -> Option<Incompatibility> {
        Self::ALL.into_iter().find(|i| i.code() == code)
    }

    /// The reason in words, for the person flashing the model.
    pub const fn description(self) -> &'static str {
        match self {
            Self::PaperTimeBase => "trained in the paper time base",
            Self::TooManyChannels => "more EMG channels than the ADC converts",
            Self::RateMismatch => "sampling rate differs from the ADC's",
            Self::WindowLongerThanTick => "iEMG window longer than a control period",
            Self::ControlPeriodTooShort => "control period shorter than the device can honour",
            Self::JointTableMismatch => "made for another hand (joint table)",
            Self::ImageTooLarge => "image larger than the model buffer",
            Self::Schedule => "the tick schedule refuses rate and period",
            Self::EmgmaxMismatch => "emgmax differs from the ADC's full scale",
            Self::HighpassTooLow => "high-pass off or below the device's minimum",
        }
    }
}

impl core::fmt::Display for Incompatibility {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.description())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_round_trips_and_is_pinned() {
        for (i, reason) in Incompatibility::ALL.iter().enumerate() {
            // The codes are 1..=10 in order: a wire value, pinned here.
            assert_eq!(usize::from(reason.code()), i + 1, "{reason:?}");
            assert_eq!(Incompatibility::from_code(reason.code()), Some(*reason));
        }
        assert_eq!(Incompatibility::from_code(0), None);
        assert_eq!(Incompatibility::from_code(11), None);
    }

    #[test]
    fn every_reason_has_its_own_description() {
        for (i, a) in Incompatibility::ALL.iter().enumerate() {
            assert!(!a.description().is_empty());
            for b in &Incompatibility::ALL[..i] {
                assert_ne!(a.description(), b.description(), "{a:?} and {b:?}");
            }
        }
    }
}
