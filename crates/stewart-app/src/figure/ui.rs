//! Draws a `Figure` on screen (egui_plot) under a header with its title, its legend (outside the
//! plot, so it covers no data) and the one "Export" menu every plot has: SVG, PNG, CSV. Log10 axes
//! are labelled by the same `ticks::decade_label` as the saved figures.

use egui::{Color32, Id, Pos2, Rect, Sense, Stroke, Ui, pos2, vec2};
use egui_plot::{
    AxisHints, GridMark, Line, LineStyle, MarkerShape, Plot, PlotPoints, PlotResponse, PlotUi,
    Points, Text, VLine,
};

use super::export::{Export, Format, export};
use super::model::{Anchor, Bounds, Figure, Mark, Marker, Scale, Series, cell_step};
use super::ticks::ticks;

/// The saves asked for this frame, drained by the app.
#[derive(Clone, Default)]
struct Queue(Vec<Export>);

/// Saves asked for by id (the browser tests): each is done when that plot next draws, and
/// dropped if it is not drawn within two frames (so it never fires later, unexpectedly). Holds
/// the pass it was asked in.
#[derive(Clone, Default)]
struct Requests(Vec<(String, Format, u64)>);

/// The names of the series the user hid, per figure.
#[derive(Clone, Default)]
struct Hidden(Vec<String>);

/// The ids of the figures drawn this frame, with the points each holds.
#[derive(Clone, Default)]
struct Drawn(Vec<(String, usize)>);

fn queue_id() -> Id {
    Id::unique("figure_export_queue")
}
fn request_id() -> Id {
    Id::unique("figure_export_request")
}
fn drawn_id() -> Id {
    Id::unique("figures_drawn")
}
fn hidden_id(fig: &Figure) -> Id {
    Id::unique(("figure_hidden", &fig.id))
}
fn zoomed_id(fig: &Figure) -> Id {
    Id::unique(("figure_zoomed", &fig.id))
}
fn reset_id(fig: &Figure) -> Id {
    Id::unique(("figure_reset", &fig.id))
}
fn bounds_id(fig: &Figure) -> Id {
    bounds_id_of(&fig.id)
}
fn bounds_id_of(id: &str) -> Id {
    Id::unique(("figure_bounds", id))
}
fn place_id(id: &str) -> Id {
    Id::unique(("figure_place", id))
}
fn colours_id(id: &str) -> Id {
    Id::unique(("figure_colours", id))
}

/// Where plot `id` was last drawn: its axes' bounds (plot coordinates: log10 on a log axis) and
/// its rectangle on screen (left, top, width, height in points). The browser tests read it.
pub fn placed(ctx: &egui::Context, id: &str) -> Option<(Bounds, [f32; 4])> {
    ctx.data(|d| Some((d.get_temp(bounds_id_of(id))?, d.get_temp(place_id(id))?)))
}

/// The colours plot `id` last drew its shown series in (as on screen: made legible against the
/// plot), one per series with points. The browser tests look for them in the plot's pixels.
pub fn placed_colours(ctx: &egui::Context, id: &str) -> Vec<[u8; 3]> {
    ctx.data(|d| d.get_temp(colours_id(id)).unwrap_or_default())
}

/// Where plot or heat map `id` was last drawn on screen: its data area (the heat map's cells)
/// as left, top, width, height in points. The tests click at places in it.
pub fn placed_rect(ctx: &egui::Context, id: &str) -> Option<[f32; 4]> {
    ctx.data(|d| d.get_temp(place_id(id)))
}

/// The saves the user asked for since the last call.
pub fn take_exports(ctx: &egui::Context) -> Vec<Export> {
    ctx.data_mut(|d| std::mem::take(&mut d.get_temp_mut_or_default::<Queue>(queue_id()).0))
}

/// Asks for plot `id` to be saved the next time it is drawn.
pub fn request(ctx: &egui::Context, id: &str, format: Format) {
    let pass = ctx.cumulative_pass_nr();
    ctx.data_mut(|d| {
        d.get_temp_mut_or_default::<Requests>(request_id())
            .0
            .push((id.to_owned(), format, pass));
    });
    ctx.request_repaint();
}

