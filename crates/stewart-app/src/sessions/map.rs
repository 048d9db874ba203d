//! The docking map session: the map of one facility over two settings, computed a few cells per
//! frame, with the model and settings it was started from (to say when it no longer matches).

use stewart_model::docking::Pieces as _;
use stewart_model::docking::{DockingMap, DockingSettings, MapJob, PieceResult, WorkSpec};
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
    /// Wall time the page spent computing it so far [ms] (none when workers compute it).
    pub compute_ms: f64,
    /// Wall time from start to done [ms] (NaN while it runs).
    pub wall_ms: f64,
    /// Its id among the jobs handed to workers.
    pub job_id: u64,
    started: web_time::Instant,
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
            wall_ms: f64::NAN,
            job_id: super::pieces::next_job_id(),
            started: web_time::Instant::now(),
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
        self.stop_clock();
    }

    fn stop_clock(&mut self) {
        if self.done && self.wall_ms.is_nan() {
            self.wall_ms = self.started.elapsed().as_secs_f64() * 1e3;
        }
    }

    /// Takes back the pieces out with workers (they are being replaced).
    pub fn requeue_all(&mut self) {
        self.job.reclaim();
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

impl super::pieces::Pieced for MapState {
    fn job_id(&self) -> u64 {
        self.job_id
    }

    fn spec(&self) -> WorkSpec {
        WorkSpec::Map {
            parameters: self.parameters,
            settings: self.settings,
            x: self.axes.x,
            y: self.axes.y,
        }
    }

    fn running(&self) -> bool {
        !self.done
    }

    fn untaken(&self) -> usize {
        self.job.untaken()
    }

    fn take(&mut self, units: usize) -> Option<std::ops::Range<usize>> {
        self.job.take(units)
    }

    fn requeue(&mut self, range: std::ops::Range<usize>) {
        self.job.requeue(range);
    }

    fn put(&mut self, start: usize, result: &PieceResult) -> Result<bool, String> {
        match result {
            PieceResult::Map(cells) => self.job.accept(start, cells).map_err(|e| e.to_string())?,
            PieceResult::Dispersion(_) => {
                return Err("a worker answered a map with a dispersion".to_owned());
            }
        }
        let (done, all) = self.job.progress();
        Ok(done >= all)
    }

    fn settle(&mut self, error: Option<String>) {
        if !self.done {
            self.error = error;
            self.done = true;
        }
        self.stop_clock();
    }
}
