//! Signs the measured message (the shared test model) with each scheme's host reference
//! library, so that the image verifies what the host produced.
use std::path::PathBuf;

fn main() {
    let message = std::fs::read("../../shared/vectors/model.myogrip").expect("shared/vectors/model.myogrip");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    std::fs::write(out.join("message.bin"), &message).unwrap();

    use ed25519_dalek::Signer as _;
    let ed = ed25519_dalek::SigningKey::from_bytes(&[7u8; 32]);
    std::fs::write(out.join("ed25519.pub"), ed.verifying_key().to_bytes()).unwrap();
    std::fs::write(out.join("ed25519.sig"), ed.sign(&message).to_bytes()).unwrap();

    let p = p256::ecdsa::SigningKey::from_slice(&[7u8; 32]).unwrap();
    let sig: p256::ecdsa::Signature = p256::ecdsa::signature::Signer::sign(&p, &message);
    let point = p.verifying_key().to_sec1_point(false);
    std::fs::write(out.join("p256.pub"), point.as_bytes()).unwrap();
    std::fs::write(out.join("p256.sig"), sig.to_bytes()).unwrap();
    println!("cargo:rerun-if-changed=build.rs");
}
