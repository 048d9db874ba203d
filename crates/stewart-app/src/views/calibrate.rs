//! The calibrate view: load a measured test (file dialog, drop, paste) or make a practice
//! experiment, choose the free parameters and their starting values, run the grey-box least
//! squares, see measured against starting and calibrated model with the residuals, the estimates
//! with their standard errors and correlations, the quick damping estimates beside, and apply the
//! result to the model (undoable; the parameters then say where their values came from).

use stewart_model::ParamName;
use stewart_model::calibrate::{Measurement, Method};

use crate::command::{AppCommand, CalibrationCommand};
use crate::context::ViewCtx;
use crate::figure::{Axis, Figure};
use crate::sessions::calibration::{CalibrationSession, ChannelCurves};

/// Measured data: grey dots' colour.
const MEASURED: egui::Color32 = egui::Color32::from_rgb(150, 150, 150);
/// The starting model.
const START: egui::Color32 = egui::Color32::from_rgb(230, 120, 60);
/// The calibrated model.
const CALIBRATED: egui::Color32 = egui::Color32::from_rgb(70, 160, 240);

/// The view's own state: pasted text and the starting-value fields being typed.
#[derive(Debug, Default)]
pub struct CalibrateView {
    /// Text pasted for loading.
    pub paste: String,
    /// The experiment counter (each "make an experiment" uses a new seed).
    experiments: u64,
    /// Starting-value fields as typed, by parameter.
    start_text: Vec<(ParamName, String)>,
}

fn eng(v: f64) -> String {
    crate::units::format_number(v, crate::units::Style::Scientific)
}

