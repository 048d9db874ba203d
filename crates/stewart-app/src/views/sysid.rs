//! The system identification view: run the chirp test on the Table III motor (or load measured
//! records or response data), see the records, the H1 estimate with its coherence, fit a chosen
//! order by vector fitting, compare the fit with the data and the truth, export the coefficients.
//! The pipeline is the engine's (`sysid::Session`); the app runs it on this view's commands.

use stewart_model::input::ChirpSweep;
use stewart_model::motor::{TABLE_III_A, TABLE_III_B};
use stewart_model::sysid::vectfit::OriginPole;
use stewart_model::sysid::{DataSource, EstimateWeighting, default_selection};

use crate::command::{AppCommand, SysidCommand};
use crate::context::ViewCtx;
use crate::figure::{Axis, Figure, Marker};
use crate::sessions::sysid::SysidRun;

/// The view's own state: the text pasted for loading.
#[derive(Debug, Default)]
pub struct SysidView {
    /// Text pasted for loading.
    pub paste: String,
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

/// The settings; a change is sent to the app, and the action it calls for returned.
fn settings_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) -> Option<SysidCommand> {
    let mut s = ctx.persisted.sysid.clone();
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
        ui.add_labelled(label.id, egui::DragValue::new(&mut s.chirp.amplitude_n_m).range(0.01..=100.0).speed(0.1));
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
                EstimateWeighting::Auto => "weights: coherence / |H| (records), 1 / |H| (response)",
                EstimateWeighting::Coherence => "weights: coherence / |H|",
                EstimateWeighting::Relative => "weights: 1 / |H|",
                EstimateWeighting::Sqrt => "weights: 1 / sqrt|H|",
                EstimateWeighting::Uniform => "weights: uniform",
                EstimateWeighting::User => "weights: the file's",
            })
            .show_ui(ui, |ui| {
                for (w, name) in [
                    (EstimateWeighting::Auto, "automatic: coherence / |H| for records, 1 / |H| for response data"),
                    (EstimateWeighting::Coherence, "coherence / |H| (noisy samples count less; records only)"),
                    (EstimateWeighting::Relative, "1 / |H| (relative)"),
                    (EstimateWeighting::Sqrt, "1 / sqrt|H|"),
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
    if s != ctx.persisted.sysid {
        ctx.send(AppCommand::SetSysidSettings(Box::new(s)));
    }
    if rerun {
        Some(SysidCommand::Run)
    } else if reestimate {
        Some(SysidCommand::Reestimate)
    } else if refit {
        Some(SysidCommand::Refit)
    } else {
        None
    }
}

impl SysidView {
    /// Draws the sysid view (scrollable: the pole table is below the plots).
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
            .auto_shrink([false, false])
            .show(ui, |ui| self.contents_ui(ctx, ui));
    }

    fn contents_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        ui.heading("System identification: chirp test, H1 estimate, vector fitting");
        egui::CollapsingHeader::new("About this view").show(ui, |ui| {
            ui.label("The paper identified the motor (Table III) from a chirp torque test by vector fitting. Here the Table III model is driven by the chirp (the torque is continuous, the encoder sampled, optional seeded noise), the frequency response is estimated by H1 = S_uy / S_uu with Welch averaging (Hann, linear detrend), and a rational model is fitted by relaxed vector fitting (our implementation of Gustavsen & Semlyen). The truth is shown beside the fit. Drop or paste a t,input,output or frequency_hz,re,im CSV to fit your own measurement.");
        });
        if let Some(action) = settings_ui(ctx, ui) {
            ctx.send(AppCommand::Sysid(action));
        }
        self.actions_ui(ctx, ui);
        // Borrowed, not cloned: the records and the estimate are megabytes, drawn every frame.
        let run = match &ctx.sessions.sysid {
            Some(Ok(r)) => r,
            Some(Err(e)) => {
                ui.colored_label(
                    crate::theme::error(ui.visuals()),
                    format!("The chirp test cannot run: {e}"),
                );
                return;
            }
            None => return,
        };
        if let Some(stale) = crate::sessions::stale_sentence(
            "This identification",
            &run.stale_against(&ctx.persisted.sysid),
        ) {
            ui.colored_label(crate::theme::notice(ui.visuals()), stale);
        }
        summary_ui(ctx.hide_timing, run, ui);
        let avail = ui.available_height();
        if ui.available_width() >= 820.0 {
            // Two columns: records and coherence beside the Bode plots.
            let h = ((avail - 20.0) / 2.0).max(150.0);
            let w = ui.available_width() / 2.0 - 8.0;
            ui.horizontal(|ui| {
                ui.vertical(|ui| {
                    ui.set_width(w);
                    records_ui(run, ui, h);
                });
                ui.vertical(|ui| {
                    ui.set_width(w);
                    frf_ui(run, ui, h);
                });
            });
        } else {
            // One column (the page scrolls): every plot keeps a readable height.
            frf_ui(run, ui, 300.0);
            records_ui(run, ui, 360.0);
        }
        pole_table_ui(run, ui);
        if let Some(scan) = &run.scan {
            let pts: Vec<[f64; 2]> = scan
                .iter()
                .filter(|p| p.rms_error.is_finite() && p.rms_error > 0.0)
                .map(|p| [p.poles as f64, p.rms_error.log10()])
                .collect();
            let mut fig = Figure::new(
                "sysid_scan",
                "Order aid: fit error against the number of poles",
                Axis::new("poles", ""),
                Axis::new("relative RMS error", "").log10(),
            );
            fig.line("error", pts).marker = Some((Marker::Dot, 4.0));
            crate::figure::ui::show(ui, &fig, 166.0, |p| p, |_| ());
        }
    }

    fn actions_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        let run = match &ctx.sessions.sysid {
            Some(Ok(r)) => Some(r),
            _ => None,
        };
        ui.horizontal_wrapped(|ui| {
            if ui.button("Order aid (error against 1..8 poles)").clicked() {
                ctx.send(AppCommand::Sysid(SysidCommand::OrderScan));
            }
            if ui.button("Export fit (JSON)").clicked() {
                match run.and_then(SysidRun::report) {
                    Some(report) => ctx.send(AppCommand::Download {
                        filename: "stewart-fit.json".to_owned(),
                        mime: "application/json",
                        text: report.to_json(),
                    }),
                    None => ctx.notice("There is no fit to export."),
                }
            }
            if ui.button("Export records (CSV)").clicked()
                && let Some(r) = run.and_then(|r| r.session.records.as_ref())
            {
                ctx.send(AppCommand::Download {
                    filename: "stewart-chirp-records.csv".to_owned(),
                    mime: "text/csv",
                    text: r.to_csv(),
                });
            }
            ui.menu_button("Load CSV", |ui| {
                let label = ui.label(
                    "Paste t,input,output records or frequency_hz,re,im (or magnitude,phase_deg) data:",
                );
                ui.add_labelled(
                    label.id,
                    egui::TextEdit::multiline(&mut self.paste)
                        .desired_rows(5)
                        .desired_width(360.0),
                );
                if ui.button("Load").clicked() {
                    ctx.send(AppCommand::LoadText {
                        name: "pasted text".to_owned(),
                        text: std::mem::take(&mut self.paste),
                    });
                    ui.close();
                }
            });
        });
    }
}

