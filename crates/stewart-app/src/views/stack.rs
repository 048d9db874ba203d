//! The animated 1-D stack: ground, k1 and c1, m1, k2, m2, k3, m3, k4 to the fixed frame, Fa as an
//! arrow; exaggerated displacements, play/pause, slow motion and a timeline shared with the plots.

use egui::{Color32, Pos2, Rect, Stroke, Vec2, pos2, vec2};

use crate::command::{AppCommand, StackMotion};
use crate::context::ViewCtx;
use crate::units::Quantity;

/// The index of the stored series' sample nearest time t, or none without samples.
fn sample_at(ctx: &ViewCtx<'_>, t: f64) -> Option<usize> {
    let n = ctx.derived.series.len();
    if n == 0 {
        return None;
    }
    let dt = ctx.scenario().simulation.dt_s;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Some(((t / dt).round().max(0.0) as usize).min(n - 1))
}

/// The state at time t from the stored series (nearest sample).
fn state_at(ctx: &ViewCtx<'_>, t: f64) -> Option<([f64; 3], f64)> {
    let s = &ctx.derived.series;
    let k = sample_at(ctx, t)?;
    Some(([s.x_m[0][k], s.x_m[1][k], s.x_m[2][k]], s.fa_n[k]))
}

/// The stack in words at time t: each mass's place and motion, and the actuator force.
pub fn describe_state(t_s: f64, x_m: [f64; 3], v_m_per_s: [f64; 3], fa_n: f64) -> String {
    use crate::units::{Style, format_number};
    let place = |x: f64| {
        let (v, unit) = if x.abs() < 1e-3 {
            (x.abs() * 1e6, "µm")
        } else {
            (x.abs() * 1e3, "mm")
        };
        if x == 0.0 {
            "at rest position".to_owned()
        } else {
            let side = if x > 0.0 { "above" } else { "below" };
            format!("{} {unit} {side} rest", format_number(v, Style::Short))
        }
    };
    let motion = |v: f64, x: f64| {
        // Still: slower than a thousandth of its displacement per second (or exactly 0).
        if v == 0.0 || v.abs() < 1e-3 * x.abs().max(1e-12) {
            "still"
        } else if v > 0.0 {
            "moving up"
        } else {
            "moving down"
        }
    };
    let masses: Vec<String> = (0..3)
        .map(|i| {
            format!(
                "m{} is {}, {}",
                i + 1,
                place(x_m[i]),
                motion(v_m_per_s[i], x_m[i])
            )
        })
        .collect();
    format!(
        "At t = {} s: {}; the actuator force is {} N.",
        format_number(t_s, Style::Short),
        masses.join("; "),
        format_number(fa_n, Style::Short)
    )
}

/// The velocities at time t from the stored series (nearest sample).
fn velocity_at(ctx: &ViewCtx<'_>, t: f64) -> Option<[f64; 3]> {
    let s = &ctx.derived.series;
    let k = sample_at(ctx, t)?;
    Some([s.v_m_per_s[0][k], s.v_m_per_s[1][k], s.v_m_per_s[2][k]])
}

/// What the stack shows of the docking run at time t (nearest output sample).
struct DockingFrame {
    x: [f64; 3],
    fa: f64,
    vehicle_m: f64,
    contact_n: f64,
    latched: bool,
    gap_m: f64,
    contact_mass: usize,
}

fn docking_at(ctx: &ViewCtx<'_>, t: f64) -> Option<DockingFrame> {
    let Some(Ok(d)) = &ctx.derived.docking else {
        return None;
    };
    let s = d.run.series.as_ref()?;
    if s.is_empty() {
        return None;
    }
    let k = s.t_s.partition_point(|&ts| ts < t).min(s.len() - 1);
    let latch_t = d
        .run
        .emulated
        .events
        .iter()
        .find(|e| e.kind == stewart_model::docking::EventKind::Latch)
        .map(|e| e.t_s);
    Some(DockingFrame {
        x: [s.x_m[0][k], s.x_m[1][k], s.x_m[2][k]],
        fa: s.actuator_force_n[k],
        vehicle_m: s.vehicle_position_m[k],
        contact_n: s.contact_force_n[k],
        latched: latch_t.is_some_and(|tl| t >= tl),
        gap_m: d.settings.gap_m,
        contact_mass: usize::from(d.settings.contact_mass.clamp(1, 3)) - 1,
    })
}

