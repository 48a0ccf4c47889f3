//! `sionne`: wiring only.

fn main() -> std::process::ExitCode {
    sionne_host::cli::main()
}
