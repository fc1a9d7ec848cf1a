//! The `modalspace` command as a library, so the Python package runs the very
//! same CLI (`modalspace._native.cli_main`).
//!
//! Exit codes: 0 success, 2 bad input (arguments, files), 1 a failure of the
//! computation.

mod report;

use clap::{Parser, Subcommand};
use std::ffi::OsString;

/// Active vibration control of flexible structures in modal space.
#[derive(Parser, Debug)]
#[command(name = "modalspace", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build the default case (thesis 5.2.2.1: the simply supported aluminium
    /// beam, 6 modes, 1 % damping) and print its modes and state space.
    ///
    /// Example: modalspace run
    Run,
}

/// Runs the CLI on `args` (the first item is the program name) and returns the
/// process exit code.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command.unwrap_or(Command::Run) {
        Command::Run => report::run_default(),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("modalspace: error: {e}");
            e.exit_code()
        }
    }
}