/// The ids of the figures drawn in the last frame; `begin_frame` starts a new list.
pub fn drawn(ctx: &egui::Context) -> Vec<String> {
    drawn_points(ctx).into_iter().map(|(id, _)| id).collect()
}

/// The figures drawn in the last frame with the points each holds (its series' points and its
/// heat map's cells): what the frame built and handed to the plots.
pub fn drawn_points(ctx: &egui::Context) -> Vec<(String, usize)> {
    ctx.data(|d| d.get_temp::<Drawn>(drawn_id()).unwrap_or_default().0)
}

/// Starts a frame's list of drawn figures.
pub fn begin_frame(ctx: &egui::Context) {
    let pass = ctx.cumulative_pass_nr();
    ctx.data_mut(|d| {
        d.insert_temp(drawn_id(), Drawn::default());
        d.get_temp_mut_or_default::<Requests>(request_id())
            .0
            .retain(|r| r.2 + 3 > pass);
    });
}

/// The header above a plot: "Export" menu, title, legend. Saves what it is asked to.
/// Returns the names of the series the user hid (a click on a legend entry hides or shows it;
/// a saved figure leaves them out too, as the plot does).
pub fn header(ui: &mut Ui, fig: &Figure) -> Vec<String> {
    let bounds: Option<Bounds> = ui.data(|d| d.get_temp(bounds_id(fig)));
    let mut hidden: Vec<String> =
        ui.data(|d| d.get_temp::<Hidden>(hidden_id(fig)).unwrap_or_default().0);
    let before = hidden.len();
    hidden.retain(|n| fig.series.iter().any(|s| &s.name == n));
    let mut changed = hidden.len() != before;
    let mut chosen = None;
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        ui.menu_button("Export", |ui| {
            for (f, what) in [
                (Format::Svg, "Figure as SVG (vector)"),
                (Format::Png, "Figure as PNG (picture)"),
                (Format::Csv, "Data as CSV"),
            ] {
                if ui.button(what).clicked() {
                    chosen = Some(f);
                    ui.close();
                }
            }
        })
        .response
        .on_hover_text("Save this plot as a figure (SVG or PNG, as shown) or its data (CSV)");
        ui.strong(&fig.title);
        let zoomed = ui.data(|d| d.get_temp::<bool>(zoomed_id(fig)).unwrap_or(false));
        if zoomed
            && ui
                .add(crate::theme::small_button(
                    ui,
                    egui::Button::new("Reset view"),
                ))
                .on_hover_text("Back to the whole curve (a double click on the plot does the same)")
                .clicked()
        {
            ui.data_mut(|d| d.insert_temp(reset_id(fig), true));
        }
        for s in fig.series.iter().filter(|s| !s.name.is_empty()) {
            let off = hidden.contains(&s.name);
            if legend_entry(ui, s, off, fig.heat_map.is_none()).clicked() {
                if off {
                    hidden.retain(|n| n != &s.name);
                } else {
                    hidden.push(s.name.clone());
                }
                changed = true;
            }
        }
    });
    if changed {
        let h = Hidden(hidden.clone());
        ui.data_mut(|d| d.insert_temp(hidden_id(fig), h));
    }
    let mut asked: Vec<Format> = ui.data_mut(|d| {
        let r = d.get_temp_mut_or_default::<Requests>(request_id());
        let mine = r.0.iter().filter(|q| q.0 == fig.id).map(|q| q.1).collect();
        r.0.retain(|q| q.0 != fig.id);
        mine
    });
    asked.extend(chosen);
    if !asked.is_empty() {
        // What the plot shows: without the series the user hid.
        let shown = if hidden.is_empty() {
            std::borrow::Cow::Borrowed(fig)
        } else {
            let mut f = fig.clone();
            f.series.retain(|s| !hidden.contains(&s.name));
            std::borrow::Cow::Owned(f)
        };
        let saves: Vec<Export> = asked
            .into_iter()
            .map(|f| export(&shown, f, bounds))
            .collect();
        ui.data_mut(|d| {
            d.get_temp_mut_or_default::<Queue>(queue_id())
                .0
                .extend(saves)
        });
    }
    ui.data_mut(|d| {
        d.get_temp_mut_or_default::<Drawn>(drawn_id())
            .0
            .push((fig.id.clone(), fig.point_count()))
    });
    hidden
}