impl CalibrateView {
    /// Draws the view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        ui.heading("Calibrate the model to a measured test");
        ui.label("The paper leaves c1 to experiment. Bring a test (the actuator force Fa and what the sensors saw) and the model's free parameters are fitted to it by least squares on the exact model (Levenberg-Marquardt on a log scale, each channel weighted by its noise), with honest standard errors; the quick damping methods a lab course uses give c1 beside it.");
        ui.add_space(4.0);
        self.load_ui(ctx, ui);
        ui.separator();
        let Some(session) = ctx.sessions.calibration.as_ref() else {
            ui.label("No data loaded. Open a CSV (t,Fa,x1,... or frequency_hz,re,im), drop one on the window, paste it below, or make an experiment.");
            return;
        };
        data_summary(ui, session);
        self.choices_ui(ctx, ui, session);
        if let Some(stale) = crate::sessions::stale_sentence(
            "This calibration",
            &session.stale_against(ctx.persisted),
        ) {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(crate::theme::notice(ui.visuals()), stale);
                if ui.button("Run it again").clicked() {
                    ctx.send(AppCommand::Calibration(CalibrationCommand::Run));
                }
            });
        }
        ui.separator();
        let width = ui.available_width();
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
            .id_salt("calibrate_scroll")
            .show(ui, |ui| {
                ui.set_max_width(width);
                match &session.run {
                    Some(Ok(run)) => {
                        results_ui(ctx, ui, session, run);
                        if let Some(check) = &run.report.model_check {
                            ui.separator();
                            model_check_ui(ui, check);
                            if let Some(mm) = &run.report.missing_mode {
                                missing_mode_ui(ui, &run.report, mm);
                            }
                        }
                        ui.separator();
                        quick_ui(ui, session);
                        ui.separator();
                        for c in &run.curves {
                            curves_ui(ui, c, matches!(session.data, Measurement::Frequency(_)));
                        }
                    }
                    Some(Err(e)) => {
                        ui.colored_label(
                            crate::theme::error(ui.visuals()),
                            format!("The calibration failed: {e}"),
                        );
                        quick_ui(ui, session);
                        for c in &session.preview {
                            curves_ui(ui, c, matches!(session.data, Measurement::Frequency(_)));
                        }
                    }
                    None => {
                        quick_ui(ui, session);
                        ui.separator();
                        for c in &session.preview {
                            curves_ui(ui, c, matches!(session.data, Measurement::Frequency(_)));
                        }
                    }
                }
            });
    }

    fn load_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Open CSV...")
                .on_hover_text("t,Fa,<outputs> with outputs among x1 x2 x3 [m], v1 v2 v3 [m/s], a1 a2 a3 [m/s^2], f_sensor [N]; or frequency_hz,re,im (or magnitude,phase_deg) of x1 per Fa")
                .clicked()
            {
                ctx.send(AppCommand::Calibration(CalibrationCommand::OpenFile));
            }
            if ui
                .button("Make an experiment")
                .on_hover_text("Synthesise a release test (hold 1 kN, let go: x1, a1 and the sensor force, 2 % noise) from hidden true values of c1 and k4, for practice: fit it, then reveal the truth")
                .clicked()
            {
                self.experiments += 1;
                let seed = web_time::SystemTime::now()
                    .duration_since(web_time::SystemTime::UNIX_EPOCH)
                    .map_or(self.experiments, |d| d.as_nanos() as u64 ^ self.experiments);
                ctx.send(AppCommand::Calibration(CalibrationCommand::MakeExperiment(seed)));
            }
            if let Some(s) = &ctx.sessions.calibration {
                if ui.button("Download data").on_hover_text("the loaded data as CSV").clicked() {
                    ctx.send(AppCommand::Download {
                        filename: "stewart-calibration-data.csv".to_owned(),
                        mime: "text/csv",
                        text: s.data.to_csv(),
                    });
                }
                if ui.button("Clear").clicked() {
                    ctx.send(AppCommand::Calibration(CalibrationCommand::Clear));
                }
            }
        });
        egui::CollapsingHeader::new("Paste CSV text")
            .id_salt("calibrate_paste")
            .show(ui, |ui| {
                ui.add(
                    egui::TextEdit::multiline(&mut self.paste)
                        .desired_rows(4)
                        .desired_width(f32::INFINITY)
                        .hint_text("t,Fa,x1\n0,0,0\n0.001,10,1e-8\n..."),
                );
                if ui.button("Load pasted text").clicked() && !self.paste.trim().is_empty() {
                    ctx.send(AppCommand::LoadText {
                        name: "pasted text".to_owned(),
                        text: std::mem::take(&mut self.paste),
                    });
                }
            });
    }

    fn choices_ui(
        &mut self,
        ctx: &mut ViewCtx<'_>,
        ui: &mut egui::Ui,
        session: &CalibrationSession,
    ) {
        let model = ctx.scenario().parameters;
        let mut c = ctx.persisted.calibration.clone();
        let mut changed = false;
        ui.horizontal_wrapped(|ui| {
            ui.strong("Free:");
            for name in ParamName::ALL {
                let mut on = c.free.contains(&name);
                if ui
                    .checkbox(&mut on, name.as_str())
                    .on_hover_text(name.description())
                    .changed()
                {
                    if on {
                        c.free.push(name);
                        c.free.sort();
                    } else {
                        c.free.retain(|n| *n != name);
                    }
                    changed = true;
                }
            }
        });
        ui.horizontal_wrapped(|ui| {
            ui.label("Start:");
            for name in c.free.clone() {
                let current = c.start_values.iter().find(|(n, _)| *n == name).map_or(model.get(name), |(_, v)| *v);
                let idx = match self.start_text.iter().position(|(n, _)| *n == name) {
                    Some(i) => i,
                    None => {
                        self.start_text.push((name, eng(current)));
                        self.start_text.len() - 1
                    }
                };
                let label = ui.label(format!("{name} [{}]", name.unit()));
                let edit = ui
                    .add(egui::TextEdit::singleline(&mut self.start_text[idx].1).desired_width(80.0))
                    .labelled_by(label.id);
                if edit.lost_focus() {
                    match stewart_model::input::parse_number(&self.start_text[idx].1).map(|v| name.check(v)) {
                        Some(Ok(v)) if v > 0.0 => {
                            c.start_values.retain(|(n, _)| *n != name);
                            if v != model.get(name) {
                                c.start_values.push((name, v));
                            }
                            changed = true;
                        }
                        _ => {
                            ctx.notice(format!("Start of {name} not taken: {} (a value above 0 on the fit's log scale)", name.allowed()));
                            self.start_text[idx].1 = eng(current);
                        }
                    }
                } else if !edit.has_focus() {
                    self.start_text[idx].1 = eng(current);
                }
            }
            let label = ui.label("starts");
            let mut starts = c.starts;
            if ui
                .add(egui::DragValue::new(&mut starts).range(1..=20))
                .labelled_by(label.id)
                .on_hover_text("more than 1 adds seeded random starts within a decade of the values above; the best fit is kept")
                .changed()
            {
                c.starts = starts;
                changed = true;
            }
        });
        if changed {
            ctx.send(AppCommand::SetCalibrationChoices(c));
        }
        ui.horizontal_wrapped(|ui| {
            let run = ui.add_enabled(!ctx.persisted.calibration.free.is_empty(), egui::Button::new("Run calibration"));
            if run.clicked() {
                ctx.send(AppCommand::Calibration(CalibrationCommand::Run));
            }
            let can_apply = matches!(&session.run, Some(Ok(r)) if r.report.parameters.values().any(|e| e.estimate.is_some()));
            if ui
                .add_enabled(can_apply, egui::Button::new("Apply to model"))
                .on_hover_text("put the estimates into the model: every view then uses them, and the parameters say where they came from (undoable)")
                .clicked()
            {
                ctx.send(AppCommand::Calibration(CalibrationCommand::Apply));
            }
            if ui.add_enabled(ctx.can_undo, egui::Button::new("Undo apply")).clicked() {
                ctx.send(AppCommand::UndoApply);
            }
            if session.truth.is_some() && !session.revealed && ui.button("Reveal the true values").clicked() {
                ctx.send(AppCommand::Calibration(CalibrationCommand::Reveal));
            }
        });
    }
}

