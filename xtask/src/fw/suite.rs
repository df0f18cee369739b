//! The one reader of the on-target tests' results: a defmt-test suite's log (decoded by
//! `defmt-print`) and QEMU's exit code.
//!
//! defmt-test prints ``(i/N) running `name`...`` before each test and `all tests passed!`
//! after the last one, then exits 0 through semihosting. A failed assertion panics; the
//! board's panic handler (or its HardFault handler, for a crash) has logged an `ERROR` line
//! and exits non-zero, so the suite stops in the test that failed. A test passed when the
//! next one started or `all tests passed!` followed it. Any other ending — a panic, a
//! crash, the timeout, an exit without `all tests passed!` — fails the test that was
//! running, and every test after it, which never ran.
use std::fmt;

/// What one suite (one test ELF, one QEMU run) did.
#[derive(Debug, PartialEq, Eq)]
pub struct Suite {
    /// Tests in the suite: defmt-test's `N`, or the ELF's count when none started.
    pub total: usize,
    pub passed: usize,
    /// Why the suite did not pass, if it did not.
    pub failure: Option<Failure>,
}

impl Suite {
    /// Tests that failed or never ran (at least one when the suite failed at all: a
    /// crash after `all tests passed!` or before the first test is still a failure).
    pub fn failed(&self) -> usize {
        let missing = self.total.saturating_sub(self.passed);
        missing.max(usize::from(self.failure.is_some()))
    }
}

