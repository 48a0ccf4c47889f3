//! `sionne`: wiring only.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = sionne_host::cli::Cli::parse();
    match sionne_host::cli::execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("sionne: {message}");
            ExitCode::FAILURE
        }
    }
}
