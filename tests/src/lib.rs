//! myogrip cross-crate tests.
//!
//! Not written yet: software-in-the-loop over vcan (in a VM) and firmware under QEMU come
//! with the firmware and hil-sim issues. The shared crate's own tests and the test
//! vectors live with `myogrip-shared` and the `myogrip` command line (host/cli) today.
