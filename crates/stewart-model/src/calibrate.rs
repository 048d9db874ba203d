//! Calibration of the model to measurements: grey-box least squares over any chosen free
//! parameters (log scale, bounds, per-channel noise weighting, standard errors, correlations,
//! identifiability in words) and the quick damping estimates that give c1 alone.

pub mod data;
pub mod lm;
pub mod model;
pub mod quick;
pub mod synth;

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use rand::{Rng as _, SeedableRng as _};
use serde::{Deserialize, Serialize};

pub use data::{Channel, FrequencyRecord, TimeRecord};
pub use quick::DampingEstimate;

use crate::error::ModelError;
use crate::params::{MAX_MAGNITUDE, MIN_MAGNITUDE, ParamName, Parameters};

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

    /// Parses a CLI name.
    pub fn parse(name: &str) -> Result<Self, ModelError> {
        Self::ALL
            .into_iter()
            .find(|m| m.as_str() == name.trim().to_ascii_lowercase())
            .ok_or_else(|| ModelError::UnknownName {
                kind: "method",
                name: name.to_owned(),
                expected: Self::ALL.map(Self::as_str).join(", "),
            })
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

/// One parameter's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterEstimate {
    /// The estimate [SI]; None when the data do not determine it (see the warnings).
    pub estimate: Option<f64>,
    /// One standard error [SI]; None when not determined (or for a quick method).
    pub std_error: Option<f64>,
    /// The starting value [SI].
    pub initial: f64,
    /// The least-squares optimum even when it is not reported as an estimate [SI].
    pub best_fit: f64,
    /// True if the optimum sits on a bound.
    pub at_bound: bool,
}

/// Everything a calibration reports (the CLI's `--json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationReport {
    /// The method used.
    pub method: Method,
    /// The free parameters, in the order of the correlation matrix.
    pub free: Vec<ParamName>,
    /// Each free parameter's estimate.
    pub parameters: BTreeMap<String, ParameterEstimate>,
    /// Correlations of the estimates (null entries when undefined).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// RMS of the residual per channel [channel unit; for a frequency response, of ln(H_model / H)].
    pub rms_residual: BTreeMap<String, f64>,
    /// The noise standard deviation each channel was weighted by [channel unit].
    pub noise: BTreeMap<String, f64>,
    /// Which noise levels were estimated from the residuals (the others were given).
    pub noise_estimated: Vec<String>,
    /// Levenberg-Marquardt iterations (of the best start).
    pub iterations: usize,
    /// True if the best start met a convergence test.
    pub converged: bool,
    /// Which test stopped it.
    pub stop_reason: String,
    /// Starts run, and how many ended at the best cost (to 1e-6).
    pub starts: usize,
    /// Starts ending at the best cost.
    pub starts_at_best: usize,
    /// Residuals fitted.
    pub residual_count: usize,
    /// What the user should know, in words.
    pub warnings: Vec<String>,
    /// A quick method's damping estimate.
    pub damping: Option<DampingEstimate>,
    /// The quick estimates of c1 the data allow (beside a least-squares fit).
    pub quick: Vec<QuickResult>,
    /// The model with every reported estimate put in (the others at their starting values).
    pub calibrated: Parameters,
}

/// A quick method's c1, or why it does not apply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuickResult {
    /// The method.
    pub method: Method,
    /// Its damping estimate.
    pub damping: Option<DampingEstimate>,
    /// The c1 that gives mode 1 that damping ratio [N s/m].
    pub c1_n_s_per_m: Option<f64>,
    /// Why it gave nothing.
    pub error: Option<String>,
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
        Method::LeastSquares => least_squares(p, data, settings),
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

fn with_theta(p: &Parameters, free: &[ParamName], theta: &[f64]) -> Parameters {
    let mut q = *p;
    for (name, t) in free.iter().zip(theta) {
        // exp(ln 1e13) can round just above the allowed range.
        *q.get_mut(*name) = t.exp().clamp(MIN_MAGNITUDE, MAX_MAGNITUDE);
    }
    q
}

/// The weighted residuals' normal equations at `theta` for the given per-channel sigmas, and the
/// raw residual sum of squares per channel.
fn evaluate(
    p: &Parameters,
    data: &Measurement,
    free: &[ParamName],
    theta: &[f64],
    sigma: &[f64],
) -> Result<(lm::Evaluation, Vec<f64>, Vec<usize>), ModelError> {
    let out = evaluate_unchecked(p, data, free, theta, sigma)?;
    let e = &out.0;
    if e.cost.is_finite()
        && e.gradient.iter().all(|v| v.is_finite())
        && e.hessian.iter().all(|v| v.is_finite())
    {
        Ok(out)
    } else {
        Err(ModelError::Numerical(
            "the least-squares normal equations are not finite (a noise level too small for these data?)".to_owned(),
        ))
    }
}

