//! The device's stepped Ed25519 check (`model::verify`) against the reference library
//! (`ed25519-dalek`): what the host signs verifies, and every changed byte, another key,
//! a missing signature is refused with its own reason.
use ed25519_dalek::{Signer, SigningKey, Verifier};
use myogrip_shared::model::signature::{key_id, set_signature, set_signer, signed_part};
use myogrip_shared::model::verify::{SignatureError, TrustedKey, Verification};
use myogrip_shared::model::{SIGNATURE_BLOCK_LEN, SignatureBlock};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod model_support;

fn signed(file: &[u8], key: &SigningKey, counter: u64) -> Vec<u8> {
    let mut file = file.to_vec();
    let public = key.verifying_key().to_bytes();
    set_signer(&mut file, counter, key_id(&public)).unwrap();
    let signature = key.sign(signed_part(&file).unwrap()).to_bytes();
    set_signature(&mut file, &signature).unwrap();
    file
}

fn trusted(key: &SigningKey) -> TrustedKey {
    TrustedKey::new(&key.verifying_key().to_bytes()).unwrap()
}

/// The device's verdict, stepped as a controller runs it; also checks it equals the
/// one-call form.
fn device(file: &[u8], key: &TrustedKey) -> Result<(), SignatureError> {
    let stepped = match Verification::start(file, key) {
        Err(e) => Err(e),
        Ok(mut v) => {
            let mut steps = 0;
            loop {
                steps += 1;
                assert!(steps < 200, "the check must end");
                if let Some(outcome) = v.step(file, key) {
                    break outcome;
                }
            }
        }
    };
    assert_eq!(stepped, Verification::run(file, key));
    stepped
}

/// The reference's verdict on the same bytes.
fn reference(file: &[u8], key: &SigningKey) -> bool {
    let block = SignatureBlock::of(file).unwrap();
    let sig = ed25519_dalek::Signature::from_bytes(&block.signature);
    key.verifying_key()
        .verify(signed_part(file).unwrap(), &sig)
        .is_ok()
}

fn model_file() -> Vec<u8> {
    model_support::default_file(1)
}

#[test]
fn what_the_host_signs_the_device_verifies_and_any_changed_byte_it_refuses() {
    let key = SigningKey::from_bytes(&[3; 32]);
    let file = signed(&model_file(), &key, 7);
    let trusted = trusted(&key);
    assert!(reference(&file, &key));
    assert_eq!(device(&file, &trusted), Ok(()));
    let n = file.len();
    let key_id_at = n - 64 - 8;
    // Every byte of the signed part and of the signature, one bit flipped.
    for at in 0..n {
        let mut bad = file.clone();
        bad[at] ^= 0x10;
        if SignatureBlock::of(&bad).is_none() {
            // The header no longer announces this file: no block to check.
            assert_eq!(
                device(&bad, &trusted),
                Err(SignatureError::Unsigned),
                "{at}"
            );
            continue;
        }
        let expected = if (key_id_at..key_id_at + 8).contains(&at) {
            SignatureError::WrongKey
        } else {
            SignatureError::BadSignature
        };
        assert!(
            !reference(&bad, &key),
            "the reference accepts a change at {at}"
        );
        assert_eq!(device(&bad, &trusted), Err(expected), "byte {at}");
    }
}

#[test]
fn random_models_and_keys_agree_with_the_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let base = model_file();
    for round in 0..40 {
        let key = SigningKey::from_bytes(&rng.random());
        let mut file = base.clone();
        // Different weights each round (the CRC follows).
        let at = 40 + rng.random_range(0..file.len() - 40 - SIGNATURE_BLOCK_LEN - 200);
        file[at] = rng.random();
        model_support::fix_crc(&mut file);
        let file = signed(&file, &key, rng.random());
        assert!(reference(&file, &key), "round {round}");
        assert_eq!(device(&file, &trusted(&key)), Ok(()), "round {round}");
        // A random signature in the same key's name.
        let mut forged = file.clone();
        let mut sig: [u8; 64] = rng.random();
        sig[63] &= 0x0F; // a canonical s, so the arithmetic runs
        set_signature(&mut forged, &sig).unwrap();
        assert!(!reference(&forged, &key));
        assert_eq!(
            device(&forged, &trusted(&key)),
            Err(SignatureError::BadSignature)
        );
    }
}

#[test]
fn unsigned_files_and_other_keys_are_named_as_such() {
    let clinic = SigningKey::from_bytes(&[3; 32]);
    let other = SigningKey::from_bytes(&[4; 32]);
    let trusted = trusted(&clinic);
    let unsigned = model_file();
    assert_eq!(device(&unsigned, &trusted), Err(SignatureError::Unsigned));
    let by_other = signed(&unsigned, &other, 1);
    assert_eq!(device(&by_other, &trusted), Err(SignatureError::WrongKey));
    // Another key's signature under the clinic's key id: a forgery.
    let mut forged = by_other.clone();
    let n = forged.len();
    forged[n - 72..n - 64].copy_from_slice(&trusted.id());
    assert_eq!(device(&forged, &trusted), Err(SignatureError::BadSignature));
    // A non-canonical s (≥ ℓ) is refused without the arithmetic.
    let mut big_s = signed(&unsigned, &clinic, 1);
    let n = big_s.len();
    big_s[n - 32..].fill(0xFF);
    assert_eq!(device(&big_s, &trusted), Err(SignatureError::BadSignature));
}

#[test]
fn the_counter_and_key_id_are_inside_what_is_signed() {
    let key = SigningKey::from_bytes(&[3; 32]);
    let file = signed(&model_file(), &key, 5);
    let mut replayed = file.clone();
    let block = SignatureBlock::of(&file).unwrap();
    set_signer(&mut replayed, 6, block.key_id).unwrap();
    set_signature(&mut replayed, &block.signature).unwrap();
    assert_eq!(SignatureBlock::of(&replayed).unwrap().counter, 6);
    assert_eq!(
        device(&replayed, &trusted(&key)),
        Err(SignatureError::BadSignature)
    );
}

#[test]
fn a_small_order_or_invalid_public_key_is_not_trusted() {
    // The identity (y = 1) and a y with no curve point.
    let mut identity = [0u8; 32];
    identity[0] = 1;
    assert!(TrustedKey::new(&identity).is_none());
    let mut not_a_point = [0u8; 32];
    not_a_point[0] = 2;
    assert!(TrustedKey::new(&not_a_point).is_none());
}
