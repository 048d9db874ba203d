//! One sample's run: the inputs put into the model and the settings, the facility's run and the
//! ideal docking's, and the outcome the statistics read.

use serde::{Deserialize, Serialize};

use crate::docking::run::run_facility;
use crate::docking::settings::{DockingSettings, Facility};
use crate::error::ModelError;
use crate::names::Named as _;
use crate::params::{ParamName, Parameters};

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

/// One run of the facility and the ideal docking at `values`, and with `stability` the loop's
/// verdict.
pub fn evaluate(
    params: &Parameters,
    settings: &DockingSettings,
    values: &[(String, f64)],
    stability: bool,
) -> Result<Outcome, ModelError> {
    let (p, s) = apply(params, settings, values)?;
    let mut o = against_ideal(&p, &s)?;
    if stability {
        o.stable = Some(crate::docking::stability::loop_stable(&p, &s)?);
    }
    Ok(o)
}

/// The facility's run (metrics only) against the ideal docking's, at exactly `p` and `s` (what a
/// map cell and a dispersion sample both make); `stable` is left unknown.
pub fn against_ideal(p: &Parameters, s: &DockingSettings) -> Result<Outcome, ModelError> {
    let e = run_facility(p, s, s.facility, None)?.metrics;
    let i = if s.facility == Facility::Ideal {
        e.clone()
    } else {
        run_facility(p, s, Facility::Ideal, None)?.metrics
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
        stable: None,
    })
}
