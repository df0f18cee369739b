//! On-target test: model decoding and validation on Cortex-M4F — the vectors' model,
//! every truncation, every byte with one bit flipped, header fields, and bodies that
//! parse but must be refused (all with a correct CRC, so the check after the CRC runs).
#![no_std]
#![no_main]

use myogrip_firmware::boards::qemu::harness::{self, Outcome, Test};
use myogrip_firmware::{ensure, ensure_eq, ensure_ok};
use myogrip_shared::model::{
    BodyError, CRC, CRC_LEN, HEADER_LEN, Model, ModelError, ShapeError, TimeBase,
};
use myogrip_shared::network::Topology;

const MODEL: &[u8] = include_bytes!("../../../../shared/vectors/model.myogrip");
/// Room for the vectors' model (3472 bytes) and edited copies of it.
const BUF: usize = 4096;

#[cortex_m_rt::entry]
fn main() -> ! {
    harness::run(
        "model",
        &[
            Test {
                name: "vector_model_decodes_and_reencodes_identically",
                run: vector_model_decodes_and_reencodes_identically,
            },
            Test {
                name: "every_truncation_is_refused",
                run: every_truncation_is_refused,
            },
            Test {
                name: "every_bit_flip_is_refused",
                run: every_bit_flip_is_refused,
            },
            Test {
                name: "trailing_byte_is_refused",
                run: trailing_byte_is_refused,
            },
            Test {
                name: "header_fields_are_checked",
                run: header_fields_are_checked,
            },
            Test {
                name: "out_of_range_period_is_refused_after_the_crc",
                run: out_of_range_period_is_refused_after_the_crc,
            },
            Test {
                name: "unknown_time_base_is_refused",
                run: unknown_time_base_is_refused,
            },
            Test {
                name: "topology_not_matching_weights_is_refused",
                run: topology_not_matching_weights_is_refused,
            },
            Test {
                name: "paper_time_base_model_is_a_valid_file_marked_paper",
                run: paper_time_base_model_is_a_valid_file_marked_paper,
            },
            Test {
                name: "invalid_model_is_not_encoded",
                run: invalid_model_is_not_encoded,
            },
        ],
    )
}

/// A copy of the vectors' model in a buffer that edits can change.
fn copy() -> ([u8; BUF], usize) {
    let mut buf = [0u8; BUF];
    let n = MODEL.len().min(BUF);
    buf[..n].copy_from_slice(&MODEL[..n]);
    (buf, n)
}

/// Rewrites the trailing CRC of `file` so that only the edited content can be refused.
fn fix_crc(file: &mut [u8]) {
    let covered = file.len().saturating_sub(CRC_LEN);
    let crc = CRC.checksum(&file[..covered]).to_le_bytes();
    file[covered..].copy_from_slice(&crc);
}

/// Encodes `model` into `buf`; returns the length.
fn encode(model: &Model<'_>, buf: &mut [u8; BUF]) -> Result<usize, harness::Failure> {
    Ok(ensure_ok!(model.encode(buf)))
}

/// The first byte where two encodings differ: where an edited field sits in the file.
fn first_difference(a: &[u8], b: &[u8]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| x != y)
}

fn vector_model_decodes_and_reencodes_identically() -> Outcome {
    ensure!(MODEL.len() <= BUF);
    let model = ensure_ok!(Model::decode(MODEL));
    ensure_eq!(model.topology, Topology::DEFAULT);
    ensure_eq!(model.features.channels, 3);
    ensure_eq!(model.time_base, TimeBase::Realtime);
    ensure_eq!(model.control_period_us, 10_000);
    ensure_eq!(model.weights.len(), 2 * Topology::DEFAULT.param_count());
    let mut buf = [0u8; BUF];
    let n = encode(&model, &mut buf)?;
    ensure_eq!(&buf[..n], MODEL);
    Ok(())
}

fn every_truncation_is_refused() -> Outcome {
    for len in 0..MODEL.len() {
        let result = Model::decode(&MODEL[..len]);
        if len >= HEADER_LEN {
            let expected = ModelError::Truncated {
                need: MODEL.len(),
                have: len,
            };
            ensure_eq!(result.err(), Some(expected));
        } else {
            ensure!(result.is_err(), "a {=usize}-byte prefix decoded", len);
        }
    }
    Ok(())
}

fn every_bit_flip_is_refused() -> Outcome {
    let (mut buf, n) = copy();
    for i in 0..n {
        let bit = 1u8 << (i % 8);
        buf[i] ^= bit;
        let result = Model::decode(&buf[..n]).map(|_| ());
        buf[i] ^= bit;
        ensure!(
            result.is_err(),
            "byte {=usize} bit {=u8:#x} flipped still decodes",
            i,
            bit
        );
        // Past the header only the CRC can tell (the header fields are checked first).
        if i >= HEADER_LEN {
            ensure!(
                matches!(result, Err(ModelError::CrcMismatch { .. })),
                "byte {=usize}: {}",
                i,
                result.err()
            );
        }
    }
    ensure_ok!(Model::decode(&buf[..n])); // restored
    Ok(())
}