/// The largest displacement the stack shows: the time response's, or the docking run's
/// (masses, vehicle and gap).
fn largest_displacement(ctx: &ViewCtx<'_>) -> f64 {
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    if ctx.persisted.view == crate::state::View::Docking {
        if let Some(Ok(d)) = &ctx.derived.docking
            && let Some(s) = &d.run.series
        {
            let x = s.x_m.iter().map(|v| peak(v)).fold(0.0, f64::max);
            return x.max(peak(&s.vehicle_position_m)).max(d.settings.gap_m);
        }
        return 0.0;
    }
    ctx.derived
        .series
        .x_m
        .iter()
        .map(|v| peak(v))
        .fold(0.0, f64::max)
}

/// For a mode or frequency animation: a caption and the displacements (unit amplitude) now.
fn shape_motion(ctx: &ViewCtx<'_>) -> Option<(String, [f64; 3])> {
    let a = ctx.derived.analysis.as_ref()?;
    let (caption, shape) = match ctx.playback.motion {
        StackMotion::Time => return None,
        StackMotion::Mode(i) => {
            let d = a.modal.damped.get(i)?;
            (
                format!(
                    "mode {}: {:.2} Hz (zeta {:.1e}), shown at 0.7 Hz; complex shape, each mass with its own phase",
                    i + 1,
                    d.natural_frequency_hz,
                    d.damping_ratio
                ),
                d.shape.map(|c| num_complex::Complex64::new(c.re, c.im)),
            )
        }
        StackMotion::Frequency(f) => (
            format!("operating deflection shape at {f:.3} Hz, shown at 0.7 Hz"),
            crate::derived::analysis::Analysis::ods(&ctx.scenario().parameters, f),
        ),
    };
    let rotor = num_complex::Complex64::from_polar(1.0, ctx.playback.phase_rad);
    Some((caption, shape.map(|u| (u * rotor).re)))
}

/// A 1-2-5 round number at or below `v`.
fn round_125(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor());
    let m = v / p;
    let r = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    r * p
}

/// The stack panel (its state is the app's playback: it has none of its own).
#[derive(Debug, Default)]
pub struct StackView;

