//! `stewart motor`: the Table III motor's poles, zeros and right-half-plane zeros.

use clap::Args;
use stewart_model::motor::{MotorReport, TransferFunction};

use crate::error::CliError;
use crate::output;

/// Arguments of `stewart motor`.
#[derive(Debug, Args)]
pub struct MotorArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Prints the motor's report.
pub fn run(a: &MotorArgs) -> Result<(), CliError> {
    let report = MotorReport::new(&TransferFunction::table_iii())?;
    if a.json {
        output::print_json(&report)
    } else {
        output::motor_text(&report);
        Ok(())
    }
}