/// One legend entry as a single widget (swatch and name), so a wrapped row never parts them.
fn legend_entry(ui: &mut Ui, s: &Series, hidden: bool, on_plot_bg: bool) -> egui::Response {
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text_color = if hidden {
        ui.visuals().weak_text_color()
    } else {
        ui.visuals().text_color()
    };
    // The colour the line is drawn in (over a heat map, the series keeps its own).
    let shown = if on_plot_bg {
        screen_color(ui.visuals(), s.color)
    } else {
        s.color
    };
    let color = if hidden {
        shown.gamma_multiply(0.3)
    } else {
        shown
    };
    let galley = ui
        .painter()
        .layout_no_wrap(s.name.clone(), font, text_color);
    let swatch = egui::vec2(22.0, 12.0);
    let size = egui::vec2(
        swatch.x + 3.0 + galley.size().x,
        swatch.y.max(galley.size().y),
    );
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click());
    let name = s.name.clone();
    response.widget_info(|| {
        egui::WidgetInfo::selected(egui::Role::CheckBox, ui.is_enabled(), !hidden, &name)
    });
    let p = ui.painter();
    let sw =
        egui::Rect::from_min_size(rect.left_center() - egui::vec2(0.0, swatch.y / 2.0), swatch);
    let c = sw.center();
    // A near-black series (the heat map's boundary) on a dark theme gets a light backing.
    let dark = u16::from(s.color.r()) + u16::from(s.color.g()) + u16::from(s.color.b()) < 180;
    if dark && ui.visuals().dark_mode {
        p.rect_filled(sw.expand(1.0), 2.0, Color32::from_gray(170));
    }
    if s.width > 0.0 {
        let stroke = Stroke::new(2.0, color);
        if s.dashed {
            p.add(egui::Shape::dashed_line(
                &[sw.left_center(), sw.right_center()],
                stroke,
                5.0,
                3.0,
            ));
        } else {
            p.line_segment([sw.left_center(), sw.right_center()], stroke);
        }
    }
    if let Some((m, r)) = s.marker {
        let r = r.clamp(2.0, 4.5);
        match m {
            Marker::Dot => {
                p.circle_filled(c, r, color);
            }
            Marker::Ring => {
                p.circle_stroke(c, r, Stroke::new(1.5, color));
            }
            Marker::Cross => {
                let st = Stroke::new(1.5, color);
                let d = egui::vec2(r, r) * std::f32::consts::FRAC_1_SQRT_2;
                p.line_segment([c - d, c + d], st);
                p.line_segment([c + egui::vec2(-d.x, d.y), c + egui::vec2(d.x, -d.y)], st);
            }
        }
    }
    let text_pos = egui::pos2(sw.right() + 3.0, rect.center().y - galley.size().y / 2.0);
    p.galley(text_pos, galley, text_color);
    response.on_hover_text(if hidden {
        "hidden: click to show it"
    } else {
        "click to hide it"
    })
}

