//! Encoding, decoding and validation of [`Model`].

use super::{
    BodyError, CRC, CRC_LEN, EncodeError, Field, HEADER_LEN, Header, MAX_BODY_BYTES,
    MAX_CONTROL_PERIOD_US, MIN_CONTROL_PERIOD_US, Model, ModelError, SIGNATURE_BLOCK_LEN,
    ShapeError, SignatureBlock,
};
use crate::joints::{JOINT_COUNT, TOUCH_COUNT};
use crate::network::NetworkQ;

/// Writes the weights as postcard bytes (length + raw) in one call rather than as a
/// sequence of single bytes; the wire form is the same, decoding borrows it.
pub(super) fn serialize_bytes<S: serde::Serializer>(
    bytes: &&[u8],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.serialize_bytes(bytes)
}

/// Length of the postcard body of `model`.
fn body_size<M: serde::Serialize>(model: &M) -> postcard::Result<usize> {
    postcard::serialize_with_flavor(model, postcard::ser_flavors::Size::default())
}

/// The whole of `body` as one canonical postcard `M`.
fn parse_body<'a, M: serde::Serialize + serde::Deserialize<'a>>(
    body: &'a [u8],
) -> Result<M, ModelError> {
    let (model, rest) =
        postcard::take_from_bytes::<M>(body).map_err(|e| ModelError::Body(e.into()))?;
    if !rest.is_empty() {
        return Err(ModelError::Body(BodyError::TrailingBytes {
            extra: rest.len(),
        }));
    }
    // Over-long varints decode to the same values: a canonical re-encoding is shorter.
    if body_size(&model).ok() != Some(body.len()) {
        return Err(ModelError::Body(BodyError::NonCanonical));
    }
    Ok(model)
}

impl<'a> Model<'a> {
    /// Everything a decoder checks after the body parses, in this order: non-finite
    /// values, feature parameters, the network's topology limits, shape against
    /// channels/joints/weights, the network's weight checks (shifts), control period,
    /// joint table.
    pub fn validate(&self) -> Result<(), ModelError> {
        for (channel, value) in (0u8..).zip(self.features.iemgmax.iter()) {
            if !value.is_finite() {
                return Err(ModelError::NonFinite {
                    field: Field::Iemgmax { channel },
                });
            }
        }
        self.features
            .validate()
            .map_err(ModelError::FeatureParams)?;

        let topology = self.topology;
        topology.check().map_err(ModelError::Network)?;
        let channels = self.features.channels;
        // Compared in usize: u8 + TOUCH_COUNT cannot overflow.
        if usize::from(topology.inputs) != usize::from(channels) + TOUCH_COUNT {
            let inputs = topology.inputs;
            return Err(ModelError::Shape(ShapeError::InputsVsChannels {
                inputs,
                channels,
            }));
        }
        if usize::from(topology.outputs) != JOINT_COUNT {
            let outputs = topology.outputs;
            return Err(ModelError::Shape(ShapeError::Outputs { outputs }));
        }
        // Topology is within the network's maxima here: a few thousand parameters.
        let expected = 2 * topology.param_count();
        if self.weights.len() != expected {
            let found = self.weights.len();
            return Err(ModelError::Shape(ShapeError::WeightBytes {
                expected,
                found,
            }));
        }
        NetworkQ::new(topology, self.quant_weights()).map_err(ModelError::Network)?;

        let period = self.control_period_us;
        if !(MIN_CONTROL_PERIOD_US..=MAX_CONTROL_PERIOD_US).contains(&period) {
            return Err(ModelError::ControlPeriodOutOfRange {
                found: period,
                min: MIN_CONTROL_PERIOD_US,
                max: MAX_CONTROL_PERIOD_US,
            });
        }
        for (joint, range) in (0u8..).zip(self.joints.0.iter()) {
            if range.min >= range.max {
                return Err(ModelError::JointTableInvalid {
                    joint,
                    min_cdeg: range.min,
                    max_cdeg: range.max,
                });
            }
        }
        Ok(())
    }

    /// Bytes of the encoded file, or `None` if postcard cannot size it (never expected).
    pub fn encoded_len(&self) -> Option<usize> {
        let body = body_size(self).ok()?;
        body.checked_add(HEADER_LEN + CRC_LEN + SIGNATURE_BLOCK_LEN)
    }

    /// Validates, then writes the whole file, unsigned ([`SignatureBlock::UNSIGNED`]), to
    /// the start of `out`; returns its length. Nothing is written unless the model is valid
    /// and fits.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        self.validate().map_err(EncodeError::Invalid)?;
        let body_len = body_size(self).map_err(|_| EncodeError::Serialize)?;
        if body_len > MAX_BODY_BYTES {
            // Unreachable while MAX_BODY_OVERHEAD holds (tested); refuse rather than write a
            // file no decoder accepts.
            let body_len = u32::try_from(body_len).unwrap_or(u32::MAX);
            let max = MAX_BODY_BYTES as u32;
            return Err(EncodeError::Invalid(ModelError::TooLarge { body_len, max }));
        }
        let total = HEADER_LEN + body_len + CRC_LEN + SIGNATURE_BLOCK_LEN;
        let have = out.len();
        let Some(file) = out.get_mut(..total) else {
            return Err(EncodeError::BufferTooSmall { need: total, have });
        };
        // body_len <= MAX_BODY_BYTES fits u32.
        let header = Header::new(body_len as u32);
        let (covered, rest) = file.split_at_mut(HEADER_LEN + body_len);
        let (crc_out, block_out) = rest.split_at_mut(CRC_LEN);
        block_out.copy_from_slice(&SignatureBlock::UNSIGNED.to_bytes());
        let (header_out, body_out) = covered.split_at_mut(HEADER_LEN);
        header_out.copy_from_slice(&header.to_bytes());
        let written = postcard::to_slice(self, body_out).map_err(|_| EncodeError::Serialize)?;
        if written.len() != body_len {
            return Err(EncodeError::Serialize);
        }
        crc_out.copy_from_slice(&CRC.checksum(covered).to_le_bytes());
        Ok(total)
    }

    /// Checks and decodes a whole file without copying: the weights borrow from `bytes`.
    /// Order: header (magic, version, flags, size limit), length (truncated, trailing),
    /// CRC, body parse, [`Model::validate`].
    pub fn decode(bytes: &'a [u8]) -> Result<Model<'a>, ModelError> {
        Self::decode_with_header(bytes).map(|(_, model)| model)
    }

    /// [`Model::decode`], also returning the header.
    pub fn decode_with_header(bytes: &'a [u8]) -> Result<(Header, Model<'a>), ModelError> {
        let header = Header::parse(bytes)?;
        header.check_len(bytes.len())?;
        let (covered, rest) = bytes.split_at(header.crc_end() - CRC_LEN);
        let stored = u32::from_le_bytes(rest.first_chunk::<CRC_LEN>().copied().unwrap_or_default());
        let computed = CRC.checksum(covered);
        if stored != computed {
            return Err(ModelError::CrcMismatch { stored, computed });
        }
        let body = covered.get(HEADER_LEN..).unwrap_or_default();
        #[cfg(feature = "read-v1")]
        let model = if header.version == super::FORMAT_VERSION_V1 {
            Model::from(parse_body::<super::ModelV1<'a>>(body)?)
        } else {
            parse_body::<Model<'a>>(body)?
        };
        #[cfg(not(feature = "read-v1"))]
        let model = parse_body::<Model<'a>>(body)?;
        model.validate()?;
        Ok((header, model))
    }
}
