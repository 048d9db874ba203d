//! `stewart calibrate`: the model's parameters from a measured test (least squares or a quick
//! damping method), or `--synthesize`: a test data set from chosen true values with noise.

use std::path::PathBuf;

use clap::Args;
use stewart_model::calibrate::synth::{
    Experiment, TestForce, synthesize_frequency, synthesize_time,
};
use stewart_model::calibrate::{CalibrationSettings, Channel, Measurement, Method, calibrate};
use stewart_model::input::{InputSignal, parse_number};
use stewart_model::names::Named;
use stewart_model::{ModelError, ParamName};

use crate::args::{ModelArgs, read_file};
use crate::error::CliError;
use crate::output;

/// Arguments of `stewart calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The measured data: `t,Fa,<outputs>` (outputs among x1 x2 x3 v1 v2 v3 a1 a2 a3 f_sensor, SI)
    /// or `frequency_hz,re,im` / `frequency_hz,magnitude,phase_deg` of one output per Fa.
    #[arg(long, value_name = "FILE", required_unless_present = "synthesize")]
    input: Option<PathBuf>,
    /// The free parameters, comma separated (m1 m2 m3 k1 k2 k3 k4 c1); the others stay at the
    /// scenario's values, which are also the starting values.
    #[arg(long, value_name = "NAMES", default_value = "c1")]
    free: String,
    /// What a frequency response is of (x1 x2 x3 v1.. a1.. f_sensor), or the channel a quick
    /// method reads.
    #[arg(long, value_name = "NAME")]
    output: Option<String>,
    /// least-squares (any free parameters) or a quick estimate of c1: log-decrement (free decay),
    /// half-power or circle (frequency response).
    #[arg(long, default_value = "least-squares")]
    method: String,
    /// A channel's noise standard deviation `NAME=SIGMA` [SI] (else estimated from the residuals);
    /// with --synthesize, the noise added. Repeatable, or comma separated.
    #[arg(long, value_name = "NAME=SIGMA")]
    noise: Vec<String>,
    /// Least-squares starts (more add seeded random starts within a decade).
    #[arg(long, default_value_t = 1)]
    starts: usize,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write the scenario with the estimates put in (and where they came from) to this file.
    #[arg(long = "scenario-out", value_name = "FILE")]
    scenario_out: Option<PathBuf>,
    /// Write a synthetic test to FILE instead of calibrating: the scenario's model with --true
    /// values, simulated exactly, sampled, with noise.
    #[arg(long, value_name = "FILE")]
    synthesize: Option<PathBuf>,
    /// With --synthesize: a true value `NAME=VALUE` (m1.. c1). Repeatable, or comma separated.
    #[arg(long = "true", value_name = "NAME=VALUE")]
    truth: Vec<String>,
    /// With --synthesize: `release:FORCE_N` (hold, then release: a free decay) or an input spec
    /// (`chirp:AMP_N,F0_HZ,F1_HZ,DURATION_S`, `step:AMP_N`, `pulse:PEAK_N,DURATION_S`, ...).
    #[arg(long, default_value = "release:1000")]
    experiment: String,
    /// With --synthesize: the channels written, comma separated.
    #[arg(long, default_value = "x1,a1")]
    outputs: String,
    /// With --synthesize: noise standard deviation as a fraction of each channel's RMS.
    #[arg(long = "noise-fraction", default_value_t = 0.01)]
    noise_fraction: f64,
    /// With --synthesize: the noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// With --synthesize: the sample interval [s].
    #[arg(long = "dt-s", default_value_t = 1e-3)]
    dt_s: f64,
    /// With --synthesize: the record length [s].
    #[arg(long = "t-end-s", default_value_t = 2.0)]
    t_end_s: f64,
    /// With --synthesize: write a frequency response of --output instead, `F_MIN_HZ:F_MAX_HZ:N`
    /// (log-spaced; the noise fraction is per part of 1 + noise).
    #[arg(long, value_name = "F_MIN:F_MAX:N")]
    frf: Option<String>,
}

fn pairs(items: &[String], flag: &str) -> Result<Vec<(String, f64)>, CliError> {
    items
        .iter()
        .flat_map(|item| item.split(',').filter(|s| !s.trim().is_empty()))
        .map(|item| {
            let (name, value) = item.split_once('=').ok_or_else(|| {
                CliError::Usage(format!("--{flag} '{item}' must look like NAME=VALUE"))
            })?;
            let v = parse_number(value).ok_or_else(|| {
                CliError::Usage(format!("--{flag} {item}: the value is not a number"))
            })?;
            Ok((name.trim().to_owned(), v))
        })
        .collect()
}

fn channels(list: &str) -> Result<Vec<Channel>, CliError> {
    list.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| Channel::parse(s).map_err(CliError::from))
        .collect()
}