fn summary_ui(hide_timing: bool, run: &SysidRun, ui: &mut egui::Ui) {
    let o = &run.session;
    let source = match o.source {
        DataSource::Simulated => "simulated chirp test on Table III",
        DataSource::Records => "loaded records",
        DataSource::Response => "loaded frequency response",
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
    match &run.fit {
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
                crate::theme::error(ui.visuals()),
                format!("The fit failed: {e}"),
            );
        }
        None => {}
    }
}

fn records_ui(o: &SysidRun, ui: &mut egui::Ui, h: f32) {
    let Some([torque, position]) = &o.record_plot else {
        ui.label("No time records: frequency response data were loaded.");
        return;
    };
    let link = egui::Id::unique("sysid_records");
    let t = Axis::new("time", "s");
    let mut tq = Figure::new(
        "sysid_torque",
        "Commanded torque (the chirp)",
        t.clone(),
        Axis::new("torque", "N m"),
    );
    tq.line("torque", torque.clone());
    let mut pos = Figure::new(
        "sysid_position",
        "Measured encoder position",
        t,
        Axis::new("position", "encoder units"),
    );
    pos.line("encoder", position.clone());
    let mut coh = Figure::new(
        "sysid_coherence",
        "Coherence",
        Axis::new("frequency", "Hz").log10(),
        Axis::new("coherence", ""),
    );
    coh.include = vec![[f64::NAN, 0.0], [f64::NAN, 1.0]];
    coh.line(
        "coherence",
        o.estimate_plot
            .iter()
            .filter(|p| p[3].is_finite())
            .map(|p| [p[0], p[3]])
            .collect(),
    );
    let rh = h / 2.0 - 4.0;
    crate::figure::ui::show(ui, &tq, rh, |p| p.link_axis(link, [true, false]), |_| ());
    crate::figure::ui::show(ui, &pos, rh, |p| p.link_axis(link, [true, false]), |_| ());
    crate::figure::ui::show(ui, &coh, h * 0.3, |p| p, |_| ());
}

