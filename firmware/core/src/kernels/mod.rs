//! Kernels: the hand-written code of formulas `shared` defines, for one CPU each, behind
//! the contracts `shared` states (and with `shared`'s code as their fallback elsewhere).
//!
//! - [`cortex_m4`]: the Cortex-M4 DSP-extension kernels of the controller's tick — the
//!   network's layers ([`DspLayer`], a [`PackedLayer`](myogrip_shared::network::PackedLayer)
//!   kernel for shared's [`PackedNet`](myogrip_shared::network::PackedNet)) and the targets
//!   ([`limit_targets`]: Eq. 19, rate limit, joint clamp). On the host (and any other CPU)
//!   they are shared's portable code, bit for bit.
pub mod cortex_m4;

pub use cortex_m4::{DspLayer, UNROLLED, WordAligned, limit_targets};
