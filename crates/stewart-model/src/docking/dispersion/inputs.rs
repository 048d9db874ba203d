//! What a dispersion varies and how: the inputs and their distributions (or the presets), a
//! calibrated set, the samples, the sampling, the sensitivity method, the envelope; each sample's
//! inputs from its unit point.

use serde::{Deserialize, Serialize};

use super::calibrated::CalibratedSet;
use super::distribution::{self, Distribution};
use super::sampling::{self, Sampling};
use crate::docking::settings::{DOCKING_NAMES, DockingSettings};
use crate::error::ModelError;
use crate::names::Named as _;
use crate::params::ParamName;

/// The most runs one dispersion may ask for (samples times runs per sample, plus the envelope).
pub const MAX_DISPERSION_RUNS: usize = 1_000_000;

/// The most inputs varied at once.
pub const MAX_INPUTS: usize = 32;

/// The metrics summarised, by their JSON names.
pub const METRICS: [&str; 6] = [
    "restitution",
    "restitution_error",
    "peak_contact_force_n",
    "peak_force_ratio",
    "contact_duration_s",
    "energy_ratio",
];

/// The IDSS closing rate, 0.05 to 0.10 m/s (a preset).
pub const IDSS_CLOSING_RATE_M_S: (f64, f64) = (0.05, 0.10);

/// The assumed spread of the contact's stiffness and damping, +-30 % (a preset: no public
/// source gives it).
pub const CONTACT_SPREAD: f64 = 0.30;

/// One varied input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariedInput {
    /// A docking setting ([`DOCKING_NAMES`]) or a model parameter (`m1` ... `c1`).
    pub name: String,
    /// Its distribution.
    pub distribution: Distribution,
}

impl VariedInput {
    /// Parses `NAME=DIST` (see [`Distribution::parse`]).
    pub fn parse(text: &str) -> Result<Self, ModelError> {
        let (name, spec) = text.split_once('=').ok_or_else(|| {
            ModelError::parse(
                "--vary",
                format!(
                    "'{text}' is not NAME=DIST ({})",
                    distribution::DISTRIBUTION_FORMS
                ),
            )
        })?;
        let name = name.trim();
        check_name(name)?;
        Ok(Self {
            name: name.to_owned(),
            distribution: Distribution::parse(name, spec)?,
        })
    }
}

/// The presets: the IDSS closing rate, and the contact's stiffness and damping +-30 % around
/// `settings`' values (assumed).
pub fn presets(settings: &DockingSettings) -> Vec<VariedInput> {
    let around = |v: f64| Distribution::Uniform {
        lo: v * (1.0 - CONTACT_SPREAD),
        hi: v * (1.0 + CONTACT_SPREAD),
    };
    vec![
        VariedInput {
            name: "closing_velocity_m_s".to_owned(),
            distribution: Distribution::Uniform {
                lo: IDSS_CLOSING_RATE_M_S.0,
                hi: IDSS_CLOSING_RATE_M_S.1,
            },
        },
        VariedInput {
            name: "contact_stiffness_n_per_m".to_owned(),
            distribution: around(settings.contact_stiffness_n_per_m),
        },
        VariedInput {
            name: "contact_damping_n_s_per_m".to_owned(),
            distribution: around(settings.contact_damping_n_s_per_m),
        },
    ]
}

/// Whether `name` can be varied: a docking setting or a model parameter.
fn check_name(name: &str) -> Result<(), ModelError> {
    let lower = name.trim().to_ascii_lowercase();
    if DOCKING_NAMES.contains(&lower.as_str()) || ParamName::find(&lower).is_some() {
        Ok(())
    } else {
        Err(ModelError::parse(
            format!("--vary {name}"),
            format!(
                "not a docking setting ({}) or a model parameter (m1, m2, m3, k1, k2, k3, k4, c1)",
                DOCKING_NAMES.join(", ")
            ),
        ))
    }
}

/// How the sensitivities are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensitivity {
    /// Spearman rank correlations of each input with each metric, from the samples themselves.
    #[default]
    RankCorrelation,
    /// First-order Sobol indices by pick-freeze: `samples (groups + 2)` runs.
    Sobol,
}

/// A capture envelope: capture over a grid of two inputs' spans (the others at their medians),
/// with the boundary found by bisection along x in each row.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnvelopeSpec {
    /// The x input (one of the varied).
    pub x: String,
    /// The y input.
    pub y: String,
    /// Points per axis (2 to 101).
    pub points: usize,
}

/// Everything a dispersion needs beyond the base model and settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DispersionSettings {
    /// The varied inputs.
    pub inputs: Vec<VariedInput>,
    /// A calibrated set, drawn as one multivariate normal.
    pub calibrated: Option<CalibratedSet>,
    /// Samples (base points).
    pub samples: usize,
    /// Random or Sobol.
    pub sampling: Sampling,
    /// The seed.
    pub seed: u64,
    /// How the sensitivities are estimated.
    pub sensitivity: Sensitivity,
    /// The metric whose largest value is the worst case (`restitution_error`: its magnitude).
    pub worst_metric: String,
    /// Also the loop's stability verdict per sample (one root count per configuration).
    pub stability: bool,
    /// A capture envelope.
    pub envelope: Option<EnvelopeSpec>,
}

impl Default for DispersionSettings {
    fn default() -> Self {
        Self {
            inputs: Vec::new(),
            calibrated: None,
            samples: 1000,
            sampling: Sampling::Random,
            seed: 1,
            sensitivity: Sensitivity::RankCorrelation,
            worst_metric: "peak_contact_force_n".to_owned(),
            stability: false,
            envelope: None,
        }
    }
}

