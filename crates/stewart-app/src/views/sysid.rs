//! The system identification view: run the chirp test on the Table III motor (or load measured
//! records or response data), see the records, the H1 estimate with its coherence, fit a chosen
//! order by vector fitting, compare the fit with the data and the truth, export the coefficients.

use egui_plot::{Legend, Line, LineStyle, MarkerShape, Plot, PlotPoints, Points};
use num_complex::Complex64;
use stewart_model::chirp::Records;
use stewart_model::input::ChirpSweep;
use stewart_model::motor::{TABLE_III_A, TABLE_III_B, TransferFunction};
use stewart_model::sysid::{EstimateWeighting, SysidSettings, default_selection};
use stewart_model::vectfit::{
    FitData, FitResult, FitSettings, OrderPoint, OriginPole, fit, order_scan,
};
use stewart_model::welch::{FrfEstimate, Selection, estimate_h1};
use web_time::Instant;

use crate::app::StewartApp;

/// The most chirp samples the view simulates (duration x rate).
pub const BROWSER_MAX_SAMPLES: f64 = 1_000_000.0;

/// Where the data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The simulated chirp test on Table III.
    Simulated,
    /// Loaded `t,input,output` records.
    Records,
    /// Loaded frequency response data.
    Response,
}

/// The fit and what is drawn of it.
#[derive(Debug, Clone)]
pub struct FitView {
    /// The fit.
    pub result: FitResult,
    /// The samples fitted.
    pub data: FitData,
    /// log10 f, |H|, phase [deg] of the fitted model over the band.
    pub curve: Vec<[f64; 3]>,
    /// Per fitted pole: (pole, nearest true pole, relative distance) when the truth is known.
    pub pole_rows: Vec<(Complex64, Option<(Complex64, f64)>)>,
    /// The largest relative distance of a true pole from its nearest fitted one.
    pub worst_pole_error: Option<f64>,
    /// Wall time of the fit [ms].
    pub fit_ms: f64,
}

/// One identification run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Where the data came from.
    pub source: Source,
    /// The records, if any.
    pub records: Option<Records>,
    /// (torque, encoder) envelopes for plotting.
    pub record_plot: Option<[Vec<[f64; 2]>; 2]>,
    /// The H1 estimate, if records were given.
    pub estimate: Option<FrfEstimate>,
    /// Loaded response data (when there are no records).
    pub response: Option<FitData>,
    /// log10 f, |H|, phase, coherence of the estimate (or the loaded data), thinned for drawing.
    pub estimate_plot: Vec<[f64; 4]>,
    /// The truth (Table III) when the data were simulated.
    pub truth: Option<TransferFunction>,
    /// The truth's curve over the band: log10 f, |H|, phase.
    pub truth_curve: Vec<[f64; 3]>,
    /// The fit, or why it failed.
    pub fit: Option<Result<FitView, String>>,
    /// Wall times [ms]: simulation, estimate.
    pub simulate_ms: f64,
    /// Estimate wall time [ms].
    pub estimate_ms: f64,
}

/// The view's state.
#[derive(Debug, Default)]
pub struct SysidPanel {
    /// The last run, or why it failed.
    pub outcome: Option<Result<Outcome, String>>,
    /// Text pasted for loading.
    pub paste: String,
    /// The model-order aid.
    pub scan: Option<Vec<OrderPoint>>,
}

fn envelope(t: &[f64], y: &[f64], buckets: usize) -> Vec<[f64; 2]> {
    let n = t.len();
    if n <= 2 * buckets {
        return t.iter().zip(y).map(|(a, b)| [*a, *b]).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets);
    let per = n.div_ceil(buckets);
    for chunk in 0..buckets {
        let a = chunk * per;
        if a >= n {
            break;
        }
        let b = (a + per).min(n);
        let (mut lo, mut hi) = (a, a);
        for k in a..b {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        let (first, second) = if lo < hi { (lo, hi) } else { (hi, lo) };
        out.push([t[first], y[first]]);
        out.push([t[second], y[second]]);
    }
    out
}

fn unwrap_deg(h: &[Complex64]) -> Vec<f64> {
    stewart_model::frf::bode_of(h).phase_deg
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1).max(1) as f64;
            (lo.ln() * (1.0 - t) + hi.ln() * t).exp()
        })
        .collect()
}

