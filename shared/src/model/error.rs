//! Why a model file was refused, precisely enough to act on.

use core::fmt;

use crate::emg::FeatureParamsError;
use crate::network::NetworkError;

/// A model file (or a model about to be encoded) is not valid. Variants are listed in
/// the order the decoder checks them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ModelError {
    /// Not a model file; `found` is the first four bytes (past the end read as 0).
    BadMagic {
        /// The file's first four bytes.
        found: [u8; 4],
    },
    /// The format version is neither [`FORMAT_VERSION`](super::FORMAT_VERSION) nor (with
    /// the `read-v1` feature) [`FORMAT_VERSION_V1`](super::FORMAT_VERSION_V1).
    UnsupportedVersion {
        /// The header's version.
        found: u16,
    },
    /// Flags are reserved; a file using them needs a newer reader.
    UnsupportedFlags {
        /// The header's flags (non-zero).
        found: u16,
    },
    /// The header announces a body longer than any valid model's.
    TooLarge {
        /// The announced body length, bytes.
        body_len: u32,
        /// [`MAX_BODY_BYTES`](super::MAX_BODY_BYTES).
        max: u32,
    },
    /// The file ends early: `need` bytes (the header's, or the whole file's as the
    /// header announces it), `have` present.
    Truncated {
        /// Bytes required.
        need: usize,
        /// Bytes present.
        have: usize,
    },
    /// The file is longer than the header announces: bytes after the CRC.
    TrailingBytes {
        /// The file length the header announces ([`Header::total_len`](super::Header::total_len)).
        expected: usize,
        /// Bytes present.
        have: usize,
    },
    /// The CRC-32 at the end of the file is not that of the bytes before it.
    CrcMismatch {
        /// The CRC the file holds.
        stored: u32,
        /// The CRC of the file's header and body.
        computed: u32,
    },
    /// The body is not a postcard model.
    Body(BodyError),
    /// A feature parameter is non-finite (checked before the range checks so NaN is named).
    NonFinite {
        /// The field holding the NaN or infinity.
        field: Field,
    },
    /// A feature parameter is out of range.
    FeatureParams(FeatureParamsError),
    /// The topology or the weights do not fit the channels and joints.
    Shape(ShapeError),
    /// The network refuses its topology or weights.
    Network(NetworkError),
    /// The control period is outside `min..=max`.
    ControlPeriodOutOfRange {
        /// The model's control period, µs.
        found: u32,
        /// The shortest accepted, µs: [`MIN_CONTROL_PERIOD_US`](super::MIN_CONTROL_PERIOD_US).
        min: u32,
        /// The longest accepted, µs: [`MAX_CONTROL_PERIOD_US`](super::MAX_CONTROL_PERIOD_US).
        max: u32,
    },
    /// A joint's min is not below its max.
    JointTableInvalid {
        /// The joint's index in [`JOINTS`](crate::joints::JOINTS) order.
        joint: u8,
        /// Its lower bound, centidegrees.
        min_cdeg: i16,
        /// Its upper bound, centidegrees.
        max_cdeg: i16,
    },
}

/// The body's bytes do not decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BodyError {
    /// The body ends inside a field.
    UnexpectedEnd,
    /// A varint is too long for its type.
    BadVarint,
    /// A value the format does not define (an unknown enum variant, a bad bool, ...).
    BadValue,
    /// Bytes left over inside the body after the model.
    TrailingBytes {
        /// The count of bytes left over.
        extra: usize,
    },
    /// Decodes, but not as the encoder writes it (e.g. an over-long varint): refused so
    /// that one model has exactly one file.
    NonCanonical,
    /// Any other postcard failure.
    Other,
}

/// Which field a [`ModelError::NonFinite`] names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Field {
    /// [`FeatureParams::iemgmax`](crate::emg::FeatureParams::iemgmax) of one channel.
    Iemgmax {
        /// The channel, 0-based.
        channel: u8,
    },
}

/// The topology or weights do not fit the rest of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ShapeError {
    /// Inputs must be the EMG channels plus the touch sensors.
    InputsVsChannels {
        /// The topology's inputs.
        inputs: u8,
        /// The feature parameters' EMG channels.
        channels: u8,
    },
    /// Outputs must be one per joint.
    Outputs {
        /// The topology's outputs.
        outputs: u8,
    },
    /// Weight bytes must be two per topology parameter.
    WeightBytes {
        /// Two per [`Topology::param_count`](crate::network::Topology::param_count).
        expected: usize,
        /// The model's weight bytes.
        found: usize,
    },
}

/// A model could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum EncodeError {
    /// The model is not valid; nothing was written.
    Invalid(ModelError),
    /// The output buffer is shorter than the file; nothing was written.
    BufferTooSmall {
        /// The encoded file's length, bytes.
        need: usize,
        /// The buffer's length, bytes.
        have: usize,
    },
    /// postcard failed although the size was checked (never expected).
    Serialize,
}