/// Draws the header and the figure as an egui_plot `Plot` in `height` points for both (the plot
/// gets what the header, however many lines it wraps to, leaves; configured further by
/// `configure`: width, links), then `extra` inside the plot; remembers the plot's bounds for a
/// save.
pub fn show<'a, R>(
    ui: &mut Ui,
    fig: &'a Figure,
    height: f32,
    configure: impl FnOnce(Plot<'a>) -> Plot<'a>,
    extra: impl FnOnce(&mut PlotUi<'a>) -> R + 'a,
) -> PlotResponse<R> {
    let top = ui.cursor().top();
    let hidden = header(ui, fig);
    let used = ui.cursor().top() - top;
    // The wheel scrolls the page; a plot pans when dragged and zooms with Ctrl + wheel or a
    // pinch, and its header offers "Reset view" while it is zoomed or panned.
    let plot_id = ui.make_persistent_id(fig.id.as_str());
    let mut plot = Plot::new(fig.id.as_str())
        .id(plot_id)
        .height((height - used).max(MIN_PLOT_HEIGHT))
        .allow_scroll(false);
    if ui.data_mut(|d| d.remove_temp::<bool>(reset_id(fig))) == Some(true) {
        plot = plot.reset();
    }
    // The grid and the tick labels of a saved figure: 1-2-5 steps, decades with 2 and 5.
    let (xs, ys) = (fig.x.scale, fig.y.scale);
    plot = plot
        .x_grid_spacer(move |input| grid_marks(xs, input))
        .custom_x_axes(vec![
            AxisHints::new_x()
                .formatter(move |m, r| tick_label(xs, m, r))
                .label_spacing(28.0..=40.0),
        ])
        .y_grid_spacer(move |input| grid_marks(ys, input))
        .custom_y_axes(vec![
            AxisHints::new_y()
                .formatter(move |m, r| tick_label(ys, m, r))
                .label_spacing(12.0..=18.0),
        ]);
    plot = plot
        .x_axis_label(fig.x.label())
        .y_axis_label(fig.y.label())
        .label_formatter(hover_label(fig));
    for p in &fig.include {
        if p[0].is_finite() {
            plot = plot.include_x(p[0]);
        }
        if p[1].is_finite() {
            plot = plot.include_y(p[1]);
        }
    }
    let visuals = ui.visuals().clone();
    // The shown series with their colours on screen, made legible once a frame.
    let shown: Vec<(&Series, Color32)> = fig
        .series
        .iter()
        .filter(|s| !hidden.contains(&s.name))
        .map(|s| (s, screen_color(&visuals, s.color)))
        .collect();
    let colours: Vec<[u8; 3]> = shown
        .iter()
        .filter(|(s, _)| !s.points.is_empty())
        .map(|(_, c)| [c.r(), c.g(), c.b()])
        .collect();
    ui.data_mut(|d| d.insert_temp(colours_id(&fig.id), colours));
    let response = configure(plot).show(ui, move |plot_ui| {
        for (s, color) in shown {
            draw_series(plot_ui, s, color);
        }
        for m in &fig.marks {
            match m {
                Mark::VLine { x, color, width } => {
                    plot_ui.vline(
                        VLine::new("", *x)
                            .color(screen_color(&visuals, *color))
                            .width(*width),
                    );
                }
                Mark::Text { x, y, text, anchor } => plot_ui.text(
                    Text::new("", egui_plot::PlotPoint::new(*x, *y), text.clone()).anchor(
                        match anchor {
                            Anchor::Start => egui::Align2::LEFT_BOTTOM,
                            Anchor::End => egui::Align2::RIGHT_BOTTOM,
                        },
                    ),
                ),
            }
        }
        extra(plot_ui)
    });
    let zoomed =
        egui_plot::PlotMemory::load(ui.ctx(), plot_id).is_some_and(|m| !m.auto_bounds.all());
    ui.data_mut(|d| d.insert_temp(zoomed_id(fig), zoomed));
    let b = response.transform.bounds();
    let bounds = Bounds {
        x: [b.min()[0], b.max()[0]],
        y: [b.min()[1], b.max()[1]],
    };
    let r = response.response.rect;
    text_alternative(ui.ctx(), response.response.id, fig);
    ui.data_mut(|d| {
        d.insert_temp(bounds_id(fig), bounds);
        d.insert_temp(
            place_id(&fig.id),
            [r.left(), r.top(), r.width(), r.height()],
        );
    });
    response
}

/// Gives the plot's node in the accessibility tree the figure's title, its description and its
/// id (the page's mirror shows the data table by it); costs nothing while the tree is off.
pub fn text_alternative(ctx: &egui::Context, id: Id, fig: &Figure) {
    ctx.accesskit_node_builder(id, |b| {
        b.set_role(egui::accesskit::Role::Image);
        b.set_label(fig.title.clone());
        b.set_description(super::text::describe(fig));
        b.set_author_id(fig.id.clone());
        #[cfg(target_arch = "wasm32")]
        crate::web_access::offer_table(fig);
    });
}

/// The hover read-out in the quantities themselves (a log axis shows the value, not its log10),
/// with their units: the nearest series' name (when there is one), x and y.
pub fn hover_text(fig: &Figure, series: Option<&str>, p: [f64; 2]) -> String {
    let with_unit = |v: f64, u: &str| {
        let v = crate::units::format_eng(v);
        // A pure number shows no unit ("-" is for headers and axis labels).
        if u.is_empty() || u == "-" {
            v
        } else {
            format!("{v} {u}")
        }
    };
    let (x, y) = (&fig.x, &fig.y);
    let xs = format!("{} = {}", x.name, with_unit(x.value(p[0]), &x.unit));
    match series.filter(|n| !n.is_empty()) {
        Some(n) => {
            let unit = fig
                .series
                .iter()
                .find(|s| s.name == n)
                .and_then(|s| s.unit.as_deref())
                .unwrap_or(&y.unit);
            format!("{n}\n{xs}\n{}", with_unit(y.value(p[1]), unit))
        }
        None => format!("{xs}\n{} = {}", y.name, with_unit(y.value(p[1]), &y.unit)),
    }
}

fn hover_label<'a>(
    fig: &'a Figure,
) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> + 'a {
    move |pos| {
        Some(match pos {
            egui_plot::HoverPosition::NearDataPoint {
                plot_name,
                position,
                ..
            } => hover_text(fig, Some(plot_name), [position.x, position.y]),
            egui_plot::HoverPosition::Elsewhere { position } => {
                hover_text(fig, None, [position.x, position.y])
            }
        })
    }
}