fn curve(f: &[f64], h: &[Complex64]) -> Vec<[f64; 3]> {
    let phase = unwrap_deg(h);
    f.iter()
        .zip(h)
        .zip(phase)
        .map(|((f, h), p)| [f.log10(), h.norm().max(1e-300).log10(), p])
        .collect()
}

impl Outcome {
    fn band(&self) -> (f64, f64) {
        let f: &[f64] = match (&self.estimate, &self.response) {
            (_, Some(d)) => &d.frequency_hz,
            (Some(e), None) => &e.frequency_hz,
            _ => &[1.0, 10.0],
        };
        let lo = f
            .iter()
            .copied()
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let hi = f.iter().copied().fold(0.0, f64::max);
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (0.1, 100.0)
        }
    }
}

/// The selection used for records: the user's, or the default for the chirp when simulated,
/// or from 4 bins up for loaded records.
fn selection_for(settings: &SysidSettings, source: Source, estimate: &FrfEstimate) -> Selection {
    if let Some(s) = settings.selection {
        return s;
    }
    match source {
        Source::Simulated => default_selection(&settings.chirp),
        Source::Records | Source::Response => Selection {
            f_min_hz: estimate.lowest_resolved_hz(),
            ..Selection::default()
        },
    }
}

/// Fits the outcome's data with the settings.
pub fn fit_outcome(outcome: &Outcome, settings: &SysidSettings) -> Result<FitView, String> {
    let data = match (&outcome.estimate, &outcome.response) {
        (Some(est), _) => est
            .select(&selection_for(settings, outcome.source, est))
            .map_err(|e| e.to_string())?,
        (None, Some(d)) => {
            let mut data = d.clone();
            if let Some(s) = settings.selection {
                data.retain_band(s.f_min_hz, s.f_max_hz);
            }
            data
        }
        (None, None) => return Err("there are no data to fit".to_owned()),
    };
    let weights = settings
        .weighting
        .weighting(&data, outcome.estimate.as_ref());
    let fit_settings = FitSettings {
        weighting: weights,
        ..settings.fit.clone()
    };
    let start = Instant::now();
    let result = fit(&data, &fit_settings).map_err(|e| e.to_string())?;
    let fit_ms = start.elapsed().as_secs_f64() * 1e3;
    let (lo, hi) = outcome.band();
    let f = log_grid(lo, hi, 500);
    let fitted_curve = curve(&f, &result.model.frequency_response(&f));
    let fitted: Vec<Complex64> = result.model.poles.iter().map(|p| (*p).into()).collect();
    let truth_poles: Option<Vec<Complex64>> = outcome.truth.as_ref().and_then(|t| t.poles().ok());
    let pole_rows = fitted
        .iter()
        .map(|p| {
            let near = truth_poles.as_ref().and_then(|tp| {
                tp.iter()
                    .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
                    .map(|t| (*t, (t - p).norm() / t.norm().max(1.0)))
            });
            (*p, near)
        })
        .collect();
    let worst_pole_error = truth_poles.map(|tp| {
        tp.iter()
            .map(|t| {
                fitted
                    .iter()
                    .map(|p| (p - t).norm())
                    .fold(f64::INFINITY, f64::min)
                    / t.norm().max(1.0)
            })
            .fold(0.0, f64::max)
    });
    Ok(FitView {
        result,
        data,
        curve: fitted_curve,
        pole_rows,
        worst_pole_error,
        fit_ms,
    })
}

fn estimate_plot(est: &FrfEstimate) -> Vec<[f64; 4]> {
    // Thin to about 500 points per decade, then unwrap the phase over the points kept (starting
    // from the principal value of the first one).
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
    let phase = unwrap_deg(&h);
    kept.iter()
        .zip(phase)
        .map(|((l, v, c), p)| [*l, v.norm().log10(), p, *c])
        .collect()
}

fn from_records(
    records: Records,
    source: Source,
    truth: Option<TransferFunction>,
    settings: &SysidSettings,
    simulate_ms: f64,
) -> Result<Outcome, String> {
    let start = Instant::now();
    let estimate = estimate_h1(&records, &settings.welch).map_err(|e| e.to_string())?;
    let estimate_ms = start.elapsed().as_secs_f64() * 1e3;
    let record_plot = Some([
        envelope(&records.time_s, &records.input, 1500),
        envelope(&records.time_s, &records.output, 1500),
    ]);
    let mut outcome = Outcome {
        source,
        records: Some(records),
        record_plot,
        estimate_plot: estimate_plot(&estimate),
        estimate: Some(estimate),
        response: None,
        truth,
        truth_curve: Vec::new(),
        fit: None,
        simulate_ms,
        estimate_ms,
    };
    finish(&mut outcome, settings);
    Ok(outcome)
}

