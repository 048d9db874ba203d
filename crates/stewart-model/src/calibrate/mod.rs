//! Calibration of the model to measurements: grey-box least squares over any chosen free
//! parameters (log scale, bounds, per-channel noise weighting, standard errors, correlations,
//! identifiability in words) and the quick damping estimates that give c1 alone.

pub mod data;
mod least_squares;
pub mod lm;
pub mod model;
pub mod quick;
mod report;
pub mod synth;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use data::{Channel, FrequencyRecord, TimeRecord};
pub use least_squares::{lag1_autocorrelation, residuals};
pub use quick::DampingEstimate;
pub use report::{CalibrationReport, ParameterEstimate, QuickResult};

use crate::error::ModelError;
use crate::names::Named;
use crate::params::{ParamName, Parameters};

/// Most free parameters (all eight).
pub const MAX_FREE: usize = 8;
/// Most starts of the least squares.
pub const MAX_STARTS: usize = 50;
/// Above this |correlation| two estimates cannot be told apart.
pub const CORRELATION_LIMIT: f64 = 0.995;
/// Above this lag-1 autocorrelation the residuals of a channel are not noise.
pub const WHITENESS_LIMIT: f64 = 0.5;
/// Above this relative standard error an estimate is not reported.
pub const UNDETERMINED_RELATIVE_ERROR: f64 = 1.0;

/// How the parameters are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Grey-box nonlinear least squares on the exact model.
    #[default]
    LeastSquares,
    /// c1 from the logarithmic decrement of a free decay.
    LogDecrement,
    /// c1 from the half-power bandwidth of a frequency response.
    HalfPower,
    /// c1 from the circle fit of a frequency response's mobility.
    Circle,
}

impl Method {
    /// All four, in the CLI's order.
    pub const ALL: [Self; 4] = [
        Self::LeastSquares,
        Self::LogDecrement,
        Self::HalfPower,
        Self::Circle,
    ];

    /// The CLI name.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::LeastSquares => "least-squares",
            Self::LogDecrement => "log-decrement",
            Self::HalfPower => "half-power",
            Self::Circle => "circle",
        }
    }
}

impl Named for Method {
    const KIND: &'static str = "method";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }
}

/// The measured data: a time record or a frequency response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Measurement {
    /// `t,Fa,<outputs>`.
    Time(TimeRecord),
    /// `frequency_hz,re,im` of one output per Fa.
    Frequency(FrequencyRecord),
}

impl Measurement {
    /// Reads either layout (told apart by the header); `output` says what a frequency response is
    /// of (x1 if None).
    pub fn from_csv(text: &str, output: Option<Channel>) -> Result<Self, ModelError> {
        if data::is_frequency_header(text) {
            FrequencyRecord::from_csv(text, output.unwrap_or(Channel::X1)).map(Self::Frequency)
        } else {
            TimeRecord::from_csv(text).map(Self::Time)
        }
    }

    /// The channels it holds.
    pub fn channels(&self) -> Vec<Channel> {
        match self {
            Self::Time(r) => r.channels.iter().map(|(c, _)| *c).collect(),
            Self::Frequency(r) => vec![r.output],
        }
    }

    /// The number of samples (time) or frequencies.
    pub fn len(&self) -> usize {
        match self {
            Self::Time(r) => r.t_s.len(),
            Self::Frequency(r) => r.frequency_hz.len(),
        }
    }

    /// True if it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The data as CSV in its own layout.
    pub fn to_csv(&self) -> String {
        match self {
            Self::Time(r) => r.to_csv(),
            Self::Frequency(r) => r.to_csv(),
        }
    }
}

/// What to calibrate and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationSettings {
    /// The method.
    pub method: Method,
    /// The free parameters (least squares; the quick methods find c1).
    pub free: Vec<ParamName>,
    /// Noise standard deviations given per channel [channel unit; for a frequency response, of
    /// ln H, without unit]; the others are estimated.
    pub noise: Vec<(Channel, f64)>,
    /// Starts of the least squares (1 = from the model's values only; more add seeded random
    /// starts within a decade of them).
    pub starts: usize,
    /// The channel the quick methods read (None: the first displacement, velocity, acceleration).
    pub output: Option<Channel>,
    /// Most Levenberg-Marquardt iterations per start.
    pub max_iterations: usize,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            method: Method::LeastSquares,
            free: vec![ParamName::C1],
            noise: Vec::new(),
            starts: 1,
            output: None,
            max_iterations: 200,
        }
    }
}