fn data_summary(ui: &mut egui::Ui, s: &CalibrationSession) {
    let channels: Vec<String> = s
        .data
        .channels()
        .iter()
        .map(|c| format!("{c} [{}]", c.unit()))
        .collect();
    let what = match &s.data {
        Measurement::Time(r) => format!(
            "{} samples at {} s, {:.3} s long",
            r.t_s.len(),
            eng(r.dt_s()),
            r.t_s.last().copied().unwrap_or(0.0)
        ),
        Measurement::Frequency(r) => format!(
            "{} frequencies, {} to {} Hz",
            r.frequency_hz.len(),
            eng(r.frequency_hz[0]),
            eng(*r.frequency_hz.last().unwrap_or(&0.0))
        ),
    };
    ui.label(format!(
        "Data: {} - {what}; channels {}.",
        s.name,
        channels.join(", ")
    ));
    if s.truth.is_some() {
        ui.small("A practice experiment: its true c1 and k4 are hidden until you reveal them. The other parameters are the model's.");
    }
}

fn results_ui(
    ctx: &ViewCtx<'_>,
    ui: &mut egui::Ui,
    s: &CalibrationSession,
    run: &crate::sessions::calibration::CalibrationRun,
) {
    let r = &run.report;
    let timing = if ctx.hide_timing {
        String::new()
    } else {
        format!(", {:.1} ms", run.compute_ms)
    };
    let status = if r.converged {
        format!("converged ({})", r.stop_reason)
    } else {
        format!("NOT converged ({})", r.stop_reason)
    };
    ui.label(format!(
        "Least squares: {} iterations, {status}, {} residuals{timing}.",
        r.iterations, r.residual_count
    ));
    egui::Grid::new("calibrate_estimates")
        .striped(true)
        .show(ui, |ui| {
            ui.strong("parameter");
            ui.strong("start");
            ui.strong(format!(
                "estimate ± 1 std error ({})",
                if r.standard_errors_shown == "robust" {
                    "robust"
                } else {
                    "white noise"
                }
            ));
            ui.strong("rel. error");
            ui.strong("white / robust std error");
            if s.revealed {
                ui.strong("true value");
            }
            ui.end_row();
            for name in &r.free {
                let Some(e) = r.parameters.get(name.as_str()) else {
                    continue;
                };
                ui.label(format!("{name} [{}]", name.unit()));
                ui.label(eng(e.initial));
                match (e.estimate, e.std_error) {
                    (Some(v), Some(se)) => {
                        ui.label(format!("{} ± {:.2e}", eng(v), se));
                        ui.label(format!("{:.3} %", 100.0 * se / v));
                    }
                    (Some(v), None) => {
                        ui.label(eng(v));
                        ui.label("-");
                    }
                    _ => {
                        ui.colored_label(crate::theme::notice(ui.visuals()), "not determined");
                        ui.label("-");
                    }
                }
                let both =
                    |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{v:.2e}"));
                ui.label(format!(
                    "{} / {}",
                    both(e.std_error_white),
                    both(e.std_error_robust)
                ));
                if s.revealed
                    && let Some(t) = &s.truth
                {
                    let truth = t.get(*name);
                    let text = match (e.estimate, e.std_error) {
                        (Some(v), Some(se)) if se > 0.0 => {
                            format!("{} ({:+.1} std errors)", eng(truth), (truth - v) / se)
                        }
                        _ => eng(truth),
                    };
                    ui.label(text);
                }
                ui.end_row();
            }
        });
    if r.free.len() > 1 {
        ui.label("Correlation of the estimates (near ±1: the data cannot tell them apart):");
        egui::Grid::new("calibrate_correlation").show(ui, |ui| {
            ui.label("");
            for n in &r.free {
                ui.strong(n.as_str());
            }
            ui.end_row();
            for (i, row) in r.correlation.iter().enumerate() {
                ui.strong(r.free[i].as_str());
                for v in row {
                    ui.label(v.map_or_else(|| "-".to_owned(), |v| format!("{v:+.3}")));
                }
                ui.end_row();
            }
        });
    }
    let residuals: Vec<String> = r
        .rms_residual
        .iter()
        .map(|(c, v)| {
            let how = if r.noise_estimated.contains(c) {
                "noise estimated"
            } else {
                "noise given"
            };
            format!(
                "{c}: RMS {v:.3e} ({how} {:.3e})",
                r.noise.get(c).copied().unwrap_or(f64::NAN)
            )
        })
        .collect();
    ui.label(format!("Residuals: {}.", residuals.join("; ")));
    for w in &r.warnings {
        ui.colored_label(crate::theme::notice(ui.visuals()), format!("Warning: {w}"));
    }
}

