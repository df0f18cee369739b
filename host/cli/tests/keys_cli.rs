//! `myogrip keys new`, `myogrip sign` and `myogrip model inspect --verify-key`, run as the
//! built binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_myogrip");

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("keys_cli")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `inspect --json --verify-key`: the signature object and whether it exited 0.
fn signature(model: &Path, key: &Path) -> (serde_json::Value, bool) {
    let out = run(&[
        "model",
        "inspect",
        s(model),
        "--json",
        "--verify-key",
        s(key),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    (json["signature"].clone(), out.status.success())
}

#[test]
fn a_new_key_signs_a_model_that_verifies_only_with_its_public_half() {
    let dir = scratch("sign");
    let stem = dir.join("clinic");
    ok(&["keys", "new", "--out", s(&stem)]);
    let (key, public) = (dir.join("clinic.key"), dir.join("clinic.pub"));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&key).unwrap().permissions().mode();
        assert_eq!(
            mode & 0o077,
            0,
            "the private key is not for others: {mode:o}"
        );
    }
    assert!(
        std::fs::read_to_string(&key)
            .unwrap()
            .contains("BEGIN PRIVATE KEY")
    );
    assert!(
        std::fs::read_to_string(&public)
            .unwrap()
            .contains("BEGIN PUBLIC KEY")
    );
    // Never over an existing key.
    assert!(!run(&["keys", "new", "--out", s(&stem)]).status.success());

    let model = dir.join("m.myogrip");
    ok(&["model", "init", "--seed", "3", "--out", s(&model)]);
    let (sig, verified) = signature(&model, &public);
    assert_eq!(sig["key_id"], serde_json::Value::Null);
    assert_eq!(sig["verified"], false);
    assert!(!verified, "an unsigned model does not verify");

    ok(&["sign", "--key", s(&key), "--counter", "41", s(&model)]);
    let (sig, verified) = signature(&model, &public);
    assert!(verified, "{sig}");
    assert_eq!(sig["counter"], 41);
    assert_eq!(sig["verified"], true);
    assert_eq!(sig["key_id"].as_str().unwrap().len(), 16);
    // The test clinic's key is another signer.
    let test_pub =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../firmware/keys/test-clinic.pub");
    let (sig, verified) = signature(&model, &test_pub);
    assert!(!verified);
    assert_eq!(sig["verified"], false);
    // One changed byte: no longer verifies, and inspect says so by its exit code.
    let mut bytes = std::fs::read(&model).unwrap();
    let n = bytes.len();
    bytes[n - 1] ^= 1;
    std::fs::write(&model, &bytes).unwrap();
    assert!(!signature(&model, &public).1);
    // Signing again replaces the block in place, with a new counter.
    ok(&["sign", "--key", s(&key), "--counter", "42", s(&model)]);
    let (sig, verified) = signature(&model, &public);
    assert!(verified && sig["counter"] == 42);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        3,
        "no temporary file is left"
    );
}

#[test]
fn signing_with_a_public_key_or_a_broken_model_fails_and_changes_nothing() {
    let dir = scratch("refuse");
    ok(&["keys", "new", "--out", s(&dir.join("c"))]);
    let model = dir.join("m.myogrip");
    ok(&["model", "init", "--seed", "4", "--out", s(&model)]);
    let before = std::fs::read(&model).unwrap();
    assert!(
        !run(&["sign", "--key", s(&dir.join("c.pub")), s(&model)])
            .status
            .success()
    );
    let mut broken = before.clone();
    broken[20] ^= 0xFF;
    std::fs::write(&model, &broken).unwrap();
    assert!(
        !run(&["sign", "--key", s(&dir.join("c.key")), s(&model)])
            .status
            .success()
    );
    assert_eq!(std::fs::read(&model).unwrap(), broken);
}
