//! On-target test: model decoding and validation on Cortex-M4F — the vectors' model,
//! every truncation, every byte with one bit flipped, header fields, and bodies that
//! parse but must be refused (all with a correct CRC, so the check after the CRC runs).
#![no_std]
#![no_main]

// The board: its panic handler, HardFault handler and defmt logger.
use myogrip_firmware as _;
use myogrip_shared::model::{
    BodyError, CRC, CRC_LEN, HEADER_LEN, Model, ModelError, SIGNATURE_BLOCK_LEN, ShapeError,
    TimeBase,
};
use myogrip_shared::network::Topology;

const MODEL: &[u8] = include_bytes!("../../../shared/vectors/model.myogrip");
/// Room for the vectors' model (3472 bytes) and edited copies of it.
const BUF: usize = 4096;

#[defmt_test::tests]
mod tests {
    use super::*;

    #[test]
    fn vector_model_decodes_and_reencodes_identically() {
        defmt::assert!(MODEL.len() <= BUF);
        let model = defmt::unwrap!(Model::decode(MODEL));
        defmt::assert_eq!(model.topology, Topology::DEFAULT);
        defmt::assert_eq!(model.features.channels, 3);
        defmt::assert_eq!(model.time_base, TimeBase::Realtime);
        defmt::assert_eq!(model.control_period_us, 10_000);
        defmt::assert_eq!(model.weights.len(), 2 * Topology::DEFAULT.param_count());
        let mut buf = [0u8; BUF];
        let n = encode(&model, &mut buf);
        // The same bytes up to the signature block (the encoder writes it unsigned).
        defmt::assert_eq!(n, MODEL.len());
        let signed = n - SIGNATURE_BLOCK_LEN;
        defmt::assert_eq!(&buf[..signed], &MODEL[..signed]);
        defmt::assert!(buf[signed..n].iter().all(|&b| b == 0));
    }

    #[test]
    fn every_truncation_is_refused() {
        for len in 0..MODEL.len() {
            let result = Model::decode(&MODEL[..len]);
            if len >= HEADER_LEN {
                let expected = ModelError::Truncated {
                    need: MODEL.len(),
                    have: len,
                };
                defmt::assert_eq!(result.err(), Some(expected));
            } else {
                defmt::assert!(result.is_err(), "a {=usize}-byte prefix decoded", len);
            }
        }
    }

    #[test]
    fn every_bit_flip_is_refused() {
        let (mut buf, n) = copy();
        // The signature block is the signature check's (the decoder reads past it).
        for i in 0..n - SIGNATURE_BLOCK_LEN {
            let bit = 1u8 << (i % 8);
            buf[i] ^= bit;
            let result = Model::decode(&buf[..n]).map(|_| ());
            buf[i] ^= bit;
            defmt::assert!(
                result.is_err(),
                "byte {=usize} bit {=u8:#x} flipped still decodes",
                i,
                bit
            );
            // Past the header only the CRC can tell (the header fields are checked first).
            if i >= HEADER_LEN {
                defmt::assert!(
                    matches!(result, Err(ModelError::CrcMismatch { .. })),
                    "byte {=usize}: {}",
                    i,
                    result.err()
                );
            }
        }
        defmt::unwrap!(Model::decode(&buf[..n])); // restored
    }

    #[test]
    fn trailing_byte_is_refused() {
        let (buf, n) = copy();
        let expected = ModelError::TrailingBytes {
            expected: n,
            have: n + 1,
        };
        defmt::assert_eq!(Model::decode(&buf[..n + 1]).err(), Some(expected));
    }

