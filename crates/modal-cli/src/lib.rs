//! The `modalspace` command as a library, so the Python package runs the very
//! same CLI (`modalspace._native.cli_main`).
//!
//! Exit codes: 0 success, 2 bad input (arguments, files), 1 a failure of the
//! computation. The commands and the case-file schema are documented in
//! `docs/cli.md`.

mod case;
mod check;
mod designs;
mod error;
mod examples;
mod export;
mod margins;
mod modes;
mod outdir;
mod performance;
mod place;
mod plots;
mod report;
mod robust;
mod run;
mod runs;
mod ui;
mod validate;

use case::Case;
use clap::{Args, Parser, Subcommand};
pub use error::CliError;
use report::Work;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use ui::Ui;

/// Active vibration control of flexible structures in modal space.
#[derive(Parser, Debug)]
#[command(name = "modalspace", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Refuse a model file the reader finds incomplete (fewer modes, nodes
    /// or values than the file's own structure implies; a truncated file)
    /// instead of reading what is there with a warning.
    #[arg(long, global = true)]
    strict: bool,
}

/// A case: a TOML file or a built-in example.
#[derive(Args, Debug, Default)]
struct CaseArg {
    /// Case file (TOML); see `modalspace examples` for complete ones.
    case: Option<PathBuf>,
    /// A built-in example instead of a file (default: ssb-mode1).
    #[arg(long, conflicts_with = "case")]
    example: Option<String>,
}