fn noise_list(items: &[String]) -> Result<Vec<(Channel, f64)>, CliError> {
    pairs(items, "noise")?
        .into_iter()
        .map(|(n, v)| Ok((Channel::parse(&n)?, v)))
        .collect()
}

/// Runs the calibration (or the synthesis) and prints it.
pub fn run(a: &CalibrateArgs) -> Result<(), CliError> {
    let scenario = a.model.scenario()?;
    if let Some(path) = &a.synthesize {
        return synthesize(a, &scenario.parameters, path);
    }
    let Some(path) = &a.input else {
        return Err(CliError::Usage(
            "--input FILE is required (or --synthesize FILE)".to_owned(),
        ));
    };
    let output = a.output.as_deref().map(Channel::parse).transpose()?;
    let data = Measurement::from_csv(&read_file(path)?, output).map_err(CliError::in_file(path))?;
    let free = a
        .free
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(ParamName::parse)
        .collect::<Result<Vec<_>, ModelError>>()?;
    let settings = CalibrationSettings {
        method: Method::parse(&a.method)?,
        free,
        noise: noise_list(&a.noise)?,
        starts: a.starts,
        output,
        ..CalibrationSettings::default()
    };
    let started = web_time::Instant::now();
    let report = calibrate(&scenario.parameters, &data, &settings)?;
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(out) = &a.scenario_out {
        let file = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let mut s = scenario.clone();
        for (name, est) in &report.parameters {
            if let (Ok(p), Some(v)) = (ParamName::parse(name), est.estimate) {
                s.parameters = s.parameters.with(p, v)?;
                s.sources.insert(p, report.source_text(&file, p));
            }
        }
        s.validate()?;
        output::write_text(&s.to_json(), Some(out))?;
    }
    if a.json {
        // The report, plus the time the calibration took in-process (for the comparison script).
        let mut v = serde_json::to_value(&report).map_err(|e| CliError::Io(e.to_string()))?;
        v["elapsed_ms"] = serde_json::json!(elapsed_ms);
        output::print_json(&v)
    } else {
        output::calibration_text(&report);
        Ok(())
    }
}

fn synthesize(
    a: &CalibrateArgs,
    base: &stewart_model::Parameters,
    path: &std::path::Path,
) -> Result<(), CliError> {
    let mut truth = *base;
    for (name, v) in pairs(&a.truth, "true")? {
        truth = truth.with(ParamName::parse(&name)?, v)?;
    }
    if let Some(spec) = &a.frf {
        let parts: Vec<&str> = spec.split(':').collect();
        let num = |s: &str| {
            parse_number(s)
                .ok_or_else(|| CliError::Usage(format!("--frf {spec}: '{s}' is not a number")))
        };
        let [lo, hi, n] = parts.as_slice() else {
            return Err(CliError::Usage(format!(
                "--frf {spec}: expected F_MIN_HZ:F_MAX_HZ:N"
            )));
        };
        let points = num(n)?;
        if !(1.0..=1e6).contains(&points) || points.fract() != 0.0 {
            return Err(CliError::Usage(format!(
                "--frf {spec}: N must be a whole number from 4 to 1e6"
            )));
        }
        let output = a
            .output
            .as_deref()
            .map(Channel::parse)
            .transpose()?
            .unwrap_or(Channel::X1);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let rec = synthesize_frequency(
            &truth,
            output,
            num(lo)?,
            num(hi)?,
            points as usize,
            a.noise_fraction,
            a.seed,
        )?;
        output::write_text(&rec.to_csv(), Some(path))?;
        eprintln!(
            "wrote {} points of {output} per Fa to {}",
            rec.frequency_hz.len(),
            path.display()
        );
        return Ok(());
    }
    let force = match a.experiment.strip_prefix("release:") {
        Some(f) => TestForce::Release {
            force_n: parse_number(f).ok_or_else(|| {
                CliError::Usage(format!(
                    "--experiment {}: the force is not a number",
                    a.experiment
                ))
            })?,
        },
        None => TestForce::Signal {
            signal: InputSignal::parse_spec(&a.experiment)?,
        },
    };
    let exp = Experiment {
        force,
        dt_s: a.dt_s,
        t_end_s: a.t_end_s,
        outputs: channels(&a.outputs)?,
        noise_fraction: a.noise_fraction,
        noise: noise_list(&a.noise)?,
        seed: a.seed,
    };
    let (rec, sigmas) = synthesize_time(&truth, &exp)?;
    output::write_text(&rec.to_csv(), Some(path))?;
    let noise: Vec<String> = rec
        .channels
        .iter()
        .zip(&sigmas)
        .map(|((c, _), s)| format!("{c} {s:.3e} {}", c.unit()))
        .collect();
    eprintln!(
        "wrote {} samples to {} (noise: {})",
        rec.t_s.len(),
        path.display(),
        noise.join(", ")
    );
    Ok(())
}
