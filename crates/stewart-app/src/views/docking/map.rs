//! The docking view's map: its axes and quantity, the session's progress and staleness, and the
//! map as one `Figure` (cells, stability boundary, unstable cells, current case, stable delays)
//! that the figure UI paints and every export writes.

use egui::{Color32, vec2};
use stewart_model::docking::{DockingMap, DockingSettings, MapAxis, MapVariable};

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::figure::model::cell_step;
use crate::figure::{Axis, ColourScale, Figure, HeatMap, Marker, Scale};
use crate::state::MapQuantity;
use crate::units::format_eng;
use crate::views::field::{NumberField, in_words};

/// The heat map's legend names of its markers.
const UNSTABLE: &str = "unstable loop (free or in contact)";
const BOUNDARY: &str = "stability boundary";
const CURRENT: &str = "current case";
const STABLE_DELAYS: &str = "stable delays (current settings)";

fn axis_ui(ui: &mut egui::Ui, name: &str, a: &mut MapAxis) {
    let l = ui.label(format!("{name} axis"));
    egui::ComboBox::from_id_salt(format!("map_axis_{name}"))
        .selected_text(variable_words(a.variable))
        .show_ui(ui, |ui| {
            for v in MapVariable::ALL {
                ui.selectable_value(&mut a.variable, v, variable_words(v));
            }
        })
        .response
        .labelled_by(l.id);
    let unit = a.variable.unit();
    for (end, words) in [(0, "from"), (1, "to")] {
        let l = ui.label(words);
        let base = *a;
        let value = if end == 0 { a.lo } else { a.hi };
        let what = format!(
            "the {name} axis's {}",
            if end == 0 { "start" } else { "end" }
        );
        ui.vertical(|ui| {
            let out = NumberField::new(("map axis", name, end), &what, unit)
                .width(64.0)
                .labelled_by(l.id)
                .show_remembered(ui, value, |v| {
                    let mut next = base;
                    if end == 0 {
                        next.lo = v;
                    } else {
                        next.hi = v;
                    }
                    next.validate().map_err(|e| in_words(&what, &e))
                });
            if let Some(v) = out.committed {
                if end == 0 {
                    a.lo = v;
                } else {
                    a.hi = v;
                }
            }
            crate::views::field::show_error(ui, out.error.as_deref());
        });
    }
    let l = ui.label("points");
    ui.add(egui::DragValue::new(&mut a.points).range(1..=201))
        .labelled_by(l.id);
    ui.checkbox(&mut a.log, "log");
    ui.end_row();
}

/// A map variable as its quantity and unit read ("loop delay [s]").
fn variable_words(v: MapVariable) -> String {
    match v.unit() {
        "" => v.quantity().to_owned(),
        unit => format!("{} [{unit}]", v.quantity()),
    }
}

