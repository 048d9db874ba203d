//! The docking view's dispersion: which inputs vary (the IDSS closing rate, the contact +-30 %,
//! the last calibration's estimates with their covariance), the samples, the session's progress,
//! and the results: the probability of capture, each metric's statistics, a histogram, the
//! sensitivities and the worst case, which loads as one run.

use stewart_model::docking::dispersion::{DispersionReport, METRICS};

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::figure::{Axis, Figure};
use crate::state::{MAX_APP_DISPERSION_SAMPLES, MAX_APP_ENVELOPE_POINTS};
use crate::units::format_eng;

/// A metric in words, with its unit.
fn metric_words(name: &str) -> (&'static str, &'static str) {
    match name {
        "restitution" => ("emulated restitution", ""),
        "restitution_error" => ("restitution error (emulated - ideal)", ""),
        "peak_contact_force_n" => ("peak contact force", "N"),
        "peak_force_ratio" => ("peak force ratio (emulated / ideal)", ""),
        "contact_duration_s" => ("contact duration", "s"),
        "energy_ratio" => ("energy ratio (after / before)", ""),
        _ => ("?", ""),
    }
}

fn value_text(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        format!("{v:.4}")
    } else {
        format!("{} {unit}", format_eng(v))
    }
}

/// Draws the dispersion section.
pub(super) fn dispersion_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.strong("Dispersion: the docking over the inputs it is not sure of");
    ui.label(
        "Each sample draws the chosen inputs, runs the facility and the ideal docking, and the \
         samples together say how the results spread, how often the latch captures, which input \
         drives what, and which sample is the worst.",
    );
    let current = ctx.persisted.dispersion;
    let mut next = current;
    let has_calibration = ctx
        .sessions
        .calibration
        .as_ref()
        .and_then(|c| c.run.as_ref())
        .is_some_and(Result::is_ok);
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(
            &mut next.closing_rate,
            "closing rate 0.05 to 0.10 m/s (IDSS)",
        );
        ui.checkbox(
            &mut next.contact,
            "contact stiffness and damping +-30 % (assumed)",
        );
        ui.add_enabled_ui(has_calibration || next.calibrated, |ui| {
            ui.checkbox(
                &mut next.calibrated,
                "the last calibration's estimates, with their covariance",
            )
        })
        .response
        .on_disabled_hover_text("run a calibration in the Calibrate view first");
    });
    ui.horizontal_wrapped(|ui| {
        let l = ui.label("samples");
        ui.add(egui::DragValue::new(&mut next.samples).range(2..=MAX_APP_DISPERSION_SAMPLES))
            .labelled_by(l.id);
        ui.checkbox(&mut next.sobol, "Sobol points (quasi-Monte Carlo)");
        let l = ui.label("seed");
        ui.add(egui::DragValue::new(&mut next.seed).range(0..=u64::from(u32::MAX)))
            .labelled_by(l.id);
    });
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(
            &mut next.sobol_indices,
            "Sobol indices (samples x (inputs + 2) runs) instead of rank correlations",
        );
        ui.checkbox(&mut next.stability, "each sample's loop stability");
        let mut envelope = next.envelope_points > 0;
        if ui
            .checkbox(
                &mut envelope,
                "capture envelope: closing rate x contact stiffness",
            )
            .changed()
        {
            next.envelope_points = if envelope { 11 } else { 0 };
        }
        if envelope {
            let l = ui.label("points a side");
            ui.add(
                egui::DragValue::new(&mut next.envelope_points).range(3..=MAX_APP_ENVELOPE_POINTS),
            )
            .labelled_by(l.id);
        }
    });
    ui.horizontal_wrapped(|ui| {
        let running = ctx.sessions.dispersion.as_ref().is_some_and(|d| !d.done);
        if running {
            if ui.button("Stop").clicked() {
                ctx.send(AppCommand::RunDispersion(false));
            }
        } else if ui
            .button("Run dispersion")
            .on_hover_text("every sample runs the facility and the ideal docking")
            .clicked()
        {
            ctx.send(AppCommand::RunDispersion(true));
        }
        if let Some(d) = &ctx.sessions.dispersion {
            super::progress::progress_bar(ui, d.progress(), "runs", d.compute_ms, ctx.hide_timing);
        }
    });
    if next != current {
        ctx.send(AppCommand::SetDispersion(next));
    }
    let Some(state) = &ctx.sessions.dispersion else {
        ui.weak("Press \"Run dispersion\".");
        return;
    };
    if let Some(e) = &state.error {
        ui.colored_label(
            crate::theme::error(ui.visuals()),
            format!("The dispersion stopped: {e}"),
        );
    }
    if let Some(stale) =
        crate::sessions::stale_sentence("This dispersion", &state.stale_against(ctx.persisted))
    {
        ui.colored_label(crate::theme::notice(ui.visuals()), stale);
    }
    let Some(r) = &state.report else {
        return;
    };
    results_ui(ctx, ui, r, next.metric);
}