#[derive(Debug, PartialEq, Eq)]
pub struct Failure {
    /// The test that was running; `None` before the first test (`#[init]`, boot) or after
    /// the last one.
    pub test: Option<String>,
    /// The panic or fault message (its `ERROR` line and the lines after it), then how the
    /// run ended.
    pub message: String,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.test {
            Some(test) => write!(f, "`{test}` failed: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

/// Reads a suite's log; `code` is QEMU's exit code (None: killed by the timeout),
/// `count_in_elf` the suite's test count from its ELF (used when no test started).
pub fn parse(log: &str, code: Option<i32>, count_in_elf: Option<usize>) -> Suite {
    let mut total = count_in_elf;
    let mut passed = 0;
    let mut running: Option<String> = None;
    let mut all_passed = false;
    // The error output since the last test started: the first ERROR line and the rest.
    let mut error: Vec<&str> = Vec::new();
    for line in log.lines() {
        let trimmed = line.trim();
        if let Some((count, name)) = started_test(trimmed) {
            passed += usize::from(running.is_some());
            running = Some(name.to_owned());
            total = Some(count);
            error.clear();
        } else if trimmed == "all tests passed!" {
            passed += usize::from(running.take().is_some());
            all_passed = true;
            error.clear();
        } else if !error.is_empty() || trimmed.starts_with("ERROR") {
            error.push(line.trim_end());
        }
    }
    let total = total
        .unwrap_or(0)
        .max(passed + usize::from(running.is_some()));
    if all_passed && code == Some(0) && passed == total {
        return Suite {
            total,
            passed,
            failure: None,
        };
    }
    let ending = match code {
        None => "it did not finish within the timeout".to_owned(),
        Some(0) if all_passed => format!("{passed} of {total} tests ran"),
        Some(0) => "it exited with 0 before the suite ended".to_owned(),
        Some(0x7E) => "panic (exit 126)".to_owned(),
        Some(0x7F) => "HardFault (exit 127)".to_owned(),
        Some(c) => format!("exit {c}"),
    };
    let mut message = error.join("\n");
    if message.is_empty() {
        message = ending;
    } else {
        message = format!("{message}\n({ending})");
    }
    let message = match (&running, all_passed) {
        (None, false) => format!("before the first test: {message}"),
        (None, true) => format!("after `all tests passed!`: {message}"),
        (Some(_), _) => message,
    };
    Suite {
        total,
        passed,
        failure: Some(Failure {
            test: running,
            message,
        }),
    }
}

/// ``(i/N) running `name`...`` → (N, name).
fn started_test(line: &str) -> Option<(usize, &str)> {
    let rest = line.strip_prefix('(')?;
    let (numbers, rest) = rest.split_once(") running `")?;
    let (_, count) = numbers.split_once('/')?;
    let name = rest.strip_suffix("`...")?;
    Some((count.parse().ok()?, name))
}

#[cfg(test)]
mod tests {
    //! On logs that `cargo xtask fw test` decoded from real runs of `tests/model.rs` and
    //! `tests/image.rs` (the failing ones with an assertion broken, `udf` and an endless
    //! loop put into `trailing_byte_is_refused`, the fourth test).
    use super::*;

    const PASSED: &str = include_str!("testdata/model-passed.log");
    const IMAGE: &str = include_str!("testdata/image-passed.log");
    const ASSERTION: &str = include_str!("testdata/model-assertion-failed.log");
    const HARD_FAULT: &str = include_str!("testdata/model-hardfault.log");
    const TIMEOUT: &str = include_str!("testdata/model-timeout.log");

    #[test]
    fn a_passing_suite_counts_every_test() {
        let suite = parse(PASSED, Some(0), Some(10));
        assert_eq!((suite.total, suite.passed, suite.failed()), (10, 10, 0));
        assert_eq!(suite.failure, None);
    }

    #[test]
    fn logs_before_and_between_tests_do_not_count() {
        let suite = parse(IMAGE, Some(0), None);
        assert_eq!((suite.total, suite.passed, suite.failure), (7, 7, None));
    }

    #[test]
    fn a_failed_assertion_names_the_test_and_its_message() {
        let suite = parse(ASSERTION, Some(0x7E), Some(10));
        assert_eq!((suite.passed, suite.failed()), (3, 7));
        let failure = suite.failure.unwrap();
        assert_eq!(failure.test.as_deref(), Some("trailing_byte_is_refused"));
        assert!(
            failure
                .message
                .starts_with("ERROR panicked at 'assertion failed: `(left == right)`'"),
            "{}",
            failure.message
        );
        assert!(
            failure.message.contains("have: 3475"),
            "{}",
            failure.message
        );
        assert!(failure.message.ends_with("(panic (exit 126))"));
    }

    #[test]
    fn a_crash_mid_suite_fails_the_running_test_and_the_rest() {
        let suite = parse(HARD_FAULT, Some(0x7F), Some(10));
        assert_eq!((suite.passed, suite.failed()), (3, 7));
        let failure = suite.failure.unwrap();
        assert_eq!(failure.test.as_deref(), Some("trailing_byte_is_refused"));
        assert!(failure.message.starts_with("ERROR HardFault at pc"));
    }

    #[test]
    fn a_timeout_fails_the_test_that_never_finished() {
        let suite = parse(TIMEOUT, None, Some(10));
        assert_eq!((suite.passed, suite.failed()), (3, 7));
        let failure = suite.failure.unwrap();
        assert_eq!(failure.test.as_deref(), Some("trailing_byte_is_refused"));
        assert_eq!(failure.message, "it did not finish within the timeout");
    }

    #[test]
    fn a_timeout_after_the_last_line_still_fails() {
        let suite = parse(PASSED, None, Some(10));
        assert_eq!((suite.passed, suite.failed()), (10, 1));
        assert!(suite.failure.unwrap().message.contains("timeout"));
    }

    #[test]
    fn a_run_that_never_started_a_test_fails_the_whole_suite() {
        let suite = parse("ERROR HardFault at pc 0x0 (lr 0x0)\n", Some(0x7F), Some(7));
        assert_eq!((suite.passed, suite.failed()), (0, 7));
        let failure = suite.failure.unwrap();
        assert_eq!(failure.test, None);
        assert!(
            failure
                .message
                .starts_with("before the first test: ERROR HardFault")
        );
        // Without the ELF's count it still counts as one failure.
        assert_eq!(parse("", Some(0), None).failed(), 1);
    }

    #[test]
    fn an_exit_code_contradicting_the_log_is_a_failure() {
        // All tests passed, then a crash (a teardown, say).
        let suite = parse(PASSED, Some(0x7F), Some(10));
        assert_eq!((suite.passed, suite.failed()), (10, 1));
        assert!(
            suite
                .failure
                .unwrap()
                .message
                .starts_with("after `all tests passed!`")
        );
        // An exit 0 in the middle of the suite.
        let suite = parse(TIMEOUT, Some(0), Some(10));
        assert_eq!(suite.failed(), 7);
        assert!(
            suite
                .failure
                .unwrap()
                .message
                .contains("before the suite ended")
        );
    }

    #[test]
    fn the_progress_line_is_parsed() {
        assert_eq!(
            started_test("(3/10) running `every_bit_flip_is_refused`..."),
            Some((10, "every_bit_flip_is_refused"))
        );
        assert_eq!(started_test("INFO (1/2) running"), None);
    }
}
