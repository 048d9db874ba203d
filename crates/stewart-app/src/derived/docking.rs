//! The docking view's runs: the chosen facility's run against the ideal docking (with time series and the loop's stability) and every facility's metrics, for one set of parameters and settings.

use stewart_model::docking::{
    Compensator, ContactMetrics, DockingRun, DockingSeries, DockingSettings, Facility,
    run_facility, simulate_docking,
};
use stewart_model::params::Parameters;

/// Output samples of the docking time series (the step is `t_end_s / DOCKING_PLOT_SAMPLES`).
pub const DOCKING_PLOT_SAMPLES: f64 = 2000.0;

/// What the docking view shows of one set of settings.
#[derive(Debug, Clone)]
pub struct DockingData {
    /// The settings these results are of.
    pub settings: DockingSettings,
    /// The chosen facility's run, the ideal docking and the latched loop (the CLI's `stewart dock`).
    pub run: DockingRun,
    /// Every facility's metrics, from ideal to real (the same settings otherwise, without the
    /// compensator: a compensated run is `run.emulated`, shown beside them).
    pub facilities: [(Facility, ContactMetrics); 3],
    /// With a compensator: the chosen facility's time series without it, drawn beside.
    pub uncompensated_series: Option<DockingSeries>,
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
        // The facilities as they are; the compensated run, when there is one, beside them.
        let compensated = run.compensation.is_some();
        let plain = DockingSettings {
            compensator: Compensator::None,
            ..*settings
        };
        let mut facilities = Vec::with_capacity(3);
        let mut uncompensated_series = None;
        for f in Facility::ALL {
            let metrics = if f == settings.facility && !compensated {
                run.emulated.clone()
            } else if f == Facility::Ideal {
                run.ideal.clone()
            } else {
                // The compensated facility without its compensator: with its series, to draw.
                let output = (f == settings.facility).then_some(dt);
                let plain_run =
                    run_facility(params, &plain, f, output).map_err(|e| e.to_string())?;
                if f == settings.facility {
                    uncompensated_series = plain_run.series;
                }
                plain_run.metrics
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
            uncompensated_series,
            compute_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}
