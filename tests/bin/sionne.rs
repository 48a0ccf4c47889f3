//! The `sionne` command line, built with the integration tests so that they can run it as
//! a subprocess (`CARGO_BIN_EXE_sionne-for-tests`): `sionne sweep` runs its cases as
//! subprocesses of the current executable. Wiring only, as `host/src/main.rs`.

fn main() -> std::process::ExitCode {
    sionne_host::cli::main()
}
