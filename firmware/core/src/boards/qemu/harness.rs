//! A minimal on-target test harness: runs a list of tests, prints one line per test and
//! a closing count over defmt, and exits with 0 (all passed) or 1.
//!
//! Lines (decoded on the host by `defmt-print`, counted by `cargo xtask fw test`):
//! `suite NAME: N tests`, then per test `test NAME ... ok` or `test NAME ... FAILED`,
//! then `suite NAME: P passed, F failed`. A test that crashes or hangs prints no line:
//! the runner counts every test without a line as failed.

/// Where a check failed (the details were logged with `defmt::error!` before returning).
#[derive(Clone, Copy, Debug, defmt::Format)]
pub struct Failure {
    pub file: &'static str,
    pub line: u32,
}

/// What a test returns: `Err` from the first failed check.
pub type Outcome = Result<(), Failure>;

/// One on-target test.
pub struct Test {
    pub name: &'static str,
    pub run: fn() -> Outcome,
}

/// Runs every test, prints the results and ends the QEMU run.
pub fn run(suite: &str, tests: &[Test]) -> ! {
    defmt::println!("suite {=str}: {=usize} tests", suite, tests.len());
    let mut failed = 0usize;
    for test in tests {
        match (test.run)() {
            Ok(()) => defmt::println!("test {=str} ... ok", test.name),
            Err(at) => {
                failed += 1;
                defmt::println!(
                    "test {=str} ... FAILED ({=str}:{=u32})",
                    test.name,
                    at.file,
                    at.line
                );
            }
        }
    }
    let passed = tests.len() - failed;
    defmt::println!(
        "suite {=str}: {=usize} passed, {=usize} failed",
        suite,
        passed,
        failed
    );
    super::exit(i32::from(failed > 0))
}

/// Prints checks that were evaluated elsewhere (a program that runs once, like the
/// firmware image) in the same format, and ends the QEMU run.
pub fn report(suite: &str, checks: &[(&str, bool)]) -> ! {
    defmt::println!("suite {=str}: {=usize} tests", suite, checks.len());
    let mut failed = 0usize;
    for &(name, ok) in checks {
        if ok {
            defmt::println!("test {=str} ... ok", name);
        } else {
            failed += 1;
            defmt::println!("test {=str} ... FAILED", name);
        }
    }
    let passed = checks.len() - failed;
    defmt::println!(
        "suite {=str}: {=usize} passed, {=usize} failed",
        suite,
        passed,
        failed
    );
    super::exit(i32::from(failed > 0))
}

/// Fails the test unless `cond` holds; an optional defmt message says more.
#[macro_export]
macro_rules! ensure {
    ($cond:expr $(,)?) => {
        if !$cond {
            defmt::error!("{=str}:{=u32}: check failed: {=str}", file!(), line!(), stringify!($cond));
            return Err($crate::boards::qemu::harness::Failure { file: file!(), line: line!() });
        }
    };
    ($cond:expr, $($msg:tt)+) => {
        if !$cond {
            defmt::error!("{=str}:{=u32}: check failed: {=str}", file!(), line!(), stringify!($cond));
            defmt::error!($($msg)+);
            return Err($crate::boards::qemu::harness::Failure { file: file!(), line: line!() });
        }
    };
}

/// Fails the test unless `left == right`, logging both values (they must be `defmt::Format`).
#[macro_export]
macro_rules! ensure_eq {
    ($left:expr, $right:expr $(,)?) => {
        match (&$left, &$right) {
            (left, right) => {
                if left != right {
                    defmt::error!(
                        "{=str}:{=u32}: {=str} != {=str}: {} vs {}",
                        file!(),
                        line!(),
                        stringify!($left),
                        stringify!($right),
                        left,
                        right
                    );
                    return Err($crate::boards::qemu::harness::Failure {
                        file: file!(),
                        line: line!(),
                    });
                }
            }
        }
    };
}

/// Unwraps an `Ok`/`Some`, or fails the test logging the error (`defmt::Format`).
#[macro_export]
macro_rules! ensure_ok {
    ($result:expr $(,)?) => {
        match $crate::boards::qemu::harness::IntoResult::into_result($result) {
            Ok(value) => value,
            Err(err) => {
                defmt::error!(
                    "{=str}:{=u32}: {=str} failed: {}",
                    file!(),
                    line!(),
                    stringify!($result),
                    err
                );
                return Err($crate::boards::qemu::harness::Failure {
                    file: file!(),
                    line: line!(),
                });
            }
        }
    };
}

/// `Result` and `Option` for [`ensure_ok!`].
pub trait IntoResult<T> {
    type Error: defmt::Format;
    fn into_result(self) -> Result<T, Self::Error>;
}

impl<T, E: defmt::Format> IntoResult<T> for Result<T, E> {
    type Error = E;
    fn into_result(self) -> Result<T, E> {
        self
    }
}

impl<T> IntoResult<T> for Option<T> {
    type Error = &'static str;
    fn into_result(self) -> Result<T, &'static str> {
        self.ok_or("None")
    }
}
