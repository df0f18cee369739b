//! The model file: everything a device needs to run a trained controller, in one
//! self-checking blob (docs/method.md §6.13: feature parameters (§6.4), control period
//! (§6.1) and EMG time base (§6.2) travel with the weights).
//!
//! # Byte layout (format version 3)
//!
//! | bytes              | content                                                        |
//! | ------------------ | -------------------------------------------------------------- |
//! | `[0..4]`           | magic `b"MYOG"`                                                |
//! | `[4..6]`           | format version, `u16` LE ([`FORMAT_VERSION`])                  |
//! | `[6..8]`           | flags, `u16` LE; none are defined, so it must be 0             |
//! | `[8..12]`          | body length `n`, `u32` LE                                      |
//! | `[12..12+n]`       | body: [`Model`] in postcard                                    |
//! | `[12+n..16+n]`     | CRC-32 (`CRC_32_ISO_HDLC`), `u32` LE, over bytes `[0..12+n]`   |
//! | `[16+n..24+n]`     | counter, `u64` LE: the signer's, rises with every signed model (anti-rollback) |
//! | `[24+n..32+n]`     | key id: the first 8 bytes of the signer's Ed25519 public key; all zero = unsigned |
//! | `[32+n..96+n]`     | Ed25519 signature (RFC 8032) over bytes `[0..32+n]`; all zero when unsigned |
//!
//! The last three fields are the signature block ([`signature`]): the counter and key id
//! are inside what is signed, so neither can be changed without the key. The CRC covers
//! header and body only, so signing (which writes the block) leaves it as it is.
//!
//! The body is postcard (varint integers, zig-zag for signed, `f32` as 4 LE bytes, enums
//! as a varint variant index, structs and arrays as their fields in order) of these fields:
//!
//! 1. `topology`: inputs, hidden, outputs (one byte each), then the [`Wiring`] variant
//!    index (version 2; version 1 has no such byte and always meant [`Wiring::Full`]);
//! 2. `features`: [`FeatureParams`] (rate mHz, TEMG, channels, high-pass Hz, emgmax,
//!    8 × iemgmax `f32`);
//! 3. `control_period_us` (varint `u32`);
//! 4. `time_base`: [`TimeBase`] variant index;
//! 5. `joints`: 16 × (min, max) `i16` centidegrees, zig-zag varints;
//! 6. `weight_format`: [`WeightFormat`] variant index then its fields (two shifts);
//! 7. `weights`: varint byte count, then the LE `i16` weights in the
//!    [`QuantWeights`] layout, borrowed straight out of the file on decode.
//!
//! Decoding checks, in this order, and stops at the first failure ([`ModelError`]):
//! magic, version, flags, announced body length ≤ [`MAX_BODY_BYTES`], file length
//! (truncated / trailing bytes), CRC, postcard parse (canonical, nothing left over), then
//! [`Model::validate`]. Decoding does not check the signature: that takes the trusted key
//! and, on a device, many polls ([`verify`], with the `verify` feature).
//!
//! A file is accepted only if it is the canonical postcard encoding of a model that passes
//! [`Model::validate`], so `encode(decode(bytes)) == bytes` for every accepted unsigned
//! file of the current version ([`Model::encode`] writes an unsigned block).
//!
//! # Versions
//!
//! - 3 (written): version 2 and the signature block.
//! - 2 (read with the `read-v1` feature): no signature block, so always unsigned; a
//!   device refuses it as unsigned ([`FORMAT_VERSION_V2`]).
//! - 1 (read with the `read-v1` feature, which the host tools enable): the version-2 body
//!   without the wiring byte; its networks are all [`Wiring::Full`], and it decodes as such
//!   (re-encoding writes version 3). Without the feature (the firmware) and for any other
//!   version the file is refused as [`ModelError::UnsupportedVersion`].

mod codec;
mod error;
mod header;
pub mod signature;
#[cfg(feature = "verify")]
pub mod verify;