/// A series' or mark's colour as drawn on a plot of this theme: 3:1 against the plot's
/// background at least (a saved figure keeps the colour itself, on white).
pub fn screen_color(visuals: &egui::Visuals, c: Color32) -> Color32 {
    crate::theme::legible(c, visuals.extreme_bg_color, 3.0)
}

fn draw_series(plot_ui: &mut PlotUi<'_>, s: &Series, color: Color32) {
    if s.width > 0.0 {
        let mut line = Line::new(s.name.clone(), PlotPoints::from(s.points.clone()))
            .color(color)
            .width(s.width);
        if s.dashed {
            line = line.style(LineStyle::dashed_loose());
        }
        plot_ui.line(line);
    }
    if let Some((m, r)) = s.marker {
        let (shape, filled) = match m {
            Marker::Dot => (MarkerShape::Circle, true),
            Marker::Ring => (MarkerShape::Circle, false),
            Marker::Cross => (MarkerShape::Cross, true),
        };
        plot_ui.points(
            Points::new(s.name.clone(), PlotPoints::from(s.points.clone()))
                .color(color)
                .radius(r)
                .shape(shape)
                .filled(filled),
        );
    }
}

/// The least height of a plot under its header [points].
pub const MIN_PLOT_HEIGHT: f32 = 80.0;

/// A grey for reference curves (an estimate under its fit).
pub const REFERENCE_GREY: Color32 = Color32::from_gray(150);

/// The grid of an axis from the figure's ticks: each labelled tick a major line, the rest minor.
fn grid_marks(scale: Scale, input: egui_plot::GridInput) -> Vec<GridMark> {
    let ts = ticks([input.bounds.0, input.bounds.1], scale);
    let labelled: Vec<f64> = ts
        .iter()
        .filter(|t| t.label.is_some())
        .map(|t| t.at)
        .collect();
    let major = labelled
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let major = if major.is_finite() && major > 0.0 {
        major
    } else {
        (input.bounds.1 - input.bounds.0)
            .abs()
            .max(f64::MIN_POSITIVE)
    };
    ts.into_iter()
        .map(|t| GridMark {
            value: t.at,
            step_size: if t.label.is_some() {
                major
            } else {
                major / 10.0
            },
        })
        .collect()
}