/// Draws the map; `scroll_here` brings its title to the top of the view.
pub(super) fn map_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui, scroll_here: bool) {
    let title = ui.strong("Map: one facility against the ideal docking over two settings");
    if scroll_here {
        title.scroll_to_me(Some(egui::Align::Min));
    }
    let current = ctx.persisted.docking_map;
    let mut next = current;
    egui::Grid::new("map_axes").num_columns(9).show(ui, |ui| {
        axis_ui(ui, "x", &mut next.x);
        axis_ui(ui, "y", &mut next.y);
    });
    ui.horizontal(|ui| {
        let l = ui.label("colour");
        egui::ComboBox::from_id_salt("map_quantity")
            .selected_text(next.quantity.label())
            .show_ui(ui, |ui| {
                for q in MapQuantity::ALL {
                    ui.selectable_value(&mut next.quantity, q, q.label());
                }
            })
            .response
            .labelled_by(l.id);
        let running = ctx.sessions.docking_map.as_ref().is_some_and(|m| !m.done);
        if running {
            if ui.button("Stop").clicked() {
                ctx.send(AppCommand::RunDockingMap(false));
            }
        } else if ui
            .button("Compute map")
            .on_hover_text(
                "every cell runs the facility and the ideal docking and tests the latched loop",
            )
            .clicked()
        {
            ctx.send(AppCommand::RunDockingMap(true));
        }
        if let Some(m) = &ctx.sessions.docking_map {
            super::progress::progress_bar(ui, m.progress(), "cells", m.compute_ms, ctx.hide_timing);
        }
    });
    if next != current {
        ctx.send(AppCommand::SetDockingMap(next));
    }
    let Some(state) = &ctx.sessions.docking_map else {
        ui.weak("Press \"Compute map\" to fill it.");
        return;
    };
    if let Some(e) = &state.error {
        ui.colored_label(
            crate::theme::error(ui.visuals()),
            format!("The map stopped: {e}"),
        );
    }
    if let Some(stale) =
        crate::sessions::stale_sentence("This map", &state.stale_against(ctx.persisted))
    {
        ui.horizontal_wrapped(|ui| {
            ui.colored_label(crate::theme::notice(ui.visuals()), stale);
            let running = !state.done;
            if !running && ui.button("Recompute the map").clicked() {
                ctx.send(AppCommand::RunDockingMap(true));
            }
        });
    }
    let map = state.map();
    let here = ctx.scenario().docking;
    let axes = (map.x_axis, map.y_axis);
    let intervals = ctx
        .derived
        .docking
        .as_ref()
        .and_then(|d| d.as_ref().ok())
        .map(|d| d.run.stability.stable_delay_intervals_s.clone())
        .unwrap_or_default();
    let fig = map_figure(map, axes, next.quantity, &here, &intervals);
    let width = ui.available_width().clamp(300.0, 640.0);
    let Some(hit) = crate::figure::ui::show_heat_map(ui, &fig, vec2(width, 340.0)) else {
        return;
    };
    if let Some((c, r)) = hit.hovered {
        hit.response
            .clone()
            .on_hover_text_at_pointer(cell_text(map, axes, (c, r)));
    }
    ui.weak(
        "Black line: the stability boundary; dotted cells: the loop is unstable there (free or in \
         contact). Green bar on the delay axis: the delays at which the current settings' loop is \
         stable. Grey: no restitution (latched, no contact, or not released). Ring: the current case.",
    );
    if !map.loop_analysed {
        ui.colored_label(
            crate::theme::notice(ui.visuals()),
            format!(
                "The restitutions are the facility's with {}; the stability boundary and the \
                 dots are the uncompensated loop's (the compensated loop is not analysed yet).",
                map.compensator.words()
            ),
        );
    }
    if let Some((c, r)) = hit.clicked {
        let mut s = here;
        let ok = axes.0.variable.apply(&mut s, map.x[c]).is_ok()
            && axes.1.variable.apply(&mut s, map.y[r]).is_ok();
        if ok {
            s.facility = state.settings.facility;
            ctx.send(AppCommand::SetDocking(s));
        }
    }
}

fn quantity_of(map: &DockingMap, q: MapQuantity, row: usize, col: usize) -> Option<f64> {
    match q {
        MapQuantity::RestitutionError => map.restitution_error[row][col],
        MapQuantity::Restitution => map.restitution[row][col],
        MapQuantity::PeakForceRatio => map.peak_force_ratio[row][col],
    }
}