fn finish(outcome: &mut Outcome, settings: &SysidSettings) {
    if let Some(t) = &outcome.truth {
        let (lo, hi) = outcome.band();
        let f = log_grid(lo, hi, 500);
        outcome.truth_curve = curve(&f, &t.frequency_response(&f));
    }
    outcome.fit = Some(fit_outcome(outcome, settings));
}

impl SysidPanel {
    /// Runs the simulated chirp test and everything after it. On an error the previous run is
    /// kept (if there is one) and the error returned.
    pub fn run_simulated(&mut self, settings: &SysidSettings) -> Result<(), String> {
        let result = Self::simulate(settings);
        match result {
            Ok(outcome) => {
                self.outcome = Some(Ok(outcome));
                self.scan = None;
                Ok(())
            }
            Err(e) => {
                if self.outcome.is_none() {
                    self.outcome = Some(Err(e.clone()));
                }
                Err(e)
            }
        }
    }

    fn simulate(settings: &SysidSettings) -> Result<Outcome, String> {
        let samples = settings.chirp.duration_s * settings.chirp.sample_rate_hz;
        if samples.is_nan() || samples > BROWSER_MAX_SAMPLES {
            return Err(format!(
                "duration x rate = {samples:.0} samples is more than the {BROWSER_MAX_SAMPLES:.0} this view runs (the page would stall); shorten the test or lower the rate, or use `stewart chirp` for longer tests"
            ));
        }
        let plant = TransferFunction::table_iii();
        let start = Instant::now();
        let records = settings.chirp.run(&plant).map_err(|e| e.to_string())?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        from_records(records, Source::Simulated, Some(plant), settings, ms)
    }

    /// Fits again with the current settings (same data).
    pub fn refit(&mut self, settings: &SysidSettings) {
        if let Some(Ok(o)) = &mut self.outcome {
            o.fit = Some(fit_outcome(o, settings));
        }
    }

    /// Re-estimates (new Welch settings) and fits; on an error the previous run is kept.
    pub fn reestimate(&mut self, settings: &SysidSettings) -> Result<(), String> {
        if let Some(Ok(o)) = &self.outcome
            && let Some(records) = o.records.clone()
        {
            let (source, truth, ms) = (o.source, o.truth.clone(), o.simulate_ms);
            self.outcome = Some(Ok(from_records(records, source, truth, settings, ms)?));
        }
        Ok(())
    }

    /// Loads pasted or dropped CSV: records (`t,input,output`) or response data. On error the
    /// current outcome is kept and the error returned.
    pub fn load_text(&mut self, text: &str, settings: &SysidSettings) -> Result<String, String> {
        if stewart_model::chirp::csv_kind(text) == stewart_model::chirp::CsvKind::Records {
            let records = Records::from_csv(text).map_err(|e| e.to_string())?;
            let n = records.time_s.len();
            let outcome = from_records(records, Source::Records, None, settings, 0.0)?;
            self.outcome = Some(Ok(outcome));
            self.scan = None;
            Ok(format!("Loaded {n} records (t,input,output)."))
        } else {
            let (data, _) =
                stewart_model::welch::frequency_data_from_csv(text).map_err(|e| e.to_string())?;
            let n = data.frequency_hz.len();
            let phase = unwrap_deg(&data.response);
            let estimate_plot = data
                .frequency_hz
                .iter()
                .zip(&data.response)
                .zip(phase)
                .filter(|((f, h), _)| **f > 0.0 && h.norm() > 0.0)
                .map(|((f, h), p)| [f.log10(), h.norm().log10(), p, f64::NAN])
                .collect();
            let mut outcome = Outcome {
                source: Source::Response,
                records: None,
                record_plot: None,
                estimate: None,
                response: Some(data),
                estimate_plot,
                truth: None,
                truth_curve: Vec::new(),
                fit: None,
                simulate_ms: 0.0,
                estimate_ms: 0.0,
            };
            finish(&mut outcome, settings);
            self.outcome = Some(Ok(outcome));
            self.scan = None;
            Ok(format!("Loaded {n} frequency response samples."))
        }
    }

