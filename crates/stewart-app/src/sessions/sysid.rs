//! What the identification view draws of one run of the engine's pipeline (`sysid::Session`):
//! record envelopes, the estimate thinned for drawing, the truth and the fit over the band.
//! Computed when a run or a fit is asked for, never per frame.

use num_complex::Complex64;
use stewart_model::frf::{bode_of, log_space};
use stewart_model::sysid::vectfit::OrderPoint;
use stewart_model::sysid::welch::FrfEstimate;
use stewart_model::sysid::{FitReport, Session, SessionFit, SysidSettings};

use crate::derived::time_plot::min_max_decimate;

/// The most chirp samples the app simulates (duration x rate): the page must not stall.
pub const BROWSER_MAX_SAMPLES: f64 = 1_000_000.0;

/// One identification run and its drawing data.
#[derive(Debug, Clone)]
pub struct SysidRun {
    /// The data: records and estimate, or response data.
    pub session: Session,
    /// The fit, or why it failed.
    pub fit: Option<Result<SessionFit, String>>,
    /// (torque, encoder) envelopes for plotting.
    pub record_plot: Option<[Vec<[f64; 2]>; 2]>,
    /// log10 f, log10 |H|, phase [deg], coherence of the estimate (or the loaded data), thinned.
    pub estimate_plot: Vec<[f64; 4]>,
    /// The truth's curve over the band: log10 f, log10 |H|, phase [deg].
    pub truth_curve: Vec<[f64; 3]>,
    /// The fitted model's curve over the band: log10 f, log10 |H|, phase [deg].
    pub fit_curve: Vec<[f64; 3]>,
    /// The model-order aid, when it was run.
    pub scan: Option<Vec<OrderPoint>>,
    /// The settings of the last estimate and fit (the chirp test's when it was simulated).
    pub settings: SysidSettings,
}

/// log10 f, log10 |H| and the unwrapped phase [deg] of a response on a frequency grid.
fn curve(f: &[f64], h: &[Complex64]) -> Vec<[f64; 3]> {
    let phase = bode_of(h).phase_deg;
    f.iter()
        .zip(h)
        .zip(phase)
        .map(|((f, h), p)| [f.log10(), h.norm().max(1e-300).log10(), p])
        .collect()
}

/// The frequencies the truth and the fit are drawn at: 500, log spaced over the data's band.
fn curve_grid(session: &Session) -> Vec<f64> {
    let (lo, hi) = session.band_hz();
    log_space(lo, hi, 500).unwrap_or_default()
}

/// About 500 points per decade of an estimate, the phase unwrapped over the points kept.
fn estimate_plot(est: &FrfEstimate) -> Vec<[f64; 4]> {
    let mut kept: Vec<(f64, Complex64, f64)> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for k in 1..est.frequency_hz.len() {
        let v = est.h1[k];
        if !(v.re.is_finite() && v.im.is_finite()) || v.norm() == 0.0 {
            continue;
        }
        let l = est.frequency_hz[k].log10();
        if l - last >= 0.002 {
            kept.push((l, v, est.coherence[k]));
            last = l;
        }
    }
    let h: Vec<Complex64> = kept.iter().map(|k| k.1).collect();
    let phase = bode_of(&h).phase_deg;
    kept.iter()
        .zip(phase)
        .map(|((l, v, c), p)| [*l, v.norm().log10(), p, *c])
        .collect()
}

/// Checks that a chirp test is short enough for the page.
pub fn check_browser_size(settings: &SysidSettings) -> Result<(), String> {
    let samples = settings.chirp.duration_s * settings.chirp.sample_rate_hz;
    if samples.is_nan() || samples > BROWSER_MAX_SAMPLES {
        return Err(format!(
            "duration x rate = {samples:.0} samples is more than the {BROWSER_MAX_SAMPLES:.0} this view runs (the page would stall); shorten the test or lower the rate, or use `stewart chirp` for longer tests"
        ));
    }
    Ok(())
}

impl SysidRun {
    /// The drawing data of a session, fitted with the settings.
    pub fn new(session: Session, settings: &SysidSettings) -> Self {
        let record_plot = session.records.as_ref().map(|r| {
            [
                min_max_decimate(&r.time_s, &r.input, 3000),
                min_max_decimate(&r.time_s, &r.output, 3000),
            ]
        });
        let estimate_plot = match (&session.estimate, &session.response) {
            (Some(est), _) => estimate_plot(est),
            (None, Some(data)) => {
                let phase = bode_of(&data.response).phase_deg;
                data.frequency_hz
                    .iter()
                    .zip(&data.response)
                    .zip(phase)
                    .filter(|((f, h), _)| **f > 0.0 && h.norm() > 0.0)
                    .map(|((f, h), p)| [f.log10(), h.norm().log10(), p, f64::NAN])
                    .collect()
            }
            (None, None) => Vec::new(),
        };
        let grid = curve_grid(&session);
        let truth_curve = session
            .truth
            .as_ref()
            .map(|t| curve(&grid, &t.frequency_response(&grid)))
            .unwrap_or_default();
        let mut run = Self {
            session,
            fit: None,
            record_plot,
            estimate_plot,
            truth_curve,
            fit_curve: Vec::new(),
            scan: None,
            settings: settings.clone(),
        };
        run.refit(settings);
        run
    }

    /// Fits again with the settings (same data).
    pub fn refit(&mut self, settings: &SysidSettings) {
        let fit = self.session.fit(settings).map_err(|e| e.to_string());
        self.fit_curve = match &fit {
            Ok(f) => {
                let grid = curve_grid(&self.session);
                curve(&grid, &f.result.model.frequency_response(&grid))
            }
            Err(_) => Vec::new(),
        };
        self.fit = Some(fit);
        self.scan = None;
        self.settings = settings.clone();
    }

    /// What differs between the settings this run was computed with and `now` (empty: it is
    /// current). A loaded measurement does not depend on the chirp test's settings.
    pub fn stale_against(&self, now: &SysidSettings) -> Vec<String> {
        let then = &self.settings;
        let mut changes = Vec::new();
        if self.session.truth.is_some() && then.chirp != now.chirp {
            changes.push("the chirp test's settings (press \"Run chirp test\")".to_owned());
        }
        if then.welch != now.welch {
            changes.push("the estimate's settings".to_owned());
        }
        if then.fit != now.fit || then.weighting != now.weighting || then.selection != now.selection
        {
            changes.push("the fit's settings".to_owned());
        }
        changes
    }

    /// Estimates again (new Welch settings) and fits; on an error the run is unchanged.
    pub fn reestimate(&self, settings: &SysidSettings) -> Result<Self, String> {
        let mut session = self.session.clone();
        session
            .reestimate(&settings.welch)
            .map_err(|e| e.to_string())?;
        Ok(Self::new(session, settings))
    }

    /// The fit, if it succeeded.
    pub fn fitted(&self) -> Option<&SessionFit> {
        self.fit.as_ref().and_then(|f| f.as_ref().ok())
    }

    /// The fit's report (the JSON shape `stewart fit --json` prints), if there is a fit.
    pub fn report(&self) -> Option<FitReport> {
        self.fitted()
            .map(|f| FitReport::new(&self.session, f, self.scan.as_deref()))
    }
}
