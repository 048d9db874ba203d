//! `stewart modal`: natural frequencies, mode shapes, damping ratios, static deflection, sensitivities.

use clap::Args;
use stewart_model::modal::ModalAnalysis;

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart modal`.
#[derive(Debug, Args)]
pub struct ModalArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the modal analysis and prints it.
pub fn run(a: &ModalArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    let m = ModalAnalysis::new(&scenario.parameters)?;
    if a.json {
        output::print_json(&output::modal_json(&m)?)
    } else {
        output::modal_table(&m);
        Ok(())
    }
}