/// The label of a grid mark: the saved figure's label of the tick there, nothing for a minor one.
fn tick_label(scale: Scale, mark: GridMark, range: &std::ops::RangeInclusive<f64>) -> String {
    let (lo, hi) = (*range.start(), *range.end());
    let near = 1e-9 * (hi - lo).abs().max(f64::MIN_POSITIVE);
    ticks([lo, hi], scale)
        .into_iter()
        .find(|t| (t.at - mark.value).abs() <= near)
        .and_then(|t| t.label)
        .unwrap_or_default()
}

/// What the user did on a painted heat map: its response, and the (column, row) of the cell
/// under the pointer and of the cell clicked.
pub struct HeatMapHit {
    /// The painted area's response (hover texts go on it).
    pub response: egui::Response,
    /// The cell under the pointer.
    pub hovered: Option<(usize, usize)>,
    /// The cell clicked this frame.
    pub clicked: Option<(usize, usize)>,
}

/// Paints a figure that holds a heat map, under its header, in `size` points: the cells, every
/// series the user has not hidden (lines broken at non-finite points, markers), the ticks and axis
/// labels (the same as in a saved figure), and the colour bar. `None` without cells.
pub fn show_heat_map(ui: &mut Ui, fig: &Figure, size: egui::Vec2) -> Option<HeatMapHit> {
    let hidden = header(ui, fig);
    let h = fig.heat_map.as_ref()?;
    let (cols, rows) = (h.x.len(), h.y.len());
    if cols == 0 || rows == 0 {
        return None;
    }
    let (response, painter) = ui.allocate_painter(size, Sense::click());
    text_alternative(ui.ctx(), response.id, fig);
    let outer = response.rect;
    let plot = Rect::from_min_max(outer.min + vec2(70.0, 20.0), outer.max - vec2(90.0, 46.0));
    // Each cell is centred on its coordinate; the axes span the cells' outer edges.
    let span = |c: &[f64]| {
        let d = cell_step(c);
        ([c[0] - d / 2.0, c[c.len() - 1] + d / 2.0], d)
    };
    let ((xr, dx), (yr, dy)) = (span(&h.x), span(&h.y));
    #[allow(clippy::cast_possible_truncation)]
    let sx = |x: f64| plot.left() + ((x - xr[0]) / (xr[1] - xr[0])) as f32 * plot.width();
    #[allow(clippy::cast_possible_truncation)]
    let sy = |y: f64| plot.bottom() - ((y - yr[0]) / (yr[1] - yr[0])) as f32 * plot.height();
    let at = |p: [f64; 2]| pos2(sx(p[0]), sy(p[1]));
    for (r, yc) in h.y.iter().enumerate() {
        for (c, xc) in h.x.iter().enumerate() {
            let colour = h.colors.get(r * cols + c).copied().unwrap_or(Color32::GRAY);
            let cell = Rect::from_two_pos(
                at([xc - dx / 2.0, yc - dy / 2.0]),
                at([xc + dx / 2.0, yc + dy / 2.0]),
            );
            painter.rect_filled(cell, 0.0, colour);
        }
    }
    let clip = painter.with_clip_rect(plot.expand(10.0));
    for s in fig.series.iter().filter(|s| !hidden.contains(&s.name)) {
        paint_series(&clip, s, &at);
    }
    let ink = ui.visuals().text_color();
    let font = egui::FontId::proportional(11.0);
    for t in ticks(xr, fig.x.scale) {
        if let Some(label) = t.label {
            let x = sx(t.at);
            painter.line_segment(
                [pos2(x, plot.bottom()), pos2(x, plot.bottom() + 4.0)],
                Stroke::new(1.0, ink),
            );
            painter.text(
                pos2(x, plot.bottom() + 5.0),
                egui::Align2::CENTER_TOP,
                label,
                font.clone(),
                ink,
            );
        }
    }
    for t in ticks(yr, fig.y.scale) {
        if let Some(label) = t.label {
            let y = sy(t.at);
            painter.line_segment(
                [pos2(plot.left() - 4.0, y), pos2(plot.left(), y)],
                Stroke::new(1.0, ink),
            );
            painter.text(
                pos2(plot.left() - 6.0, y),
                egui::Align2::RIGHT_CENTER,
                label,
                font.clone(),
                ink,
            );
        }
    }
    painter.text(
        pos2(plot.center().x, plot.bottom() + 22.0),
        egui::Align2::CENTER_TOP,
        fig.x.label(),
        font.clone(),
        ink,
    );
    painter.text(
        pos2(outer.left() + 2.0, plot.top() - 2.0),
        egui::Align2::LEFT_BOTTOM,
        fig.y.label(),
        font.clone(),
        ink,
    );
    if let Some(scale) = &h.scale {
        let bar = Rect::from_min_max(
            pos2(plot.right() + 14.0, plot.top()),
            pos2(plot.right() + 28.0, plot.bottom()),
        );
        #[allow(clippy::cast_precision_loss)]
        let step = bar.height() / scale.ramp.len().max(1) as f32;
        for (i, colour) in scale.ramp.iter().enumerate() {
            #[allow(clippy::cast_precision_loss)]
            let y0 = bar.bottom() - step * i as f32;
            painter.rect_filled(
                Rect::from_min_max(pos2(bar.left(), y0 - step), pos2(bar.right(), y0)),
                0.0,
                *colour,
            );
        }
        let mid = 0.5 * (scale.lo + scale.hi);
        for (v, y) in [
            (scale.hi, bar.top()),
            (mid, bar.center().y),
            (scale.lo, bar.bottom()),
        ] {
            painter.text(
                pos2(bar.right() + 3.0, y),
                egui::Align2::LEFT_CENTER,
                format!("{v:.3}"),
                font.clone(),
                ink,
            );
        }
    }
    ui.data_mut(|d| {
        d.insert_temp(
            place_id(&fig.id),
            [plot.left(), plot.top(), plot.width(), plot.height()],
        );
    });
    #[allow(clippy::cast_precision_loss)]
    let (cw, ch) = (plot.width() / cols as f32, plot.height() / rows as f32);
    let cell_at = |p: Pos2| {
        if !plot.contains(p) {
            return None;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let c = (((p.x - plot.left()) / cw) as usize).min(cols - 1);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let r = (((plot.bottom() - p.y) / ch) as usize).min(rows - 1);
        Some((c, r))
    };
    let hovered = response.hover_pos().and_then(cell_at);
    let clicked = if response.clicked() {
        response.interact_pointer_pos().and_then(cell_at)
    } else {
        None
    };
    Some(HeatMapHit {
        response,
        hovered,
        clicked,
    })
}

/// One series on a painter: its line (broken at non-finite points) and its markers.
fn paint_series(painter: &egui::Painter, s: &Series, at: &dyn Fn([f64; 2]) -> Pos2) {
    let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
    if s.width > 0.0 {
        let stroke = Stroke::new(s.width, s.color);
        for run in s.points.split(|p| !finite(p)) {
            if run.len() >= 2 {
                painter.add(egui::Shape::line(
                    run.iter().map(|p| at(*p)).collect(),
                    stroke,
                ));
            }
        }
    }
    if let Some((marker, r)) = s.marker {
        for p in s.points.iter().filter(|p| finite(p)) {
            let c = at(*p);
            match marker {
                Marker::Dot => {
                    painter.circle_filled(c, r, s.color);
                }
                Marker::Ring => {
                    painter.circle_stroke(c, r, Stroke::new(2.0, s.color));
                    painter.circle_stroke(c, r + 2.0, Stroke::new(1.0, Color32::BLACK));
                }
                Marker::Cross => {
                    let d = r * std::f32::consts::FRAC_1_SQRT_2;
                    let stroke = Stroke::new(1.5, s.color);
                    painter.line_segment([c + vec2(-d, -d), c + vec2(d, d)], stroke);
                    painter.line_segment([c + vec2(-d, d), c + vec2(d, -d)], stroke);
                }
            }
        }
    }
}
