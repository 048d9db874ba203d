//! What a calibration is asked for: the method, the free parameters, noise levels, starts, and
//! the limits that judge its result.

use serde::{Deserialize, Serialize};

use super::data::Channel;
use crate::error::ModelError;
use crate::names::Named;
use crate::params::{ParamName, Parameters};

/// Most free parameters (all eight).
pub const MAX_FREE: usize = 8;
/// Most starts of the least squares.
pub const MAX_STARTS: usize = 50;
/// Above this |correlation| two estimates cannot be told apart.
pub const CORRELATION_LIMIT: f64 = 0.995;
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