    /// The fitted model as JSON (pole-residue, state space, Table III layout).
    pub fn fit_json(&self) -> Option<String> {
        let Some(Ok(o)) = &self.outcome else {
            return None;
        };
        let Some(Ok(f)) = &o.fit else {
            return None;
        };
        let m = &f.result.model;
        let value = serde_json::json!({
            "poles": m.poles,
            "residues": m.residues,
            "d": m.d,
            "e": m.e,
            "rms_error": f.result.rms_error,
            "iterations": f.result.iterations,
            "converged": f.result.converged,
            "samples": f.data.frequency_hz.len(),
            "state_space": m.state_space(),
            "transfer_function": m.transfer_function(),
            "table_iii_layout": m.table_layout(),
            "worst_pole_error_vs_table_iii": f.worst_pole_error,
        });
        serde_json::to_string_pretty(&value).ok()
    }
}

/// Adds a widget labelled by an earlier label (for screen readers and tests).
trait AddLabelled {
    fn add_labelled(&mut self, label: egui::Id, widget: impl egui::Widget) -> egui::Response;
}

impl AddLabelled for egui::Ui {
    fn add_labelled(&mut self, label: egui::Id, widget: impl egui::Widget) -> egui::Response {
        self.add(widget).labelled_by(label)
    }
}

fn sweep_name(s: ChirpSweep) -> &'static str {
    match s {
        ChirpSweep::Linear => "linear",
        ChirpSweep::Logarithmic => "logarithmic",
    }
}

