//! The what-if view: sweep one parameter (k4 by default) and see the natural frequencies, damping
//! ratios, static deflection and peak response against it; freeze a baseline A and compare it with
//! the live B in a difference table; the poles in the s-plane, trailing as a slider moves.

use stewart_model::ParamName;
use stewart_model::sweep::Sweep;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::derived::analysis::Analysis;
use crate::derived::pole_points;
use crate::figure::{Axis, Figure, Mark, Marker};
use crate::sessions::Baseline;
use crate::units::{Quantity, Units, format_eng};

/// One row of the A/B difference table: name, A, B (display units), unit.
pub fn difference_rows(
    live: Option<&Analysis>,
    baseline: Option<&Baseline>,
    units: Units,
) -> Vec<(String, f64, f64, &'static str)> {
    let (Some(b), Some(a)) = (live, baseline.map(|x| &x.analysis)) else {
        return Vec::new();
    };
    let dq = Quantity::Displacement;
    let fq = Quantity::Force;
    let mut rows = Vec::new();
    for i in 0..3 {
        rows.push((
            format!("f{} [Hz]", i + 1),
            a.modal.natural_frequencies_hz[i],
            b.modal.natural_frequencies_hz[i],
            "Hz",
        ));
    }
    for i in 0..3 {
        rows.push((
            format!("zeta{}", i + 1),
            a.modal.damping_ratios[i],
            b.modal.damping_ratios[i],
            "",
        ));
    }
    let per_kn = 1e3;
    for i in 0..3 {
        rows.push((
            format!("static x{} per kN", i + 1),
            dq.to_display(units, a.modal.static_deflection_m_per_n[i] * per_kn),
            dq.to_display(units, b.modal.static_deflection_m_per_n[i] * per_kn),
            dq.unit(units),
        ));
    }
    rows.push((
        "peak |x3| (time)".to_owned(),
        dq.to_display(units, a.time_peaks.x_m[2].value.abs()),
        dq.to_display(units, b.time_peaks.x_m[2].value.abs()),
        dq.unit(units),
    ));
    rows.push((
        "peak |base reaction| (time)".to_owned(),
        fq.to_display(units, a.time_peaks.base_reaction_n.value.abs()),
        fq.to_display(units, b.time_peaks.base_reaction_n.value.abs()),
        fq.unit(units),
    ));
    rows
}

/// The lines of the four sweep plots: natural frequencies, damping ratios, static deflection per
/// kN (display units) and peak receptance, each as (name, values).
fn sweep_lines(sweep: &Sweep, units: Units) -> [Vec<(String, Vec<f64>)>; 4] {
    let dq = Quantity::Displacement;
    let per = |f: &dyn Fn(usize) -> (String, Vec<f64>)| (0..3).map(f).collect::<Vec<_>>();
    [
        per(&|i| {
            (
                format!("f{}", i + 1),
                sweep.natural_frequencies_hz.iter().map(|v| v[i]).collect(),
            )
        }),
        per(&|i| {
            (
                format!("zeta{}", i + 1),
                sweep.damping_ratios.iter().map(|v| v[i]).collect(),
            )
        }),
        per(&|i| {
            (
                format!("x{} per kN", i + 1),
                sweep
                    .static_deflection_m_per_n
                    .iter()
                    .map(|v| dq.to_display(units, v[i] * 1e3))
                    .collect(),
            )
        }),
        per(&|i| {
            (
                format!("peak |X{}/Fa|", i + 1),
                sweep.peak_receptance_m_per_n.iter().map(|v| v[i]).collect(),
            )
        }),
    ]
}

/// The what-if view (no state of its own).
#[derive(Debug, Default)]
pub struct WhatIfView;

impl WhatIfView {
    /// Draws the what-if view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        // The four sweeps and the pole map are taller than a laptop's window: the page scrolls.
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
            .id_salt("whatif_page")
            .show(ui, |ui| whatif_view_ui(ctx, ui));
    }
}

