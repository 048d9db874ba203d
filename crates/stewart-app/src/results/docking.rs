//! The docking view's data: the chosen facility's run against the ideal docking (with time series and the latched loop's stability), every facility's metrics, and the map computed a few cells per frame.

use stewart_model::docking::{
    ContactMetrics, DockingMap, DockingRun, DockingSettings, Facility, MapJob, run_facility,
    simulate_docking,
};
use stewart_model::params::Parameters;

/// Output samples of the docking time series (the step is `t_end_s / DOCKING_PLOT_SAMPLES`).
pub const DOCKING_PLOT_SAMPLES: f64 = 2000.0;

/// The least wall time a frame spends on map cells [ms] (more when frames are slow: see the app).
pub const MAP_FRAME_BUDGET_MS: f64 = 12.0;

/// What the docking view shows of one set of settings.
#[derive(Debug, Clone)]
pub struct DockingData {
    /// The settings these results are of.
    pub settings: DockingSettings,
    /// The chosen facility's run, the ideal docking and the latched loop (the CLI's `stewart dock`).
    pub run: DockingRun,
    /// Every facility's metrics, from ideal to real (the same settings otherwise).
    pub facilities: [(Facility, ContactMetrics); 3],
    /// Wall time of this computation [ms].
    pub compute_ms: f64,
}

impl DockingData {
    /// Runs the chosen facility with its time series, the ideal docking, the stability analysis
    /// and the other two facilities' metrics.
    pub fn compute(params: &Parameters, settings: &DockingSettings) -> Result<Self, String> {
        let start = web_time::Instant::now();
        let dt = settings.t_end_s / DOCKING_PLOT_SAMPLES;
        let run = simulate_docking(params, settings, Some(dt)).map_err(|e| e.to_string())?;
        let mut facilities = Vec::with_capacity(3);
        for f in Facility::ALL {
            let metrics = if f == settings.facility {
                run.emulated.clone()
            } else if f == Facility::Ideal {
                run.ideal.clone()
            } else {
                run_facility(params, settings, f, None)
                    .map_err(|e| e.to_string())?
                    .metrics
            };
            facilities.push((f, metrics));
        }
        let facilities: [(Facility, ContactMetrics); 3] = facilities
            .try_into()
            .map_err(|_| "internal: three facilities expected".to_owned())?;
        Ok(Self {
            settings: *settings,
            run,
            facilities,
            compute_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// The map, while it is computed and once it is done.
#[derive(Debug, Clone)]
pub struct MapState {
    /// The job (its map fills in as it advances).
    job: MapJob,
    /// The settings it was started with.
    pub settings: DockingSettings,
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
        axes: &crate::state::DockingMapSettings,
    ) -> Result<Self, String> {
        let job = MapJob::new(params, settings, &axes.x, &axes.y).map_err(|e| e.to_string())?;
        Ok(Self {
            job,
            settings: *settings,
            done: false,
            error: None,
            compute_ms: 0.0,
        })
    }

    /// Computes cells for about `budget_ms` of wall time (at least one).
    pub fn advance(&mut self, budget_ms: f64) {
        if self.done {
            return;
        }
        let start = web_time::Instant::now();
        loop {
            match self.job.advance(1) {
                Ok(true) => {
                    self.done = true;
                    break;
                }
                Ok(false) => {}
                Err(e) => {
                    self.error = Some(e.to_string());
                    self.done = true;
                    break;
                }
            }
            if start.elapsed().as_secs_f64() * 1e3 >= budget_ms {
                break;
            }
        }
        self.compute_ms += start.elapsed().as_secs_f64() * 1e3;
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
}
