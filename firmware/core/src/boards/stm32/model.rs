//! The model built into the image: the controller falls back on it when neither A/B slot
//! holds a valid model (a fresh board, or both slots damaged).
//!
//! It is the file named by `MYOGRIP_MODEL` at build time (absolute, or relative to
//! `firmware/`), by default `shared/vectors/model.myogrip`; `build.rs` resolves the path.
//! It is validated at boot like any slot image, never trusted for being built in.
pub static DEFAULT_MODEL: &[u8] = include_bytes!(env!("MYOGRIP_MODEL"));
