//! myogrip's host CAN link: the [`link::CanLink`] trait over SocketCAN and an in-memory bus,
//! the candump log format, and the host side of a model transfer. Depends on `shared` only.
#![forbid(unsafe_code)]
pub mod candump;
pub mod flash;
pub mod link;
