//! Clinic keys and model signatures on the host: see README.md.
pub mod keys;
pub mod sign;

pub use keys::{read_public_key, read_signing_key, test_key, write_key_pair};
pub use sign::{Check, check, counter_now, sign};
