fn main() -> std::process::ExitCode {
    myogrip::main()
}
