//! Calibration of the model to measurements: grey-box least squares over any chosen free
//! parameters (log scale, bounds, per-channel noise weighting, standard errors, correlations,
//! identifiability in words) and the quick damping estimates that give c1 alone.
//!
//! - [`data`]: channels, time records, frequency responses ([`Measurement`]).
//! - `settings`: the method, free parameters, noise levels, starts, and the limits that judge a fit.
//! - `least_squares`: the grey-box least squares in phases; [`lm`] its Levenberg-Marquardt,
//!   [`model`] the predictions and sensitivities it fits.
//! - [`missing_mode`]: the refit with a mode the model lacks, and the bias it shows.
//! - [`quick`]: the quick damping estimates of c1.
//! - `report`: what a calibration reports; [`synth`]: synthetic measurements.

pub mod adequacy;
pub mod data;
mod least_squares;
pub mod lm;
pub mod missing_mode;
pub mod model;
pub mod quick;
mod report;
mod settings;
pub mod synth;

use std::collections::BTreeMap;

pub use data::{Channel, FrequencyRecord, Measurement, TimeRecord};
pub use least_squares::residuals;
pub use quick::{DampingEstimate, QuickResult, quick_estimate, quick_methods_for};
pub use report::{CalibrationReport, ParameterEstimate};
pub use settings::{
    CORRELATION_LIMIT, CalibrationSettings, MAX_FREE, MAX_STARTS, Method,
    UNDETERMINED_RELATIVE_ERROR,
};

use crate::error::ModelError;
use crate::params::{ParamName, Parameters};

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
                            std_error_white: None,
                            std_error_robust: None,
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
                        model_check: None,
                        standard_errors_shown: "white".to_owned(),
                        robust_bandwidth_lags: None,
                        missing_mode: None,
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
