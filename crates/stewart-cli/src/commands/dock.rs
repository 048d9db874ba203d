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
    /// The compensator in the vehicle simulation's force path: none, virtual_damping,
    /// prediction, phase_lead or passivity (default: the scenario's, none if none). Its
    /// estimates are --set k_hat=..., c_hat=..., delay_hat=... (the truth unless set),
    /// damping_gain=... for virtual_damping. The loop's command delay, noise, filter and servo
    /// limits are --set command_delay_s=..., sensor_noise_n=..., noise_seed=...,
    /// sensor_filter_hz=..., sensor_filter_order=..., actuator_force_limit_n=...,
    /// actuator_rate_limit_n_per_s=....
    #[arg(long, value_name = "NAME")]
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