fn results_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui, r: &DispersionReport, chosen: usize) {
    let p = &r.capture_probability;
    ui.label(format!(
        "Capture (the latch closing) in {} of {} samples: probability {:.3}, 95 % interval {:.3} to {:.3} (Wilson).",
        p.successes, p.trials, p.estimate, p.lo, p.hi
    ));
    if let Some(p) = &r.stable_probability {
        ui.label(format!(
            "A stable loop in {} of {} samples: probability {:.3}, 95 % interval {:.3} to {:.3} (Wilson).",
            p.successes, p.trials, p.estimate, p.lo, p.hi
        ));
    }
    egui::Grid::new("dispersion_metrics")
        .striped(true)
        .show(ui, |ui| {
            for h in ["metric", "mean", "sd", "5 %", "median", "95 %", "samples"] {
                ui.strong(h);
            }
            ui.end_row();
            for m in METRICS {
                let Some(s) = r.metrics.get(m) else {
                    continue;
                };
                let (words, unit) = metric_words(m);
                ui.label(words);
                for v in [s.mean, s.sd, s.p5, s.p50, s.p95] {
                    ui.label(value_text(v, unit));
                }
                ui.label(format!("{}", s.count));
                ui.end_row();
            }
        });
    let name = METRICS.get(chosen).copied().unwrap_or(METRICS[0]);
    let mut pick = chosen.min(METRICS.len() - 1);
    ui.horizontal(|ui| {
        let l = ui.label("histogram of");
        egui::ComboBox::from_id_salt("dispersion_metric")
            .selected_text(metric_words(name).0)
            .show_ui(ui, |ui| {
                for (i, m) in METRICS.iter().enumerate() {
                    ui.selectable_value(&mut pick, i, metric_words(m).0);
                }
            })
            .response
            .labelled_by(l.id);
    });
    if pick != chosen {
        let mut c = ctx.persisted.dispersion;
        c.metric = pick;
        ctx.send(AppCommand::SetDispersion(c));
    }
    if let Some(s) = r.metrics.get(name) {
        let (words, unit) = metric_words(name);
        let mut fig = Figure::new(
            "docking_dispersion_histogram",
            format!("{words} over {} samples", s.count),
            Axis::new(words, unit),
            Axis::new("samples", ""),
        );
        // A frequency polygon: each bin's count at its centre (x rises, as every line's does).
        let h = &s.histogram;
        #[allow(clippy::cast_precision_loss)]
        let points: Vec<[f64; 2]> = h
            .counts
            .iter()
            .enumerate()
            .map(|(i, c)| [0.5 * (h.edges[i] + h.edges[i + 1]), *c as f64])
            .collect();
        fig.line("samples per bin (at its centre)", points).marker =
            Some((crate::figure::Marker::Dot, 2.5));
        crate::figure::ui::show(ui, &fig, 180.0, |p| p, |_| ());
        if let Some(per) = r.sensitivity.get(name) {
            let with = |e: &stewart_model::docking::dispersion::statistics::Estimate| {
                format!(
                    "{:+.2} ({:+.2} to {:+.2})",
                    e.estimate, e.interval[0], e.interval[1]
                )
            };
            let parts: Vec<String> = per
                .iter()
                .map(|(k, v)| match (v.first, v.total, v.rank_correlation) {
                    (Some(f), Some(t), _) => {
                        format!("{k} {}, total {}", with(&f), with(&t))
                    }
                    (_, _, Some(rho)) => format!("{k} {}", with(&rho)),
                    _ => format!("{k}: none ({})", v.reason.as_deref().unwrap_or("no index")),
                })
                .collect();
            let how = if r.sensitivity_method.starts_with("first-order") {
                "first-order and total Sobol index of each input, 95 % intervals"
            } else {
                "rank correlation with each input, 95 % interval"
            };
            ui.label(format!("What drives it ({how}): {}.", parts.join(", ")));
        }
    }
    if let Some(e) = &r.envelope {
        envelope_ui(ui, e);
    }
    if let Some(w) = &r.worst {
        let (words, unit) = metric_words(&w.metric);
        let at: Vec<String> = w
            .inputs
            .iter()
            .map(|(k, v)| format!("{k} = {v:.4e}"))
            .collect();
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "Worst case, the largest {words}: {} at {}.",
                value_text(w.value, unit),
                at.join(", ")
            ));
            if ui
                .button("Load the worst case")
                .on_hover_text("puts its inputs into the docking settings and the model")
                .clicked()
            {
                ctx.send(AppCommand::LoadDispersionWorst);
            }
        });
    }
}

/// The capture envelope: captured or not per cell, and where it changes along each row.
fn envelope_ui(ui: &mut egui::Ui, e: &stewart_model::docking::dispersion::Envelope) {
    use crate::figure::{HeatMap, Marker};
    let captured = e.captured.iter().flatten().filter(|c| **c).count();
    let cells = e.x.len() * e.y.len();
    ui.label(format!(
        "Capture envelope over {} x {} settings (the other inputs at their medians): captured in \
         {captured} of {cells}; {} boundary points.",
        e.x.len(),
        e.y.len(),
        e.boundary.len()
    ));
    let mut fig = Figure::new(
        "docking_dispersion_envelope",
        "capture envelope",
        Axis::new("closing velocity", "m/s"),
        Axis::new("contact stiffness", "N/m"),
    );
    let values: Vec<Option<f64>> = e
        .captured
        .iter()
        .flatten()
        .map(|c| Some(if *c { 1.0 } else { 0.0 }))
        .collect();
    let (no, yes) = (
        egui::Color32::from_gray(90),
        egui::Color32::from_rgb(60, 140, 80),
    );
    let colors = values
        .iter()
        .map(|v| if v == &Some(1.0) { yes } else { no })
        .collect();
    fig.heat_map = Some(HeatMap {
        quantity: "captured (1) or not (0) [-]".to_owned(),
        x: e.x.clone(),
        y: e.y.clone(),
        values,
        colors,
        scale: Some(crate::figure::ColourScale {
            lo: 0.0,
            hi: 1.0,
            ramp: vec![no, yes],
        }),
    });
    if !e.boundary.is_empty() {
        fig.points("boundary (bisection)", e.boundary.clone(), Marker::Dot, 3.0)
            .color = egui::Color32::BLACK;
    }
    let width = ui.available_width().min(640.0);
    crate::figure::ui::show_heat_map(ui, &fig, egui::vec2(width, 300.0));
}