/// One group of unit dimensions: an input, or the calibrated set (its parameters together).
#[derive(Debug, Clone)]
pub(super) struct Group {
    pub(super) name: String,
    pub(super) dims: std::ops::Range<usize>,
}

impl DispersionSettings {
    /// The groups of unit dimensions, in order: each non-fixed input, then the calibrated set.
    pub(super) fn groups(&self) -> Vec<Group> {
        let mut d = 0;
        let mut out = Vec::new();
        for i in &self.inputs {
            let k = i.distribution.dimensions();
            if k > 0 {
                out.push(Group {
                    name: i.name.clone(),
                    dims: d..d + k,
                });
                d += k;
            }
        }
        if let Some(c) = &self.calibrated {
            out.push(Group {
                name: format!("calibrated ({})", c.names.join(", ")),
                dims: d..d + c.names.len(),
            });
        }
        out
    }

    pub(super) fn dimensions(&self) -> usize {
        self.groups().last().map_or(0, |g| g.dims.end)
    }

    /// Runs per sample: 1, or `groups + 2` for Sobol indices.
    pub(super) fn runs_per_sample(&self) -> usize {
        match self.sensitivity {
            Sensitivity::RankCorrelation => 1,
            Sensitivity::Sobol => self.groups().len() + 2,
        }
    }

    /// Checks the settings: names, counts, limits, the envelope's inputs.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.inputs.is_empty() && self.calibrated.is_none() {
            return Err(ModelError::parse(
                "--vary",
                "nothing is varied: give --vary NAME=DIST (or --calibration REPORT.json)",
            ));
        }
        if self.inputs.len() > MAX_INPUTS {
            return Err(ModelError::TooLarge {
                what: "varied inputs".to_owned(),
                requested: format!("{}", self.inputs.len()),
                limit: format!("{MAX_INPUTS}"),
            });
        }
        let mut seen = std::collections::BTreeSet::new();
        for i in &self.inputs {
            check_name(&i.name)?;
            i.distribution.validate(&i.name)?;
            if !seen.insert(i.name.to_ascii_lowercase()) {
                return Err(ModelError::parse(
                    format!("--vary {}", i.name),
                    "given twice: vary each input once",
                ));
            }
        }
        if let Some(c) = &self.calibrated {
            c.validate()?;
            for n in &c.names {
                if seen.contains(n) {
                    return Err(ModelError::parse(
                        format!("--vary {n}"),
                        "is also in the calibrated set: vary it once",
                    ));
                }
            }
        }
        if self.samples < 2 {
            return Err(ModelError::out_of_range(
                "samples",
                self.samples as f64,
                "at least 2",
            ));
        }
        let dims = self.dimensions();
        let needed = if self.sensitivity == Sensitivity::Sobol {
            2 * dims
        } else {
            dims
        };
        if needed > sampling::MAX_DIMENSIONS {
            return Err(ModelError::TooLarge {
                what: "random dimensions".to_owned(),
                requested: format!("{needed}"),
                limit: format!("{}", sampling::MAX_DIMENSIONS),
            });
        }
        if self.sampling == Sampling::Sobol && self.samples > sampling::MAX_SOBOL_SAMPLES {
            return Err(ModelError::out_of_range(
                "samples",
                self.samples as f64,
                format!("at most {} with --sobol", sampling::MAX_SOBOL_SAMPLES),
            ));
        }
        let runs = self.samples.saturating_mul(self.runs_per_sample());
        if runs > MAX_DISPERSION_RUNS {
            return Err(ModelError::TooLarge {
                what: "dispersion runs".to_owned(),
                requested: format!("{runs}"),
                limit: format!("{MAX_DISPERSION_RUNS}"),
            });
        }
        if !METRICS.contains(&self.worst_metric.as_str()) {
            return Err(ModelError::parse(
                "worst metric",
                format!("'{}' is none of {}", self.worst_metric, METRICS.join(", ")),
            ));
        }
        if let Some(e) = &self.envelope {
            for n in [&e.x, &e.y] {
                if !self
                    .inputs
                    .iter()
                    .any(|i| i.name == *n && i.distribution.dimensions() > 0)
                {
                    return Err(ModelError::parse(
                        "--envelope",
                        format!("{n} is not one of the varied inputs"),
                    ));
                }
            }
            if e.x == e.y {
                return Err(ModelError::parse(
                    "--envelope",
                    "x and y are the same input: choose two",
                ));
            }
            if !(2..=101).contains(&e.points) {
                return Err(ModelError::out_of_range(
                    "--envelope points",
                    e.points as f64,
                    "2 to 101",
                ));
            }
        }
        Ok(())
    }

    /// The inputs' values at a point whose unit coordinates `u(dim)` gives.
    pub(super) fn values(&self, u: impl Fn(usize) -> f64) -> Vec<(String, f64)> {
        let mut d = 0;
        let mut out = Vec::new();
        for i in &self.inputs {
            let v = if i.distribution.dimensions() > 0 {
                let v = i.distribution.quantile(u(d));
                d += 1;
                v
            } else {
                i.distribution.quantile(0.5)
            };
            out.push((i.name.clone(), v));
        }
        if let Some(c) = &self.calibrated {
            let z: Vec<f64> = (0..c.names.len())
                .map(|j| distribution::normal_quantile(u(d + j)))
                .collect();
            for (name, v) in c.names.iter().zip(c.draw(&z)) {
                out.push((name.clone(), v));
            }
        }
        out
    }

    /// The inputs of base sample `index` (what the worst case and a reproduction load).
    pub fn sample(&self, index: usize) -> Vec<(String, f64)> {
        self.values(|d| sampling::unit(self.sampling, self.seed, index, d))
    }
}