/// Blue (low) - white (middle) - red (high) for t in [-1, 1].
fn diverging(t: f64) -> Color32 {
    let t = t.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| a + (b - a) * u;
    let (r, g, b) = if t < 0.0 {
        let u = -t;
        (
            lerp(245.0, 40.0, u),
            lerp(245.0, 90.0, u),
            lerp(245.0, 200.0, u),
        )
    } else {
        (
            lerp(245.0, 200.0, t),
            lerp(245.0, 40.0, t),
            lerp(245.0, 40.0, t),
        )
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Color32::from_rgb(r as u8, g as u8, b as u8)
}

/// The colour of a cell value, and the scale's ends and middle for the legend.
/// Centred on 0 (the error) or 1 (a ratio; the restitution of a lossless contact), reaching the
/// 90th percentile of the distance from the centre over the cells where the loop is stable, so
/// the unstable corner (dotted, its numbers huge) does not wash out the rest: cells beyond are
/// drawn at the end colour. All cells count when none is stable.
fn colour_scale(map: &DockingMap, q: MapQuantity) -> (f64, f64) {
    let centre = if q == MapQuantity::RestitutionError {
        0.0
    } else {
        1.0
    };
    let distances = |stable_only: bool| -> Vec<f64> {
        (0..map.y.len())
            .flat_map(|r| (0..map.x.len()).map(move |c| (r, c)))
            .filter(|&(r, c)| !stable_only || map.stable[r][c])
            .filter_map(|(r, c)| quantity_of(map, q, r, c))
            .filter(|v| v.is_finite())
            .map(|v| (v - centre).abs())
            .collect()
    };
    let mut d = distances(true);
    if d.is_empty() {
        d = distances(false);
    }
    d.sort_by(f64::total_cmp);
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    let m = d
        .get(((d.len() as f64 - 1.0) * 0.9).round().max(0.0) as usize)
        .copied()
        .unwrap_or(0.0)
        .max(1e-6);
    (centre - m, centre + m)
}

/// A map axis as a figure axis: its quantity and unit, log10 when it is log spaced.
fn map_axis(a: &MapAxis) -> Axis {
    let axis = Axis::new(a.variable.quantity(), a.variable.unit());
    if a.log { axis.log10() } else { axis }
}

/// A value's plot coordinate on an axis (its log10 on a log axis).
fn coord(a: &Axis, v: f64) -> f64 {
    if a.scale == Scale::Log10 {
        v.log10()
    } else {
        v
    }
}

/// The edges of cell `i` along an axis of cell centres `c`: (low, high).
fn cell_edges(c: &[f64], i: usize) -> (f64, f64) {
    let d = cell_step(c);
    (c[i] - d / 2.0, c[i] + d / 2.0)
}

/// The heat map as a figure: its cells with their values and colours, the stability boundary,
/// the unstable cells, the current case and the current settings' stable delays.
fn map_figure(
    map: &DockingMap,
    axes: (MapAxis, MapAxis),
    q: MapQuantity,
    here: &DockingSettings,
    intervals: &[[f64; 2]],
) -> Figure {
    let (xa, ya) = (map_axis(&axes.0), map_axis(&axes.1));
    let (lo, hi) = colour_scale(map, q);
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let xs: Vec<f64> = map.x.iter().map(|v| coord(&xa, *v)).collect();
    let ys: Vec<f64> = map.y.iter().map(|v| coord(&ya, *v)).collect();
    let mut values = Vec::new();
    let mut colors = Vec::new();
    let mut unstable = Vec::new();
    for r in 0..map.y.len() {
        for c in 0..map.x.len() {
            let v = quantity_of(map, q, r, c).filter(|v| v.is_finite());
            values.push(v);
            colors.push(v.map_or(Color32::from_gray(70), |v| diverging((v - mid) / half)));
            if !map.stable[r][c] {
                unstable.push([xs[c], ys[r]]);
            }
        }
    }
    let mut fig = Figure::new(
        "docking_map",
        format!("{} over {} and {}", q.label(), xa.name, ya.name),
        xa.clone(),
        ya.clone(),
    );
    fig.heat_map = Some(HeatMap {
        quantity: format!("{} [-]", q.label()),
        x: xs.clone(),
        y: ys.clone(),
        values,
        colors,
        scale: Some(ColourScale {
            lo,
            hi,
            ramp: (0..40)
                .map(|i| diverging(f64::from(i) / 40.0 * 2.0 - 1.0))
                .collect(),
        }),
    });
    if xs.is_empty() || ys.is_empty() {
        return fig;
    }
    // The stability boundary: every edge between a stable and an unstable cell, one segment
    // each (separated by a gap in the series).
    let mut boundary = Vec::new();
    for r in 0..map.y.len() {
        for c in 0..map.x.len() {
            let (x0, x1) = cell_edges(&xs, c);
            let (y0, y1) = cell_edges(&ys, r);
            if c + 1 < map.x.len() && map.stable[r][c] != map.stable[r][c + 1] {
                boundary.extend([[x1, y0], [x1, y1], [f64::NAN, f64::NAN]]);
            }
            if r + 1 < map.y.len() && map.stable[r][c] != map.stable[r + 1][c] {
                boundary.extend([[x0, y1], [x1, y1], [f64::NAN, f64::NAN]]);
            }
        }
    }
    // Words for a screen reader: how much is stable, and where the boundary crosses the
    // first and the last row.
    let n_stable: usize = map.stable.iter().flatten().filter(|s| **s).count();
    let total = map.x.len() * map.y.len();
    let mut words = format!("The latched loop is stable in {n_stable} of {total} cells.");
    for r in [0, map.y.len() - 1] {
        let flips: Vec<String> = (1..map.x.len())
            .filter(|c| map.stable[r][*c] != map.stable[r][c - 1])
            .map(|c| {
                format!(
                    "{} at {} {}",
                    if map.stable[r][c] {
                        "stable"
                    } else {
                        "unstable"
                    },
                    crate::figure::text::num(0.5 * (map.x[c - 1] + map.x[c])),
                    axes.0.variable.unit()
                )
            })
            .collect();
        words.push_str(&format!(
            " At {} {} {}: {}.",
            fig.y.name,
            crate::figure::text::num(map.y[r]),
            axes.1.variable.unit(),
            if flips.is_empty() {
                format!(
                    "{} across the row",
                    if map.stable[r][0] {
                        "stable"
                    } else {
                        "unstable"
                    }
                )
            } else {
                format!("from {}, turning {}", fig.x.name, flips.join(", then "))
            }
        ));
    }
    fig.facts.push(words);
    let b = fig.line(BOUNDARY, boundary);
    b.color = Color32::BLACK;
    b.width = 2.5;
    fig.points(UNSTABLE, unstable, Marker::Dot, 2.0).color = Color32::from_gray(20);
    // The current settings' stable delays, along the edge of the delay axis.
    let green = Color32::from_rgb(40, 170, 80);
    let (x_low, _) = cell_edges(&xs, 0);
    let (y_low, _) = cell_edges(&ys, 0);
    let mut band = Vec::new();
    for i in intervals {
        let (a, b) = (i[0].max(1e-300), i[1]);
        if axes.0.variable == MapVariable::Delay {
            band.extend([
                [coord(&xa, a), y_low],
                [coord(&xa, b), y_low],
                [f64::NAN, f64::NAN],
            ]);
        } else if axes.1.variable == MapVariable::Delay {
            band.extend([
                [x_low, coord(&ya, a)],
                [x_low, coord(&ya, b)],
                [f64::NAN, f64::NAN],
            ]);
        }
    }
    if !band.is_empty() {
        let s = fig.line(STABLE_DELAYS, band);
        s.color = green;
        s.width = 4.0;
    }
    let (xv, yv) = (axes.0.variable.value(here), axes.1.variable.value(here));
    fig.points(
        CURRENT,
        vec![[coord(&xa, xv), coord(&ya, yv)]],
        Marker::Ring,
        6.0,
    )
    .color = crate::theme::MARKER_COLOR;
    fig
}

fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        format_eng(v)
    } else {
        format!("{} {unit}", format_eng(v))
    }
}

/// The hover text of a cell: its inputs, the three quantities and the loop's verdict.
fn cell_text(map: &DockingMap, axes: (MapAxis, MapAxis), (c, r): (usize, usize)) -> String {
    format!(
        "{} {}\n{} {}\nrestitution {}\nerror {}\npeak force ratio {}\nloop {}\nclick to load this case",
        axes.0.variable.quantity(),
        with_unit(map.x[c], axes.0.variable.unit()),
        axes.1.variable.quantity(),
        with_unit(map.y[r], axes.1.variable.unit()),
        map.restitution[r][c].map_or("-".to_owned(), |v| format!("{v:.4}")),
        map.restitution_error[r][c].map_or("-".to_owned(), |v| format!("{v:+.4}")),
        map.peak_force_ratio[r][c].map_or("-".to_owned(), |v| format!("{v:.4}")),
        if map.stable[r][c] {
            "stable"
        } else {
            "unstable"
        },
    )
}
