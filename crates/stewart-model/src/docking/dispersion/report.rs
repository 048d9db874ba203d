//! What a dispersion reports: each input's samples, each metric's statistics, the probabilities,
//! the sensitivities, the worst case and the capture envelope.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::inputs::DispersionSettings;
use super::sampling::Sampling;
use super::statistics::{Proportion, Summary};
use crate::docking::settings::Facility;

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
    pub sensitivity: BTreeMap<String, BTreeMap<String, super::statistics::InputSensitivity>>,
    /// How it was estimated.
    pub sensitivity_method: String,
    /// The worst case.
    pub worst: Option<Worst>,
    /// The capture envelope, when asked.
    pub envelope: Option<Envelope>,
    /// Everything needed to repeat it.
    pub settings: DispersionSettings,
}
