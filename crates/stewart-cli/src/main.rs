//! The `stewart` command-line tool: the engine's analyses for scripts and acceptance checks. This
//! file parses and dispatches; each subcommand is in `commands/`, everything printed in `output.rs`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod args;
mod commands;
mod error;
mod output;

use commands::{
    calibrate, chirp, derive, dock, estimate, fit, frf, link, modal, motor, simulate, sweep, timing,
};
use error::CliError;

#[derive(Debug, Parser)]
#[command(
    name = "stewart",
    version,
    about = "Vertical dynamics of the Stewart platform used for spacecraft docking tests (three-mass model)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The paper's derivation of k1..k4 and m1..m3, line by line, checked against the printed numbers.
    Derive(derive::DeriveArgs),
    /// Natural frequencies, mode shapes, damping ratios, static deflection, sensitivities.
    Modal(modal::ModalArgs),
    /// Time response to an input force, exact at the samples.
    Simulate(simulate::SimulateArgs),
    /// Frequency response X1, X2, X3 per Fa and the base-reaction transmissibility.
    Frf(frf::FrfArgs),
    /// Sweep one parameter: natural frequencies, damping ratios, static deflection, peak receptance.
    Sweep(sweep::SweepArgs),
    /// The motor transfer function of Table III: poles, zeros, right-half-plane zeros.
    Motor(motor::MotorArgs),
    /// The motor's chirp test (Table III model): writes `t,input,output` CSV (torque [N m], encoder).
    Chirp(chirp::ChirpArgs),
    /// H1 frequency response estimate (Welch) from `t,input,output` records: writes
    /// `frequency_hz,re,im,coherence` CSV.
    Estimate(estimate::EstimateArgs),
    /// Vector fitting of a rational model to frequency response data (`frequency_hz,re,im` or
    /// `frequency_hz,magnitude,phase_deg`) or to records (`t,input,output`, estimated first).
    Fit(fit::FitArgs),
    /// A docking emulated by a facility (ideal, delay, platform) against the ideal docking: restitution,
    /// peak force, duration, energy, the loop's stability free, in contact and latched; or a map
    /// over two settings.
    #[command(after_help = stewart_model::docking::docking_settings_help())]
    Dock(dock::DockArgs),
    /// Calibrate the model to a measured test: any free parameters by least squares (estimates,
    /// standard errors, correlations, identifiability) or c1 by a quick damping method; or
    /// `--synthesize` a test data set from chosen true values with noise.
    Calibrate(Box<calibrate::CalibrateArgs>),
    /// A URL fragment that opens the browser app on this scenario.
    Link(link::LinkArgs),
    /// Time the simulator in-process (used by the benchmark comparison script).
    #[command(hide = true)]
    Timing(timing::TimingArgs),
}

fn run(command: &Command) -> Result<(), CliError> {
    match command {
        Command::Derive(a) => derive::run(a),
        Command::Modal(a) => modal::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Frf(a) => frf::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Motor(a) => motor::run(a),
        Command::Chirp(a) => chirp::run(a),
        Command::Estimate(a) => estimate::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Dock(a) => dock::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Link(a) => link::run(a),
        Command::Timing(a) => timing::run(a),
    }
}

/// A closed standard output (`stewart ... | head`) ends the tool quietly, as Unix tools do:
/// `println!` panics on it, and that panic alone is not reported.
fn quiet_on_closed_output() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if error::is_broken_pipe_panic(message) {
            std::process::exit(i32::from(error::BROKEN_PIPE_STATUS));
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_closed_output();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            let text = e.to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!("{}", line.trim());
            return ExitCode::from(2);
        }
    };
    match run(&cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::BrokenPipe) => ExitCode::from(error::BROKEN_PIPE_STATUS),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
