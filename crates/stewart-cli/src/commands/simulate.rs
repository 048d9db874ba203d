//! `stewart simulate`: the time response to an input force, exact at the samples, as CSV (the
//! engine's one time-series layout), JSON arrays, or a summary of finals and peaks.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde_json::json;
use stewart_model::InputSignal;
use stewart_model::peaks::ResponsePeaks;
use stewart_model::scenario::Scenario;
use stewart_model::series_csv;
use stewart_model::simulation::{EnergyTracking, Sample, SimulationSettings, Simulator};
use stewart_model::system::mechanical_energy_j;

use crate::args::{ModelArgs, read_file};
use crate::error::CliError;
use crate::output::{self, io};

/// `--format`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// One row per sample.
    Csv,
    /// One array per quantity.
    Json,
    /// Finals, peaks and the energy totals.
    Summary,
}

/// Arguments of `stewart simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// step:AMP_N, impulse:IMPULSE_NS, sine:AMP_N,FREQ_HZ, chirp:AMP_N,F0_HZ,F1_HZ,DURATION_S[,log],
    /// pulse:PEAK_N,DURATION_S, ramp:RATE_N_PER_S, none, file:PATH.csv (columns t,Fa).
    #[arg(long, value_name = "SPEC")]
    input: Option<String>,
    /// End time [s] (default: the scenario's).
    #[arg(
        long = "t-end-s",
        alias = "t-end",
        value_name = "S",
        allow_negative_numbers = true
    )]
    t_end_s: Option<f64>,
    /// Sample interval [s] (default: the scenario's).
    #[arg(
        long = "dt-s",
        alias = "dt",
        value_name = "S",
        allow_negative_numbers = true
    )]
    dt_s: Option<f64>,
    /// csv (one row per sample), json (arrays) or summary (finals and peaks).
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "PATH")]
    output: Option<PathBuf>,
}

/// Reads the input spec (or the file it names) into the scenario and simulates.
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    let mut scenario = a.model.scenario()?;
    if let Some(spec) = &a.input {
        scenario.input = match spec.strip_prefix("file:") {
            Some(path) => {
                let path = Path::new(path);
                InputSignal::from_csv(&read_file(path)?).map_err(CliError::in_file(path))?
            }
            None => InputSignal::parse_spec(spec)?,
        };
    }
    let settings = SimulationSettings {
        t_end_s: a.t_end_s.unwrap_or(scenario.simulation.t_end_s),
        dt_s: a.dt_s.unwrap_or(scenario.simulation.dt_s),
    };
    match a.format {
        Format::Csv => csv(&scenario, &settings, a.output.as_deref()),
        Format::Json => arrays(&scenario, &settings, a.output.as_deref()),
        Format::Summary => summary(&scenario, &settings, a.output.as_deref()),
    }
}

fn simulator(
    scenario: &Scenario,
    settings: &SimulationSettings,
    energy: EnergyTracking,
) -> Result<Simulator, CliError> {
    Ok(Simulator::new(
        &scenario.parameters,
        &scenario.input,
        &scenario.initial,
        settings,
        energy,
    )?)
}

/// Every sample, streamed, in the engine's time-series layout.
fn csv(
    scenario: &Scenario,
    settings: &SimulationSettings,
    output: Option<&Path>,
) -> Result<(), CliError> {
    let sim = simulator(scenario, settings, EnergyTracking::On)?;
    let mut out = output::writer(output)?;
    let p = scenario.parameters;
    out.write_all(series_csv::header().as_bytes()).map_err(io)?;
    let mut failure = None;
    sim.run(|s| {
        if failure.is_none()
            && let Err(e) = series_csv::write_row(&mut out, &p, s)
        {
            failure = Some(e);
        }
    })?;
    if let Some(e) = failure {
        return Err(io(e));
    }
    out.flush().map_err(io)
}

/// One JSON array per quantity.
fn arrays(
    scenario: &Scenario,
    settings: &SimulationSettings,
    output: Option<&Path>,
) -> Result<(), CliError> {
    let series = simulator(scenario, settings, EnergyTracking::On)?.run_collect()?;
    let mut out = output::writer(output)?;
    let value = json!({
        "t": series.t_s, "x1": series.x_m[0], "x2": series.x_m[1], "x3": series.x_m[2],
        "v1": series.v_m_per_s[0], "v2": series.v_m_per_s[1], "v3": series.v_m_per_s[2],
        "fa": series.fa_n, "dissipated": series.dissipated_j, "work": series.work_j,
    });
    serde_json::to_writer(&mut out, &value).map_err(|e| crate::output::json_io(&e))?;
    writeln!(out).map_err(io)?;
    out.flush().map_err(io)
}

/// Finals, peaks and the energies at t_end. The energy totals are exact (the quadratic forms
/// applied once to the sum of z z' over the steps), so the balance at t_end checks them.
fn summary(
    scenario: &Scenario,
    settings: &SimulationSettings,
    output: Option<&Path>,
) -> Result<(), CliError> {
    let p = scenario.parameters;
    let sim = simulator(scenario, settings, EnergyTracking::Totals)?;
    let mut peaks = ResponsePeaks::default();
    let mut last = Sample::default();
    let totals = sim.run_with_totals(|s| {
        peaks.observe(&p, s);
        last = *s;
    })?;
    let e0 = mechanical_energy_j(&p, &scenario.initial.x_m, &scenario.initial.v_m_per_s);
    let e_end = mechanical_energy_j(&p, &last.x_m, &last.v_m_per_s);
    let balance = (totals.work_j - (e_end - e0) - totals.dissipated_j).abs();
    let mut peak_obj = serde_json::Map::new();
    let named = [
        ("x1", peaks.x_m[0]),
        ("x2", peaks.x_m[1]),
        ("x3", peaks.x_m[2]),
        ("v1", peaks.v_m_per_s[0]),
        ("v2", peaks.v_m_per_s[1]),
        ("v3", peaks.v_m_per_s[2]),
        ("base_reaction", peaks.base_reaction_n),
    ];
    for (n, peak) in named {
        peak_obj.insert(n.to_owned(), json!({"value": peak.value, "t": peak.t_s}));
    }
    let value = json!({
        "samples": sim.sample_count(),
        "t_end": last.t_s,
        "final": {"x1": last.x_m[0], "x2": last.x_m[1], "x3": last.x_m[2],
                  "v1": last.v_m_per_s[0], "v2": last.v_m_per_s[1], "v3": last.v_m_per_s[2], "fa": last.fa_n},
        "peaks": peak_obj,
        "dissipated_j": totals.dissipated_j,
        "work_j": totals.work_j,
        "energy_balance_error_j": balance,
    });
    let text = serde_json::to_string_pretty(&value).map_err(|e| CliError::Io(e.to_string()))?;
    let mut out = output::writer(output)?;
    writeln!(out, "{text}").map_err(io)?;
    out.flush().map_err(io)
}
