//! Which models this controller runs: signed by the clinic's key it was built with
//! (`MYOGRIP_CLINIC_KEY`, firmware/core/build.rs; the test key by default), with a counter
//! above the running model's. The check itself is shared's
//! ([`myogrip_shared::model::verify`]); a transfer runs it a step per poll
//! (`transfer::Controller::check_work`), boot and `provision` at once.

use myogrip_shared::model::verify::{SignatureError, TrustedKey, Verification};
use myogrip_shared::model::{FORMAT_VERSION, Header, ModelError, SignatureBlock};
use myogrip_shared::protocol::AbortReason;

include!(concat!(env!("OUT_DIR"), "/clinic_key.rs"));

/// The built-in key, decoded once at boot (build.rs has checked that it decodes).
pub(super) fn trusted_key() -> Option<TrustedKey> {
    TrustedKey::new(&CLINIC_KEY)
}

/// The abort reason of a signature refusal.
pub(super) fn abort_reason(e: SignatureError) -> AbortReason {
    match e {
        SignatureError::Unsigned => AbortReason::Unsigned,
        SignatureError::WrongKey => AbortReason::WrongKey,
        SignatureError::BadSignature => AbortReason::BadSignature,
    }
}

/// An older format version (no signature block) in a file's first bytes: refused as
/// unsigned, whether or not this build could read it (host builds can: `read-v1`).
pub(super) fn older_version(head: &[u8]) -> Option<u16> {
    match Header::parse(head) {
        Ok(h) if h.version < FORMAT_VERSION => Some(h.version),
        Err(ModelError::UnsupportedVersion { found }) if found < FORMAT_VERSION => Some(found),
        _ => None,
    }
}

/// Starts the check of `image`: `Ok(None)` when there is nothing to check (an unsigned
/// version-3 model in a development build with `allow-unsigned`).
pub(super) fn start(
    image: &[u8],
    key: Option<&TrustedKey>,
) -> Result<Option<Verification>, SignatureError> {
    let key = key.ok_or(SignatureError::WrongKey)?;
    match Verification::start(image, key) {
        Ok(v) => Ok(Some(v)),
        Err(SignatureError::Unsigned)
            if cfg!(feature = "allow-unsigned") && SignatureBlock::of(image).is_some() =>
        {
            Ok(None)
        }
        Err(e) => Err(e),
    }
}

/// The whole check at once (boot, `provision`: nothing ticks yet).
pub(super) fn check(image: &[u8], key: Option<&TrustedKey>) -> Result<(), SignatureError> {
    match (start(image, key)?, key) {
        (Some(mut v), Some(key)) => loop {
            if let Some(outcome) = v.step(image, key) {
                return outcome;
            }
        },
        _ => Ok(()),
    }
}

/// The anti-rollback counter of an image (0 without a signature block).
pub(super) fn counter(image: &[u8]) -> u64 {
    SignatureBlock::of(image).map_or(0, |b| b.counter)
}
