#![forbid(unsafe_code)]
fn main() -> std::process::ExitCode {
    myogrip::main()
}