pub use error::{BodyError, EncodeError, Field, ModelError, ShapeError};
pub use header::Header;
pub use signature::{SIGNATURE_BLOCK_LEN, SignatureBlock};

use crate::crc32::Crc32;
use crate::emg::{FeatureParams, MAX_CHANNELS};
use crate::joints::JOINT_COUNT;
use crate::network::{
    JOINT_RANGES_CENTIDEG, JointRangeCentideg, MAX_HIDDEN, MAX_INPUTS, MAX_OUTPUTS, QuantWeights,
    Topology, Wiring,
};

/// First four bytes of every model file.
pub const MAGIC: [u8; 4] = *b"MYOG";
/// The format version this code writes (and reads, beside [`FORMAT_VERSION_V1`] and
/// [`FORMAT_VERSION_V2`] with the `read-v1` feature).
pub const FORMAT_VERSION: u16 = 3;
/// The previous format version: the current one without the signature block.
pub const FORMAT_VERSION_V2: u16 = 2;
/// The previous format version, read as [`Wiring::Full`] networks.
pub const FORMAT_VERSION_V1: u16 = 1;
/// Bytes before the body.
pub const HEADER_LEN: usize = 12;
/// Bytes after the body.
pub const CRC_LEN: usize = 4;
/// The file checksum: CRC-32/ISO-HDLC (zlib's, `cksum -a crc32b`'s).
pub const CRC: Crc32 = Crc32::new(&crc::CRC_32_ISO_HDLC);

/// docs/method.md §6.1: the 10 ms control step (defined with the tick schedule).
pub use crate::emg::schedule::DEFAULT_CONTROL_PERIOD_US;
/// Shortest accepted control period: faster than 1 kHz gains the joint motors nothing
/// and, at a 1 kHz recording, would tick more often than samples arrive.
pub const MIN_CONTROL_PERIOD_US: u32 = 1_000;
/// Longest accepted control period: at 100 ms the motor law (Eq. 20, ωv = 2 s⁻¹)
/// already moves a fifth of the way per tick; slower than that is no longer control.
pub const MAX_CONTROL_PERIOD_US: u32 = 100_000;

/// Weight bytes of the largest topology the network accepts.
pub const MAX_WEIGHT_BYTES: usize = 2 * Topology {
    inputs: MAX_INPUTS as u8,
    hidden: MAX_HIDDEN as u8,
    outputs: MAX_OUTPUTS as u8,
    wiring: Wiring::Full,
}
.param_count();
/// Upper bound of every body field except the weights themselves (including the weights'
/// length prefix); the worst case is checked by a test.
pub const MAX_BODY_OVERHEAD: usize = 256;
/// Longest body a decoder accepts; a header announcing more is refused before the body
/// is read (so a device receiving a file piecewise can refuse it from its header).
pub const MAX_BODY_BYTES: usize = MAX_BODY_OVERHEAD + MAX_WEIGHT_BYTES;
/// Upper bound of a valid model file's length (12 416 bytes).
pub const MAX_MODEL_BYTES: usize = HEADER_LEN + MAX_BODY_BYTES + CRC_LEN + SIGNATURE_BLOCK_LEN;

/// Which EMG clock the model was trained against (docs/method.md §6.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum TimeBase {
    /// EMG advances by period × rate samples per control step (what ships).
    Realtime,
    /// One recorded iEMG frame per step (reproducing the paper); devices refuse it.
    Paper,
}

/// How `weights` encodes numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum WeightFormat {
    /// Little-endian `i16` `q`, weight = `q · 2^-shift`, one shift per layer.
    I16Pow2 {
        /// The hidden layer's shift; `0..=`[`MAX_WEIGHT_SHIFT`](crate::network::MAX_WEIGHT_SHIFT)
        /// in a valid model.
        hidden_shift: u8,
        /// The output layer's shift; `0..=`[`MAX_WEIGHT_SHIFT`](crate::network::MAX_WEIGHT_SHIFT)
        /// in a valid model.
        output_shift: u8,
    },
}

