//! What a calibration reports: each parameter's estimate, correlations, noise levels, warnings.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::adequacy::ModelCheck;
use super::missing_mode::MissingModeRefit;
use super::quick::{DampingEstimate, QuickResult};
use super::settings::Method;
use crate::params::{ParamName, Parameters};

/// One parameter's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterEstimate {
    /// The estimate [SI]; None when the data do not determine it (see the warnings).
    pub estimate: Option<f64>,
    /// One standard error [SI], the one the report shows (see
    /// [`CalibrationReport::standard_errors_shown`]); None when not determined (or for a quick
    /// method).
    pub std_error: Option<f64>,
    /// The white-noise standard error `s sqrt((J'WJ)^-1)` [SI].
    #[serde(default)]
    pub std_error_white: Option<f64>,
    /// The robust (Newey-West sandwich) standard error [SI], for a time record.
    #[serde(default)]
    pub std_error_robust: Option<f64>,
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
    /// The model check of a time record's residuals (see [`super::adequacy`]).
    #[serde(default)]
    pub model_check: Option<ModelCheck>,
    /// Which standard errors `std_error` is: `white` (the residuals pass the model check, or
    /// there is no check) or `robust` (the check rejects: the residuals are correlated).
    #[serde(default = "white")]
    pub standard_errors_shown: String,
    /// The robust covariance's Newey-West bandwidth [lags].
    #[serde(default)]
    pub robust_bandwidth_lags: Option<f64>,
    /// When the model check names a peak none of the model's modes explains: the fit redone
    /// with a mode there, and how far it moves each estimate (see [`super::missing_mode`]).
    #[serde(default, skip_deserializing)]
    pub missing_mode: Option<MissingModeRefit>,
}

fn white() -> String {
    "white".to_owned()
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