fn trailing_byte_is_refused() -> Outcome {
    let (buf, n) = copy();
    let expected = ModelError::TrailingBytes {
        expected: n,
        have: n + 1,
    };
    ensure_eq!(Model::decode(&buf[..n + 1]).err(), Some(expected));
    Ok(())
}

fn header_fields_are_checked() -> Outcome {
    let (mut buf, n) = copy();
    buf[4] = 3; // version 3: newer than this reader
    fix_crc(&mut buf[..n]);
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::UnsupportedVersion { found: 3 })
    );
    // The firmware reads version 2 only (shared's `read-v1` is off: the flash budget); the
    // host re-encodes a version-1 file when it flashes it.
    let (mut buf, n) = copy();
    buf[4] = 1;
    fix_crc(&mut buf[..n]);
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::UnsupportedVersion { found: 1 })
    );
    let (mut buf, n) = copy();
    buf[6] = 1; // a reserved flag
    fix_crc(&mut buf[..n]);
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::UnsupportedFlags { found: 1 })
    );
    let (mut buf, n) = copy();
    buf[..4].copy_from_slice(b"MYOH");
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::BadMagic { found: *b"MYOH" })
    );
    let (mut buf, n) = copy();
    buf[8..12].copy_from_slice(&u32::MAX.to_le_bytes()); // announces a huge body
    ensure!(matches!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::TooLarge { .. })
    ));
    Ok(())
}

fn out_of_range_period_is_refused_after_the_crc() -> Outcome {
    let model = ensure_ok!(Model::decode(MODEL));
    // 10 000 and 10 001 are both two-byte varints: their first difference is the field.
    let mut other = [0u8; BUF];
    let n = encode(
        &Model {
            control_period_us: 10_001,
            ..model
        },
        &mut other,
    )?;
    ensure_eq!(n, MODEL.len());
    let at = ensure_ok!(first_difference(MODEL, &other[..n]));
    ensure_eq!((MODEL[at], MODEL[at + 1]), (0x90, 0x4E)); // 10 000 as a varint
    let (mut buf, n) = copy();
    buf[at] = 0xF4; // 500 µs as a varint: 0xF4 0x03
    buf[at + 1] = 0x03;
    fix_crc(&mut buf[..n]);
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::ControlPeriodOutOfRange {
            found: 500,
            min: 1_000,
            max: 100_000
        })
    );
    Ok(())
}

/// The time base's variant index, located by encoding the model with the other variant.
fn time_base_offset() -> Result<usize, harness::Failure> {
    let model = ensure_ok!(Model::decode(MODEL));
    let mut other = [0u8; BUF];
    let n = encode(
        &Model {
            time_base: TimeBase::Paper,
            ..model
        },
        &mut other,
    )?;
    ensure_eq!(n, MODEL.len());
    let at = ensure_ok!(first_difference(MODEL, &other[..n]));
    ensure_eq!((MODEL[at], other[at]), (0, 1));
    Ok(at)
}

fn unknown_time_base_is_refused() -> Outcome {
    let at = time_base_offset()?;
    let (mut buf, n) = copy();
    buf[at] = 2; // neither Realtime (0) nor Paper (1)
    fix_crc(&mut buf[..n]);
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::Body(BodyError::BadValue))
    );
    Ok(())
}

fn topology_not_matching_weights_is_refused() -> Outcome {
    let (mut buf, n) = copy();
    // The body starts with the topology, one byte per field: hidden 30 → 31.
    ensure_eq!(buf[HEADER_LEN + 1], 30);
    buf[HEADER_LEN + 1] = 31;
    fix_crc(&mut buf[..n]);
    let expected = Topology {
        hidden: 31,
        ..Topology::DEFAULT
    };
    ensure_eq!(
        Model::decode(&buf[..n]).err(),
        Some(ModelError::Shape(ShapeError::WeightBytes {
            expected: 2 * expected.param_count(),
            found: 2 * Topology::DEFAULT.param_count(),
        }))
    );
    Ok(())
}

fn paper_time_base_model_is_a_valid_file_marked_paper() -> Outcome {
    let at = time_base_offset()?;
    let (mut buf, n) = copy();
    buf[at] = 1;
    fix_crc(&mut buf[..n]);
    let model = ensure_ok!(Model::decode(&buf[..n]));
    ensure_eq!(model.time_base, TimeBase::Paper);
    Ok(())
}

fn invalid_model_is_not_encoded() -> Outcome {
    let model = ensure_ok!(Model::decode(MODEL));
    let mut buf = [0xA5u8; BUF];
    let bad = Model {
        control_period_us: 0,
        ..model
    };
    ensure!(bad.encode(&mut buf).is_err());
    ensure!(
        buf.iter().all(|&b| b == 0xA5),
        "an invalid model wrote bytes"
    );
    Ok(())
}
