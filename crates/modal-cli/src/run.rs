//! `modalspace run`: build a case, compute its outcome, write the output
//! folder and report (terminal table or JSON summary).

use crate::case::Case;
use crate::error::CliError;
use crate::report::{compute, print_run, Work};
use crate::ui::Ui;
use std::path::Path;

/// `modalspace run`.
pub fn run(case: &Case, base: &Path, ui: &Ui, out_dir: Option<&Path>, work: Work) -> Result<(), CliError> {
    let built = case.build(base)?;
    let outcome = compute(case, &built, work, ui)?;
    if let Some(dir) = out_dir {
        crate::outdir::write(dir, case, &built, &outcome)?;
    }
    if ui.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&outcome.summary).map_err(|e| CliError::Computation(e.to_string()))?
        );
    } else if !ui.quiet {
        print_run(case, &built, &outcome, ui);
        if let Some(dir) = out_dir {
            println!("wrote {}", dir.display());
        }
    }
    Ok(())
}