fn whatif_view_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("What-if");
    egui::CollapsingHeader::new("About this view").show(ui, |ui| {
        ui.label("Each point of the sweep is a full modal analysis of the model with one parameter changed: the natural frequencies, damping ratios, the static deflection K^-1 F and the largest |X/Fa| at the resonances. The yellow line is the current value: drag on a plot to move it. Freeze a baseline to compare every view against it.");
    });
    let mut w = ctx.persisted.whatif;
    let units = ctx.units();
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::new("whatif_param", "swept parameter")
            .selected_text(w.parameter.as_str())
            .show_ui(ui, |ui| {
                for n in ParamName::ALL {
                    if ui.selectable_label(w.parameter == n, n.as_str()).clicked()
                        && w.parameter != n
                    {
                        w.parameter = n;
                        let (lo, hi) = crate::derived::analysis::default_range(
                            n,
                            ctx.scenario().parameters.get(n),
                        );
                        w.from = lo;
                        w.to = hi;
                    }
                }
            });
        let q = Quantity::of(w.parameter.kind());
        for (label, v) in [("from", &mut w.from), ("to", &mut w.to)] {
            let mut d = q.to_display(units, *v);
            let l = ui.label(label);
            let speed = d.abs() * 0.01 + 1e-9;
            if ui
                .add(
                    egui::DragValue::new(&mut d)
                        .speed(speed)
                        .suffix(format!(" {}", q.unit(units))),
                )
                .labelled_by(l.id)
                .changed()
            {
                *v = q.to_si(units, d);
            }
        }
        let l = ui.label("points");
        ui.add(egui::DragValue::new(&mut w.points).range(2..=400))
            .labelled_by(l.id);
    });
    if w != ctx.persisted.whatif {
        ctx.send(AppCommand::SetWhatIf(w));
    }
    ui.horizontal(|ui| {
        if ui
            .button("Freeze baseline")
            .on_hover_text("keep the current scenario as A; every view overlays it")
            .clicked()
        {
            ctx.send(AppCommand::FreezeBaseline);
        }
        if ctx.baseline().is_some() && ui.button("Clear baseline").clicked() {
            ctx.send(AppCommand::ClearBaseline);
        }
    });
    if let Some(e) = ctx
        .derived
        .analysis
        .as_ref()
        .and_then(|a| a.sweep_error.as_ref())
    {
        ui.colored_label(crate::theme::error(ui.visuals()), format!("Sweep: {e}"));
    }
    let rows = difference_rows(ctx.derived.analysis.as_ref(), ctx.baseline(), units);
    if !rows.is_empty() {
        egui::Grid::new("ab_table")
            .striped(true)
            .num_columns(5)
            .show(ui, |ui| {
                for h in ["quantity", "A (baseline)", "B (live)", "B - A", "%"] {
                    ui.strong(h);
                }
                ui.end_row();
                for (name, a, b, unit) in &rows {
                    ui.label(name);
                    ui.label(format!("{} {unit}", format_eng(*a)));
                    ui.label(format!("{} {unit}", format_eng(*b)));
                    ui.label(format!("{:+.4e}", b - a));
                    ui.label(if *a != 0.0 {
                        format!("{:+.3} %", 100.0 * (b - a) / a)
                    } else {
                        "-".to_owned()
                    });
                    ui.end_row();
                }
            });
    }
    let Some(sweep) = ctx.derived.analysis.as_ref().and_then(|a| a.sweep.as_ref()) else {
        return;
    };
    let q = Quantity::of(sweep.parameter.kind());
    let current = q
        .to_display(units, ctx.scenario().parameters.get(sweep.parameter))
        .max(1e-300)
        .log10();
    let xs = |sw: &Sweep| -> Vec<f64> {
        sw.values
            .iter()
            .map(|v| q.to_display(units, *v).log10())
            .collect()
    };
    let x = xs(sweep);
    // A's sweep, when it swept the same parameter: drawn dashed under B's.
    let base_sweep = ctx
        .baseline()
        .and_then(|b| b.analysis.sweep.as_ref())
        .filter(|b| b.parameter == sweep.parameter);
    let base_x = base_sweep.map(xs).unwrap_or_default();
    let base_lines = base_sweep.map(|b| sweep_lines(b, units));
    let x_axis = Axis::new(sweep.parameter.as_str(), q.unit(units)).log10();
    // Two plots a row; one, full width, on a narrow screen (a phone), where two would not fit.
    let per_row = if ui.available_width() < 560.0 { 1 } else { 2 };
    let h = if per_row == 1 {
        220.0
    } else {
        ((ui.available_height() - 20.0) / 2.0).max(166.0)
    };
    #[allow(clippy::cast_precision_loss)]
    let plot_w = (ui.available_width() / per_row as f32 - 8.0).max(160.0);
    let mut dragged_to = None;
    let link = egui::Id::unique("whatif_plots");
    // A log axis leaves out what is not positive (a gap, not a made-up tiny value).
    let to_y = |v: f64, log_y: bool| {
        if !log_y {
            v
        } else if v > 0.0 {
            v.log10()
        } else {
            f64::NAN
        }
    };
    let lines = sweep_lines(sweep, units);
    let dq = Quantity::Displacement;
    let specs = [
        (
            "whatif_f",
            "Natural frequencies",
            // Mode 1 (a few Hz) and modes 2 and 3 (hundreds) span decades.
            Axis::new("natural frequency", "Hz").log10(),
        ),
        (
            "whatif_zeta",
            "Damping ratios",
            Axis::new("damping ratio", "").log10(),
        ),
        (
            "whatif_static",
            "Static deflection per kN",
            Axis::new("static deflection per kN", dq.unit(units)),
        ),
        (
            "whatif_peak",
            "Peak receptance",
            Axis::new("peak receptance", "m/N").log10(),
        ),
    ];
    let figures: Vec<Figure> = specs
        .into_iter()
        .enumerate()
        .map(|(k, (id, title, y))| {
            let log_y = y.scale == crate::figure::Scale::Log10;
            let mut fig = Figure::new(id, title, x_axis.clone(), y);
            for (name, ys) in &lines[k] {
                let pts = x
                    .iter()
                    .zip(ys)
                    .map(|(a, b)| [*a, to_y(*b, log_y)])
                    .collect();
                fig.line(name.clone(), pts);
            }
            if let Some(base) = &base_lines {
                for (i, (name, ys)) in base[k].iter().enumerate() {
                    let pts = base_x
                        .iter()
                        .zip(ys)
                        .map(|(a, b)| [*a, to_y(*b, log_y)])
                        .collect();
                    let color = fig.series.get(i).map(|s| s.color);
                    let s = fig.line(format!("A: {name}"), pts);
                    if let Some(c) = color {
                        s.color = c;
                    }
                    s.dashed = true;
                }
            }
            fig.mark(Mark::VLine {
                x: current,
                color: crate::theme::MARKER_COLOR,
                width: 2.0,
            });
            fig
        })
        .collect();
    let series_plot = |ui: &mut egui::Ui, fig: &Figure| {
        ui.vertical(|ui| {
            ui.set_width(plot_w);
            let r = crate::figure::ui::show(
                ui,
                fig,
                h,
                |p| {
                    p.width(plot_w)
                        .link_axis(link, [true, false])
                        .allow_drag(false)
                },
                |plot_ui| plot_ui.pointer_coordinate(),
            );
            if r.response.dragged() || r.response.clicked() {
                r.inner.map(|p| p.x)
            } else {
                None
            }
        })
        .inner
    };
    for pair in figures.chunks(per_row) {
        ui.horizontal(|ui| {
            for fig in pair {
                dragged_to = dragged_to.or(series_plot(ui, fig));
            }
        });
    }
    pole_map_ui(ctx, ui);
    if let Some(lx) = dragged_to {
        let v = q.to_si(units, 10f64.powf(lx));
        ctx.send(AppCommand::SetParameter(sweep.parameter, v));
    }
}

fn pole_map_ui(ctx: &ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.label("Poles in the s-plane (Re [1/s], Im / 2pi [Hz]); the trail shows where they were as parameters changed:");
    let trail = &ctx.derived.pole_trail;
    let current = ctx.derived.analysis.as_ref().map(|a| &a.modal.damped);
    let base = ctx.baseline().map(|b| &b.analysis.modal.damped);
    let mut fig = Figure::new(
        "pole_map",
        "Poles in the s-plane",
        Axis::new("Re(lambda)", "1/s"),
        Axis::new("Im(lambda) / 2pi", "Hz"),
    );
    for mode in 0..3 {
        let pts: Vec<[f64; 2]> = trail.iter().map(|p| [p[mode][0], p[mode][1]]).collect();
        fig.points(format!("trail mode {}", mode + 1), pts, Marker::Dot, 1.5);
    }
    if let Some(d) = current {
        fig.points("poles now", pole_points(d).to_vec(), Marker::Cross, 5.0);
    }
    if let Some(d) = base {
        fig.points("A: poles", pole_points(d).to_vec(), Marker::Ring, 5.0);
    }
    let height = (ui.available_height() - 4.0).max(186.0);
    crate::figure::ui::show(ui, &fig, height, |p| p, |_| ());
}
