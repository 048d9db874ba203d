//! `stewart chirp`: the motor's chirp test on the Table III model, written as `t,input,output` CSV.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use stewart_model::input::ChirpSweep;
use stewart_model::motor::TransferFunction;
use stewart_model::sysid::chirp::ChirpTest;

use crate::error::CliError;
use crate::output;

/// `--sweep`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SweepArg {
    /// Frequency rises linearly.
    Linear,
    /// Frequency rises exponentially.
    Log,
}

/// The chirp test's settings.
#[derive(Debug, Args, Clone)]
pub struct ChirpTestArgs {
    /// linear or log frequency rise.
    #[arg(long, value_enum, default_value = "log")]
    sweep: SweepArg,
    /// Torque amplitude [N m].
    #[arg(
        long = "amplitude-n-m",
        alias = "amplitude-nm",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    amplitude_n_m: f64,
    /// Start frequency [Hz].
    #[arg(long = "f0-hz", default_value_t = 0.05, allow_negative_numbers = true)]
    f0_hz: f64,
    /// End frequency [Hz].
    #[arg(long = "f1-hz", default_value_t = 200.0, allow_negative_numbers = true)]
    f1_hz: f64,
    /// Duration [s].
    #[arg(
        long = "duration-s",
        default_value_t = 120.0,
        allow_negative_numbers = true
    )]
    duration_s: f64,
    /// Sample rate [Hz].
    #[arg(
        long = "sample-rate-hz",
        default_value_t = 2000.0,
        allow_negative_numbers = true
    )]
    sample_rate_hz: f64,
    /// Standard deviation of Gaussian noise on the encoder output (output units).
    #[arg(
        long = "noise-std",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    noise_std: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl ChirpTestArgs {
    /// The engine's test.
    pub fn test(&self) -> ChirpTest {
        ChirpTest {
            sweep: match self.sweep {
                SweepArg::Linear => ChirpSweep::Linear,
                SweepArg::Log => ChirpSweep::Logarithmic,
            },
            amplitude_n_m: self.amplitude_n_m,
            f0_hz: self.f0_hz,
            f1_hz: self.f1_hz,
            duration_s: self.duration_s,
            sample_rate_hz: self.sample_rate_hz,
            noise_std: self.noise_std,
            seed: self.seed,
        }
    }
}

/// Arguments of `stewart chirp`.
#[derive(Debug, Args)]
pub struct ChirpArgs {
    #[command(flatten)]
    chirp: ChirpTestArgs,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "PATH")]
    output: Option<PathBuf>,
}

/// Runs the test and writes its records.
pub fn run(a: &ChirpArgs) -> Result<(), CliError> {
    let records = a.chirp.test().run(&TransferFunction::table_iii())?;
    output::write_text(&records.to_csv(), a.output.as_deref())
}
