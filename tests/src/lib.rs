//! myogrip's software-in-the-loop tests: the binaries in `src/bin/` run inside the vcan VM
//! (`cargo xtask sil`, see `xtask/src/sil/mod.rs`), over a real `vcan0`.
//!
//! - `sil_smoke`: the protocol's frames cross `vcan0` through SocketCAN;
//! - `sil`: the closed loop — the simulated hand, the firmware core and `myogrip flash` as
//!   processes (docs/sil.md).
//!
//! Both use [libtest-mimic](https://docs.rs/libtest-mimic) through [`run`]: the standard
//! test output and arguments (a name filter, `--exact`, `--skip`, `--list`), one test at a
//! time because they share `vcan0`.
#![forbid(unsafe_code)]
use std::process::ExitCode;

pub use libtest_mimic::{Failed, Trial};

/// Runs `trials` with the command line's libtest arguments, one at a time. Each flag in
/// `own_flags` is this binary's, not libtest's: it is taken out of the command line with
/// the value that follows it, and returned as (flag, value) pairs in order.
pub fn run(own_flags: &[&str], trials: impl FnOnce(&[(String, String)]) -> Vec<Trial>) -> ExitCode {
    let (own, libtest) = split_args(std::env::args(), own_flags);
    let mut args = libtest_mimic::Arguments::from_iter(libtest);
    // The tests share vcan0 and the hand's and controller's processes.
    args.test_threads = Some(1);
    // The VM's serial console looks like a terminal; the runner reads plain text.
    args.color.get_or_insert(libtest_mimic::ColorSetting::Never);
    libtest_mimic::run(&args, trials(&own)).exit_code()
}

/// Splits a command line (program name first) into this binary's flags with their values,
/// and what is left for libtest (program name kept).
pub fn split_args(
    args: impl IntoIterator<Item = String>,
    own_flags: &[&str],
) -> (Vec<(String, String)>, Vec<String>) {
    let mut own = Vec::new();
    let mut rest = Vec::new();
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        if own_flags.contains(&arg.as_str()) {
            let value = it.next().unwrap_or_default();
            own.push((arg, value));
        } else {
            rest.push(arg);
        }
    }
    (own, rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn own_flags_and_their_values_are_taken_out_of_the_command_line() {
        let (own, rest) = split_args(
            strings(&["sil", "--model", "m.myogrip", "pickup", "--exact"]),
            &["--model"],
        );
        assert_eq!(own, vec![("--model".to_owned(), "m.myogrip".to_owned())]);
        assert_eq!(rest, strings(&["sil", "pickup", "--exact"]));
    }

    #[test]
    fn an_own_flag_without_a_value_keeps_an_empty_one() {
        let (own, rest) = split_args(strings(&["sil", "--model"]), &["--model"]);
        assert_eq!(own, vec![("--model".to_owned(), String::new())]);
        assert_eq!(rest, strings(&["sil"]));
    }
}
