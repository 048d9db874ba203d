//! `stewart derive`: the paper's derivation of k1..k4 and m1..m3, checked against the printed numbers.

use clap::Args;
use stewart_model::derivation::{Derivation, Projection};

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart derive`.
#[derive(Debug, Args)]
pub struct DeriveArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Use the standard inclined-strut projection instead of the paper's.
    #[arg(long)]
    inclined_strut: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the derivation and prints it.
pub fn run(a: &DeriveArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    let mut inputs = scenario.derivation;
    if a.inclined_strut {
        inputs.projection = Projection::InclinedStrut;
    }
    let d = Derivation::new(&inputs, scenario.parameters.c1_n_s_per_m)?;
    if a.json {
        output::print_json(&d)
    } else {
        output::derivation_table(&d);
        Ok(())
    }
}