/// The refit with a mode at the residual peak: the sentence, and each estimate beside its
/// refitted value and the bias between them.
fn missing_mode_ui(
    ui: &mut egui::Ui,
    report: &stewart_model::calibrate::CalibrationReport,
    mm: &stewart_model::calibrate::missing_mode::MissingModeRefit,
) {
    ui.strong("Refit with the missing mode (how far off the estimates are)");
    let three_mass = report
        .parameters
        .iter()
        .filter_map(|(k, e)| e.estimate.map(|v| (k.clone(), (v, e.std_error))))
        .collect();
    let sentence = mm.sentence(&three_mass);
    if mm.explains {
        ui.colored_label(crate::theme::notice(ui.visuals()), sentence);
    } else {
        ui.label(sentence);
    }
    if !mm.explains {
        return;
    }
    egui::Grid::new("calibrate_missing_mode")
        .striped(true)
        .show(ui, |ui| {
            ui.strong("parameter");
            ui.strong("three-mass estimate");
            ui.strong("refitted with the mode");
            ui.strong("bias");
            ui.end_row();
            for (name, v) in &mm.refitted {
                let est = report.parameters.get(name).and_then(|e| e.estimate);
                ui.label(name);
                ui.label(est.map_or_else(|| "-".to_owned(), |e| format!("{e:.5e}")));
                ui.label(match mm.refitted_std_error.get(name) {
                    Some(se) => format!("{v:.5e} ± {se:.1e}"),
                    None => format!("{v:.5e}"),
                });
                ui.label(
                    mm.bias
                        .get(name)
                        .map_or_else(|| "-".to_owned(), |b| format!("{:+.1} %", 100.0 * b / v)),
                );
                ui.end_row();
            }
        });
}

