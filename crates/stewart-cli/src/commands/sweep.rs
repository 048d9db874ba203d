//! `stewart sweep`: one parameter swept; natural frequencies, damping, static and peak response.

use clap::Args;
use stewart_model::ParamName;
use stewart_model::names::Named;
use stewart_model::sweep::{Spacing, Sweep};

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// m1 m2 m3 k1 k2 k3 k4 c1
    name: String,
    /// First value [SI].
    #[arg(long, allow_negative_numbers = true)]
    from: f64,
    /// Last value [SI].
    #[arg(long, allow_negative_numbers = true)]
    to: f64,
    /// Number of values.
    #[arg(long)]
    points: usize,
    /// Logarithmic spacing.
    #[arg(long)]
    log: bool,
    #[command(flatten)]
    model: ModelArgs,
    /// Print JSON (default: CSV).
    #[arg(long)]
    json: bool,
}

/// Runs the sweep and prints it.
pub fn run(a: &SweepArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    let name = ParamName::parse(&a.name)?;
    let spacing = if a.log {
        Spacing::Logarithmic
    } else {
        Spacing::Linear
    };
    let s = Sweep::new(&scenario.parameters, name, a.from, a.to, a.points, spacing)?;
    if a.json {
        output::print_json(&s)
    } else {
        output::sweep_csv(name, &s);
        Ok(())
    }
}
