//! Dispersions of a docking test: any docking setting or model parameter drawn from a
//! distribution (and a calibrated set as a multivariate normal with the calibration's
//! covariance), sampled pseudo-randomly or by a scrambled Sobol sequence, each sample one run of
//! the facility against the ideal docking; the metrics' statistics, the probability of capture,
//! the worst case, the sensitivities and a capture envelope over two inputs.
//!
//! - [`distribution`]: the inputs' distributions and inverse distribution functions.
//! - [`sampling`]: the unit points, reproducible from (seed, index).
//! - [`statistics`]: summaries, Wilson intervals, rank correlations, Sobol indices.
//! - `calibrated`: a calibration report's estimates and covariance as one input.
//! - `campaign`: the runs (all cores natively, or a few per frame: [`DispersionJob`]) and the
//!   report; `envelope`: the capture envelope.

mod calibrated;
mod campaign;
pub mod distribution;
mod envelope;
pub mod sampling;
pub mod statistics;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use calibrated::CalibratedSet;
pub use campaign::{DispersionJob, run_dispersion};
pub use distribution::Distribution;
pub use sampling::Sampling;
use statistics::{Proportion, Summary};

use super::run::run_facility;
use super::settings::{DOCKING_NAMES, DockingSettings, Facility};
use crate::error::ModelError;
use crate::names::Named as _;
use crate::params::{ParamName, Parameters};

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
struct Group {
    name: String,
    dims: std::ops::Range<usize>,
}

impl DispersionSettings {
    /// The groups of unit dimensions, in order: each non-fixed input, then the calibrated set.
    fn groups(&self) -> Vec<Group> {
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

    fn dimensions(&self) -> usize {
        self.groups().last().map_or(0, |g| g.dims.end)
    }

    /// Runs per sample: 1, or `groups + 2` for Sobol indices.
    fn runs_per_sample(&self) -> usize {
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
    fn values(&self, u: impl Fn(usize) -> f64) -> Vec<(String, f64)> {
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

/// What one run gives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The emulated restitution (None: latched or not released).
    pub restitution: Option<f64>,
    /// Emulated minus ideal restitution.
    pub restitution_error: Option<f64>,
    /// The emulated peak contact force [N].
    pub peak_contact_force_n: f64,
    /// Emulated over ideal peak force.
    pub peak_force_ratio: Option<f64>,
    /// Contact duration [s].
    pub contact_duration_s: f64,
    /// Energy after over before.
    pub energy_ratio: f64,
    /// Whether the latch closed.
    pub captured: bool,
    /// The first touch [s].
    pub first_contact_s: Option<f64>,
    /// The loop's stability verdict, when asked.
    pub stable: Option<bool>,
}

impl Outcome {
    /// A metric by its name in [`METRICS`].
    pub fn metric(&self, name: &str) -> Option<f64> {
        match name {
            "restitution" => self.restitution,
            "restitution_error" => self.restitution_error,
            "peak_contact_force_n" => Some(self.peak_contact_force_n),
            "peak_force_ratio" => self.peak_force_ratio,
            "contact_duration_s" => Some(self.contact_duration_s),
            "energy_ratio" => Some(self.energy_ratio),
            _ => None,
        }
    }
}

/// The model and settings with `values` put in.
pub fn apply(
    params: &Parameters,
    settings: &DockingSettings,
    values: &[(String, f64)],
) -> Result<(Parameters, DockingSettings), ModelError> {
    let mut p = *params;
    let mut s = *settings;
    for (name, v) in values {
        if !s.set(name, *v)? {
            let pn = ParamName::parse(name)?;
            p = p.with(pn, *v)?;
        }
    }
    s.validate()?;
    Ok((p, s))
}

/// One run of the facility and the ideal docking at `values`.
pub fn evaluate(
    params: &Parameters,
    settings: &DockingSettings,
    values: &[(String, f64)],
    stability: bool,
) -> Result<Outcome, ModelError> {
    let (p, s) = apply(params, settings, values)?;
    let e = run_facility(&p, &s, s.facility, None)?.metrics;
    let i = if s.facility == Facility::Ideal {
        e.clone()
    } else {
        run_facility(&p, &s, Facility::Ideal, None)?.metrics
    };
    Ok(Outcome {
        restitution: e.restitution,
        restitution_error: match (e.restitution, i.restitution) {
            (Some(a), Some(b)) => Some(a - b),
            _ => None,
        },
        peak_contact_force_n: e.peak_contact_force_n,
        peak_force_ratio: (i.peak_contact_force_n > 0.0)
            .then(|| e.peak_contact_force_n / i.peak_contact_force_n),
        contact_duration_s: e.contact_duration_s,
        energy_ratio: e.energy_ratio,
        captured: e.latched,
        first_contact_s: e.first_contact_s,
        stable: if stability {
            Some(super::stability::loop_stable(&p, &s)?)
        } else {
            None
        },
    })
}

/// What is reported of one input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputReport {
    /// Its distribution as given (`uniform:0.05:0.1`, or `calibrated` for the set's members).
    pub distribution: String,
    /// The samples' mean.
    pub sample_mean: f64,
    /// The samples' standard deviation.
    pub sample_sd: f64,
}

/// The worst case found: loadable as one run (`set`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// The metric.
    pub metric: String,
    /// Its value there.
    pub value: f64,
    /// The base sample's index.
    pub index: usize,
    /// The inputs.
    pub inputs: BTreeMap<String, f64>,
    /// The same as `--set NAME=VALUE` arguments.
    pub set: Vec<String>,
}

/// A capture envelope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The x input.
    pub x_name: String,
    /// The y input.
    pub y_name: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// Captured per cell, rows over y.
    pub captured: Vec<Vec<bool>>,
    /// Where capture changes along x, per row that has a change: `[x, y]` to 1e-4 of a cell.
    pub boundary: Vec<[f64; 2]>,
}

/// Everything a dispersion reports (the CLI's `--json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DispersionReport {
    /// Base samples.
    pub samples: usize,
    /// `random` or `sobol`.
    pub sampling: Sampling,
    /// The seed.
    pub seed: u64,
    /// The facility.
    pub facility: Facility,
    /// Runs made (two facilities' runs count as one).
    pub runs: usize,
    /// Each input.
    pub inputs: BTreeMap<String, InputReport>,
    /// Each metric's statistics.
    pub metrics: BTreeMap<String, Summary>,
    /// The first touch's statistics.
    pub first_contact_s: Option<Summary>,
    /// The probability of capture (the latch closing).
    pub capture_probability: Proportion,
    /// The probability that the loop is stable, when asked.
    pub stable_probability: Option<Proportion>,
    /// Each metric's sensitivity to each input (or group).
    pub sensitivity: BTreeMap<String, BTreeMap<String, Option<f64>>>,
    /// How it was estimated.
    pub sensitivity_method: String,
    /// The worst case.
    pub worst: Option<Worst>,
    /// The capture envelope, when asked.
    pub envelope: Option<Envelope>,
    /// Everything needed to repeat it.
    pub settings: DispersionSettings,
}
