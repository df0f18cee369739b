//! Every truncation and every single-byte corruption of a valid default model file is
//! rejected, with the error the damaged region calls for; no input makes decode panic.

mod model_support;

use model_support::{default_file, fix_crc, frame};
use myogrip_shared::model::{
    HEADER_LEN, MAX_BODY_BYTES, MAX_MODEL_BYTES, Model, ModelError, SIGNATURE_BLOCK_LEN,
};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn default_model_fits_in_4_kib() {
    let file = default_file(1);
    println!(
        "default model (3 channels, 30 hidden, 16 outputs): {} bytes",
        file.len()
    );
    assert!(file.len() <= 4096, "{} bytes", file.len());
    assert!(file.len() <= MAX_MODEL_BYTES);
    assert!(Model::decode(&file).is_ok());
}

#[test]
fn every_truncation_is_rejected_as_truncated() {
    let file = default_file(2);
    for len in 0..file.len() {
        let need = if len < HEADER_LEN {
            HEADER_LEN
        } else {
            file.len()
        };
        assert_eq!(
            Model::decode(&file[..len]),
            Err(ModelError::Truncated { need, have: len }),
            "cut at {len}"
        );
    }
}

#[test]
fn appended_bytes_are_rejected() {
    let mut file = default_file(3);
    let expected = file.len();
    file.push(0);
    assert_eq!(
        Model::decode(&file),
        Err(ModelError::TrailingBytes {
            expected,
            have: expected + 1
        })
    );
}

/// Each bit flip, plus 0x00, 0xFF and +1, at every position.
fn corruptions(original: u8) -> impl Iterator<Item = u8> {
    (0..8)
        .map(move |bit| original ^ (1 << bit))
        .chain([0x00, 0xFF, original.wrapping_add(1)])
        .filter(move |&v| v != original)
}

#[test]
fn every_single_byte_corruption_is_rejected_with_a_sensible_error() {
    let file = default_file(4);
    let mut damaged = file.clone();
    let mut count = 0usize;
    // The signature block is the signature check's (tests/signature.rs): the decoder
    // reads past it.
    let block_at = file.len() - SIGNATURE_BLOCK_LEN;
    for pos in 0..block_at {
        for value in corruptions(file[pos]) {
            damaged[pos] = value;
            let err = Model::decode(&damaged).expect_err("corruption accepted");
            let sensible = match pos {
                0..4 => matches!(err, ModelError::BadMagic { .. }),
                // An older version that a `read-v1` build reads has no signature block:
                // the length is then wrong, and the file is never misread.
                4..6 => {
                    matches!(err, ModelError::UnsupportedVersion { .. })
                        || (cfg!(feature = "read-v1")
                            && matches!(err, ModelError::TrailingBytes { .. }))
                }
                6..8 => matches!(err, ModelError::UnsupportedFlags { .. }),
                8..12 => matches!(
                    err,
                    ModelError::Truncated { .. }
                        | ModelError::TrailingBytes { .. }
                        | ModelError::TooLarge { .. }
                ),
                // Body and CRC: only the checksum can tell (a version of the format
                // that has no signature block reads the length as wrong).
                _ => matches!(err, ModelError::CrcMismatch { .. }),
            };
            assert!(sensible, "byte {pos} = {value:#04x}: {err:?}");
            count += 1;
        }
        damaged[pos] = file[pos];
    }
    println!("{count} corruptions of a {}-byte file rejected", file.len());
}

/// Past the CRC: every single-byte change of the body with the CRC recomputed either
/// fails validation or decodes to a model that re-encodes to exactly these bytes (the
/// decoder accepts only canonical encodings of valid models).
#[test]
fn body_mutations_with_valid_crc_never_panic_and_accepted_ones_are_canonical() {
    let file = default_file(5);
    let mut rng = ChaCha8Rng::seed_from_u64(55);
    let mut accepted = 0usize;
    let mut rejected = 0usize;
    for pos in HEADER_LEN..file.len() - 4 - SIGNATURE_BLOCK_LEN {
        for _ in 0..3 {
            let mut damaged = file.clone();
            damaged[pos] = rng.random();
            fix_crc(&mut damaged);
            match Model::decode(&damaged) {
                Ok(model) => {
                    let mut again = vec![0u8; MAX_MODEL_BYTES];
                    let n = model
                        .encode(&mut again)
                        .expect("an accepted model re-encodes");
                    assert_eq!(&again[..n], &damaged[..], "byte {pos}");
                    accepted += 1;
                }
                Err(_) => rejected += 1,
            }
        }
    }
    // Most positions are weights (any value valid); the metadata ones mostly fail.
    assert!(
        accepted > 0 && rejected > 0,
        "accepted {accepted}, rejected {rejected}"
    );
}

#[test]
fn seeded_random_bytes_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let valid = default_file(6);
    for i in 0..2000 {
        let len = rng.random_range(0..64usize.max(i * 2));
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        // Half of them start with a valid header prefix so the later checks are reached.
        if i % 2 == 0 {
            let n = HEADER_LEN.min(bytes.len());
            bytes[..n].copy_from_slice(&valid[..n]);
        }
        let _ = Model::decode(&bytes);
        let _ = Model::decode(&frame(&bytes));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = Model::decode(&bytes);
    }

    /// A correct header and CRC around arbitrary bytes: reaches postcard and validation.
    #[test]
    fn arbitrary_framed_bodies_never_panic(body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let file = frame(&body);
        prop_assert!(body.len() <= MAX_BODY_BYTES);
        if let Ok(model) = Model::decode(&file) {
            let mut again = vec![0u8; MAX_MODEL_BYTES];
            let n = model.encode(&mut again).unwrap();
            prop_assert_eq!(&again[..n], &file[..]);
        }
    }
}
