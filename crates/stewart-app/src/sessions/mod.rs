//! What the user starts and the app keeps until they drop it: the frozen baseline, the
//! identification run, the calibration, the docking map and the dispersion (the last two also in
//! pieces on workers: [`pieces`]). Written only by the app's `apply`;
//! each records what it was computed from, so a view can say when it no longer matches the model
//! on screen (and offer to compute it again).

pub mod baseline;
pub mod calibration;
pub mod dispersion;
mod frames;
pub mod map;
pub mod pieces;
pub mod stale;
pub mod sysid;

pub use baseline::Baseline;
use calibration::CalibrationSession;
use map::MapState;
pub use stale::stale_sentence;
use sysid::SysidRun;

/// Every session (none is derived from the persisted state: each is started by the user).
#[derive(Debug, Default)]
pub struct Sessions {
    /// The frozen baseline A, if any.
    pub baseline: Option<Baseline>,
    /// The identification view's last run.
    pub sysid: Option<Result<SysidRun, String>>,
    /// The calibrate view's measurement and last run.
    pub calibration: Option<CalibrationSession>,
    /// The docking map, computed a few cells per frame.
    pub docking_map: Option<MapState>,
    /// The docking dispersion, computed a few runs per frame.
    pub dispersion: Option<dispersion::DispersionState>,
}
