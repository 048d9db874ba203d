//! The calibrate view's data: the loaded measurement (or a made experiment with hidden true
//! values), the last least-squares run with the curves it draws (measured, starting model,
//! calibrated model, residuals), and the quick estimates. Computed on demand, never per frame.

use stewart_model::Parameters;
use stewart_model::calibrate::synth::{Experiment, TestForce, synthesize_time};
use stewart_model::calibrate::{
    CalibrationReport, CalibrationSettings, Channel, Measurement, QuickResult, calibrate, model,
    quick_estimate, quick_methods_for,
};
use stewart_model::frf::bode_of;

/// Most measured values x starts x free parameters the app calibrates at once (the fit runs on
/// the page's thread; the CLI has no such limit). 2,000 samples x 2 channels x 2 free: 8,000.
pub const BROWSER_MAX_WORK: usize = 800_000;

/// Most points drawn per curve.
const MAX_DRAWN: usize = 4000;

/// The curves of one channel (time: x = t [s]; frequency: x = log10 f, y = log10 |H| and the
/// phase in a second set).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChannelCurves {
    /// The channel.
    pub name: String,
    /// Its unit (for a response: per N).
    pub unit: String,
    /// The measurement.
    pub measured: Vec<[f64; 2]>,
    /// The model at the starting values.
    pub start: Vec<[f64; 2]>,
    /// The calibrated model.
    pub calibrated: Vec<[f64; 2]>,
    /// Calibrated minus measured (a response: ln |H_model / H| ).
    pub residual: Vec<[f64; 2]>,
    /// A response's phases [deg]: measured, start, calibrated (empty for a time record).
    pub phase: [Vec<[f64; 2]>; 3],
}

/// One run of the least squares and what the view draws of it.
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    /// The report.
    pub report: CalibrationReport,
    /// The starting model.
    pub start: Parameters,
    /// One set of curves per channel.
    pub curves: Vec<ChannelCurves>,
    /// Wall time of the calibration [ms].
    pub compute_ms: f64,
}

/// What is loaded in the calibrate view.
#[derive(Debug, Clone)]
pub struct CalibrationSession {
    /// Where the data came from (a file name, "pasted text", or the made experiment's name).
    pub name: String,
    /// The measurement.
    pub data: Measurement,
    /// The hidden true values of a made experiment.
    pub truth: Option<Parameters>,
    /// True once the user asked to see them.
    pub revealed: bool,
    /// The last run, or why it failed.
    pub run: Option<Result<CalibrationRun, String>>,
    /// The quick estimates (with the model as it was when they were computed).
    pub quick: Vec<QuickResult>,
    /// The measured curves before any run (so the data show at once).
    pub preview: Vec<ChannelCurves>,
}

fn stride(n: usize) -> usize {
    n.div_ceil(MAX_DRAWN).max(1)
}

/// The curves of `data` against the model `start` and (if given) `calibrated`.
pub fn curves(
    data: &Measurement,
    start: &Parameters,
    calibrated: Option<&Parameters>,
) -> Vec<ChannelCurves> {
    match data {
        Measurement::Time(r) => {
            let s = stride(r.t_s.len());
            let at = |q: &Parameters| {
                model::predict_time(q, r, &[], false)
                    .ok()
                    .map(|p| p.outputs)
            };
            let start_out = at(start);
            let cal_out = calibrated.and_then(at);
            r.channels
                .iter()
                .enumerate()
                .map(|(ci, (c, y))| {
                    let pick = |v: &[f64]| -> Vec<[f64; 2]> {
                        (0..v.len()).step_by(s).map(|k| [r.t_s[k], v[k]]).collect()
                    };
                    let measured = pick(y);
                    let start = start_out.as_ref().map(|o| pick(&o[ci])).unwrap_or_default();
                    let (calibrated, residual) = match &cal_out {
                        Some(o) => {
                            let res: Vec<f64> = o[ci].iter().zip(y).map(|(a, b)| a - b).collect();
                            (pick(&o[ci]), pick(&res))
                        }
                        None => (Vec::new(), Vec::new()),
                    };
                    ChannelCurves {
                        name: c.as_str().to_owned(),
                        unit: c.unit().to_owned(),
                        measured,
                        start,
                        calibrated,
                        residual,
                        phase: Default::default(),
                    }
                })
                .collect()
        }
        Measurement::Frequency(r) => {
            let lf: Vec<f64> = r.frequency_hz.iter().map(|f| f.log10()).collect();
            let mag = |h: &[num_complex::Complex64]| -> Vec<[f64; 2]> {
                lf.iter()
                    .zip(h)
                    .map(|(x, h)| [*x, h.norm().max(1e-300).log10()])
                    .collect()
            };
            let phase = |h: &[num_complex::Complex64]| -> Vec<[f64; 2]> {
                lf.iter()
                    .zip(bode_of(h).phase_deg)
                    .map(|(x, p)| [*x, p])
                    .collect()
            };
            let start_h = model::predict_frequency(start, r).unwrap_or_default();
            let cal_h = calibrated
                .and_then(|q| model::predict_frequency(q, r).ok())
                .unwrap_or_default();
            let residual = lf
                .iter()
                .zip(cal_h.iter().zip(&r.response))
                .map(|(x, (a, b))| [*x, (a / b).norm().ln()])
                .collect();
            vec![ChannelCurves {
                name: format!("{} per Fa", r.output.as_str()),
                unit: format!("{}/N", r.output.unit()),
                measured: mag(&r.response),
                start: mag(&start_h),
                calibrated: mag(&cal_h),
                residual,
                phase: [phase(&r.response), phase(&start_h), phase(&cal_h)],
            }]
        }
    }
}