fn frf_ui(o: &SysidRun, ui: &mut egui::Ui, h: f32) {
    let link = egui::Id::unique("sysid_frf");
    let fit = o.fitted();
    let freq = Axis::new("frequency", "Hz").log10();
    let mut mag = Figure::new(
        "sysid_mag",
        "Chirp identification: magnitude (estimate, fit, truth)",
        freq.clone(),
        Axis::new("|H|", "encoder units / N m").log10(),
    );
    let mut phase = Figure::new(
        "sysid_phase",
        "Chirp identification: phase",
        freq,
        Axis::new("phase", "deg"),
    );
    for (fig, k) in [(&mut mag, 1), (&mut phase, 2)] {
        let est = fig.line(
            "estimate (H1)",
            o.estimate_plot.iter().map(|p| [p[0], p[k]]).collect(),
        );
        est.color = crate::figure::ui::REFERENCE_GREY;
        // The same colour for the same curve in both linked plots.
        let [samples, fitted, truth] = [
            crate::figure::auto_color(0),
            crate::figure::auto_color(1),
            crate::figure::auto_color(2),
        ];
        if k == 1
            && let Some(f) = fit
        {
            let used: Vec<[f64; 2]> = f
                .data
                .frequency_hz
                .iter()
                .zip(&f.data.response)
                .map(|(x, h)| [x.log10(), h.norm().log10()])
                .collect();
            fig.points("samples fitted", used, Marker::Dot, 1.5).color = samples;
        }
        if fit.is_some() {
            let f = fig.line("fit", o.fit_curve.iter().map(|p| [p[0], p[k]]).collect());
            f.width = 2.0;
            f.color = fitted;
        }
        if !o.truth_curve.is_empty() {
            let t = fig.line(
                "truth (Table III)",
                o.truth_curve.iter().map(|p| [p[0], p[k]]).collect(),
            );
            t.dashed = true;
            t.color = truth;
        }
    }
    crate::figure::ui::show(
        ui,
        &mag,
        h * 0.6,
        |p| p.link_axis(link, [true, false]),
        |_| (),
    );
    crate::figure::ui::show(
        ui,
        &phase,
        h * 0.7,
        |p| p.link_axis(link, [true, false]),
        |_| (),
    );
}

fn pole_table_ui(o: &SysidRun, ui: &mut egui::Ui) {
    let Some(f) = o.fitted() else {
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
                    for (i, (p, near)) in f.pole_matches.iter().enumerate() {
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
                        let show_printed = o.session.truth.is_some() && layout.origin_factor;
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