/// Output conventions shared by the commands.
#[derive(Args, Debug, Default)]
struct OutputArgs {
    /// Write summary.json, time series (CSV, NPZ), FRFs (CSV) and plots
    /// (SVG, PNG) to this folder (written aside and renamed at the end).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the machine-readable summary (JSON) on stdout, nothing else.
    #[arg(long, conflicts_with = "quiet")]
    json: bool,
    /// Print nothing on stdout (errors still go to stderr).
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build the case, design every controller, simulate each against the
    /// open loop, compute the FRFs and metrics, print the summary table and
    /// optionally write an output folder.
    #[command(after_help = "Examples:\n  \
        modalspace run                                (the default example, ssb-mode1)\n  \
        modalspace run --example ssb-modes12 --out results\n  \
        modalspace run my_case.toml --json > summary.json\n  \
        modalspace run --example bracket-mode1 --quiet --out bracket")]
    Run {
        #[command(flatten)]
        case: CaseArg,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Time simulations only (open loop and each controller, every run of
    /// the case); no FRFs.
    #[command(after_help = "Examples:\n  \
        modalspace simulate --example ssb-mode1 --out sim\n  \
        modalspace simulate my_case.toml --json")]
    Simulate {
        #[command(flatten)]
        case: CaseArg,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Exact frequency responses only (open loop and each stable closed
    /// loop, first disturbance to every sensor); no time simulation.
    #[command(after_help = "Examples:\n  \
        modalspace frf --example ssb-modes12 --out frf\n  \
        modalspace frf my_case.toml --json")]
    Frf {
        #[command(flatten)]
        case: CaseArg,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Frequencies, damping, DOF layout and the mass-normalisation check of
    /// a model: a file (UFF, Nastran .pch/.f06, CalculiX .frd, NPZ, JSON,
    /// CSV), a built-in model (beam, fe-beam, bracket) or an example's model.
    #[command(after_help = "Examples:\n  \
        modalspace modes bracket\n  \
        modalspace modes fe-beam --out beam-modes     (with a mode-shape plot)\n  \
        modalspace modes ssb-modes12\n  \
        modalspace modes tests/fixtures/pyuff_6dof.uff --json")]
    Modes {
        /// A model file, `beam`, `fe-beam`, `bracket`, or an example name.
        model: String,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Where the case's actuators and sensors should go: ranks every (node,
    /// DOF) by how well it reaches the controlled modes, penalised by what it
    /// adds to the other modes (spillover), and chooses k of each greedily
    /// and by a convex relaxation whose bound says how far the choice can be
    /// from the optimum.
    #[command(after_help = "Examples:\n  \
        modalspace place --example ssb-modes12\n  \
        modalspace place --example bracket-modes12 --actuators 2 --sensors 2 --json\n  \
        modalspace place my_case.toml --targets 2 --dofs y --out placement   (with a score-vs-x plot for beams)")]
    Place {
        #[command(flatten)]
        case: CaseArg,
        /// Target modes, e.g. `--targets 1,2` (default: the case's control.modes).
        #[arg(long, value_delimiter = ',')]
        targets: Option<Vec<u32>>,
        /// Number of actuators to choose (default: as many as the case has).
        #[arg(long)]
        actuators: Option<usize>,
        /// Number of sensors to choose (default: as many as the case has).
        #[arg(long)]
        sensors: Option<usize>,
        /// Candidate DOFs at every node, e.g. `--dofs y` (default: all of the model's).
        #[arg(long, value_delimiter = ',')]
        dofs: Option<Vec<String>>,
        /// Weight lambda of the spillover penalty (dimensionless, >= 0).
        #[arg(long, default_value_t = 0.25)]
        spillover_weight: f64,
        /// Set measure: geomean (log-det like) or worst (worst target mode).
        #[arg(long, default_value = "geomean")]
        criterion: modal_core::design::placement::Criterion,
        /// How many of the best single locations to list.
        #[arg(long, default_value_t = 8)]
        top: usize,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// List the built-in example cases.
    #[command(
        after_help = "Examples:\n  modalspace examples\n  modalspace examples --show bracket-mode1 > my_case.toml"
    )]
    Examples {
        /// Print the case file of this example.
        #[arg(long)]
        show: Option<String>,
    },
    /// Robustness of every designed loop to model error: frequency-shift,
    /// delay, gain and disk margins, a Monte-Carlo over the case's
    /// `[robustness]` section (probability of instability, reductions) and
    /// the worst case in the uncertainty box.
    #[command(after_help = "Examples:\n  \
        modalspace robust                                  (the default example)\n  \
        modalspace robust --example ssb-modes12 --samples 10000 --out robust\n  \
        modalspace robust my_case.toml --json")]
    Robust {
        #[command(flatten)]
        case: CaseArg,
        /// Monte-Carlo samples (default: `[robustness] samples`, else 1000).
        #[arg(long)]
        samples: Option<usize>,
        /// Seed (default: `[robustness] seed`, else 0).
        #[arg(long)]
        seed: Option<u64>,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Per-mode controllability and observability from each actuator and
    /// sensor, and the spillover stability of every designed loop.
    #[command(after_help = "Examples:\n  modalspace check --example ssb-mode1\n  modalspace check my_case.toml")]
    Check(CaseArg),
    /// Export a designed controller (discrete observer controller, zero-order
    /// hold at the sample time) as Rust source or a C header.
    #[command(after_help = "Examples:\n  \
        modalspace export-controller --example ssb-mode1 --lang rust > controller.rs\n  \
        modalspace export-controller my_case.toml --lang c --controller 1 --sample-time-s 2e-4 > ctrl.h\n  \
        modalspace export-controller --example ssb-mode1 --lang c --form current > ctrl.h")]
    ExportController {
        #[command(flatten)]
        case: CaseArg,
        /// "rust" or "c".
        #[arg(long, value_parser = ["rust", "c"])]
        lang: String,
        /// Which controller of the case (0-based, in design order).
        #[arg(long, default_value_t = 0)]
        controller: usize,
        /// Controller sample time (s).
        #[arg(long, default_value_t = 1e-4)]
        sample_time_s: f64,
        /// C scalar type: double or float.
        #[arg(long, default_value = "double", value_parser = ["double", "float"])]
        c_scalar: String,
        /// The runtime form: dense (predictor, dense Ad), modal (predictor,
        /// Ad as 2x2 blocks per mode) or current (current estimator).
        #[arg(long, default_value = "dense", value_parser = ["dense", "modal", "current"])]
        form: String,
    },
}

fn load(arg: &CaseArg, strict: bool) -> Result<(Case, PathBuf), CliError> {
    let (mut case, base) = match (&arg.case, &arg.example) {
        (Some(path), _) => (Case::read(path)?, path.parent().unwrap_or(Path::new(".")).to_path_buf()),
        (None, name) => {
            let name = name.as_deref().unwrap_or(examples::DEFAULT);
            let text = examples::lookup(name).ok_or_else(|| {
                let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.0).collect();
                CliError::Input(format!(
                    "unknown example {name:?}: the examples are {}",
                    names.join(", ")
                ))
            })?;
            (Case::parse(text, &format!("example {name}"))?, PathBuf::from("."))
        }
    };
    case.strict = strict;
    Ok((case, base))
}

fn run_case(arg: &CaseArg, output: &OutputArgs, work: Work, strict: bool) -> Result<(), CliError> {
    let (case, base) = load(arg, strict)?;
    let ui = Ui::new(output.json, output.quiet);
    run::run(&case, &base, &ui, output.out.as_deref(), work)
}

fn execute(command: Command, strict: bool) -> Result<(), CliError> {
    match command {
        Command::Run { case, output } => run_case(
            &case,
            &output,
            Work {
                simulate: true,
                frf: true,
            },
            strict,
        ),
        Command::Simulate { case, output } => run_case(
            &case,
            &output,
            Work {
                simulate: true,
                frf: false,
            },
            strict,
        ),
        Command::Frf { case, output } => run_case(
            &case,
            &output,
            Work {
                simulate: false,
                frf: true,
            },
            strict,
        ),
        Command::Modes { model, output } => {
            let ui = Ui::new(output.json, output.quiet);
            modes::run(&model, strict, &ui, output.out.as_deref())
        }
        Command::Place {
            case,
            targets,
            actuators,
            sensors,
            dofs,
            spillover_weight,
            criterion,
            top,
            output,
        } => {
            let origin = case
                .case
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| format!("example {}", case.example.as_deref().unwrap_or(examples::DEFAULT)));
            let (c, base) = load(&case, strict)?;
            let ui = Ui::new(output.json, output.quiet);
            let req = place::PlaceRequest {
                targets,
                actuators,
                sensors,
                dofs,
                spillover_weight,
                criterion,
                top,
            };
            place::run(&c, &base, &origin, &req, &ui, output.out.as_deref())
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
                        println!("{name:<16} {line}");
                    }
                }
            }
            Ok(())
        }
        Command::Robust {
            case,
            samples,
            seed,
            output,
        } => {
            let (c, base) = load(&case, strict)?;
            let ui = Ui::new(output.json, output.quiet);
            robust::run(&c, &base, &ui, output.out.as_deref(), samples, seed)
        }
        Command::Check(arg) => {
            let (case, base) = load(&arg, strict)?;
            let built = case.build(&base)?;
            let (text, warnings, _) = check::check_report(&case, &built.plant)?;
            print!("{text}");
            for w in &warnings {
                println!("warning: {w}");
            }
            Ok(())
        }
        Command::ExportController {
            case,
            lang,
            controller,
            sample_time_s,
            c_scalar,
            form,
        } => {
            let (case, base) = load(&case, strict)?;
            let built = case.build(&base)?;
            print!(
                "{}",
                export::export(&case, &built, controller, sample_time_s, &lang, &c_scalar, &form)?
            );
            Ok(())
        }
    }
}

/// Exit code of a run stopped by SIGINT or SIGTERM (128 + SIGINT).
pub const INTERRUPTED: i32 = 130;

/// Makes SIGINT and SIGTERM (Ctrl-C, `kill`) end the process at once with
/// exit code [`INTERRUPTED`], after removing the hidden staging folder of
/// `--out` being written. For the binary only: a host process (Python)
/// keeps its own handlers.
pub fn handle_interrupts() {
    let installed = ctrlc::set_handler(|| {
        let _held = outdir::remove_staging();
        eprintln!("modalspace: interrupted");
        std::process::exit(INTERRUPTED);
    });
    if let Err(e) = installed {
        eprintln!("modalspace: warning: no interrupt handler ({e}); an interrupt may leave a hidden staging folder");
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
    let command = cli.command.unwrap_or(Command::Run {
        case: CaseArg::default(),
        output: OutputArgs::default(),
    });
    match execute(command, cli.strict) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("modalspace: error: {e}");
            e.exit_code()
        }
    }
}
