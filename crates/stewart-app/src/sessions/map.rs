//! The docking map session: the map of one facility over two settings, computed a few cells per
//! frame, with the model and settings it was started from (to say when it no longer matches).

use stewart_model::docking::{DockingMap, DockingSettings, MapJob};
use stewart_model::params::Parameters;

use crate::state::DockingMapSettings;

/// The least wall time a frame spends on map cells [ms] (more when frames are slow: see the app).
pub const MAP_FRAME_BUDGET_MS: f64 = 12.0;

/// The map, while it is computed and once it is done.
#[derive(Debug, Clone)]
pub struct MapState {
    /// The job (its map fills in as it advances).
    job: MapJob,
    /// The model it was started from.
    pub parameters: Parameters,
    /// The settings it was started with.
    pub settings: DockingSettings,
    /// The axes and quantity it was started with.
    pub axes: DockingMapSettings,
    /// Complete.
    pub done: bool,
    /// Why it stopped, if it failed.
    pub error: Option<String>,
    /// Wall time spent on it so far [ms].
    pub compute_ms: f64,
}

impl MapState {
    /// Prepares a map (validates the axes and the corner cells).
    pub fn start(
        params: &Parameters,
        settings: &DockingSettings,
        axes: &DockingMapSettings,
    ) -> Result<Self, String> {
        let job = MapJob::new(params, settings, &axes.x, &axes.y).map_err(|e| e.to_string())?;
        Ok(Self {
            job,
            parameters: *params,
            settings: *settings,
            axes: *axes,
            done: false,
            error: None,
            compute_ms: 0.0,
        })
    }

    /// Computes cells for about `budget_ms` of wall time (at least one).
    pub fn advance(&mut self, budget_ms: f64) {
        let job = &mut self.job;
        super::frames::advance_for(
            budget_ms,
            &mut self.done,
            &mut self.error,
            &mut self.compute_ms,
            || job.advance(1).map_err(|e| e.to_string()),
        );
    }

    /// Computes the remaining cells at once (tests and the web handle).
    pub fn finish(&mut self) {
        while !self.done {
            self.advance(f64::INFINITY);
        }
    }

    /// Cells done and in all.
    pub fn progress(&self) -> (usize, usize) {
        self.job.progress()
    }

    /// The map (cells not yet computed are empty).
    pub fn map(&self) -> &DockingMap {
        self.job.map()
    }

    /// What differs between the inputs it was started from and `persisted` (empty: it is
    /// current). The map's colour choice is not an input: any quantity is drawn from the same cells.
    pub fn stale_against(&self, persisted: &crate::state::Persisted) -> Vec<String> {
        let mut changes =
            super::stale::parameter_changes(&self.parameters, &persisted.scenario.parameters);
        changes.extend(super::stale::docking_changes(
            &self.settings,
            &persisted.scenario.docking,
        ));
        let now = &persisted.docking_map;
        if self.axes.x != now.x || self.axes.y != now.y {
            changes.push("the map's axes".to_owned());
        }
        changes
    }
}
