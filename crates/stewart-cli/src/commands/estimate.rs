//! `stewart estimate`: the H1 frequency response estimate (Welch) of `t,input,output` records.

use std::path::PathBuf;

use clap::Args;
use stewart_model::sysid::chirp::Records;
use stewart_model::sysid::welch::estimate_h1;

use crate::args::{WelchArgs, read_file};
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Records CSV (`t,input,output`).
    #[arg(long, value_name = "FILE.csv")]
    input: PathBuf,
    #[command(flatten)]
    welch: WelchArgs,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "PATH")]
    output: Option<PathBuf>,
}

/// Estimates and writes `frequency_hz,re,im,coherence`.
pub fn run(a: &EstimateArgs) -> Result<(), CliError> {
    let records = Records::from_csv(&read_file(&a.input)?).map_err(CliError::in_file(&a.input))?;
    let est = estimate_h1(&records, &a.welch.settings())?;
    output::write_text(&output::estimate_csv(&est), a.output.as_deref())
}