impl From<postcard::Error> for BodyError {
    fn from(err: postcard::Error) -> BodyError {
        use postcard::Error as P;
        match err {
            P::DeserializeUnexpectedEnd => BodyError::UnexpectedEnd,
            P::DeserializeBadVarint => BodyError::BadVarint,
            // serde's custom error here is an unknown variant index.
            P::DeserializeBadBool
            | P::DeserializeBadEnum
            | P::DeserializeBadOption
            | P::SerdeDeCustom => BodyError::BadValue,
            _ => BodyError::Other,
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ModelError::BadMagic { found } => write!(
                f,
                "not a model file: magic {:02x} {:02x} {:02x} {:02x}, expected \"MYOG\"",
                found[0], found[1], found[2], found[3]
            ),
            ModelError::UnsupportedVersion { found } => write!(
                f,
                "unsupported format version {found} (this reader knows {} and {})",
                super::FORMAT_VERSION_V1,
                super::FORMAT_VERSION
            ),
            ModelError::UnsupportedFlags { found } => {
                write!(f, "unsupported header flags 0x{found:04x}")
            }
            ModelError::TooLarge { body_len, max } => {
                write!(f, "body length {body_len} exceeds the maximum {max}")
            }
            ModelError::Truncated { need, have } => {
                write!(f, "truncated: need {need} bytes, have {have}")
            }
            ModelError::TrailingBytes { expected, have } => {
                write!(
                    f,
                    "trailing bytes: file should be {expected} bytes, is {have}"
                )
            }
            ModelError::CrcMismatch { stored, computed } => {
                write!(
                    f,
                    "CRC mismatch: stored 0x{stored:08x}, computed 0x{computed:08x}"
                )
            }
            ModelError::Body(e) => write!(f, "body does not parse: {e}"),
            ModelError::NonFinite {
                field: Field::Iemgmax { channel },
            } => {
                write!(f, "non-finite value: iemgmax[{channel}]")
            }
            ModelError::FeatureParams(e) => write!(f, "feature parameter out of range: {e}"),
            ModelError::Shape(e) => write!(f, "shape mismatch: {e}"),
            ModelError::Network(e) => write!(f, "network parameter out of range: {e:?}"),
            ModelError::ControlPeriodOutOfRange { found, min, max } => {
                write!(f, "control period {found} µs out of range {min}..={max} µs")
            }
            ModelError::JointTableInvalid {
                joint,
                min_cdeg,
                max_cdeg,
            } => write!(
                f,
                "joint table invalid: joint {joint} min {min_cdeg} cdeg is not below max {max_cdeg} cdeg"
            ),
        }
    }
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BodyError::UnexpectedEnd => f.write_str("ends inside a field"),
            BodyError::BadVarint => f.write_str("bad varint"),
            BodyError::BadValue => f.write_str("undefined value (unknown enum variant)"),
            BodyError::TrailingBytes { extra } => write!(f, "{extra} bytes after the model"),
            BodyError::NonCanonical => f.write_str("not in canonical encoding"),
            BodyError::Other => f.write_str("postcard error"),
        }
    }
}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ShapeError::InputsVsChannels { inputs, channels } => write!(
                f,
                "{inputs} inputs, expected {channels} EMG channels + {} touch sensors",
                crate::joints::TOUCH_COUNT
            ),
            ShapeError::Outputs { outputs } => write!(
                f,
                "{outputs} outputs, expected one per joint ({})",
                crate::joints::JOINT_COUNT
            ),
            ShapeError::WeightBytes { expected, found } => {
                write!(f, "{found} weight bytes, topology needs {expected}")
            }
        }
    }
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EncodeError::Invalid(e) => write!(f, "invalid model: {e}"),
            EncodeError::BufferTooSmall { need, have } => {
                write!(f, "buffer too small: need {need} bytes, have {have}")
            }
            EncodeError::Serialize => f.write_str("postcard serialisation failed"),
        }
    }
}

impl ModelError {
    /// The one-byte reason code a device reports (the `detail` of a transfer abort
    /// `ModelInvalid` and of the fault `ModelRejected`): 1-based variant order above.
    pub const fn code(&self) -> u8 {
        match self {
            ModelError::BadMagic { .. } => 1,
            ModelError::UnsupportedVersion { .. } => 2,
            ModelError::UnsupportedFlags { .. } => 3,
            ModelError::TooLarge { .. } => 4,
            ModelError::Truncated { .. } => 5,
            ModelError::TrailingBytes { .. } => 6,
            ModelError::CrcMismatch { .. } => 7,
            ModelError::Body(_) => 8,
            ModelError::NonFinite { .. } => 9,
            ModelError::FeatureParams(_) => 10,
            ModelError::Shape(_) => 11,
            ModelError::Network(_) => 12,
            ModelError::ControlPeriodOutOfRange { .. } => 13,
            ModelError::JointTableInvalid { .. } => 14,
        }
    }
}

impl core::error::Error for ModelError {}
impl core::error::Error for EncodeError {}