/// The model check: its verdict in words, each channel's residual autocorrelation against its
/// bounds and the residual spectrum with its named peaks.
fn model_check_ui(ui: &mut egui::Ui, check: &stewart_model::calibrate::adequacy::ModelCheck) {
    use crate::figure::model::{Anchor, Axis, Figure, Mark};
    ui.strong("Model check (are the residuals the noise?)");
    if check.rejects {
        ui.colored_label(crate::theme::notice(ui.visuals()), &check.verdict);
    } else {
        ui.label(&check.verdict);
    }
    for c in &check.channels {
        ui.label(format!(
            "{}: Ljung-Box Q = {:.1} over 20 lags (p = {:.2e}); cross-correlation with Fa p = {:.2e}{}.",
            c.channel,
            c.ljung_box_q,
            c.ljung_box_p,
            c.input_cross_correlation_p,
            if c.rejects { ": rejected" } else { "" }
        ));
    }
    let mut auto = Figure::new(
        "calibrate_residual_autocorrelation",
        "Residual autocorrelation (dashed: the 95 % bounds of white noise)",
        Axis::new("lag", "samples"),
        Axis::new("autocorrelation", ""),
    );
    #[allow(clippy::cast_precision_loss)]
    for c in &check.channels {
        let points = c
            .autocorrelation
            .iter()
            .enumerate()
            .map(|(k, v)| [(k + 1) as f64, *v])
            .collect();
        auto.line(c.channel.clone(), points);
    }
    if let Some(c) = check.channels.first() {
        #[allow(clippy::cast_precision_loss)]
        let last = c.autocorrelation.len() as f64;
        for sign in [1.0, -1.0] {
            let b = sign * c.autocorrelation_bound;
            auto.line(
                if sign > 0.0 { "bound" } else { "-bound" },
                vec![[1.0, b], [last, b]],
            )
            .dashed = true;
        }
    }
    crate::figure::ui::show(ui, &auto, 150.0, |p| p, |_| ());
    let mut spectrum = Figure::new(
        "calibrate_residual_spectrum",
        "Residual spectrum (named: the peaks the check found)",
        Axis::new("frequency", "Hz"),
        Axis::new("power density (relative to its median)", "").log10(),
    );
    for c in &check.channels {
        let mut sorted: Vec<f64> = c.spectrum.iter().skip(2).copied().collect();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
        if median <= 0.0 {
            continue;
        }
        let points = c
            .spectrum_hz
            .iter()
            .zip(&c.spectrum)
            .skip(1)
            .filter(|(_, p)| **p > 0.0)
            .map(|(f, p)| [*f, (p / median).log10()])
            .collect();
        spectrum.line(format!("{} residual", c.channel), points);
        for peak in &c.peaks {
            let what = match peak.model_mode_hz {
                Some(m) => format!(
                    "{:.1} Hz ({}: on the model's {m:.1} Hz mode)",
                    peak.frequency_hz, c.channel
                ),
                None => format!(
                    "{:.1} Hz ({}: not in the model)",
                    peak.frequency_hz, c.channel
                ),
            };
            // Beside the peak, with room above it for the words.
            let top = peak.ratio_to_median.log10();
            spectrum.include.push([peak.frequency_hz, top + 0.6]);
            spectrum.mark(Mark::Text {
                x: peak.frequency_hz + 5.0,
                y: top + 0.2,
                text: what,
                anchor: Anchor::Start,
            });
        }
    }
    crate::figure::ui::show(ui, &spectrum, 170.0, |p| p, |_| ());
}

