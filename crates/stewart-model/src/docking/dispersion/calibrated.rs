//! A calibration's estimates and their covariance as one input of a dispersion: a multivariate
//! normal drawn by its Cholesky factor, from the standard errors the report shows (robust when
//! its model check rejects) and the correlations.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::calibrate::CalibrationReport;
use crate::error::ModelError;
use crate::names::Named as _;
use crate::params::{ParamName, Parameters};

/// Relative difference beyond which a fixed parameter of the report's model and of the model
/// being dispersed make them different models.
const SAME_MODEL_TOLERANCE: f64 = 1e-9;

/// The calibrated parameters as a multivariate normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibratedSet {
    /// The parameters (`c1`, `k4` ...).
    pub names: Vec<String>,
    /// Their estimates [SI].
    pub mean: Vec<f64>,
    /// Their covariance [SI^2].
    pub covariance: Vec<Vec<f64>>,
    /// Which standard errors it was made from (`white` or `robust`).
    pub standard_errors: String,
    /// The model the report was calibrated on (its fixed parameters must be the model's).
    pub model: Parameters,
}

impl CalibratedSet {
    /// The set a report gives: its estimates, the standard errors it shows and their
    /// correlations.
    pub fn from_report(report: &CalibrationReport) -> Result<Self, ModelError> {
        let field = "--calibration";
        let mut names = Vec::new();
        let mut mean = Vec::new();
        let mut se = Vec::new();
        for name in &report.free {
            let e = report.parameters.get(name.as_str()).ok_or_else(|| {
                ModelError::parse(field, format!("the report has no estimate of {name}"))
            })?;
            let (Some(v), Some(s)) = (e.estimate, e.std_error) else {
                return Err(ModelError::parse(
                    field,
                    format!(
                        "the report gives {name} no estimate with a standard error (not determined by its data?)"
                    ),
                ));
            };
            names.push(name.as_str().to_owned());
            mean.push(v);
            se.push(s);
        }
        let k = names.len();
        if k == 0 {
            return Err(ModelError::parse(
                field,
                "the report has no free parameters",
            ));
        }
        if report.correlation.len() != k || report.correlation.iter().any(|r| r.len() != k) {
            return Err(ModelError::parse(
                field,
                format!("the report's correlation matrix is not {k} x {k}"),
            ));
        }
        let mut covariance = vec![vec![0.0; k]; k];
        for i in 0..k {
            for j in 0..k {
                let r = report.correlation[i][j].ok_or_else(|| {
                    ModelError::parse(
                        field,
                        format!(
                            "the report's correlation of {} and {} is undefined",
                            names[i], names[j]
                        ),
                    )
                })?;
                covariance[i][j] = r * se[i] * se[j];
            }
        }
        let set = Self {
            names,
            mean,
            covariance,
            standard_errors: report.standard_errors_shown.clone(),
            model: report.calibrated,
        };
        set.validate()?;
        Ok(set)
    }

    /// Checks the names, the sizes, finite numbers and a positive definite covariance.
    pub fn validate(&self) -> Result<(), ModelError> {
        let field = "--calibration";
        let k = self.names.len();
        for n in &self.names {
            ParamName::parse(n)?;
        }
        if self.mean.len() != k
            || self.covariance.len() != k
            || self.covariance.iter().any(|r| r.len() != k)
        {
            return Err(ModelError::parse(
                field,
                format!("{k} parameters need {k} means and a {k} x {k} covariance"),
            ));
        }
        if self
            .mean
            .iter()
            .chain(self.covariance.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Err(ModelError::parse(
                field,
                "the means and covariance must be finite",
            ));
        }
        if self.cholesky().is_none() {
            return Err(ModelError::parse(
                field,
                "the covariance is not positive definite (a correlation of +-1, or a zero standard error)",
            ));
        }
        Ok(())
    }

    fn cholesky(&self) -> Option<DMatrix<f64>> {
        let k = self.names.len();
        let c = DMatrix::from_fn(k, k, |i, j| {
            0.5 * (self.covariance[i][j] + self.covariance[j][i])
        });
        c.cholesky().map(|ch| ch.l())
    }

    /// Refuses a model whose fixed parameters differ from the report's: the estimates belong
    /// to that model.
    pub fn check_model(&self, params: &Parameters) -> Result<(), ModelError> {
        for name in ParamName::ALL {
            if self.names.iter().any(|n| n == name.as_str()) {
                continue;
            }
            let (a, b) = (self.model.get(name), params.get(name));
            if (a - b).abs() > SAME_MODEL_TOLERANCE * a.abs().max(b.abs()) {
                return Err(ModelError::parse(
                    "--calibration",
                    format!(
                        "the report was calibrated on another model: its {name} is {a:e} {}, this model's {b:e}",
                        name.unit()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `mean + L z` for standard normal `z`.
    pub fn draw(&self, z: &[f64]) -> Vec<f64> {
        let k = self.names.len();
        let Some(l) = self.cholesky() else {
            return self.mean.clone();
        };
        let x = l * DVector::from_column_slice(&z[..k]);
        self.mean.iter().zip(x.iter()).map(|(m, d)| m + d).collect()
    }
}