fn evaluate_unchecked(
    p: &Parameters,
    data: &Measurement,
    free: &[ParamName],
    theta: &[f64],
    sigma: &[f64],
) -> Result<(lm::Evaluation, Vec<f64>, Vec<usize>), ModelError> {
    let q = with_theta(p, free, theta);
    q.validate()?;
    let n = free.len();
    let mut g = DVector::zeros(n);
    let mut h = DMatrix::zeros(n, n);
    let mut cost = 0.0;
    let mut row = vec![0.0; n];
    match data {
        Measurement::Time(r) => {
            let pred = model::predict_time(&q, r, free, true)?;
            let mut ssr = vec![0.0; r.channels.len()];
            for (ci, (_, y)) in r.channels.iter().enumerate() {
                let w = 1.0 / sigma[ci];
                for k in 0..y.len() {
                    let res = pred.outputs[ci][k] - y[k];
                    ssr[ci] += res * res;
                    let rw = res * w;
                    cost += 0.5 * rw * rw;
                    for j in 0..n {
                        row[j] = pred.sensitivities[ci][j][k] * w;
                    }
                    accumulate(&mut g, &mut h, &row, rw);
                }
            }
            let counts = r.channels.iter().map(|(_, y)| y.len()).collect();
            Ok((
                lm::Evaluation {
                    cost,
                    gradient: g,
                    hessian: h,
                },
                ssr,
                counts,
            ))
        }
        Measurement::Frequency(r) => {
            let w = 1.0 / sigma[0];
            let mut ssr = 0.0;
            for (f, hm) in r.frequency_hz.iter().zip(&r.response) {
                let (hp, dh) = model::response_with_sensitivities(
                    &q,
                    r.output,
                    std::f64::consts::TAU * f,
                    free,
                )?;
                let ratio = hp / hm;
                let res = [ratio.norm().ln(), ratio.arg()];
                for (part, rv) in res.iter().enumerate() {
                    ssr += rv * rv;
                    let rw = rv * w;
                    cost += 0.5 * rw * rw;
                    for j in 0..n {
                        let d = dh[j] / hp;
                        row[j] = if part == 0 { d.re } else { d.im } * w;
                    }
                    accumulate(&mut g, &mut h, &row, rw);
                }
            }
            if !cost.is_finite() {
                return Err(ModelError::Numerical(
                    "the frequency-response residuals are not finite".to_owned(),
                ));
            }
            Ok((
                lm::Evaluation {
                    cost,
                    gradient: g,
                    hessian: h,
                },
                vec![ssr],
                vec![2 * r.frequency_hz.len()],
            ))
        }
    }
}

/// `sum r_k r_(k+1) / sum r_k^2` about the mean: near 0 for white noise, near 1 for a misfit.
pub fn lag1_autocorrelation(r: &[f64]) -> f64 {
    if r.len() < 3 {
        return 0.0;
    }
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    let den: f64 = r.iter().map(|v| (v - mean).powi(2)).sum();
    if den == 0.0 {
        return 0.0;
    }
    r.windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / den
}

fn accumulate(g: &mut DVector<f64>, h: &mut DMatrix<f64>, row: &[f64], r: f64) {
    let n = row.len();
    for i in 0..n {
        g[i] += row[i] * r;
        for j in 0..=i {
            let v = row[i] * row[j];
            h[(i, j)] += v;
            if i != j {
                h[(j, i)] += v;
            }
        }
    }
}

/// The residuals of `q` against `data`, per channel (time records: model minus measurement;
/// frequency responses: ln(H_model / H) as its real and imaginary parts interleaved).
pub fn residuals(q: &Parameters, data: &Measurement) -> Result<Vec<Vec<f64>>, ModelError> {
    match data {
        Measurement::Time(r) => {
            let pred = model::predict_time(q, r, &[], false)?;
            Ok(r.channels
                .iter()
                .zip(pred.outputs)
                .map(|((_, y), m)| m.iter().zip(y).map(|(a, b)| a - b).collect())
                .collect())
        }
        Measurement::Frequency(r) => {
            let h = model::predict_frequency(q, r)?;
            Ok(vec![
                h.iter()
                    .zip(&r.response)
                    .flat_map(|(a, b)| {
                        let ratio = a / b;
                        [ratio.norm().ln(), ratio.arg()]
                    })
                    .collect(),
            ])
        }
    }
}

