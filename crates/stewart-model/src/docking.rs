//! The docking test: a contact event, the ideal docking it should be, and what the facility's hardware in the loop does to it.
//!
//! - [`settings`]: vehicle, contact, facility and loop timing ([`DockingSettings`]).
//! - [`contact`]: the unilateral Kelvin-Voigt contact with its optional capture latch, and the
//!   ideal docking's closed forms ([`IdealImpact`]).
//! - [`engine`]: exact piecewise-linear propagation with matrix exponentials and event location.
//! - [`run`]: the `ideal`, `delay` and `platform` facilities, metrics and time series.
//! - [`stability`]: the latched loop's spectral radius and critical delay.
//! - [`map`]: restitution, its error, peak force ratio and stability over two variables.

pub mod contact;
pub mod engine;
pub mod map;
pub mod run;
pub mod settings;
pub mod stability;

use serde::{Deserialize, Serialize};

pub use contact::{ContactMode, IdealImpact};
pub use engine::{ContactEvent, EventKind};
pub use map::{DockingMap, MapAxis, MapJob, MapVariable, docking_map};
pub use run::{ContactMetrics, DockingSeries, FacilityRun, ServoModel, run_facility};
pub use settings::{DOCKING_NAMES, DockingSettings, Facility};
pub use stability::{LatchedLoop, LatchedStability, latched_loop_stable, latched_stability};

use crate::error::ModelError;
use crate::params::Parameters;

/// A docking run: the facility's emulation, the ideal docking, the latched loop's stability.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DockingRun {
    /// The facility emulated.
    pub facility: Facility,
    /// The ideal docking's metrics.
    pub ideal: ContactMetrics,
    /// The facility's metrics.
    pub emulated: ContactMetrics,
    /// The latched loop's stability figures.
    pub stability: LatchedStability,
    /// The facility's time series with the ideal contact force alongside, when asked for.
    pub series: Option<DockingSeries>,
}

/// Runs `settings.facility` and the ideal docking and analyses the latched loop.
/// `output_dt_s`: the time series' output step, or `None` for the metrics only.
pub fn simulate_docking(
    params: &Parameters,
    settings: &DockingSettings,
    output_dt_s: Option<f64>,
) -> Result<DockingRun, ModelError> {
    let emulated = run_facility(params, settings, settings.facility, output_dt_s)?;
    let ideal = run_facility(params, settings, Facility::Ideal, output_dt_s)?;
    let stability = latched_stability(params, settings)?;
    let series = emulated.series.map(|mut s| {
        s.ideal_contact_force_n = ideal.series.map(|i| i.contact_force_n).unwrap_or_default();
        s
    });
    Ok(DockingRun {
        facility: settings.facility,
        ideal: ideal.metrics,
        emulated: emulated.metrics,
        stability,
        series,
    })
}
