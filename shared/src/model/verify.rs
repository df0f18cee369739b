//! The device's signature check (Ed25519, RFC 8032, cofactorless as `ed25519-dalek`'s
//! `verify`), cut into steps so that a controller can run one per poll and keep ticking on
//! time: the whole check is ≈ 2 M instructions on a Cortex-M4, one step at most
//! [`HASH_BYTES_PER_STEP`] of SHA-512 or [`BITS_PER_STEP`] bits of the double scalar
//! multiplication (`cargo xtask fw bench` measures both). The arithmetic is
//! `curve25519-dalek`'s; only the order of its steps is ours, and
//! tests check the result against `ed25519-dalek` (host/keys, firmware/core/tests).
//!
//! The check: `k = SHA-512(R ‖ A ‖ M) mod ℓ`, then `[s]B + [k](−A)` by one left-to-right
//! double-and-add over the bits of both scalars (Shamir's trick, with `B − A`
//! precomputed), compressed and compared with `R`. Variable time: it handles public data
//! only (the public key, the model, its signature).

use curve25519_dalek::constants::ED25519_BASEPOINT_POINT;
use curve25519_dalek::edwards::{CompressedEdwardsY, EdwardsPoint};
use curve25519_dalek::scalar::Scalar;
use curve25519_dalek::traits::Identity;
use sha2::{Digest, Sha512};

use super::signature::{KEY_ID_LEN, PUBLIC_KEY_LEN, SignatureBlock, key_id, signed_part};

/// Bytes of the signed part hashed per step.
pub const HASH_BYTES_PER_STEP: usize = 512;
/// Scalar bits per step of the multiplication (each a doubling and at most one addition).
pub const BITS_PER_STEP: u32 = 8;
/// Both scalars are below the group order ℓ < 2^253: the higher bits are zero.
const SCALAR_BITS: u32 = 253;

/// Why a model's signature is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SignatureError {
    /// No signature: an unsigned version-3 file (key id all zero), or an older version.
    Unsigned,
    /// Signed by another key than the trusted one.
    WrongKey,
    /// Signed in the trusted key's name, but the signature does not verify (a forgery, or
    /// a changed byte).
    BadSignature,
}

/// The key models must be signed with, with what the check needs of it precomputed.
#[derive(Clone, Copy, Debug)]
pub struct TrustedKey {
    public: [u8; PUBLIC_KEY_LEN],
    minus_a: EdwardsPoint,
    b_minus_a: EdwardsPoint,
}

impl TrustedKey {
    /// The key of these public-key bytes; `None` if they are no point of the curve or a
    /// point of small order (a key that anything verifies under).
    pub fn new(public: &[u8; PUBLIC_KEY_LEN]) -> Option<TrustedKey> {
        let a = CompressedEdwardsY(*public).decompress()?;
        if a.is_small_order() {
            return None;
        }
        let minus_a = -a;
        Some(TrustedKey {
            public: *public,
            minus_a,
            b_minus_a: ED25519_BASEPOINT_POINT + minus_a,
        })
    }

    /// The key id models signed with it carry.
    pub fn id(&self) -> [u8; KEY_ID_LEN] {
        key_id(&self.public)
    }
}

/// A check in progress over one model file, which must not change until it ends.
#[derive(Clone, Debug)]
pub struct Verification {
    stage: Stage,
    r: [u8; 32],
    s: [u8; 32],
    k: [u8; 32],
    sha: Sha512,
    hashed: usize,
    acc: EdwardsPoint,
    bit: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Hash,
    Multiply,
    Compare,
    Done(Result<(), SignatureError>),
}

impl Verification {
    /// Starts checking `file` against `key`: refuses at once what needs no arithmetic
    /// (no signature, another signer, a non-canonical `s`).
    pub fn start(file: &[u8], key: &TrustedKey) -> Result<Verification, SignatureError> {
        let block = SignatureBlock::of(file).ok_or(SignatureError::Unsigned)?;
        if block.is_unsigned() {
            return Err(SignatureError::Unsigned);
        }
        if block.key_id != key.id() {
            return Err(SignatureError::WrongKey);
        }
        let (r, s) = block.signature.split_at(32);
        let r: [u8; 32] = r.try_into().map_err(|_| SignatureError::BadSignature)?;
        let s: [u8; 32] = s.try_into().map_err(|_| SignatureError::BadSignature)?;
        if bool::from(Scalar::from_canonical_bytes(s).is_none()) {
            return Err(SignatureError::BadSignature);
        }
        let mut sha = Sha512::new();
        sha.update(r);
        sha.update(key.public);
        Ok(Verification {
            stage: Stage::Hash,
            r,
            s,
            k: [0; 32],
            sha,
            hashed: 0,
            acc: EdwardsPoint::identity(),
            bit: SCALAR_BITS,
        })
    }

    /// One step; the outcome once the check is complete (then again on every call).
    /// `file` and `key` must be those of [`Verification::start`].
    pub fn step(&mut self, file: &[u8], key: &TrustedKey) -> Option<Result<(), SignatureError>> {
        match self.stage {
            Stage::Hash => {
                let Some(message) = signed_part(file) else {
                    self.stage = Stage::Done(Err(SignatureError::BadSignature));
                    return self.outcome();
                };
                let end = (self.hashed + HASH_BYTES_PER_STEP).min(message.len());
                self.sha
                    .update(message.get(self.hashed..end).unwrap_or_default());
                self.hashed = end;
                if end == message.len() {
                    let wide: [u8; 64] = self.sha.finalize_reset().into();
                    self.k = Scalar::from_bytes_mod_order_wide(&wide).to_bytes();
                    self.stage = Stage::Multiply;
                }
            }
            Stage::Multiply => {
                for _ in 0..BITS_PER_STEP {
                    if self.bit == 0 {
                        break;
                    }
                    self.bit -= 1;
                    self.acc = self.acc + self.acc;
                    let add = match (bit(&self.k, self.bit), bit(&self.s, self.bit)) {
                        (false, false) => None,
                        (true, false) => Some(&key.minus_a),
                        (false, true) => Some(&ED25519_BASEPOINT_POINT),
                        (true, true) => Some(&key.b_minus_a),
                    };
                    if let Some(point) = add {
                        self.acc += point;
                    }
                }
                if self.bit == 0 {
                    self.stage = Stage::Compare;
                }
            }
            Stage::Compare => {
                let ok = self.acc.compress().0 == self.r;
                let outcome = if ok {
                    Ok(())
                } else {
                    Err(SignatureError::BadSignature)
                };
                self.stage = Stage::Done(outcome);
            }
            Stage::Done(_) => {}
        }
        self.outcome()
    }

    fn outcome(&self) -> Option<Result<(), SignatureError>> {
        match self.stage {
            Stage::Done(outcome) => Some(outcome),
            _ => None,
        }
    }

    /// The whole check at once (at boot, where nothing ticks yet; on the host).
    pub fn run(file: &[u8], key: &TrustedKey) -> Result<(), SignatureError> {
        let mut v = Verification::start(file, key)?;
        loop {
            if let Some(outcome) = v.step(file, key) {
                return outcome;
            }
        }
    }
}

/// Bit `i` of a little-endian scalar.
fn bit(scalar: &[u8; 32], i: u32) -> bool {
    let byte = scalar.get((i / 8) as usize).copied().unwrap_or(0);
    (byte >> (i % 8)) & 1 == 1
}