fn least_squares(
    p: &Parameters,
    data: &Measurement,
    settings: &CalibrationSettings,
) -> Result<CalibrationReport, ModelError> {
    let free = &settings.free;
    let n = free.len();
    let channels = data.channels();
    let theta0: Vec<f64> = free.iter().map(|f| p.get(*f).ln()).collect();
    let lo: Vec<f64> = theta0
        .iter()
        .map(|t| (t - 3.0 * std::f64::consts::LN_10).max(MIN_MAGNITUDE.ln()))
        .collect();
    let hi: Vec<f64> = theta0
        .iter()
        .map(|t| (t + 3.0 * std::f64::consts::LN_10).min(MAX_MAGNITUDE.ln()))
        .collect();
    let given = |c: Channel| {
        settings
            .noise
            .iter()
            .find(|(n, _)| *n == c)
            .map(|(_, s)| *s)
    };
    // First pass: the channels scaled by their own spread (a frequency response by 1).
    let mut sigma: Vec<f64> = match data {
        Measurement::Time(r) => r
            .channels
            .iter()
            .map(|(c, y)| {
                given(*c).map_or_else(
                    || {
                        let mean = y.iter().sum::<f64>() / y.len() as f64;
                        let rms = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                            / y.len() as f64)
                            .sqrt();
                        if rms > 0.0 {
                            Ok(rms)
                        } else {
                            Err(ModelError::parse(
                                format!("channel {c}"),
                                "is constant: it carries no information",
                            ))
                        }
                    },
                    Ok,
                )
            })
            .collect::<Result<_, _>>()?,
        Measurement::Frequency(r) => vec![given(r.output).unwrap_or(1.0)],
    };
    let lm_settings = lm::LmSettings {
        max_iterations: settings.max_iterations,
        ..lm::LmSettings::default()
    };
    let mut starts: Vec<Vec<f64>> = vec![theta0.clone()];
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5eed);
    for _ in 1..settings.starts {
        starts.push(
            theta0
                .iter()
                .zip(lo.iter().zip(&hi))
                .map(|(t, (l, h))| {
                    (t + rng.random_range(-1.0..1.0) * std::f64::consts::LN_10).clamp(*l, *h)
                })
                .collect(),
        );
    }
    let run = |start: &[f64], sigma: &[f64]| {
        lm::minimize(
            |th| evaluate(p, data, free, th, sigma).map(|e| e.0),
            start,
            &lo,
            &hi,
            &lm_settings,
        )
    };
    let mut outcomes = Vec::with_capacity(starts.len());
    let mut starts_failed = 0usize;
    for s in &starts {
        match run(s, &sigma) {
            Ok(o) => outcomes.push(o),
            Err(e) if starts.len() == 1 => return Err(e),
            Err(_) => starts_failed += 1,
        }
    }
    let best_of = |outcomes: &[lm::LmOutcome]| -> Option<usize> {
        (0..outcomes.len())
            .min_by(|&a, &b| outcomes[a].at_end.cost.total_cmp(&outcomes[b].at_end.cost))
    };
    let mut best = best_of(&outcomes)
        .map(|i| outcomes[i].clone())
        .ok_or_else(|| {
            ModelError::Numerical("no start of the least squares could be evaluated".to_owned())
        })?;
    let starts_at_best = outcomes
        .iter()
        .filter(|o| {
            (o.at_end.cost - best.at_end.cost).abs()
                <= 1e-6 * best.at_end.cost.max(f64::MIN_POSITIVE)
        })
        .count();
    // Second pass: weight each channel by its residual's noise level (estimated, dof-corrected).
    let (_, ssr, counts) = evaluate(p, data, free, &best.theta, &sigma)?;
    let total: usize = counts.iter().sum();
    if total <= n {
        return Err(ModelError::parse(
            "calibration data",
            format!("{total} residuals for {n} free parameters: more data are needed"),
        ));
    }
    let dof = (total - n) as f64 / total as f64;
    let mut estimated = Vec::new();
    let mut new_sigma = sigma.clone();
    for (ci, c) in channels.iter().enumerate() {
        if given(*c).is_none() {
            // Floored at 1e-9 of the first pass's scale: an exact fit (no noise) must not give
            // weights that overflow.
            new_sigma[ci] = (ssr[ci] / (counts[ci] as f64 * dof))
                .sqrt()
                .max(1e-9 * sigma[ci]);
            estimated.push(c.as_str().to_owned());
        }
    }
    if channels.len() > 1 && !estimated.is_empty() {
        sigma = new_sigma;
        best = run(&best.theta.clone(), &sigma)?;
    } else {
        sigma = new_sigma;
    }
    let (eval, ssr, counts) = evaluate(p, data, free, &best.theta, &sigma)?;
    let s2 = 2.0 * eval.cost / (total - n) as f64;
    // The standard errors are scaled by the residual variance s^2 (chi^2 per degree of freedom).
    // With every noise level given, s^2 also checks them: near 1 when they are right.
    let all_given = channels.iter().all(|c| given(*c).is_some());

    // Covariance of theta = ln p: s^2 (J'J)^-1, through the unit-diagonal (correlation-scaled) form.
    let hdiag: Vec<f64> = (0..n).map(|j| eval.hessian[(j, j)]).collect();
    let hmax = hdiag.iter().copied().fold(0.0, f64::max);
    let mut warnings = Vec::new();
    let mut undetermined = vec![false; n];
    for j in 0..n {
        if hdiag[j].is_nan() || hdiag[j] <= 1e-24 * hmax || hdiag[j] == 0.0 {
            undetermined[j] = true;
            warnings.push(format!("{}: the data do not depend on it (no measurable effect on these channels), so it is not estimated.", free[j]));
        }
    }
    let scale: Vec<f64> = hdiag
        .iter()
        .map(|d| if *d > 0.0 { 1.0 / d.sqrt() } else { 0.0 })
        .collect();
    let unit = DMatrix::from_fn(n, n, |i, j| eval.hessian[(i, j)] * scale[i] * scale[j]);
    // Never decompose a non-finite matrix (nalgebra's SVD would not stop).
    if !unit.iter().all(|v| v.is_finite()) || !s2.is_finite() {
        return Err(ModelError::Numerical(
            "the normal matrix at the optimum is not finite".to_owned(),
        ));
    }
    let eig = unit.clone().symmetric_eigen();
    let eig_max = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let inv_unit = unit
        .clone()
        .pseudo_inverse(1e-13 * eig_max.max(f64::MIN_POSITIVE))
        .ok();
    let cov = inv_unit.map(|iu| {
        DMatrix::from_fn(n, n, |i, j| {
            s2 * 0.5 * (iu[(i, j)] + iu[(j, i)]) * scale[i] * scale[j]
        })
    });
    let mut correlation = vec![vec![None; n]; n];
    if let Some(cov) = &cov {
        for i in 0..n {
            for j in 0..=i {
                let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
                if d > 0.0 && !undetermined[i] && !undetermined[j] {
                    let r = Some(if i == j {
                        1.0
                    } else {
                        (cov[(i, j)] / d).clamp(-1.0, 1.0)
                    });
                    correlation[i][j] = r;
                    correlation[j][i] = r;
                }
            }
        }
    }
    // Near-dependent groups: an eigenvalue of the unit-diagonal normal matrix near 0.
    for (k, lam) in eig.eigenvalues.iter().enumerate() {
        if *lam < 1e-8 * eig_max && n > 1 {
            let v = eig.eigenvectors.column(k);
            let group: Vec<usize> = (0..n)
                .filter(|&j| v[j].abs() > 0.2 && !undetermined[j])
                .collect();
            if group.len() >= 2 {
                let names: Vec<&str> = group.iter().map(|&j| free[j].as_str()).collect();
                warnings.push(format!("{}: the data determine only a combination of these (the Jacobian is rank-deficient), so they are not estimated; fix all but one of them.", names.join(", ")));
                for j in group {
                    undetermined[j] = true;
                }
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            if let Some(r) = correlation[i][j]
                && r.abs() > CORRELATION_LIMIT
                && !(undetermined[i] && undetermined[j])
            {
                warnings.push(format!(
                        "{} and {} cannot be told apart from these data (correlation {r:+.4}): only a combination of them is determined, so neither is reported; fix one of them, or measure a channel or frequency range where they act differently.",
                        free[i], free[j]
                    ));
                undetermined[i] = true;
                undetermined[j] = true;
            }
        }
    }
    let mut parameters = BTreeMap::new();
    let mut calibrated = *p;
    for (j, name) in free.iter().enumerate() {
        let value = best.theta[j].exp();
        let se_theta = cov.as_ref().map(|c| c[(j, j)].max(0.0).sqrt());
        let std_error = se_theta.map(|s| s * value).filter(|s| s.is_finite());
        if !undetermined[j]
            && let Some(rel) = se_theta
        {
            if rel > UNDETERMINED_RELATIVE_ERROR {
                warnings.push(format!("{name}: the data do not determine it (one standard error is {:.0} % of the value), so it is not reported.", 100.0 * rel));
                undetermined[j] = true;
            } else if rel > 0.25 {
                warnings.push(format!(
                    "{name} is poorly determined: one standard error is {:.0} % of the value.",
                    100.0 * rel
                ));
            }
        }
        if best.at_bound[j] {
            warnings.push(format!("{name} stopped at its bound (1000 times from its start, or the end of its allowed range): the start is far off, or the data do not hold it."));
        }
        let report = !undetermined[j];
        if report {
            *calibrated.get_mut(*name) = value;
        }
        parameters.insert(
            name.as_str().to_owned(),
            ParameterEstimate {
                estimate: report.then_some(value),
                std_error: if report { std_error } else { None },
                initial: p.get(*name),
                best_fit: value,
                at_bound: best.at_bound[j],
            },
        );
    }
    if all_given && !(0.25..=4.0).contains(&s2) {
        warnings.push(format!(
            "The given noise levels do not match the residuals (chi-square per degree of freedom {s2:.3}, near 1 when they are right); the standard errors are scaled by it."
        ));
    }
    if !best.converged {
        warnings.push(format!(
            "The least squares did not converge ({}): the estimates are where it stopped.",
            best.reason
        ));
    }
    if starts_failed > 0 {
        warnings.push(format!(
            "{starts_failed} of {} starts could not be computed (the model failed there) and were left out.",
            settings.starts
        ));
    }
    if settings.starts > 1 && starts_at_best + starts_failed < settings.starts {
        warnings.push(format!(
            "{} of {} starts reached the best fit; {} stopped in other minima.",
            starts_at_best,
            settings.starts,
            settings.starts - starts_at_best - starts_failed
        ));
    }
    // Residuals that are not noise: a systematic misfit makes neighbouring residuals alike.
    if let Measurement::Time(_) = data {
        let q = with_theta(p, free, &best.theta);
        if let Ok(res) = residuals(&q, data) {
            for (c, r) in channels.iter().zip(&res) {
                let rho = lag1_autocorrelation(r);
                if rho > WHITENESS_LIMIT {
                    warnings.push(format!(
                        "The residuals of {c} are not noise (neighbouring residuals correlate {rho:.2}): the model does not explain these data (a fixed parameter is wrong, or a mechanism is missing), and the standard errors are then too small."
                    ));
                }
            }
        }
    }
    let mut rms_residual = BTreeMap::new();
    let mut noise = BTreeMap::new();
    for (ci, c) in channels.iter().enumerate() {
        rms_residual.insert(c.as_str().to_owned(), (ssr[ci] / counts[ci] as f64).sqrt());
        noise.insert(c.as_str().to_owned(), sigma[ci]);
    }
    let quick = if free.contains(&ParamName::C1) {
        quick_methods_for(data)
            .iter()
            .map(|m| quick_estimate(&calibrated, data, *m, settings.output))
            .collect()
    } else {
        Vec::new()
    };
    Ok(CalibrationReport {
        method: Method::LeastSquares,
        free: free.clone(),
        parameters,
        correlation,
        rms_residual,
        noise,
        noise_estimated: estimated,
        iterations: best.iterations,
        converged: best.converged,
        stop_reason: best.reason.to_owned(),
        starts: settings.starts,
        starts_at_best,
        residual_count: total,
        warnings,
        damping: None,
        quick,
        calibrated,
    })
}

impl CalibrationReport {
    /// The one line a scenario keeps about where `name`'s calibrated value came from:
    /// `calibrated from FILE (least squares, 2.2e4 ± 1.1e2 N s/m)`.
    pub fn source_text(&self, file: &str, name: ParamName) -> String {
        let file: String = file.chars().filter(|c| !c.is_control()).take(120).collect();
        let est = self.parameters.get(name.as_str());
        let figure = match est.and_then(|e| e.estimate.map(|v| (v, e.std_error))) {
            Some((v, Some(se))) => format!(", {v:.4e} ± {se:.2e} {}", name.unit()),
            Some((v, None)) => format!(", {v:.4e} {}", name.unit()),
            None => String::new(),
        };
        format!(
            "calibrated from {file} ({}{figure})",
            self.method.as_str().replace('-', " ")
        )
    }
}