fn quick_ui(ui: &mut egui::Ui, s: &CalibrationSession) {
    if s.quick.is_empty() {
        return;
    }
    ui.strong("Quick estimates of c1 (mode 1's damping ratio, turned into c1 through the model)");
    egui::Grid::new("calibrate_quick")
        .striped(true)
        .show(ui, |ui| {
            ui.strong("method");
            ui.strong("damping ratio");
            ui.strong("frequency [Hz]");
            ui.strong("c1 [N s/m]");
            ui.end_row();
            for q in &s.quick {
                ui.label(match q.method {
                    Method::LogDecrement => "logarithmic decrement",
                    Method::HalfPower => "half-power bandwidth",
                    Method::Circle => "circle fit (mobility)",
                    Method::LeastSquares => "least squares",
                });
                match (&q.damping, q.c1_n_s_per_m) {
                    (Some(d), Some(c1)) => {
                        ui.label(format!("{:.5}", d.damping_ratio));
                        ui.label(format!("{:.4}", d.frequency_hz));
                        ui.label(eng(c1));
                    }
                    _ => {
                        ui.colored_label(
                            crate::theme::notice(ui.visuals()),
                            "does not apply (below)",
                        );
                        ui.label("");
                        ui.label("");
                    }
                }
                ui.end_row();
            }
        });
    for q in &s.quick {
        if let Some(e) = &q.error {
            ui.colored_label(crate::theme::notice(ui.visuals()), e);
        }
    }
    ui.small("Why they differ: the decrement reads only the decay's peaks (noise biases the small late ones), the half-power formula is exact only for light damping (its error grows as zeta squared) and needs a fine frequency grid, the circle assumes one mode; the least squares uses every sample of every channel with the whole model, so it has the smallest error, and it says how large that error is.");
}

fn curves_ui(ui: &mut egui::Ui, c: &ChannelCurves, frequency: bool) {
    let id = format!("calibrate_{}", c.name);
    let width = ui.available_width().max(200.0);
    let x_axis = if frequency {
        Axis::new("frequency", "Hz").log10()
    } else {
        Axis::new("time", "s")
    };
    let y_axis = if frequency {
        Axis::new(format!("|{}|", c.name), c.unit.clone()).log10()
    } else {
        Axis::new(c.name.clone(), c.unit.clone())
    };
    let three = |fig: &mut Figure, curves: [&Vec<[f64; 2]>; 3]| {
        fig.line("measured", curves[0].clone()).color = MEASURED;
        if !curves[1].is_empty() {
            let s = fig.line("start model", curves[1].clone());
            s.color = START;
            s.dashed = true;
        }
        if !curves[2].is_empty() {
            fig.line("calibrated", curves[2].clone()).color = CALIBRATED;
        }
    };
    let mut main = Figure::new(
        format!("{id}_main"),
        format!("{}: measured and models", c.name),
        x_axis.clone(),
        y_axis,
    );
    three(&mut main, [&c.measured, &c.start, &c.calibrated]);
    crate::figure::ui::show(ui, &main, 196.0, |p| p.width(width), |_| ());
    if frequency && !c.phase[0].is_empty() {
        let mut phase = Figure::new(
            format!("{id}_phase"),
            format!("{}: phase", c.name),
            x_axis.clone(),
            Axis::new("phase", "deg"),
        );
        three(&mut phase, [&c.phase[0], &c.phase[1], &c.phase[2]]);
        crate::figure::ui::show(ui, &phase, 136.0, |p| p.width(width), |_| ());
    }
    if !c.residual.is_empty() {
        let y = if frequency {
            Axis::new("ln |model / data|", "")
        } else {
            Axis::new("residual", c.unit.clone())
        };
        let mut res = Figure::new(
            format!("{id}_residual"),
            format!("{}: residual", c.name),
            x_axis,
            y,
        );
        let s = res.line("calibrated - measured", c.residual.clone());
        s.color = CALIBRATED;
        s.width = 1.0;
        crate::figure::ui::show(ui, &res, 116.0, |p| p.width(width), |_| ());
    }
    ui.add_space(6.0);
}
