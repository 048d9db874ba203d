//! `stewart dock`: one docking emulated by a facility against the ideal docking, or a map over two settings.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use stewart_model::docking::{Compensator, Facility, MapAxis, docking_map, simulate_docking};
use stewart_model::names::Named as _;

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart dock`.
#[derive(Debug, Args)]
pub struct DockArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The facility (default: the scenario's, `platform` if none).
    #[arg(long, value_enum)]
    facility: Option<FacilityArg>,
    #[arg(long, value_name = "NAME", help = compensation_help())]
    compensation: Option<String>,
    /// Print JSON (the run's figures, or the map with two --map).
    #[arg(long)]
    json: bool,
    /// Write the time series as CSV to this file (t, vehicle position and velocity, x1..x3,
    /// contact force, sensor force, Fa, the force on the vehicle, the ideal contact force).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// The CSV's output step [s].
    #[arg(long = "dt-s", value_name = "S", default_value_t = 1e-4)]
    dt_s: f64,
    /// A map axis `NAME=LO:HI:N[:log]`; give it twice, x then y. NAME: delay_s,
    /// contact_stiffness_n_per_m, vehicle_mass_kg, closing_velocity_m_s, servo_bandwidth_hz,
    /// command_delay_s, sensor_filter_hz, sensor_noise_n; a compensator's damping_gain,
    /// lead_ratio, lead_time_constant_s, delay_hat_s; or an estimate's error: k_hat_error and
    /// c_hat_error (relative: k_hat = (1 + e) k), delay_hat_error_s (delay_hat = the loop
    /// delay + e).
    #[arg(long, value_name = "NAME=LO:HI:N[:log]")]
    map: Vec<String>,
    /// A dispersion: vary a docking setting or a model parameter, DIST one of uniform:LO:HI,
    /// normal:MEAN:SD, lognormal:MEDIAN:GSD, truncnormal:MEAN:SD:LO:HI; give it once per input.
    #[arg(long, value_name = "NAME=DIST")]
    vary: Vec<String>,
    /// Add the presets to the varied inputs: the IDSS closing rate 0.05-0.10 m/s, and the
    /// contact stiffness and damping +-30 % (assumed).
    #[arg(long)]
    presets: bool,
    /// The dispersion's samples.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    samples: usize,
    /// Sample by a scrambled Sobol sequence (quasi-Monte Carlo) instead of pseudo-random.
    #[arg(long)]
    sobol: bool,
    /// The dispersion's seed: every sample is reproducible from (seed, index).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Draw the calibrated parameters of a `stewart calibrate --json` report together, from its
    /// estimates and covariance (the standard errors it shows).
    #[arg(long, value_name = "REPORT.json")]
    calibration: Option<PathBuf>,
    /// The sensitivities: rank (Spearman correlations, from the samples) or sobol (first-order
    /// indices by pick-freeze: samples x (inputs + 2) runs).
    #[arg(long, value_name = "rank|sobol", default_value = "rank")]
    sensitivity: String,
    /// The metric whose largest value is the worst case.
    #[arg(long, value_name = "METRIC", default_value = "peak_contact_force_n")]
    worst: String,
    /// Also the loop's stability verdict per sample.
    #[arg(long)]
    stability: bool,
    /// A capture envelope over two varied inputs, `X,Y[,N]` (N points per axis, default 21).
    #[arg(long, value_name = "X,Y[,N]")]
    envelope: Option<String>,
}

/// `--facility`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum FacilityArg {
    /// The docking itself, no facility.
    Ideal,
    /// A perfect platform behind a sampled, delayed force loop.
    Delay,
    /// The paper's three-mass platform under its position servo.
    Platform,
}

impl From<FacilityArg> for Facility {
    fn from(f: FacilityArg) -> Self {
        match f {
            FacilityArg::Ideal => Self::Ideal,
            FacilityArg::Delay => Self::Delay,
            FacilityArg::Platform => Self::Platform,
        }
    }
}

/// Runs the docking (or the map) and prints it.
pub fn run(a: &DockArgs) -> Result<(), CliError> {
    let mut scenario = a.model.docking_scenario()?;
    if let Some(f) = a.facility {
        scenario.docking.facility = f.into();
    }
    if let Some(name) = &a.compensation {
        scenario.docking.compensator = Compensator::parse(name)?;
    }
    let (params, settings) = (&scenario.parameters, &scenario.docking);
    if !a.vary.is_empty() || a.presets || a.calibration.is_some() {
        if !a.map.is_empty() || a.csv.is_some() {
            return Err(CliError::Usage(
                "a dispersion (--vary, --presets, --calibration) cannot be combined with --map or --csv".to_owned(),
            ));
        }
        return dispersion(a, params, settings);
    }
    if !a.map.is_empty() {
        let [x, y] = a.map.as_slice() else {
            return Err(CliError::Usage(format!(
                "--map was given {} time(s): give it twice, for x and for y",
                a.map.len()
            )));
        };
        if a.csv.is_some() {
            return Err(CliError::Usage(
                "--csv writes one run's time series: it cannot be combined with --map".to_owned(),
            ));
        }
        let map = docking_map(params, settings, &MapAxis::parse(x)?, &MapAxis::parse(y)?)?;
        return if a.json {
            output::print_json(&map)
        } else {
            output::docking_map_text(&map);
            Ok(())
        };
    }
    let run = simulate_docking(params, settings, a.csv.as_ref().map(|_| a.dt_s))?;
    if let (Some(path), Some(series)) = (&a.csv, &run.series) {
        output::write_text(&series.to_csv(), Some(path))?;
    }
    if a.json {
        output::print_json(&run.report())
    } else {
        output::docking_text(&run.report());
        Ok(())
    }
}

/// `--vary ...`: the dispersion, with a progress line on stderr.
fn dispersion(
    a: &DockArgs,
    params: &stewart_model::Parameters,
    settings: &stewart_model::docking::DockingSettings,
) -> Result<(), CliError> {
    use stewart_model::docking::dispersion::{
        CalibratedSet, DispersionSettings, EnvelopeSpec, Sampling, Sensitivity, VariedInput,
        presets, run_dispersion,
    };
    let mut inputs = if a.presets {
        presets(settings)
    } else {
        Vec::new()
    };
    let mut varied: Vec<String> = Vec::new();
    for v in &a.vary {
        let input = VariedInput::parse(v)?;
        if varied.contains(&input.name) {
            return Err(CliError::Usage(format!(
                "--vary {}: given more than once (each input is varied by one distribution)",
                input.name
            )));
        }
        varied.push(input.name.clone());
        // A --vary replaces the presets' distribution of the same input.
        inputs.retain(|i| i.name != input.name);
        inputs.push(input);
    }
    let calibrated = match &a.calibration {
        Some(path) => {
            let text = crate::args::read_file(path)?;
            let report: stewart_model::calibrate::CalibrationReport = serde_json::from_str(&text)
                .map_err(|e| {
                CliError::Usage(format!(
                    "--calibration {}: not a `stewart calibrate --json` report ({e})",
                    path.display()
                ))
            })?;
            Some(CalibratedSet::from_report(&report)?)
        }
        None => None,
    };
    let sensitivity = match a.sensitivity.trim().to_ascii_lowercase().as_str() {
        "rank" => Sensitivity::RankCorrelation,
        "sobol" => Sensitivity::Sobol,
        other => {
            return Err(CliError::Usage(format!(
                "--sensitivity {other}: use rank or sobol"
            )));
        }
    };
    let envelope = match &a.envelope {
        Some(text) => {
            let parts: Vec<&str> = text.split(',').map(str::trim).collect();
            let points = match parts.get(2) {
                Some(n) => n.parse().map_err(|_| {
                    CliError::Usage(format!("--envelope {text}: N must be a whole number"))
                })?,
                None => 21,
            };
            match parts.as_slice() {
                [x, y] | [x, y, _] => Some(EnvelopeSpec {
                    x: (*x).to_owned(),
                    y: (*y).to_owned(),
                    points,
                }),
                _ => {
                    return Err(CliError::Usage(format!(
                        "--envelope {text}: give X,Y or X,Y,N"
                    )));
                }
            }
        }
        None => None,
    };
    let disp = DispersionSettings {
        inputs,
        calibrated,
        samples: a.samples,
        sampling: if a.sobol {
            Sampling::Sobol
        } else {
            Sampling::Random
        },
        seed: a.seed,
        sensitivity,
        worst_metric: a.worst.trim().to_owned(),
        stability: a.stability,
        envelope,
    };
    // A progress bar only on a terminal (indicatif draws nothing elsewhere): a log or a pipe
    // gets nothing.
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "dispersion: {bar:40} {pos} / {len} runs, {elapsed} (about {eta} left)",
    ) {
        bar.set_style(style);
    }
    let progress = |done: usize, all: usize| {
        bar.set_length(all as u64);
        bar.set_position(done as u64);
        if done == all {
            bar.finish();
        }
    };
    let report = run_dispersion(params, settings, &disp, &progress)?;
    if a.json {
        output::print_json(&report)
    } else {
        output::dispersion_text(&report);
        Ok(())
    }
}

/// `--compensation`'s help, its names from the engine's one list.
fn compensation_help() -> String {
    let names: Vec<&str> = stewart_model::docking::Compensator::ALL
        .iter()
        .map(|c| c.as_str())
        .collect();
    format!(
        "The compensator in the vehicle simulation's force path: {} (default: the scenario's, \
         none if none). Its estimates are --set k_hat=..., c_hat=..., delay_hat=... (the truth \
         unless set), damping_gain=... for virtual_damping. The loop's command delay, noise, \
         filter and servo limits are --set command_delay_s=..., sensor_noise_n=..., \
         noise_seed=..., sensor_filter_hz=..., sensor_filter_order=..., \
         actuator_force_limit_n=..., actuator_rate_limit_n_per_s=....",
        names.join(", ")
    )
}