impl CalibrationSession {
    /// A loaded measurement (no run yet): its curves against the model and its quick estimates.
    pub fn new(
        name: String,
        data: Measurement,
        truth: Option<Parameters>,
        model: &Parameters,
    ) -> Self {
        let quick = quick_methods_for(&data)
            .iter()
            .map(|m| quick_estimate(model, &data, *m, None))
            .collect();
        let preview = curves(&data, model, None);
        Self {
            name,
            data,
            truth,
            revealed: false,
            run: None,
            quick,
            preview,
        }
    }

    /// Runs the least squares from `start` with `settings`, keeping the result (or its error).
    pub fn run(&mut self, start: &Parameters, settings: &CalibrationSettings) {
        let t0 = web_time::Instant::now();
        let result = calibrate(start, &self.data, settings);
        let compute_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.run = Some(match result {
            Ok(report) => {
                let curves = curves(&self.data, start, Some(&report.calibrated));
                self.quick = report.quick.clone();
                if self.quick.is_empty() {
                    self.quick = quick_methods_for(&self.data)
                        .iter()
                        .map(|m| quick_estimate(&report.calibrated, &self.data, *m, None))
                        .collect();
                }
                Ok(CalibrationRun {
                    report,
                    start: *start,
                    curves,
                    compute_ms,
                })
            }
            Err(e) => Err(e.to_string()),
        });
    }
}

/// A practice experiment: the model with hidden true c1 (log-uniform 4e3..4e4 N s/m) and k4
/// (0.7..1.4 times the model's), released from 1 kN at rest (a free decay, what a lab does),
/// 3 s at 1 kHz, x1, a1 and the sensor force with 2 % noise. Deterministic in `seed`.
pub fn make_experiment(model: &Parameters, seed: u64) -> Result<(Parameters, Measurement), String> {
    // A small, explicit generator (splitmix64) so the same seed gives the same truth everywhere.
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let mut truth = *model;
    truth.c1_n_s_per_m = 4e3 * 10f64.powf(next());
    truth.k4_n_per_m = model.k4_n_per_m.max(1.0) * (0.7 + 0.7 * next());
    let exp = Experiment {
        force: TestForce::Release { force_n: 1000.0 },
        dt_s: 1e-3,
        t_end_s: 3.0,
        outputs: vec![Channel::X1, Channel::A1, Channel::FSensor],
        noise_fraction: 0.02,
        noise: Vec::new(),
        seed,
    };
    let (record, _) = synthesize_time(&truth, &exp).map_err(|e| e.to_string())?;
    Ok((truth, Measurement::Time(record)))
}

impl CalibrationSession {
    /// What differs between the starting model of the last run and the one the calibrate view
    /// would start from now (empty: the run is current, or its estimates are what the model now
    /// holds, as after "apply").
    pub fn stale_against(&self, persisted: &crate::state::Persisted) -> Vec<String> {
        let Some(Ok(run)) = &self.run else {
            return Vec::new();
        };
        let model = persisted.scenario.parameters;
        if model == run.report.calibrated {
            return Vec::new();
        }
        let choices = &persisted.calibration;
        let mut changes = super::stale::parameter_changes(&run.start, &choices.start(&model));
        if run.report.free != choices.free {
            changes.push("the free parameters".to_owned());
        }
        changes
    }
}
