//! Replays the committed corpus through the targets' bodies with plain `cargo test`:
//! what CI runs when no fuzzing engine is at hand, and a quick check that every input
//! the fuzzer kept still passes.

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("corpus entry").path();
        run(&std::fs::read(&path).expect("corpus file"));
        n += 1;
    }
    assert!(n > 0, "{}: empty corpus", dir.display());
}

#[test]
fn can_decode_corpus() {
    replay("can_decode", myogrip_fuzz::can_decode::run);
}

#[test]
fn model_decode_corpus() {
    replay("model_decode", myogrip_fuzz::model_decode::run);
}

#[test]
fn transfer_corpus() {
    replay("transfer", myogrip_fuzz::transfer::run);
}
