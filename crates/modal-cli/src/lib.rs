//! The `modalspace` command as a library, so the Python package runs the very
//! same CLI (`modalspace._native.cli_main`).
//!
//! Exit codes: 0 success, 2 bad input (arguments, files), 1 a failure of the
//! computation.

mod case;
mod check;
mod designs;
mod error;
mod examples;
mod performance;
mod report;

use case::Case;
use clap::{Args, Parser, Subcommand};
pub use error::CliError;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// Active vibration control of flexible structures in modal space.
#[derive(Parser, Debug)]
#[command(name = "modalspace", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// A case: a TOML file or a built-in example.
#[derive(Args, Debug, Default)]
struct CaseArg {
    /// Case file (TOML); see `modalspace examples` for complete ones.
    case: Option<PathBuf>,
    /// A built-in example instead of a file.
    #[arg(long, conflicts_with = "case")]
    example: Option<String>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build the case, design its controllers and print the modes, the state
    /// space and every closed loop's verdict.
    ///
    /// Examples:
    ///   modalspace run                      (the default example, ssb-mode1)
    ///   modalspace run --example ssb-modes12
    ///   modalspace run my_case.toml
    Run(CaseArg),
    /// List the built-in example cases.
    ///
    /// Example: modalspace examples
    Examples {
        /// Print the case file of this example.
        #[arg(long)]
        show: Option<String>,
    },
    /// Per-mode controllability and observability from each actuator and
    /// sensor, and the spillover stability of every designed loop.
    ///
    /// Examples:
    ///   modalspace check --example ssb-mode1
    ///   modalspace check my_case.toml
    Check(CaseArg),
}

fn load(arg: &CaseArg) -> Result<(Case, PathBuf), CliError> {
    match (&arg.case, &arg.example) {
        (Some(path), _) => Ok((Case::read(path)?, path.parent().unwrap_or(Path::new(".")).to_path_buf())),
        (None, name) => {
            let name = name.as_deref().unwrap_or(examples::DEFAULT);
            let text = examples::lookup(name).ok_or_else(|| {
                let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.0).collect();
                CliError::Input(format!(
                    "unknown example {name:?}: the examples are {}",
                    names.join(", ")
                ))
            })?;
            Ok((Case::parse(text, &format!("example {name}"))?, PathBuf::from(".")))
        }
    }
}

fn execute(command: Command) -> Result<(), CliError> {
    match command {
        Command::Run(arg) => {
            let (case, base) = load(&arg)?;
            report::run(&case, &base)
        }
        Command::Examples { show } => {
            match show {
                Some(name) => {
                    let text =
                        examples::lookup(&name).ok_or_else(|| CliError::Input(format!("unknown example {name:?}")))?;
                    print!("{text}");
                }
                None => {
                    for (name, line, _) in examples::EXAMPLES {
                        println!("{name:<14} {line}");
                    }
                }
            }
            Ok(())
        }
        Command::Check(arg) => {
            let (case, base) = load(&arg)?;
            let built = case.build(&base)?;
            let (text, warnings) = check::check_report(&case, &built.plant)?;
            print!("{text}");
            for w in &warnings {
                println!("warning: {w}");
            }
            Ok(())
        }
    }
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
    match execute(cli.command.unwrap_or(Command::Run(CaseArg::default()))) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("modalspace: error: {e}");
            e.exit_code()
        }
    }
}
