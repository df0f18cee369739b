//! The one reader of the repository's line-oriented text files, `no_std` and allocation-free:
//! [`csv`] (comma-separated fields: the test vectors, EMG recordings, episode traces) and
//! [`candump`] (can-utils' `candump -l` log lines: `frames.log`, bus logs).
//!
//! Every error carries the 1-based line it was found on, so a firmware build script, the
//! QEMU image, a test and a host tool all name the same place in a bad file. Numbers are
//! parsed by [`parse_int`], [`parse_hex`] and `core`'s float parser (`str::parse::<f32>`),
//! which round correctly, so a value written with `{}` reads back bit for bit.

pub mod candump;
pub mod csv;
mod number;

pub use number::{parse_hex, parse_int};
