//! Signing a model file and the reference check.
use anyhow::{Context, Result, anyhow, bail};
use ed25519_dalek::{Signer, SigningKey, Verifier, VerifyingKey};
use myogrip_shared::model::signature::{
    KEY_ID_LEN, key_id, set_signature, set_signer, signed_part,
};
use myogrip_shared::model::{FORMAT_VERSION, Model, SignatureBlock};

/// A counter that rises with time: seconds since 1970. Two signings in one second get the
/// same counter; pass one explicitly (`--counter`) to sign faster than that.
pub fn counter_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Signs a current-version model file in memory: counter and key id, then the signature
/// over all before it. The file must decode (a broken model is not signed).
pub fn sign(file: &mut [u8], key: &SigningKey, counter: u64) -> Result<SignatureBlock> {
    let (header, _) =
        Model::decode_with_header(file).map_err(|e| anyhow!("not a valid model: {e}"))?;
    if header.version != FORMAT_VERSION {
        bail!(
            "format version {} has no signature block: upgrade it first (`myogrip model upgrade`)",
            header.version
        );
    }
    let id = key_id(&key.verifying_key().to_bytes());
    set_signer(file, counter, id).context("writing the counter and key id")?;
    let part = signed_part(file).context("the signed part")?;
    let signature = key.sign(part).to_bytes();
    set_signature(file, &signature).context("writing the signature")?;
    SignatureBlock::of(file).context("reading the block back")
}

/// What a model file says about its signer, and whether the signature verifies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Check {
    /// The key id in the file (all zero: unsigned).
    pub key_id: [u8; KEY_ID_LEN],
    pub counter: u64,
    /// Signed by `key` and the signature verifies over the file.
    pub verified: bool,
}

/// The reference check of `file` against `key` (`ed25519-dalek`'s `verify_strict`); `None`
/// for a file without a signature block (an older version).
pub fn check(file: &[u8], key: &VerifyingKey) -> Option<Check> {
    let block = SignatureBlock::of(file)?;
    let verified = !block.is_unsigned()
        && block.key_id == key_id(&key.to_bytes())
        && signed_part(file).is_some_and(|part| {
            let sig = ed25519_dalek::Signature::from_bytes(&block.signature);
            key.verify_strict(part, &sig).is_ok() && key.verify(part, &sig).is_ok()
        });
    Some(Check {
        key_id: block.key_id,
        counter: block.counter,
        verified,
    })
}

#[cfg(test)]
mod tests {
    use myogrip_shared::model::verify::{SignatureError, TrustedKey, Verification};

    use super::*;
    use crate::test_key;

    fn model() -> Vec<u8> {
        std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/vectors/model.myogrip"
        ))
        .unwrap()
    }

    /// The shared test model, unsigned (encoded again: whatever version it has).
    fn unsigned() -> Vec<u8> {
        let file = model();
        let model = Model::decode(&file).unwrap();
        let mut out = vec![0u8; myogrip_shared::model::MAX_MODEL_BYTES];
        let n = model.encode(&mut out).unwrap();
        out.truncate(n);
        out
    }

    #[test]
    fn a_signed_file_verifies_here_and_on_the_device_and_tampering_fails_both() {
        let key = test_key();
        let mut file = unsigned();
        let block = sign(&mut file, &key, 42).unwrap();
        assert_eq!(block.counter, 42);
        let c = check(&file, &key.verifying_key()).unwrap();
        assert!(c.verified);
        let trusted = TrustedKey::new(&key.verifying_key().to_bytes()).unwrap();
        assert_eq!(Verification::run(&file, &trusted), Ok(()));
        for at in [
            0,
            20,
            file.len() / 2,
            file.len() - 81,
            file.len() - 70,
            file.len() - 1,
        ] {
            let mut bad = file.clone();
            bad[at] ^= 1;
            let host = check(&bad, &key.verifying_key()).is_some_and(|c| c.verified);
            assert!(!host, "byte {at}");
            assert!(Verification::run(&bad, &trusted).is_err(), "byte {at}");
        }
    }

    #[test]
    fn another_key_and_an_unsigned_file_do_not_verify() {
        let key = test_key();
        let other = SigningKey::from_bytes(&[9; 32]);
        let mut file = unsigned();
        assert!(!check(&file, &key.verifying_key()).unwrap().verified);
        sign(&mut file, &other, 1).unwrap();
        let c = check(&file, &key.verifying_key()).unwrap();
        assert!(!c.verified);
        assert_eq!(c.key_id, key_id(&other.verifying_key().to_bytes()));
        let trusted = TrustedKey::new(&key.verifying_key().to_bytes()).unwrap();
        assert_eq!(
            Verification::run(&file, &trusted),
            Err(SignatureError::WrongKey)
        );
    }
}
