//! Parameter sweeps: natural frequencies, damping ratios, static deflection and peak receptance of
//! each mass against one parameter over a linear or logarithmic range.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::frf::resonance_peaks;
use crate::modal::ModalAnalysis;
use crate::params::{ParamName, Parameters};

/// Most points one sweep may hold.
pub const MAX_SWEEP_POINTS: usize = 1_000_000;

/// Linear or logarithmic spacing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Evenly spaced values.
    Linear,
    /// Evenly spaced logarithms.
    #[default]
    Logarithmic,
}

/// The results of a sweep, one entry per value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The parameter swept.
    pub parameter: ParamName,
    /// Its values [SI].
    pub values: Vec<f64>,
    /// Undamped natural frequencies, ascending [Hz].
    pub natural_frequencies_hz: Vec<[f64; 3]>,
    /// Damping ratios in the order of the modes.
    pub damping_ratios: Vec<[f64; 3]>,
    /// Static deflection of x1, x2, x3 per newton at m1 [m/N].
    pub static_deflection_m_per_n: Vec<[f64; 3]>,
    /// The largest `|X_i / Fa|` over the three resonances, for x1, x2, x3 [m/N].
    pub peak_receptance_m_per_n: Vec<[f64; 3]>,
}

/// The values of a sweep from `from` to `to` inclusive.
pub fn sweep_values(
    name: ParamName,
    from: f64,
    to: f64,
    points: usize,
    spacing: Spacing,
) -> Result<Vec<f64>, ModelError> {
    name.check(from)
        .map_err(|_| ModelError::out_of_range("from", from, name.allowed()))?;
    name.check(to)
        .map_err(|_| ModelError::out_of_range("to", to, name.allowed()))?;
    if points == 0 || points > MAX_SWEEP_POINTS {
        #[allow(clippy::cast_precision_loss)]
        return Err(ModelError::out_of_range(
            "points",
            points as f64,
            format!("a whole number from 1 to {MAX_SWEEP_POINTS}"),
        ));
    }
    if spacing == Spacing::Logarithmic && (from <= 0.0 || to <= 0.0) {
        return Err(ModelError::out_of_range(
            if from <= 0.0 { "from" } else { "to" },
            if from <= 0.0 { from } else { to },
            "a value greater than 0 for a logarithmic sweep",
        ));
    }
    if points == 1 {
        return Ok(vec![from]);
    }
    #[allow(clippy::cast_precision_loss)]
    let last = (points - 1) as f64;
    let mut v: Vec<f64> = (0..points)
        .map(|i| {
            #[allow(clippy::cast_precision_loss)]
            let u = i as f64 / last;
            match spacing {
                Spacing::Linear => from + (to - from) * u,
                Spacing::Logarithmic => (from.ln() + (to.ln() - from.ln()) * u).exp(),
            }
        })
        .collect();
    v[0] = from;
    v[points - 1] = to;
    Ok(v)
}

impl Sweep {
    /// Runs the sweep. Fails on the first value that makes the system invalid, naming it.
    pub fn new(
        base: &Parameters,
        name: ParamName,
        from: f64,
        to: f64,
        points: usize,
        spacing: Spacing,
    ) -> Result<Self, ModelError> {
        let values = sweep_values(name, from, to, points, spacing)?;
        let n = values.len();
        let mut out = Self {
            parameter: name,
            values: Vec::with_capacity(n),
            natural_frequencies_hz: Vec::with_capacity(n),
            damping_ratios: Vec::with_capacity(n),
            static_deflection_m_per_n: Vec::with_capacity(n),
            peak_receptance_m_per_n: Vec::with_capacity(n),
        };
        for v in values {
            let p = base.with(name, v)?;
            let modal = ModalAnalysis::new(&p)?;
            let peaks = resonance_peaks(&p, &modal);
            let peak = [0, 1, 2].map(|i| peaks.iter().map(|m| m[i].1).fold(0.0, f64::max));
            out.values.push(v);
            out.natural_frequencies_hz
                .push(modal.natural_frequencies_hz);
            out.damping_ratios.push(modal.damping_ratios);
            out.static_deflection_m_per_n
                .push(modal.static_deflection_m_per_n);
            out.peak_receptance_m_per_n.push(peak);
        }
        Ok(out)
    }
}