impl CalibrationSettings {
    /// Checks the ranges.
    pub fn validate(&self, p: &Parameters) -> Result<(), ModelError> {
        if self.method == Method::LeastSquares {
            if self.free.is_empty() {
                return Err(ModelError::parse(
                    "free",
                    "choose at least one free parameter (for example c1)",
                ));
            }
            if self.free.len() > MAX_FREE {
                return Err(ModelError::parse("free", "at most the eight parameters"));
            }
            for (i, name) in self.free.iter().enumerate() {
                if self.free[..i].contains(name) {
                    return Err(ModelError::parse("free", format!("{name} is named twice")));
                }
                let v = p.get(*name);
                if v.is_nan() || v <= 0.0 {
                    return Err(ModelError::out_of_range(
                        format!("{name} (start)"),
                        v,
                        "a starting value above 0 (the fit works on a log scale)",
                    ));
                }
            }
        }
        for (c, s) in &self.noise {
            if !(s.is_finite() && *s > 0.0) {
                return Err(ModelError::out_of_range(
                    format!("noise {c}"),
                    *s,
                    format!(
                        "a standard deviation above 0 (in {}; of ln H, without unit, for a frequency response)",
                        c.unit()
                    ),
                ));
            }
        }
        if self.starts == 0 || self.starts > MAX_STARTS {
            return Err(ModelError::out_of_range(
                "starts",
                self.starts as f64,
                format!("a count from 1 to {MAX_STARTS}"),
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return Err(ModelError::out_of_range(
                "max_iterations",
                self.max_iterations as f64,
                "a count from 1 to 10000",
            ));
        }
        Ok(())
    }
}

/// Runs the calibration of `p` (starting values, fixed values) against `data`.
pub fn calibrate(
    p: &Parameters,
    data: &Measurement,
    settings: &CalibrationSettings,
) -> Result<CalibrationReport, ModelError> {
    p.validate()?;
    settings.validate(p)?;
    match data {
        Measurement::Time(r) => r.validate()?,
        Measurement::Frequency(r) => r.validate()?,
    }
    for (c, _) in &settings.noise {
        if !data.channels().contains(c) {
            return Err(ModelError::parse(
                format!("noise {c}"),
                format!("the data have no channel {c}"),
            ));
        }
    }
    match settings.method {
        Method::LeastSquares => least_squares::least_squares(p, data, settings),
        m => {
            let q = quick_estimate(p, data, m, settings.output);
            let initial = p.c1_n_s_per_m;
            match (q.c1_n_s_per_m, &q.damping) {
                (Some(c1), Some(d)) => {
                    let mut calibrated = *p;
                    calibrated.c1_n_s_per_m = c1;
                    let mut parameters = BTreeMap::new();
                    parameters.insert(
                        "c1".to_owned(),
                        ParameterEstimate {
                            estimate: Some(c1),
                            std_error: None,
                            initial,
                            best_fit: c1,
                            at_bound: false,
                        },
                    );
                    Ok(CalibrationReport {
                        method: m,
                        free: vec![ParamName::C1],
                        parameters,
                        correlation: vec![vec![Some(1.0)]],
                        rms_residual: BTreeMap::new(),
                        noise: BTreeMap::new(),
                        noise_estimated: Vec::new(),
                        iterations: 0,
                        converged: true,
                        stop_reason: "closed form".to_owned(),
                        starts: 1,
                        starts_at_best: 1,
                        residual_count: d.points_used,
                        warnings: Vec::new(),
                        damping: Some(d.clone()),
                        quick: Vec::new(),
                        calibrated,
                    })
                }
                _ => Err(ModelError::parse(
                    "calibration data",
                    q.error.unwrap_or_default(),
                )),
            }
        }
    }
}

/// The channel a quick method reads: the one asked for, else the first displacement, velocity,
/// acceleration.
fn quick_channel(data: &Measurement, asked: Option<Channel>) -> Result<Channel, ModelError> {
    let channels = data.channels();
    match asked {
        Some(c) if channels.contains(&c) => Ok(c),
        Some(c) => Err(ModelError::parse(
            format!("output {c}"),
            format!(
                "the data have no channel {c} (they have {})",
                channels
                    .iter()
                    .map(|c| c.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
        None => Channel::ALL
            .into_iter()
            .filter(|c| *c != Channel::FSensor)
            .find(|c| channels.contains(c))
            .ok_or_else(|| {
                ModelError::parse("log decrement", "needs a motion channel (x, v or a)")
            }),
    }
}

/// One quick method on `data`: its damping estimate and the c1 that gives it.
pub fn quick_estimate(
    p: &Parameters,
    data: &Measurement,
    method: Method,
    output: Option<Channel>,
) -> QuickResult {
    let near = crate::modal::ModalAnalysis::new(p)
        .ok()
        .map(|m| m.damped[0].natural_frequency_hz);
    let damping = match (method, data) {
        (Method::LogDecrement, Measurement::Time(r)) => {
            quick_channel(data, output).and_then(|c| match r.channel(c) {
                Some(y) => quick::log_decrement(&r.t_s, y, &r.fa_n),
                None => Err(ModelError::parse("log decrement", "needs a motion channel")),
            })
        }
        (Method::HalfPower, Measurement::Frequency(r)) => {
            quick::half_power(&r.frequency_hz, &r.response, near)
        }
        (Method::Circle, Measurement::Frequency(r)) => {
            quick::circle_fit(r.output, &r.frequency_hz, &r.response, near)
        }
        (Method::LogDecrement, Measurement::Frequency(_)) => Err(ModelError::parse(
            "log decrement",
            "needs a time record of a free decay (t,Fa,<outputs>), not a frequency response",
        )),
        (_, Measurement::Time(_)) => Err(ModelError::parse(
            method.as_str(),
            "needs a frequency response (frequency_hz,re,im), not a time record",
        )),
        (Method::LeastSquares, _) => Err(ModelError::parse(
            "quick estimate",
            "least squares is not a quick method",
        )),
    };
    match damping.and_then(|d| quick::c1_for_damping_ratio(p, d.damping_ratio).map(|c| (d, c))) {
        Ok((d, c1)) => QuickResult {
            method,
            damping: Some(d),
            c1_n_s_per_m: Some(c1),
            error: None,
        },
        Err(e) => QuickResult {
            method,
            damping: None,
            c1_n_s_per_m: None,
            error: Some(e.to_string()),
        },
    }
}

/// The quick methods that apply to this kind of data.
pub fn quick_methods_for(data: &Measurement) -> &'static [Method] {
    match data {
        Measurement::Time(_) => &[Method::LogDecrement],
        Measurement::Frequency(_) => &[Method::HalfPower, Method::Circle],
    }
}