impl StackView {
    /// Draws the stack panel.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        ui.heading("The stack");
        let t_end = ctx.timeline_end_s();
        let before = *ctx.playback;
        let mut pb = before;
        ui.horizontal(|ui| {
            let label = if pb.playing { "Pause" } else { "Play" };
            if ui.button(label).clicked() {
                pb.playing = !pb.playing;
            }
            if ui.button("Rewind").on_hover_text("back to t = 0").clicked() {
                pb.t_s = 0.0;
            }
        });
        ui.horizontal(|ui| {
            ui.label("speed");
            ui.add(
                egui::Slider::new(&mut pb.speed, 1e-3..=1.0)
                    .logarithmic(true)
                    .text("× real time"),
            );
        });
        // The slider shows the cursor rounded; only the user's own move of it moves the cursor.
        let mut t_s = pb.t_s;
        let slider_t = ui.add(
            egui::Slider::new(&mut t_s, 0.0..=t_end)
                .text("t [s]")
                .max_decimals(5),
        );
        if slider_t.changed() && (slider_t.dragged() || slider_t.clicked() || slider_t.has_focus())
        {
            pb.t_s = t_s;
        }
        let max_disp = largest_displacement(ctx);
        let height = ui.available_height().max(200.0);
        // Auto exaggeration: the largest displacement moves 8 % of the panel height.
        let px_per_m_auto = round_125(0.08 * f64::from(height) / max_disp.max(1e-12));
        let mut exaggeration_px_per_m = pb.exaggeration.unwrap_or(px_per_m_auto);
        ui.horizontal(|ui| {
            let mut auto = pb.exaggeration.is_none();
            ui.checkbox(&mut auto, "auto");
            let label = ui.label("exaggeration");
            let mut factor = exaggeration_px_per_m / 3780.0; // ~3780 px per m on a 96 dpi screen
            let speed = factor * 0.01;
            let before = factor;
            // A focused field commits its shown digits when it loses focus (13.228 for
            // 13.2283): only a change beyond them (a drag moves 1 % a pixel) is an edit.
            if ui
                .add(
                    egui::DragValue::new(&mut factor)
                        .speed(speed)
                        .range(1e-3..=1e9),
                )
                .labelled_by(label.id)
                .changed()
                && (factor - before).abs() > 1e-3 * before.abs()
            {
                auto = false;
                exaggeration_px_per_m = factor * 3780.0;
            }
            pb.exaggeration = if auto {
                None
            } else {
                Some(exaggeration_px_per_m)
            };
        });
        // Below 1 the factor keeps two significant digits (×0.13, not ×0).
        let factor = exaggeration_px_per_m / 3780.0;
        let digits = if factor >= 10.0 {
            0
        } else if factor >= 1.0 {
            1
        } else {
            2
        };
        ui.label(format!("displacements shown ×{factor:.digits$}"));
        let docking = ctx.persisted.view == crate::state::View::Docking;
        if docking {
            let (response, painter) =
                ui.allocate_painter(ui.available_size(), egui::Sense::hover());
            match docking_at(ctx, ctx.playback.t_s) {
                Some(f) => {
                    let max_fa = match &ctx.derived.docking {
                        Some(Ok(d)) => d.run.series.as_ref().map_or(0.0, |s| {
                            s.actuator_force_n
                                .iter()
                                .fold(0.0_f64, |a, b| a.max(b.abs()))
                        }),
                        _ => 0.0,
                    };
                    let blocks = draw_stack(
                        &painter,
                        response.rect,
                        f.x,
                        f.fa,
                        max_fa,
                        exaggeration_px_per_m,
                        Some(ctx.units()),
                    );
                    draw_docking(&painter, response.rect, &blocks, &f, exaggeration_px_per_m);
                }
                None => {
                    painter.text(
                        response.rect.center(),
                        egui::Align2::CENTER_CENTER,
                        "no docking run",
                        egui::FontId::default(),
                        Color32::GRAY,
                    );
                }
            }
        } else if let Some((label, x)) = shape_motion(ctx) {
            ui.horizontal_wrapped(|ui| {
                ui.label(label);
                if ui
                    .add(crate::theme::small_button(
                        ui,
                        egui::Button::new("back to the time response"),
                    ))
                    .clicked()
                {
                    pb.motion = StackMotion::Time;
                }
            });
            let (response, painter) =
                ui.allocate_painter(ui.available_size(), egui::Sense::hover());
            // Unit amplitude moves 10 % of the panel; Fa is not drawn (the shape is per unit force).
            let px_per_unit = f64::from(response.rect.height()) * 0.10;
            draw_stack(&painter, response.rect, x, 0.0, 0.0, px_per_unit, None);
        } else {
            let (response, painter) =
                ui.allocate_painter(ui.available_size(), egui::Sense::click_and_drag());
            let rect = response.rect;
            if let Some((x, fa)) = state_at(ctx, ctx.playback.t_s) {
                let max_fa = ctx
                    .derived
                    .series
                    .fa_n
                    .iter()
                    .fold(0.0_f64, |a, b| a.max(b.abs()));
                draw_stack(
                    &painter,
                    rect,
                    x,
                    fa,
                    max_fa,
                    exaggeration_px_per_m,
                    Some(ctx.units()),
                );
                // While it plays the words stay put (a reader cannot follow 60 a second):
                // paused, they give the state drawn.
                let words = if ctx.playback.playing {
                    format!(
                        "Playing at {} times real time; pause it to hear where each mass is.",
                        crate::units::format_number(ctx.playback.speed, crate::units::Style::Short)
                    )
                } else {
                    let v = velocity_at(ctx, ctx.playback.t_s).unwrap_or_default();
                    describe_state(ctx.playback.t_s, x, v, fa)
                };
                ui.ctx().accesskit_node_builder(response.id, |b| {
                    b.set_role(egui::accesskit::Role::Image);
                    b.set_label("The stack".to_owned());
                    b.set_description(words);
                });
            } else {
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "no response",
                    egui::FontId::default(),
                    Color32::GRAY,
                );
            }
        }
        if pb != before {
            ctx.send(AppCommand::SetPlayback(pb));
        }
        if ctx.playback.playing {
            ui.ctx().request_repaint();
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_stack(
    painter: &egui::Painter,
    rect: Rect,
    x: [f64; 3],
    fa: f64,
    max_fa: f64,
    px_per_m: f64,
    units: Option<crate::units::Units>,
) -> [Rect; 3] {
    let ink = painter.ctx().global_style().visuals.text_color();
    let stroke = Stroke::new(1.5, ink);
    let cx = rect.center().x;
    let w = rect.width().min(220.0) * 0.55;
    let ground = rect.bottom() - 20.0;
    let frame = rect.top() + 20.0;
    let span = ground - frame;
    // Rest positions (bottom edge of each block), spaced along the panel.
    let heights = [span * 0.14, span * 0.10, span * 0.08];
    let rest = [
        ground - span * 0.22,
        ground - span * 0.50,
        ground - span * 0.74,
    ];
    #[allow(clippy::cast_possible_truncation)]
    let shift = |i: usize| (x[i] * px_per_m) as f32;
    let bottom = [0, 1, 2].map(|i| rest[i] - shift(i));
    let top = [0, 1, 2].map(|i| bottom[i] - heights[i]);
    hatch(
        painter,
        pos2(cx - w, ground),
        pos2(cx + w, ground),
        true,
        stroke,
    );
    hatch(
        painter,
        pos2(cx - w * 0.5, frame),
        pos2(cx + w * 0.5, frame),
        false,
        stroke,
    );
    // k1 and c1 side by side from the ground to m1.
    zigzag(
        painter,
        pos2(cx - w * 0.35, ground),
        pos2(cx - w * 0.35, bottom[0]),
        8,
        stroke,
        "k1",
    );
    dashpot(
        painter,
        pos2(cx + w * 0.35, ground),
        pos2(cx + w * 0.35, bottom[0]),
        stroke,
    );
    zigzag(
        painter,
        pos2(cx, top[0]),
        pos2(cx, bottom[1]),
        6,
        stroke,
        "k2",
    );
    zigzag(
        painter,
        pos2(cx, top[1]),
        pos2(cx, bottom[2]),
        6,
        stroke,
        "k3",
    );
    zigzag(painter, pos2(cx, top[2]), pos2(cx, frame), 8, stroke, "k4");
    let colors = [
        Color32::from_rgb(55, 105, 190),
        Color32::from_rgb(40, 130, 75),
        Color32::from_rgb(180, 85, 45),
    ];
    let widths = [w, w * 0.8, w * 0.55];
    let dq = Quantity::Displacement;
    let blocks = [0, 1, 2].map(|i| {
        Rect::from_min_max(
            pos2(cx - widths[i] * 0.5, top[i]),
            pos2(cx + widths[i] * 0.5, bottom[i]),
        )
    });
    for i in 0..3 {
        let r = blocks[i];
        painter.rect_filled(r, 3.0, colors[i]);
        painter.text(
            r.center(),
            egui::Align2::CENTER_CENTER,
            format!("m{}", i + 1),
            egui::FontId::proportional(12.0),
            Color32::WHITE,
        );
        let value = match units {
            Some(u) => format!("{:+.2} {}", dq.to_display(u, x[i]), dq.unit(u)),
            None => format!("{:+.3}", x[i]),
        };
        // Beside the block, kept inside the panel: against its right edge when the block
        // leaves too little room, and inside the block, under its name, when there is none.
        let font = egui::FontId::proportional(11.0);
        let text_w = painter
            .layout_no_wrap(value.clone(), font.clone(), ink)
            .size()
            .x;
        let x_fit = rect.right() - 2.0 - text_w;
        if x_fit >= r.right() + 4.0 {
            let pos = pos2((r.right() + 16.0).min(x_fit), r.center().y);
            painter.text(pos, egui::Align2::LEFT_CENTER, value, font, ink);
        } else {
            let pos = pos2(r.center().x, r.center().y + 8.0);
            painter.text(pos, egui::Align2::CENTER_TOP, value, font, Color32::WHITE);
        }
        // The rest position, for reference.
        painter.line_segment(
            [
                pos2(cx + widths[i] * 0.5 + 4.0, rest[i]),
                pos2(cx + widths[i] * 0.5 + 14.0, rest[i]),
            ],
            Stroke::new(1.0, Color32::from_gray(120)),
        );
    }
    // Fa on m1, pointing up when positive, scaled by the largest |Fa|.
    if max_fa > 0.0 {
        #[allow(clippy::cast_possible_truncation)]
        let len = (fa / max_fa) as f32 * span * 0.12;
        let base = pos2(cx - w * 0.5 - 18.0, (top[0] + bottom[0]) * 0.5);
        let tip = base - vec2(0.0, len);
        let color = crate::theme::marker(&painter.ctx().global_style().visuals);
        painter.arrow(base, tip - base, Stroke::new(2.5, color));
        let fq = Quantity::Force;
        painter.text(
            base + vec2(-4.0, 14.0),
            egui::Align2::RIGHT_CENTER,
            format!(
                "Fa {:.0} {}",
                fq.to_display(units.unwrap_or_default(), fa),
                fq.unit(units.unwrap_or_default())
            ),
            egui::FontId::proportional(11.0),
            color,
        );
    }
    blocks
}

/// The docking halves beside the stack: the active half on an arm from the contact mass, the
/// passive half fixed `gap` above the arm's start, and the simulated vehicle as a dashed box at
/// its own position (the platform follows it). The passive half turns red while the contact
/// pushes; a latch shows as a bar across.
fn draw_docking(
    painter: &egui::Painter,
    rect: Rect,
    blocks: &[Rect; 3],
    f: &DockingFrame,
    px_per_m: f64,
) {
    let ink = painter.ctx().global_style().visuals.text_color();
    let block = blocks[f.contact_mass];
    #[allow(clippy::cast_possible_truncation)]
    let px = |m: f64| (m * px_per_m) as f32;
    let rod_x = (rect.right() - 56.0).max(block.right() + 20.0);
    let tip = pos2(rod_x, block.top() - 18.0);
    // The arm from the contact mass to the probe.
    painter.line_segment(
        [
            pos2(block.right(), block.center().y),
            pos2(rod_x, block.center().y),
        ],
        Stroke::new(2.0, ink),
    );
    painter.line_segment([pos2(rod_x, block.center().y), tip], Stroke::new(2.0, ink));
    painter.add(egui::Shape::convex_polygon(
        vec![tip + vec2(-6.0, 6.0), tip, tip + vec2(6.0, 6.0)],
        ink,
        Stroke::NONE,
    ));
    // Where the tip was at t = 0 (the contact mass at rest), and the passive half a gap above.
    let tip_rest_y = tip.y - px(f.x[f.contact_mass]);
    let target_y = tip_rest_y - px(f.gap_m);
    let touching = f.contact_n > 0.0 || f.latched;
    let plate = if touching {
        crate::theme::error(&painter.ctx().global_style().visuals)
    } else {
        Color32::from_rgb(150, 150, 170)
    };
    hatch(
        painter,
        pos2(rod_x - 14.0, target_y),
        pos2(rod_x + 14.0, target_y),
        false,
        Stroke::new(3.0, plate),
    );
    painter.text(
        pos2(rod_x, target_y - 12.0),
        egui::Align2::CENTER_BOTTOM,
        "passive half",
        egui::FontId::proportional(10.0),
        ink,
    );
    if f.latched {
        painter.rect_filled(
            Rect::from_center_size(pos2(rod_x, target_y + 2.0), vec2(30.0, 4.0)),
            1.0,
            crate::theme::marker(&painter.ctx().global_style().visuals),
        );
        painter.text(
            pos2(rod_x - 22.0, target_y + 4.0),
            egui::Align2::RIGHT_TOP,
            "latched",
            egui::FontId::proportional(11.0),
            crate::theme::marker(&painter.ctx().global_style().visuals),
        );
    } else if f.contact_n > 0.0 {
        painter.text(
            pos2(rod_x - 22.0, target_y + 4.0),
            egui::Align2::RIGHT_TOP,
            format!("contact {:.0} N", f.contact_n),
            egui::FontId::proportional(11.0),
            crate::theme::error(&painter.ctx().global_style().visuals),
        );
    }
    // The simulated vehicle, drawn at its own position on the same scale.
    let vy = tip_rest_y - px(f.vehicle_m);
    let vr = Rect::from_center_size(pos2(rod_x + 30.0, vy), vec2(14.0, 10.0));
    painter.rect_stroke(
        vr,
        1.0,
        Stroke::new(
            1.0,
            crate::theme::marker(&painter.ctx().global_style().visuals),
        ),
        egui::StrokeKind::Middle,
    );
    painter.text(
        vr.center_bottom() + vec2(0.0, 3.0),
        egui::Align2::CENTER_TOP,
        "vehicle",
        egui::FontId::proportional(10.0),
        crate::theme::marker(&painter.ctx().global_style().visuals),
    );
}

fn hatch(painter: &egui::Painter, a: Pos2, b: Pos2, below: bool, stroke: Stroke) {
    painter.line_segment([a, b], stroke);
    let n = 10;
    for i in 0..=n {
        #[allow(clippy::cast_precision_loss)]
        let p = a + (b - a) * (i as f32 / n as f32);
        let d = if below {
            vec2(-6.0, 8.0)
        } else {
            vec2(-6.0, -8.0)
        };
        painter.line_segment([p, p + d], Stroke::new(1.0, stroke.color));
    }
}

fn zigzag(painter: &egui::Painter, a: Pos2, b: Pos2, turns: usize, stroke: Stroke, label: &str) {
    let len = b - a;
    let lead = 0.15;
    let mut pts = vec![a, a + len * lead];
    let normal = Vec2::new(-len.y, len.x).normalized() * 7.0;
    for i in 0..turns {
        #[allow(clippy::cast_precision_loss)]
        let f = lead + (1.0 - 2.0 * lead) * (i as f32 + 0.5) / turns as f32;
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        pts.push(a + len * f + normal * side);
    }
    pts.push(a + len * (1.0 - lead));
    pts.push(b);
    painter.add(egui::Shape::line(pts, stroke));
    painter.text(
        a + len * 0.5 + normal * 2.2,
        egui::Align2::LEFT_CENTER,
        label,
        egui::FontId::proportional(11.0),
        stroke.color,
    );
}

fn dashpot(painter: &egui::Painter, a: Pos2, b: Pos2, stroke: Stroke) {
    let mid = a + (b - a) * 0.5;
    let cyl_w = 8.0;
    let cyl_top = mid.y + 10.0;
    // Rod from the ground to the cylinder, cylinder open at the top, piston from m1.
    painter.line_segment([a, pos2(a.x, mid.y + 22.0)], stroke);
    painter.line_segment(
        [
            pos2(a.x - cyl_w, mid.y + 22.0),
            pos2(a.x + cyl_w, mid.y + 22.0),
        ],
        stroke,
    );
    painter.line_segment(
        [
            pos2(a.x - cyl_w, mid.y + 22.0),
            pos2(a.x - cyl_w, cyl_top - 12.0),
        ],
        stroke,
    );
    painter.line_segment(
        [
            pos2(a.x + cyl_w, mid.y + 22.0),
            pos2(a.x + cyl_w, cyl_top - 12.0),
        ],
        stroke,
    );
    painter.line_segment(
        [
            pos2(a.x - cyl_w + 2.0, mid.y + 4.0),
            pos2(a.x + cyl_w - 2.0, mid.y + 4.0),
        ],
        Stroke::new(2.5, stroke.color),
    );
    painter.line_segment([pos2(a.x, mid.y + 4.0), b], stroke);
    painter.text(
        pos2(a.x + cyl_w + 3.0, mid.y + 12.0),
        egui::Align2::LEFT_CENTER,
        "c1",
        egui::FontId::proportional(11.0),
        stroke.color,
    );
}
