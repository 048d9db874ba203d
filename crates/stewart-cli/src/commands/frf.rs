//! `stewart frf`: X1, X2, X3 per Fa and the base-reaction transmissibility over frequency.

use clap::Args;
use stewart_model::frf::{FrequencyGrid, FrequencyResponse};

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart frf`.
#[derive(Debug, Args)]
pub struct FrfArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Lowest frequency [Hz].
    #[arg(
        long = "f-min-hz",
        alias = "f-min",
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    f_min_hz: f64,
    /// Highest frequency [Hz].
    #[arg(
        long = "f-max-hz",
        alias = "f-max",
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    f_max_hz: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, value_name = "N")]
    points: usize,
    /// Add this many points around each resonance (resolves the lightly damped modes).
    #[arg(long, value_name = "N", default_value_t = 0)]
    refine: usize,
    /// Print JSON (default: CSV).
    #[arg(long)]
    json: bool,
}

/// Computes the response on the grid and prints it.
pub fn run(a: &FrfArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    let grid = if a.refine > 0 {
        FrequencyGrid::Refined {
            f_min_hz: a.f_min_hz,
            f_max_hz: a.f_max_hz,
            points: a.points,
            per_mode: a.refine,
        }
    } else {
        FrequencyGrid::Log {
            f_min_hz: a.f_min_hz,
            f_max_hz: a.f_max_hz,
            points: a.points,
        }
    };
    let r = FrequencyResponse::on_grid(&scenario.parameters, &grid)?;
    if a.json {
        output::print_json(&output::frf_json(&r))
    } else {
        output::frf_csv(&r)
    }
}
