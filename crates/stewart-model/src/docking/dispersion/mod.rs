//! Dispersions of a docking test: any docking setting or model parameter drawn from a
//! distribution (and a calibrated set as a multivariate normal with the calibration's
//! covariance), sampled pseudo-randomly or by a scrambled Sobol sequence, each sample one run of
//! the facility against the ideal docking; the metrics' statistics, the probability of capture,
//! the worst case, the sensitivities and a capture envelope over two inputs.
//!
//! - [`distribution`]: the inputs' distributions and inverse distribution functions.
//! - [`sampling`]: the unit points, reproducible from (seed, index).
//! - [`statistics`]: summaries, Wilson intervals, rank correlations, Sobol indices.
//! - `inputs`: what varies and how ([`DispersionSettings`]); `sample`: one sample's run;
//!   `report`: what it reports.
//! - `calibrated`: a calibration report's estimates and covariance as one input.
//! - `campaign`: the runs (all cores natively, or a few per frame: [`DispersionJob`]) and the
//!   report; `envelope`: the capture envelope.

mod calibrated;
mod campaign;
pub mod distribution;
mod envelope;
mod inputs;
mod report;
mod sample;
pub mod sampling;
pub mod statistics;

pub use calibrated::CalibratedSet;
pub use campaign::{DispersionJob, DispersionUnit, run_dispersion};
pub use distribution::Distribution;
pub use inputs::{
    CONTACT_SPREAD, DispersionSettings, EnvelopeSpec, IDSS_CLOSING_RATE_M_S, MAX_DISPERSION_RUNS,
    MAX_INPUTS, METRICS, Sensitivity, VariedInput, presets,
};
pub use report::{DispersionReport, Envelope, InputReport, Worst};
pub use sample::{Outcome, against_ideal, apply, evaluate};
pub use sampling::Sampling;