    #[test]
    fn header_fields_are_checked() {
        let (mut buf, n) = copy();
        buf[4] = 4; // version 4: newer than this reader
        fix_crc(&mut buf[..n]);
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::UnsupportedVersion { found: 4 })
        );
        // The firmware reads version 3 only (shared's `read-v1` is off: the flash budget;
        // older files have no signature, so it refuses them anyway).
        for old in [1, 2] {
            let (mut buf, n) = copy();
            buf[4] = old;
            fix_crc(&mut buf[..n]);
            defmt::assert_eq!(
                Model::decode(&buf[..n]).err(),
                Some(ModelError::UnsupportedVersion {
                    found: u16::from(old)
                })
            );
        }
        let (mut buf, n) = copy();
        buf[6] = 1; // a reserved flag
        fix_crc(&mut buf[..n]);
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::UnsupportedFlags { found: 1 })
        );
        let (mut buf, n) = copy();
        buf[..4].copy_from_slice(b"MYOH");
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::BadMagic { found: *b"MYOH" })
        );
        let (mut buf, n) = copy();
        buf[8..12].copy_from_slice(&u32::MAX.to_le_bytes()); // announces a huge body
        defmt::assert!(matches!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::TooLarge { .. })
        ));
    }

    #[test]
    fn out_of_range_period_is_refused_after_the_crc() {
        let model = defmt::unwrap!(Model::decode(MODEL));
        // 10 000 and 10 001 are both two-byte varints: their first difference is the field.
        let mut other = [0u8; BUF];
        let n = encode(
            &Model {
                control_period_us: 10_001,
                ..model
            },
            &mut other,
        );
        defmt::assert_eq!(n, MODEL.len());
        let at = defmt::unwrap!(first_difference(MODEL, &other[..n]));
        defmt::assert_eq!((MODEL[at], MODEL[at + 1]), (0x90, 0x4E)); // 10 000 as a varint
        let (mut buf, n) = copy();
        buf[at] = 0xF4; // 500 µs as a varint: 0xF4 0x03
        buf[at + 1] = 0x03;
        fix_crc(&mut buf[..n]);
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::ControlPeriodOutOfRange {
                found: 500,
                min: 1_000,
                max: 100_000
            })
        );
    }

    #[test]
    fn unknown_time_base_is_refused() {
        let at = time_base_offset();
        let (mut buf, n) = copy();
        buf[at] = 2; // neither Realtime (0) nor Paper (1)
        fix_crc(&mut buf[..n]);
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::Body(BodyError::BadValue))
        );
    }

    #[test]
    fn topology_not_matching_weights_is_refused() {
        let (mut buf, n) = copy();
        // The body starts with the topology, one byte per field: hidden 30 → 31.
        defmt::assert_eq!(buf[HEADER_LEN + 1], 30);
        buf[HEADER_LEN + 1] = 31;
        fix_crc(&mut buf[..n]);
        let expected = Topology {
            hidden: 31,
            ..Topology::DEFAULT
        };
        defmt::assert_eq!(
            Model::decode(&buf[..n]).err(),
            Some(ModelError::Shape(ShapeError::WeightBytes {
                expected: 2 * expected.param_count(),
                found: 2 * Topology::DEFAULT.param_count(),
            }))
        );
    }

    #[test]
    fn paper_time_base_model_is_a_valid_file_marked_paper() {
        let at = time_base_offset();
        let (mut buf, n) = copy();
        buf[at] = 1;
        fix_crc(&mut buf[..n]);
        let model = defmt::unwrap!(Model::decode(&buf[..n]));
        defmt::assert_eq!(model.time_base, TimeBase::Paper);
    }

    #[test]
    fn invalid_model_is_not_encoded() {
        let model = defmt::unwrap!(Model::decode(MODEL));
        let mut buf = [0xA5u8; BUF];
        let bad = Model {
            control_period_us: 0,
            ..model
        };
        defmt::assert!(bad.encode(&mut buf).is_err());
        defmt::assert!(
            buf.iter().all(|&b| b == 0xA5),
            "an invalid model wrote bytes"
        );
    }
}

/// A copy of the vectors' model in a buffer that edits can change.
fn copy() -> ([u8; BUF], usize) {
    let mut buf = [0u8; BUF];
    let n = MODEL.len().min(BUF);
    buf[..n].copy_from_slice(&MODEL[..n]);
    (buf, n)
}

/// Rewrites the CRC of `file` (before its signature block) so that only the edited
/// content can be refused.
fn fix_crc(file: &mut [u8]) {
    let covered = file.len().saturating_sub(CRC_LEN + SIGNATURE_BLOCK_LEN);
    let crc = CRC.checksum(&file[..covered]).to_le_bytes();
    file[covered..covered + CRC_LEN].copy_from_slice(&crc);
}

/// Encodes `model` into `buf`; returns the length.
fn encode(model: &Model<'_>, buf: &mut [u8; BUF]) -> usize {
    defmt::unwrap!(model.encode(buf))
}

/// The first byte where two encodings differ: where an edited field sits in the file.
fn first_difference(a: &[u8], b: &[u8]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| x != y)
}

/// The time base's variant index, located by encoding the model with the other variant.
fn time_base_offset() -> usize {
    let model = defmt::unwrap!(Model::decode(MODEL));
    let mut other = [0u8; BUF];
    let n = encode(
        &Model {
            time_base: TimeBase::Paper,
            ..model
        },
        &mut other,
    );
    defmt::assert_eq!(n, MODEL.len());
    let at = defmt::unwrap!(first_difference(MODEL, &other[..n]));
    defmt::assert_eq!((MODEL[at], other[at]), (0, 1));
    at
}
