//! The docking dispersion session: the chosen inputs drawn over many runs of the facility against
//! the ideal docking, a few runs per frame, with the model and settings it was started from.

use stewart_model::calibrate::CalibrationReport;
use stewart_model::docking::Pieces as _;
use stewart_model::docking::dispersion::{
    CalibratedSet, DispersionJob, DispersionReport, DispersionSettings, EnvelopeSpec, Sampling,
    Sensitivity, presets,
};
use stewart_model::docking::{DockingSettings, PieceResult, WorkSpec};
use stewart_model::params::Parameters;

use crate::state::{DispersionChoices, MAX_APP_DISPERSION_SAMPLES, MAX_APP_ENVELOPE_POINTS};

/// The dispersion the choices ask for: the presets chosen and, when asked and given, the
/// calibration's set.
pub fn dispersion_settings(
    choices: &DispersionChoices,
    settings: &DockingSettings,
    calibration: Option<&CalibrationReport>,
) -> Result<DispersionSettings, String> {
    let all = presets(settings);
    let mut inputs = Vec::new();
    if choices.closing_rate {
        inputs.extend(
            all.iter()
                .filter(|i| i.name == "closing_velocity_m_s")
                .cloned(),
        );
    }
    if choices.contact {
        inputs.extend(
            all.iter()
                .filter(|i| i.name.starts_with("contact_"))
                .cloned(),
        );
    }
    let calibrated = match (choices.calibrated, calibration) {
        (true, Some(r)) => Some(CalibratedSet::from_report(r).map_err(|e| e.to_string())?),
        (true, None) => {
            return Err(
                "there is no calibration to draw from: run one in the Calibrate view".to_owned(),
            );
        }
        (false, _) => None,
    };
    if !(2..=MAX_APP_DISPERSION_SAMPLES).contains(&choices.samples) {
        return Err(format!(
            "samples must be 2 to {MAX_APP_DISPERSION_SAMPLES}, not {}",
            choices.samples
        ));
    }
    let envelope = match choices.envelope_points {
        0 => None,
        n if !(3..=MAX_APP_ENVELOPE_POINTS).contains(&n) => {
            return Err(format!(
                "envelope points must be 3 to {MAX_APP_ENVELOPE_POINTS} a side, or 0 for none, not {n}"
            ));
        }
        _ if !(choices.closing_rate && choices.contact) => {
            return Err(
                "the capture envelope is over the closing rate and the contact stiffness: vary both"
                    .to_owned(),
            );
        }
        n => Some(EnvelopeSpec {
            x: "closing_velocity_m_s".to_owned(),
            y: "contact_stiffness_n_per_m".to_owned(),
            points: n,
        }),
    };
    Ok(DispersionSettings {
        inputs,
        calibrated,
        samples: choices.samples,
        sampling: if choices.sobol {
            Sampling::Sobol
        } else {
            Sampling::Random
        },
        seed: choices.seed,
        sensitivity: if choices.sobol_indices {
            Sensitivity::Sobol
        } else {
            Sensitivity::RankCorrelation
        },
        stability: choices.stability,
        envelope,
        ..DispersionSettings::default()
    })
}

/// The dispersion, while it runs and once it is done.
#[derive(Debug, Clone)]
pub struct DispersionState {
    job: DispersionJob,
    /// The model it was started from.
    pub parameters: Parameters,
    /// The settings it was started with.
    pub settings: DockingSettings,
    /// The choices it was started with.
    pub choices: DispersionChoices,
    /// The report, once done.
    pub report: Option<DispersionReport>,
    /// Complete (or stopped by an error).
    pub done: bool,
    /// Why it stopped, if it failed.
    pub error: Option<String>,
    /// Wall time the page spent computing it so far [ms] (none when workers compute it).
    pub compute_ms: f64,
    /// Wall time from start to done [ms] (NaN while it runs).
    pub wall_ms: f64,
    /// Its id among the jobs handed to workers.
    pub job_id: u64,
    /// What it draws (for the workers).
    disp: DispersionSettings,
    started: web_time::Instant,
}

impl DispersionState {
    /// Prepares the runs (validates everything).
    pub fn start(
        params: &Parameters,
        settings: &DockingSettings,
        choices: &DispersionChoices,
        calibration: Option<&CalibrationReport>,
    ) -> Result<Self, String> {
        let disp = dispersion_settings(choices, settings, calibration)?;
        let job = DispersionJob::new(params, settings, &disp).map_err(|e| e.to_string())?;
        Ok(Self {
            job,
            parameters: *params,
            settings: *settings,
            choices: *choices,
            report: None,
            done: false,
            error: None,
            compute_ms: 0.0,
            wall_ms: f64::NAN,
            job_id: super::pieces::next_job_id(),
            disp,
            started: web_time::Instant::now(),
        })
    }

    /// Makes runs for about `budget_ms` of wall time (at least one).
    pub fn advance(&mut self, budget_ms: f64) {
        let job = &mut self.job;
        super::frames::advance_for(
            budget_ms,
            &mut self.done,
            &mut self.error,
            &mut self.compute_ms,
            || job.advance(1).map_err(|e| e.to_string()),
        );
        self.finish_up();
    }

    /// Once done: the report and the wall time.
    fn finish_up(&mut self) {
        if self.done && self.error.is_none() && self.report.is_none() {
            self.report = self.job.report();
        }
        if self.done && self.wall_ms.is_nan() {
            self.wall_ms = self.started.elapsed().as_secs_f64() * 1e3;
        }
    }

    /// Takes back the pieces out with workers (they are being replaced).
    pub fn requeue_all(&mut self) {
        self.job.reclaim();
    }

    /// Makes the remaining runs at once (tests and the web handle).
    pub fn finish(&mut self) {
        while !self.done {
            self.advance(f64::INFINITY);
        }
    }

    /// Runs done and in all.
    pub fn progress(&self) -> (usize, usize) {
        self.job.progress()
    }

    /// What differs between the inputs it was started from and `persisted` (empty: current).
    pub fn stale_against(&self, persisted: &crate::state::Persisted) -> Vec<String> {
        let mut changes =
            super::stale::parameter_changes(&self.parameters, &persisted.scenario.parameters);
        changes.extend(super::stale::docking_changes(
            &self.settings,
            &persisted.scenario.docking,
        ));
        // The histogram's metric is a view of the same runs, not an input.
        let now = DispersionChoices {
            metric: self.choices.metric,
            ..persisted.dispersion
        };
        if now != self.choices {
            changes.push("the dispersion's inputs or samples".to_owned());
        }
        changes
    }
}

impl super::pieces::Pieced for DispersionState {
    fn job_id(&self) -> u64 {
        self.job_id
    }

    fn spec(&self) -> WorkSpec {
        WorkSpec::Dispersion {
            parameters: self.parameters,
            settings: self.settings,
            dispersion: Box::new(self.disp.clone()),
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
            PieceResult::Dispersion(units) => {
                self.job.accept(start, units).map_err(|e| e.to_string())?
            }
            PieceResult::Map(_) => {
                return Err("a worker answered a dispersion with a map".to_owned());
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
        self.finish_up();
    }
}
