//! `mmt-host`: the slave-side controller and link manager on real ports.

use std::process::ExitCode;

use clap::Parser;
use host::cli::Cli;

fn main() -> ExitCode {
    match host::cli::run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("mmt-host: error: {msg}");
            ExitCode::FAILURE
        }
    }
}
