//! The docking dispersion session: the chosen inputs drawn over many runs of the facility against
//! the ideal docking, a few runs per frame, with the model and settings it was started from.

use stewart_model::calibrate::CalibrationReport;
use stewart_model::docking::DockingSettings;
use stewart_model::docking::dispersion::{
    CalibratedSet, DispersionJob, DispersionReport, DispersionSettings, Sampling, presets,
};
use stewart_model::params::Parameters;

use crate::state::{DispersionChoices, MAX_APP_DISPERSION_SAMPLES};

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
    /// Wall time spent on it so far [ms].
    pub compute_ms: f64,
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
        if self.done && self.error.is_none() && self.report.is_none() {
            self.report = self.job.report();
        }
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
        let now = persisted.dispersion;
        if (
            now.closing_rate,
            now.contact,
            now.calibrated,
            now.samples,
            now.sobol,
            now.seed,
        ) != (
            self.choices.closing_rate,
            self.choices.contact,
            self.choices.calibrated,
            self.choices.samples,
            self.choices.sobol,
            self.choices.seed,
        ) {
            changes.push("the dispersion's inputs or samples".to_owned());
        }
        changes
    }
}
