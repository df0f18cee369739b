//! Key pairs and their files.
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ed25519_dalek::pkcs8::spki::der::pem::LineEnding;
use ed25519_dalek::pkcs8::{DecodePrivateKey, DecodePublicKey, EncodePrivateKey, EncodePublicKey};
use ed25519_dalek::{SigningKey, VerifyingKey};
use rand::TryRng;

/// The test key of the QEMU tests, the firmware's host tests and the SIL: its public half
/// is what a firmware is built with unless `MYOGRIP_CLINIC_KEY` names another
/// (firmware/core/build.rs). Checked in on purpose: it signs only test models.
const TEST_KEY_PEM: &str = include_str!("../../../firmware/keys/test-clinic.key");

/// The checked-in test key.
pub fn test_key() -> SigningKey {
    SigningKey::from_pkcs8_pem(TEST_KEY_PEM)
        .expect("firmware/keys/test-clinic.key is a PKCS#8 Ed25519 key")
}

/// A new key from the operating system's random source.
pub fn generate() -> Result<SigningKey> {
    let mut secret = [0u8; 32];
    rand::rngs::SysRng
        .try_fill_bytes(&mut secret)
        .map_err(|e| anyhow::anyhow!("reading the system's random source: {e}"))?;
    Ok(SigningKey::from_bytes(&secret))
}

/// Writes a new key pair as `STEM.key` (PKCS#8 PEM, created with mode 0600, never over an
/// existing file) and `STEM.pub` (SPKI PEM); returns both paths.
pub fn write_key_pair(stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let key = generate()?;
    let private = stem.with_extension("key");
    let public = stem.with_extension("pub");
    for path in [&private, &public] {
        if path.exists() {
            bail!("{} exists: a key is never overwritten", path.display());
        }
    }
    let pem = key
        .to_pkcs8_pem(LineEnding::LF)
        .map_err(|e| anyhow::anyhow!("encoding the private key: {e}"))?;
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let mut file = options
        .open(&private)
        .with_context(|| format!("creating {}", private.display()))?;
    file.write_all(pem.as_bytes())
        .and_then(|()| file.sync_all())
        .with_context(|| format!("writing {}", private.display()))?;
    let spki = key
        .verifying_key()
        .to_public_key_pem(LineEnding::LF)
        .map_err(|e| anyhow::anyhow!("encoding the public key: {e}"))?;
    std::fs::write(&public, spki).with_context(|| format!("writing {}", public.display()))?;
    Ok((private, public))
}

/// A private key file (PKCS#8 PEM).
pub fn read_signing_key(path: &Path) -> Result<SigningKey> {
    let pem =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    SigningKey::from_pkcs8_pem(&pem).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a PKCS#8 PEM Ed25519 private key: {e}",
            path.display()
        )
    })
}

/// A public key file (SPKI PEM).
pub fn read_public_key(path: &Path) -> Result<VerifyingKey> {
    let pem =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    VerifyingKey::from_public_key_pem(&pem).map_err(|e| {
        anyhow::anyhow!(
            "{}: not an SPKI PEM Ed25519 public key: {e}",
            path.display()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_pair_round_trips_through_its_files_and_is_never_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("clinic");
        let (private, public) = write_key_pair(&stem).unwrap();
        assert_eq!(private, dir.path().join("clinic.key"));
        let key = read_signing_key(&private).unwrap();
        assert_eq!(read_public_key(&public).unwrap(), key.verifying_key());
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&private).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let before = std::fs::read(&private).unwrap();
        assert!(write_key_pair(&stem).is_err());
        assert_eq!(std::fs::read(&private).unwrap(), before);
        // Two new keys differ.
        let other = write_key_pair(&dir.path().join("other")).unwrap();
        assert_ne!(
            read_signing_key(&other.0).unwrap().to_bytes(),
            key.to_bytes()
        );
    }

    #[test]
    fn the_test_key_reads_and_a_public_key_is_no_private_one() {
        let key = test_key();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.pub");
        std::fs::write(
            &path,
            key.verifying_key()
                .to_public_key_pem(LineEnding::LF)
                .unwrap(),
        )
        .unwrap();
        let err = read_signing_key(&path).unwrap_err();
        assert!(format!("{err:#}").contains("PKCS#8"), "{err:#}");
    }
}