fn settings_ui(app: &mut StewartApp, ui: &mut egui::Ui) -> (bool, bool, bool) {
    let mut s = app.persisted.sysid.clone();
    let (mut rerun, mut reestimate, mut refit) = (false, false, false);
    ui.horizontal_wrapped(|ui| {
        ui.strong("Chirp test");
        egui::ComboBox::from_label("sweep")
            .selected_text(sweep_name(s.chirp.sweep))
            .show_ui(ui, |ui| {
                for k in [ChirpSweep::Logarithmic, ChirpSweep::Linear] {
                    ui.selectable_value(&mut s.chirp.sweep, k, sweep_name(k));
                }
            });
        let label = ui.label("amplitude [N m]");
        ui.add_labelled(label.id, egui::DragValue::new(&mut s.chirp.amplitude_nm).range(0.01..=100.0).speed(0.1));
        let label = ui.label("f0 [Hz]");
        ui.add_labelled(label.id,
            egui::DragValue::new(&mut s.chirp.f0_hz)
                .range(0.001..=100.0)
                .speed(0.01),
        );
        let label = ui.label("f1 [Hz]");
        ui.add_labelled(label.id, egui::DragValue::new(&mut s.chirp.f1_hz).range(0.01..=5000.0).speed(1.0));
        let label = ui.label("duration [s]");
        ui.add_labelled(label.id, egui::DragValue::new(&mut s.chirp.duration_s).range(1.0..=600.0).speed(1.0));
        let label = ui.label("rate [Hz]");
        ui.add_labelled(label.id,
            egui::DragValue::new(&mut s.chirp.sample_rate_hz)
                .range(10.0..=20000.0)
                .speed(10.0),
        );
        let label = ui.label("noise std");
        ui.add_labelled(label.id,
            egui::DragValue::new(&mut s.chirp.noise_std)
                .range(0.0..=1.0)
                .speed(1e-6)
                .max_decimals(8),
        )
        .on_hover_text("white Gaussian noise on the encoder output (its units); the output at 100 Hz is about 3e-4 for 10 N m");
        let label = ui.label("seed");
        ui.add_labelled(label.id, egui::DragValue::new(&mut s.chirp.seed).range(0..=u64::MAX));
        if ui.button("Run chirp test").clicked() {
            rerun = true;
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.strong("Estimate");
        let mut auto = s.welch.segment_len == 0;
        if ui
            .checkbox(
                &mut auto,
                "segment: largest power of two <= half the record",
            )
            .changed()
        {
            s.welch.segment_len = if auto { 0 } else { 16384 };
            reestimate = true;
        }
        if !auto {
            let mut exp = (s.welch.segment_len.max(16) as f64).log2().round() as u32;
            if ui
                .add(egui::Slider::new(&mut exp, 6..=20).text("log2 segment"))
                .changed()
            {
                s.welch.segment_len = 1 << exp;
                reestimate = true;
            }
        }
        if ui
            .add(egui::Slider::new(&mut s.welch.overlap, 0.0..=0.9).text("overlap"))
            .drag_stopped()
        {
            reestimate = true;
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.strong("Fit");
        let min_poles = usize::from(s.fit.origin == OriginPole::Prescribed).max(1);
        if ui
            .add(egui::Slider::new(&mut s.fit.poles, min_poles..=16).text("poles"))
            .changed()
        {
            refit = true;
        }
        let mut prescribed = s.fit.origin == OriginPole::Prescribed;
        if ui
            .checkbox(&mut prescribed, "origin pole prescribed (s = 0)")
            .on_hover_text("the encoder position integrates the speed: fix one pole at s = 0 exactly, or leave every pole free")
            .changed()
        {
            s.fit.origin = if prescribed {
                OriginPole::Prescribed
            } else {
                OriginPole::Fitted
            };
            s.fit.poles = s.fit.poles.max(1);
            refit = true;
        }
        egui::ComboBox::from_label("weighting")
            .selected_text(match s.weighting {
                EstimateWeighting::Coherence => "weights: coherence / |H|",
                EstimateWeighting::Relative => "weights: 1 / |H|",
                EstimateWeighting::Uniform => "weights: uniform",
            })
            .show_ui(ui, |ui| {
                for (w, name) in [
                    (EstimateWeighting::Coherence, "coherence / |H| (noisy samples count less)"),
                    (EstimateWeighting::Relative, "1 / |H| (relative)"),
                    (EstimateWeighting::Uniform, "uniform (fits the largest values)"),
                ] {
                    if ui.selectable_value(&mut s.weighting, w, name).changed() {
                        refit = true;
                    }
                }
            });
        if ui.checkbox(&mut s.fit.fit_constant, "constant d").changed() {
            refit = true;
        }
        if ui.checkbox(&mut s.fit.fit_proportional, "proportional e").changed() {
            refit = true;
        }
        if ui.checkbox(&mut s.fit.enforce_stability, "stable poles").changed() {
            refit = true;
        }
        let mut auto_band = s.selection.is_none();
        if ui.checkbox(&mut auto_band, "automatic band").on_hover_text("simulated: 5 f0 to 0.75 f1, coherence at least 0.9").changed() {
            s.selection = if auto_band {
                None
            } else {
                Some(default_selection(&s.chirp))
            };
            refit = true;
        }
        if let Some(sel) = &mut s.selection {
            let label = ui.label("from [Hz]");
            refit |= ui.add_labelled(label.id, egui::DragValue::new(&mut sel.f_min_hz).range(0.0..=1e5).speed(0.01))
                .changed();
            let label = ui.label("to [Hz]");
            refit |= ui.add_labelled(label.id, egui::DragValue::new(&mut sel.f_max_hz).range(0.0..=1e6).speed(1.0))
                .changed();
            let label = ui.label("min coherence");
            refit |= ui.add_labelled(label.id, egui::DragValue::new(&mut sel.min_coherence).range(0.0..=1.0).speed(0.01))
                .changed();
        }
    });
    if s != app.persisted.sysid {
        app.persisted.sysid = s;
        app.touch();
    }
    (rerun, reestimate, refit)
}

/// Draws the sysid view (scrollable: the pole table is below the plots).
pub fn sysid_view_ui(app: &mut StewartApp, ui: &mut egui::Ui) {
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| sysid_contents(app, ui));
}

fn sysid_contents(app: &mut StewartApp, ui: &mut egui::Ui) {
    ui.heading("System identification: chirp test, H1 estimate, vector fitting");
    egui::CollapsingHeader::new("About this view").show(ui, |ui| {
        ui.label("The paper identified the motor (Table III) from a chirp torque test by vector fitting. Here the Table III model is driven by the chirp (the torque is continuous, the encoder sampled, optional seeded noise), the frequency response is estimated by H1 = S_uy / S_uu with Welch averaging (Hann, linear detrend), and a rational model is fitted by relaxed vector fitting (our implementation of Gustavsen & Semlyen). The truth is shown beside the fit. Drop or paste a t,input,output or frequency_hz,re,im CSV to fit your own measurement.");
    });
    let (rerun, reestimate, refit) = settings_ui(app, ui);
    let settings = app.persisted.sysid.clone();
    if rerun || app.sysid.outcome.is_none() {
        if let Err(e) = app.sysid.run_simulated(&settings)
            && rerun
        {
            app.notices.push(format!("The chirp test did not run: {e}"));
        }
    } else if reestimate && let Err(e) = app.sysid.reestimate(&settings) {
        app.notices
            .push(format!("The estimate was not redone: {e}"));
    } else if refit {
        app.sysid.refit(&settings);
    }
    ui.horizontal_wrapped(|ui| {
        if ui.button("Order aid (error against 1..8 poles)").clicked()
            && let Some(Ok(o)) = &app.sysid.outcome
            && let Some(Ok(f)) = &o.fit
        {
            let fs = FitSettings {
                weighting: settings.weighting.weighting(&f.data, o.estimate.as_ref()),
                ..settings.fit.clone()
            };
            app.sysid.scan = Some(order_scan(&f.data, &fs, 8));
        }
        if ui.button("Export fit (JSON)").clicked() {
            match app.sysid.fit_json() {
                Some(text) => {
                    let r =
                        crate::platform::download("stewart-fit.json", "application/json", &text);
                    app.notices
                        .push(r.unwrap_or_else(|e| format!("Download failed: {e}")));
                }
                None => app.notices.push("There is no fit to export.".to_owned()),
            }
        }
        if ui.button("Export records (CSV)").clicked()
            && let Some(Ok(o)) = &app.sysid.outcome
            && let Some(r) = &o.records
        {
            let text = r.to_csv();
            let r = crate::platform::download("stewart-chirp-records.csv", "text/csv", &text);
            app.notices
                .push(r.unwrap_or_else(|e| format!("Download failed: {e}")));
        }
        ui.menu_button("Load CSV", |ui| {
            let label = ui.label(
                "Paste t,input,output records or frequency_hz,re,im (or magnitude,phase_deg) data:",
            );
            ui.add_labelled(
                label.id,
                egui::TextEdit::multiline(&mut app.sysid.paste)
                    .desired_rows(5)
                    .desired_width(360.0),
            );
            if ui.button("Load").clicked() {
                let text = std::mem::take(&mut app.sysid.paste);
                let msg = app
                    .sysid
                    .load_text(&text, &settings)
                    .unwrap_or_else(|e| format!("The CSV was not loaded: {e}"));
                app.notices.push(msg);
                ui.close();
            }
        });
    });
    // Borrowed, not cloned: the records and the estimate are megabytes, drawn every frame.
    let hide_timing = app.hide_timing;
    let outcome = match &app.sysid.outcome {
        Some(Ok(o)) => o,
        Some(Err(e)) => {
            ui.colored_label(
                egui::Color32::from_rgb(220, 60, 60),
                format!("The chirp test cannot run: {e}"),
            );
            return;
        }
        None => return,
    };
    summary_ui(hide_timing, outcome, ui);
    let avail = ui.available_height();
    if ui.available_width() >= 820.0 {
        // Two columns: records and coherence beside the Bode plots.
        let h = ((avail - 20.0) / 2.0).max(150.0);
        let w = ui.available_width() / 2.0 - 8.0;
        ui.horizontal(|ui| {
            ui.vertical(|ui| {
                ui.set_width(w);
                records_ui(outcome, ui, h);
            });
            ui.vertical(|ui| {
                ui.set_width(w);
                frf_ui(outcome, ui, h);
            });
        });
    } else {
        // One column (the page scrolls): every plot keeps a readable height.
        frf_ui(outcome, ui, 300.0);
        records_ui(outcome, ui, 360.0);
    }
    pole_table_ui(outcome, ui);
    if let Some(scan) = &app.sysid.scan {
        Plot::new("sysid_scan")
            .height(140.0)
            .x_axis_label("poles")
            .y_axis_label("log10 relative RMS error")
            .show(ui, |plot_ui| {
                let pts: Vec<[f64; 2]> = scan
                    .iter()
                    .filter(|p| p.rms_error.is_finite() && p.rms_error > 0.0)
                    .map(|p| [p.poles as f64, p.rms_error.log10()])
                    .collect();
                plot_ui.line(Line::new("error", PlotPoints::from(pts.clone())));
                plot_ui.points(Points::new("", pts).radius(4.0));
            });
    }
}

fn summary_ui(hide_timing: bool, o: &Outcome, ui: &mut egui::Ui) {
    let source = match o.source {
        Source::Simulated => "simulated chirp test on Table III",
        Source::Records => "loaded records",
        Source::Response => "loaded frequency response",
    };
    let mut line = format!("Data: {source}");
    if let Some(r) = &o.records {
        line.push_str(&format!(", {} samples", r.time_s.len()));
    }
    if let Some(e) = &o.estimate {
        line.push_str(&format!(
            "; H1 from {} segments of {} samples",
            e.segments, e.segment_len
        ));
    }
    if !hide_timing {
        line.push_str(&format!(
            "; simulate {:.0} ms, estimate {:.0} ms",
            o.simulate_ms, o.estimate_ms
        ));
    }
    ui.label(line);
    match &o.fit {
        Some(Ok(f)) => {
            let mut text = format!(
                "Fit: {} poles to {} samples, relative RMS error {:.3e}, {} iterations{}",
                f.result.model.poles.len(),
                f.data.frequency_hz.len(),
                f.result.rms_error,
                f.result.iterations,
                if f.result.converged {
                    ""
                } else {
                    " (poles still moving)"
                }
            );
            if let Some(w) = f.worst_pole_error {
                text.push_str(&format!("; worst pole error against Table III {:.2e}", w));
            }
            if !hide_timing {
                text.push_str(&format!("; fit {:.1} ms", f.fit_ms));
            }
            ui.label(text);
        }
        Some(Err(e)) => {
            ui.colored_label(
                egui::Color32::from_rgb(220, 60, 60),
                format!("The fit failed: {e}"),
            );
        }
        None => {}
    }
}

fn records_ui(o: &Outcome, ui: &mut egui::Ui, h: f32) {
    let Some([torque, position]) = &o.record_plot else {
        ui.label("No time records: frequency response data were loaded.");
        return;
    };
    let link = egui::Id::unique("sysid_records");
    Plot::new("sysid_torque")
        .height(h / 2.0 - 4.0)
        .link_axis(link, [true, false])
        .x_axis_label("time [s]")
        .y_axis_label("commanded torque [N m]")
        .show(ui, |plot_ui| {
            plot_ui.line(Line::new("torque", PlotPoints::from(torque.clone())));
        });
    Plot::new("sysid_position")
        .height(h / 2.0 - 4.0)
        .link_axis(link, [true, false])
        .x_axis_label("time [s]")
        .y_axis_label("encoder position")
        .show(ui, |plot_ui| {
            plot_ui.line(Line::new("encoder", PlotPoints::from(position.clone())));
        });
    Plot::new("sysid_coherence")
        .height(h * 0.3)
        .x_grid_spacer(egui_plot::log_grid_spacer(10))
        .custom_x_axes(vec![crate::plot_axes::decades_x()])
        .include_y(0.0)
        .include_y(1.0)
        .x_axis_label("frequency [Hz]")
        .y_axis_label("coherence")
        .show(ui, |plot_ui| {
            let pts: Vec<[f64; 2]> = o
                .estimate_plot
                .iter()
                .filter(|p| p[3].is_finite())
                .map(|p| [p[0], p[3]])
                .collect();
            plot_ui.line(Line::new("coherence", PlotPoints::from(pts)));
        });
}

fn frf_ui(o: &Outcome, ui: &mut egui::Ui, h: f32) {
    let link = egui::Id::unique("sysid_frf");
    let fit = o.fit.as_ref().and_then(|f| f.as_ref().ok());
    Plot::new("sysid_mag")
        .height(h * 0.6)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .x_grid_spacer(egui_plot::log_grid_spacer(10))
        .custom_x_axes(vec![crate::plot_axes::decades_x()])
        .y_grid_spacer(egui_plot::log_grid_spacer(10))
        .custom_y_axes(vec![crate::plot_axes::decades_y()])
        .x_axis_label("frequency [Hz]")
        .y_axis_label("|H| (log)")
        .show(ui, |plot_ui| {
            let est: Vec<[f64; 2]> = o.estimate_plot.iter().map(|p| [p[0], p[1]]).collect();
            plot_ui.line(
                Line::new("estimate (H1)", PlotPoints::from(est))
                    .color(egui::Color32::from_gray(150)),
            );
            if let Some(f) = fit {
                let used: Vec<[f64; 2]> = f
                    .data
                    .frequency_hz
                    .iter()
                    .zip(&f.data.response)
                    .map(|(x, h)| [x.log10(), h.norm().log10()])
                    .collect();
                plot_ui.points(
                    Points::new("samples fitted", used)
                        .radius(1.5)
                        .shape(MarkerShape::Circle),
                );
                let c: Vec<[f64; 2]> = f.curve.iter().map(|p| [p[0], p[1]]).collect();
                plot_ui.line(Line::new("fit", PlotPoints::from(c)).width(2.0));
            }
            if !o.truth_curve.is_empty() {
                let t: Vec<[f64; 2]> = o.truth_curve.iter().map(|p| [p[0], p[1]]).collect();
                plot_ui.line(
                    Line::new("truth (Table III)", PlotPoints::from(t))
                        .style(LineStyle::dashed_loose()),
                );
            }
        });
    Plot::new("sysid_phase")
        .height(h * 0.4 + h * 0.3)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .x_grid_spacer(egui_plot::log_grid_spacer(10))
        .custom_x_axes(vec![crate::plot_axes::decades_x()])
        .x_axis_label("frequency [Hz]")
        .y_axis_label("phase [deg]")
        .show(ui, |plot_ui| {
            let est: Vec<[f64; 2]> = o.estimate_plot.iter().map(|p| [p[0], p[2]]).collect();
            plot_ui.line(
                Line::new("estimate (H1)", PlotPoints::from(est))
                    .color(egui::Color32::from_gray(150)),
            );
            if let Some(f) = fit {
                let c: Vec<[f64; 2]> = f.curve.iter().map(|p| [p[0], p[2]]).collect();
                plot_ui.line(Line::new("fit", PlotPoints::from(c)).width(2.0));
            }
            if !o.truth_curve.is_empty() {
                let t: Vec<[f64; 2]> = o.truth_curve.iter().map(|p| [p[0], p[2]]).collect();
                plot_ui.line(
                    Line::new("truth (Table III)", PlotPoints::from(t))
                        .style(LineStyle::dashed_loose()),
                );
            }
        });
}

fn pole_table_ui(o: &Outcome, ui: &mut egui::Ui) {
    let Some(Ok(f)) = &o.fit else {
        return;
    };
    egui::CollapsingHeader::new("Poles, residues and coefficients")
        .default_open(true)
        .show(ui, |ui| {
            let top_wrapped = egui::Layout::left_to_right(egui::Align::Min).with_main_wrap(true);
            ui.with_layout(top_wrapped, |ui| {
                egui::Grid::new("sysid_poles").striped(true).show(ui, |ui| {
                    ui.strong("pole [rad/s]");
                    ui.strong("residue");
                    ui.strong("nearest true pole");
                    ui.strong("rel. error");
                    ui.end_row();
                    for (i, (p, near)) in f.pole_rows.iter().enumerate() {
                        let r = f.result.model.residues[i];
                        ui.label(format!("{:.6} {:+.6}j", p.re, p.im));
                        ui.label(format!("{:.5e} {:+.5e}j", r.re, r.im));
                        match near {
                            Some((t, e)) => {
                                ui.label(format!("{:.6} {:+.6}j", t.re, t.im));
                                ui.label(format!("{e:.2e}"));
                            }
                            None => {
                                ui.label("-");
                                ui.label("-");
                            }
                        }
                        ui.end_row();
                    }
                    ui.label(format!("d = {:.4e}", f.result.model.d));
                    ui.label(format!("e = {:.4e}", f.result.model.e));
                    ui.end_row();
                });
                ui.separator();
                let layout = f.result.model.table_layout();
                egui::Grid::new("sysid_coefficients")
                    .striped(true)
                    .show(ui, |ui| {
                        ui.strong("Table III layout");
                        ui.strong("fitted");
                        ui.strong("printed");
                        ui.end_row();
                        let show_printed = o.truth.is_some() && layout.origin_factor;
                        for (i, a) in layout.a.iter().enumerate() {
                            ui.label(format!("a{i}"));
                            ui.label(format!("{a:.6e}"));
                            ui.label(if show_printed && i < 4 {
                                format!("{:.6e}", TABLE_III_A[i])
                            } else {
                                "-".to_owned()
                            });
                            ui.end_row();
                        }
                        for (i, b) in layout.b.iter().enumerate() {
                            ui.label(format!("b{i}"));
                            ui.label(format!("{b:.6e}"));
                            ui.label(if show_printed && i < 4 {
                                format!("{:.6e}", TABLE_III_B[i])
                            } else {
                                "-".to_owned()
                            });
                            ui.end_row();
                        }
                        ui.label(if layout.origin_factor {
                            "denominator x s"
                        } else {
                            "no origin factor"
                        });
                        ui.end_row();
                    });
            });
        });
}
