//! The signature block at the end of a version-3 model file (layout: [`super`]): who
//! signed the model, its anti-rollback counter, and the Ed25519 signature over everything
//! before the signature. Only the format lives here; the check is [`super::verify`] (the
//! device's) and the host's signing tool (`host/keys`).

use super::{FORMAT_VERSION, Header};

/// Bytes of the counter (`u64` LE).
pub const COUNTER_LEN: usize = 8;
/// Bytes of the key id: the first bytes of the signer's public key.
pub const KEY_ID_LEN: usize = 8;
/// Bytes of an Ed25519 public key.
pub const PUBLIC_KEY_LEN: usize = 32;
/// Bytes of an Ed25519 signature (R then S).
pub const SIGNATURE_LEN: usize = 64;
/// Bytes of the block: counter, key id, signature.
pub const SIGNATURE_BLOCK_LEN: usize = COUNTER_LEN + KEY_ID_LEN + SIGNATURE_LEN;

/// A signer's key id: the first [`KEY_ID_LEN`] bytes of its public key. It names the key
/// (which key signed, for a clear refusal); the signature check uses the whole key.
pub fn key_id(public_key: &[u8; PUBLIC_KEY_LEN]) -> [u8; KEY_ID_LEN] {
    let mut id = [0u8; KEY_ID_LEN];
    id.copy_from_slice(&public_key[..KEY_ID_LEN]);
    id
}

/// The signature block's fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SignatureBlock {
    /// The anti-rollback counter: a device refuses a model whose counter is not above the
    /// running model's.
    pub counter: u64,
    /// [`key_id`] of the signer; all zero in an unsigned file.
    pub key_id: [u8; KEY_ID_LEN],
    /// The signature over [`signed_part`]; all zero in an unsigned file.
    pub signature: [u8; SIGNATURE_LEN],
}

impl SignatureBlock {
    /// What [`Model::encode`](super::Model::encode) writes: no signer, counter 0.
    pub const UNSIGNED: SignatureBlock = SignatureBlock {
        counter: 0,
        key_id: [0; KEY_ID_LEN],
        signature: [0; SIGNATURE_LEN],
    };

    /// No signer named (the key id is all zero).
    pub fn is_unsigned(&self) -> bool {
        self.key_id == [0; KEY_ID_LEN]
    }

    /// The wire bytes.
    pub fn to_bytes(&self) -> [u8; SIGNATURE_BLOCK_LEN] {
        let mut out = [0u8; SIGNATURE_BLOCK_LEN];
        let (counter, rest) = out.split_at_mut(COUNTER_LEN);
        let (key_id, signature) = rest.split_at_mut(KEY_ID_LEN);
        counter.copy_from_slice(&self.counter.to_le_bytes());
        key_id.copy_from_slice(&self.key_id);
        signature.copy_from_slice(&self.signature);
        out
    }

    /// The block of `file`, a model file of the current version whose header parses and
    /// whose length is the announced one; `None` for anything else (an older version has
    /// no block: unsigned).
    pub fn of(file: &[u8]) -> Option<SignatureBlock> {
        let at = block_start(file)?;
        let bytes = file.get(at..)?.first_chunk::<SIGNATURE_BLOCK_LEN>()?;
        let (counter, rest) = bytes.split_first_chunk::<COUNTER_LEN>()?;
        let (key_id, signature) = rest.split_first_chunk::<KEY_ID_LEN>()?;
        Some(SignatureBlock {
            counter: u64::from_le_bytes(*counter),
            key_id: *key_id,
            signature: signature.first_chunk::<SIGNATURE_LEN>().copied()?,
        })
    }
}

/// Where the signature block of `file` starts, for a current-version file of the
/// announced length.
fn block_start(file: &[u8]) -> Option<usize> {
    let header = Header::parse(file).ok()?;
    if header.version != FORMAT_VERSION || header.check_len(file.len()).is_err() {
        return None;
    }
    Some(header.crc_end())
}

/// The bytes the signature covers: all but the signature itself (header, body, CRC,
/// counter, key id). `None` as for [`SignatureBlock::of`].
pub fn signed_part(file: &[u8]) -> Option<&[u8]> {
    let end = block_start(file)? + COUNTER_LEN + KEY_ID_LEN;
    file.get(..end)
}

/// Writes counter and key id into `file` (before signing: they are signed) and clears the
/// signature; `None` (nothing written) if `file` is not a current-version file.
pub fn set_signer(file: &mut [u8], counter: u64, key_id: [u8; KEY_ID_LEN]) -> Option<()> {
    let at = block_start(file)?;
    let block = SignatureBlock {
        counter,
        key_id,
        signature: [0; SIGNATURE_LEN],
    };
    file.get_mut(at..at + SIGNATURE_BLOCK_LEN)?
        .copy_from_slice(&block.to_bytes());
    Some(())
}

/// Writes the signature into `file`; `None` (nothing written) if `file` is not a
/// current-version file.
pub fn set_signature(file: &mut [u8], signature: &[u8; SIGNATURE_LEN]) -> Option<()> {
    let at = block_start(file)? + COUNTER_LEN + KEY_ID_LEN;
    file.get_mut(at..at + SIGNATURE_LEN)?
        .copy_from_slice(signature);
    Some(())
}
