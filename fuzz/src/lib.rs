//! The fuzz targets' bodies, one module each: the `fuzz_targets/*.rs` binaries call them
//! under libFuzzer, and `tests/corpus.rs` replays the committed corpus through them with
//! plain `cargo test` (no fuzzing engine needed).

pub mod can_decode;
pub mod model_decode;
pub mod transfer;