/// The joint table a model was trained for, in joint order (shared::joints), as the
/// centidegree ranges Eq. 19 takes ([`target_centideg`](crate::network::target_centideg)).
/// Stored so a device can refuse a model made for a different hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointTable(pub [JointRangeCentideg; JOINT_COUNT]);

impl JointTable {
    /// [`JOINTS`](crate::joints::JOINTS) in centidegrees.
    pub const DEFAULT: JointTable = JointTable(JOINT_RANGES_CENTIDEG);
}

/// A model: decoded as a zero-copy view into the file's bytes, or built by a tool and
/// encoded. The field order is the body's wire order: do not reorder.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Model<'a> {
    /// The network's shape: inputs = channels + touch sensors, outputs = joints.
    pub topology: Topology,
    /// The feature chain's parameters (docs/method.md §6.4).
    pub features: FeatureParams,
    /// Control tick period in µs (docs/method.md §6.1).
    pub control_period_us: u32,
    /// The EMG clock the model was trained against.
    pub time_base: TimeBase,
    /// The hand the model was trained for.
    pub joints: JointTable,
    /// How [`Model::weights`] encodes numbers.
    pub weight_format: WeightFormat,
    /// The weights as [`QuantWeights::bytes`].
    #[serde(borrow, serialize_with = "codec::serialize_bytes")]
    pub weights: &'a [u8],
}

/// The version-1 body: [`Model`] without the topology's wiring byte.
#[cfg(feature = "read-v1")]
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct ModelV1<'a> {
    topology: TopologyV1,
    features: FeatureParams,
    control_period_us: u32,
    time_base: TimeBase,
    joints: JointTable,
    weight_format: WeightFormat,
    #[serde(borrow, serialize_with = "codec::serialize_bytes")]
    weights: &'a [u8],
}

#[cfg(feature = "read-v1")]
#[derive(serde::Serialize, serde::Deserialize)]
struct TopologyV1 {
    inputs: u8,
    hidden: u8,
    outputs: u8,
}

#[cfg(feature = "read-v1")]
impl<'a> From<ModelV1<'a>> for Model<'a> {
    fn from(v1: ModelV1<'a>) -> Model<'a> {
        let TopologyV1 {
            inputs,
            hidden,
            outputs,
        } = v1.topology;
        Model {
            topology: Topology {
                inputs,
                hidden,
                outputs,
                wiring: Wiring::Full,
            },
            features: v1.features,
            control_period_us: v1.control_period_us,
            time_base: v1.time_base,
            joints: v1.joints,
            weight_format: v1.weight_format,
            weights: v1.weights,
        }
    }
}

impl<'a> Model<'a> {
    /// The shipping defaults around the given weights: [`Topology::for_channels`],
    /// paper feature parameters, the 10 ms step, the real-time EMG clock, the default
    /// joints. Not validated ([`Model::encode`] does): a `channels` outside
    /// 1..=[`MAX_CHANNELS`] is reported as a feature-parameter error.
    pub fn with_defaults(channels: u8, weights: QuantWeights<'a>) -> Model<'a> {
        Model {
            // Clamped only so that the topology arithmetic cannot overflow.
            topology: Topology::for_channels(channels.min(MAX_CHANNELS as u8)),
            features: FeatureParams::paper_default(channels),
            control_period_us: DEFAULT_CONTROL_PERIOD_US,
            time_base: TimeBase::Realtime,
            joints: JointTable::DEFAULT,
            weight_format: WeightFormat::I16Pow2 {
                hidden_shift: weights.hidden_shift,
                output_shift: weights.output_shift,
            },
            weights: weights.bytes,
        }
    }

    /// The weights as the network takes them.
    pub fn quant_weights(&self) -> QuantWeights<'a> {
        let WeightFormat::I16Pow2 {
            hidden_shift,
            output_shift,
        } = self.weight_format;
        QuantWeights {
            hidden_shift,
            output_shift,
            bytes: self.weights,
        }
    }
}
