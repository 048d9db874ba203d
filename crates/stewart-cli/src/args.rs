//! Arguments shared by several commands (the scenario and `--set`, Welch settings) and file input.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use stewart_model::names::Named;
use stewart_model::scenario::Scenario;
use stewart_model::sysid::welch::{Detrend, WelchSettings, Window};
use stewart_model::{ModelError, ParamName};

use crate::error::CliError;

/// Largest input file read [bytes].
const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;

/// The model: a scenario file and parameter overrides.
#[derive(Debug, Args, Clone, Default)]
pub struct ModelArgs {
    /// A scenario JSON file (the app's "download scenario").
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Override a parameter: m1 m2 m3 [kg], k1 k2 k3 k4 [N/m], c1 [N s/m]. Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl ModelArgs {
    /// The scenario with the overrides applied, validated.
    pub fn scenario(&self) -> Result<Scenario, CliError> {
        self.scenario_with(false)
    }

    /// The scenario with the overrides applied, where `--set` also takes the docking names
    /// (`vehicle_mass_kg`, `delay_s`, ...), validated with its docking section.
    pub fn docking_scenario(&self) -> Result<Scenario, CliError> {
        let scenario = self.scenario_with(true)?;
        scenario.docking.validate()?;
        Ok(scenario)
    }

    fn scenario_with(&self, docking: bool) -> Result<Scenario, CliError> {
        let mut scenario = match &self.scenario {
            Some(path) => {
                Scenario::from_json(&read_file(path)?).map_err(CliError::in_file(path))?
            }
            None => Scenario::default(),
        };
        for item in &self.set {
            let Some((name, value)) = item.split_once('=') else {
                return Err(CliError::Usage(format!(
                    "--set '{item}' must look like NAME=VALUE, e.g. k4=60000"
                )));
            };
            if docking {
                let value = stewart_model::input::parse_number(value).ok_or_else(|| {
                    CliError::Usage(format!("--set {item}: the value is not a number"))
                })?;
                if scenario.docking.set(name, value)? {
                    continue;
                }
                if ParamName::parse(name).is_err() {
                    return Err(CliError::Usage(format!(
                        "--set {name}: unknown name; expected a parameter (m1 m2 m3 k1 k2 k3 k4 c1) or a docking setting ({})",
                        stewart_model::docking::DOCKING_NAMES.join(" ")
                    )));
                }
            }
            let name = ParamName::parse(name)?;
            let value = stewart_model::input::parse_number(value)
                .ok_or_else(|| ModelError::out_of_range(name.as_str(), f64::NAN, name.allowed()))?;
            scenario.parameters = scenario.parameters.with(name, value)?;
        }
        scenario.parameters.validate()?;
        Ok(scenario)
    }
}

/// Welch averaging for an H1 estimate.
#[derive(Debug, Args, Clone)]
pub struct WelchArgs {
    /// Samples per Welch segment (default: the largest power of two at most half the record).
    #[arg(long = "segment-len", value_name = "N")]
    pub segment_len: Option<usize>,
    /// Segment overlap, a fraction.
    #[arg(long, default_value_t = 0.75, allow_negative_numbers = true)]
    pub overlap: f64,
    /// hann or rectangular.
    #[arg(long, value_enum, default_value = "hann")]
    pub window: WindowArg,
    /// none, mean or linear.
    #[arg(long, value_enum, default_value = "linear")]
    pub detrend: DetrendArg,
}

/// `--window`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum WindowArg {
    /// Hann.
    Hann,
    /// None.
    Rectangular,
}

/// `--detrend`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum DetrendArg {
    /// Keep as is.
    None,
    /// Remove the mean.
    Mean,
    /// Remove a fitted line.
    Linear,
}

impl WelchArgs {
    /// The engine's settings.
    pub fn settings(&self) -> WelchSettings {
        WelchSettings {
            segment_len: self.segment_len.unwrap_or(0),
            overlap: self.overlap,
            window: match self.window {
                WindowArg::Hann => Window::Hann,
                WindowArg::Rectangular => Window::Rectangular,
            },
            detrend: match self.detrend {
                DetrendArg::None => Detrend::None,
                DetrendArg::Mean => Detrend::Mean,
                DetrendArg::Linear => Detrend::Linear,
            },
        }
    }
}

/// Reads a text file of at most 512 MB.
pub fn read_file(path: &Path) -> Result<String, CliError> {
    let meta = std::fs::metadata(path)
        .map_err(|e| CliError::Io(format!("cannot read {}: {e}", path.display())))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(CliError::Io(format!(
            "{} is larger than {MAX_FILE_BYTES} bytes",
            path.display()
        )));
    }
    std::fs::read_to_string(path)
        .map_err(|e| CliError::Io(format!("cannot read {}: {e}", path.display())))
}
