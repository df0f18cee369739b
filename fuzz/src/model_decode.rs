//! `Model::decode` on arbitrary bytes, and the device's signature check on them. A decoded
//! model re-encodes (it passed `validate`, which `encode` repeats), the encoding decodes
//! to an equal model, and encoding that again gives the same bytes: decode ∘ encode is
//! the identity the model tests assert. (Not asserted: that the encoding equals the
//! input — postcard accepts some non-canonical bodies.)
//!
//! The file's CRC stops almost every mutation before the body parser, so each input is
//! also decoded with its body (the bytes between a header's and the CRC and signature
//! block's length, or all of it when shorter) re-framed with a correct header, CRC and an
//! unsigned signature block: that reaches postcard and `validate` with bodies the encoder
//! would never write.
//!
//! The signature check (`model::verify`, with the test key the firmware is built with)
//! runs on the input as given and on the re-framed file claimed in the trusted key's name
//! with the input's last 64 bytes as its signature (so the arithmetic runs on arbitrary
//! signatures, not only the cheap refusals); whenever the arithmetic ran, its verdict must
//! be ed25519-dalek's (`myogrip_keys::check`), and it must never panic. The arithmetic
//! (≈ 0.3 ms here) runs for the claimed file only when the input's length is a multiple of
//! [`CLAIM_EVERY`], so the target still makes 10⁷ runs in minutes; the cheap refusals run
//! on every input.

use std::sync::LazyLock;

use myogrip_firmware::controller::CLINIC_KEY;
use myogrip_shared::model::signature::{SIGNATURE_LEN, set_signature, set_signer};
use myogrip_shared::model::verify::{TrustedKey, Verification};
use myogrip_shared::model::{
    CRC, CRC_LEN, FORMAT_VERSION, HEADER_LEN, MAGIC, MAX_MODEL_BYTES, Model, SIGNATURE_BLOCK_LEN,
    SignatureBlock,
};

/// One input length in this many gets the claimed-signature check.
const CLAIM_EVERY: usize = 64;

static KEY: LazyLock<TrustedKey> =
    LazyLock::new(|| TrustedKey::new(&CLINIC_KEY).expect("the build's key"));
static PUBLIC: LazyLock<ed25519_dalek::VerifyingKey> = LazyLock::new(|| {
    ed25519_dalek::VerifyingKey::from_bytes(&CLINIC_KEY).expect("the build's key")
});

pub fn run(input: &[u8]) {
    check(input);
    signature(input);
    let body = input
        .get(HEADER_LEN..input.len().saturating_sub(CRC_LEN + SIGNATURE_BLOCK_LEN))
        .unwrap_or(input);
    let mut framed = frame(body);
    check(&framed);
    // The same file in the trusted key's name, with a signature from the input.
    let mut claimed = [0u8; SIGNATURE_LEN];
    for (dst, src) in claimed.iter_mut().rev().zip(input.iter().rev()) {
        *dst = *src;
    }
    let counter = input.len() as u64;
    if input.len().is_multiple_of(CLAIM_EVERY)
        && set_signer(&mut framed, counter, KEY.id()).is_some()
    {
        set_signature(&mut framed, &claimed);
        signature(&framed);
    }
}

/// A file around `body` with the documented header, a correct CRC and an unsigned block.
fn frame(body: &[u8]) -> Vec<u8> {
    let mut file = Vec::with_capacity(body.len() + HEADER_LEN + CRC_LEN + SIGNATURE_BLOCK_LEN);
    file.extend_from_slice(&MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&0u16.to_le_bytes());
    file.extend_from_slice(&(body.len() as u32).to_le_bytes());
    file.extend_from_slice(body);
    let crc = CRC.checksum(&file);
    file.extend_from_slice(&crc.to_le_bytes());
    file.extend_from_slice(&SignatureBlock::UNSIGNED.to_bytes());
    file
}

fn check(input: &[u8]) {
    let Ok(model) = Model::decode(input) else {
        return;
    };
    let mut first = vec![0u8; MAX_MODEL_BYTES];
    let n = model.encode(&mut first).expect("a decoded model encodes");
    assert_eq!(model.encoded_len(), Some(n));
    let first = &first[..n];
    let again = Model::decode(first).expect("an encoded model decodes");
    assert_eq!(again, model);
    let mut second = vec![0u8; MAX_MODEL_BYTES];
    let m = again.encode(&mut second).expect("re-encodes");
    assert_eq!(&second[..m], first);
}

/// The device's check; where it gets past the cheap refusals, the reference agrees.
fn signature(file: &[u8]) {
    let verdict = Verification::run(file, &KEY);
    if Verification::start(file, &KEY).is_ok() {
        let reference = myogrip_keys::check(file, &PUBLIC).is_some_and(|c| c.verified);
        assert_eq!(verdict.is_ok(), reference, "device {verdict:?}");
    }
}
