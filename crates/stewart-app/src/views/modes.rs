//! The modes view: natural and damped frequencies, damping ratios, mode shapes over the three
//! masses (with the complex modes' phases), plain-words descriptions, and the stack in each mode.

use crate::command::{AppCommand, StackMotion};
use crate::context::ViewCtx;
use crate::figure::{Axis, Figure, Marker};

/// One color per mode, shared by its line and its points.
const MODE_COLORS: [egui::Color32; 3] = [
    egui::Color32::from_rgb(90, 150, 230),
    egui::Color32::from_rgb(90, 190, 120),
    egui::Color32::from_rgb(230, 130, 80),
];

/// The modes view (no state of its own).
#[derive(Debug, Default)]
pub struct ModesView;

impl ModesView {
    /// Draws the modes view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        modes_view_ui(ctx, ui);
    }
}

fn modes_view_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("Modes");
    egui::CollapsingHeader::new("About this view").show(ui, |ui| {
        ui.label("Undamped modes solve K phi = w^2 M phi; damped ones det(lambda^2 M + lambda C + K) = 0, with f_d = Im(lambda)/2pi and zeta = -Re(lambda)/|lambda|. With c1 only at m1 the damping is not proportional, so the damped mode shapes are complex: each mass has its own phase, shown in the table and in the stack's animation.");
    });
    let Some(a) = ctx.derived.analysis.as_ref() else {
        ui.label("No modes: the parameters cannot be analysed.");
        return;
    };
    let m = &a.modal;
    let base = ctx.baseline().map(|b| &b.analysis.modal);
    // Scrolls sideways when the window is narrower than the table (nothing is cut off).
    egui::ScrollArea::horizontal()
        .id_salt("modes_table_scroll")
        .show(ui, |ui| {
            egui::Grid::new("modes_table")
                .striped(true)
                .num_columns(6)
                .show(ui, |ui| {
                    for h in ["mode", "", "f_n [Hz]", "f_d [Hz]", "zeta"] {
                        ui.strong(h);
                    }
                    if base.is_some() {
                        ui.strong("baseline A f_n [Hz]");
                    }
                    ui.end_row();
                    for i in 0..3 {
                        ui.label(format!("{}", i + 1));
                        let animating = ctx.playback.motion == StackMotion::Mode(i);
                        // A framed button (a selectable label has no frame until hovered).
                        if ui
                            .add(
                                egui::Button::new(format!("animate mode {}", i + 1))
                                    .selected(animating),
                            )
                            .clicked()
                        {
                            let mut pb = *ctx.playback;
                            pb.motion = if animating {
                                StackMotion::Time
                            } else {
                                StackMotion::Mode(i)
                            };
                            pb.playing = true;
                            ctx.send(AppCommand::SetPlayback(pb));
                        }
                        ui.label(format!("{:.4}", m.natural_frequencies_hz[i]));
                        ui.label(format!("{:.4}", m.damped_frequencies_hz[i]));
                        ui.label(format!("{:.3e}", m.damping_ratios[i]));
                        if let Some(b) = &base {
                            let d = m.natural_frequencies_hz[i] - b.natural_frequencies_hz[i];
                            ui.label(format!(
                                "{:.4} ({:+.4}, {:+.3} %)",
                                b.natural_frequencies_hz[i],
                                d,
                                100.0 * d / b.natural_frequencies_hz[i]
                            ));
                        }
                        ui.end_row();
                    }
                });
        });
    // What each mode is, in words, under the table (wrapped text in a grid row overlapped the
    // next row).
    for i in 0..3 {
        ui.label(format!("Mode {}: {}.", i + 1, m.describe(i)));
    }
    ui.add_space(4.0);
    egui::ScrollArea::horizontal()
        .id_salt("shapes_table_scroll")
        .show(ui, |ui| {
            egui::Grid::new("shapes_table")
                .striped(true)
                .num_columns(4)
                .show(ui, |ui| {
                    for h in ["mode", "x1", "x2", "x3"] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for i in 0..3 {
                        ui.label(format!("{} undamped", i + 1));
                        for v in m.mode_shapes[i] {
                            ui.label(format!("{v:+.5}"));
                        }
                        ui.end_row();
                        ui.label(format!("{} damped |u|, phase", i + 1));
                        for c in m.damped[i].shape {
                            ui.label(format!(
                                "{:.5} at {:+.3} deg",
                                (c.re * c.re + c.im * c.im).sqrt(),
                                c.im.atan2(c.re).to_degrees()
                            ));
                        }
                        ui.end_row();
                    }
                });
        });
    ui.add_space(6.0);
    let mut fig = Figure::new(
        "mode_shapes",
        "Mode shapes over the masses (largest entry +1)",
        Axis::new("mass (1 = m1, 2 = m2, 3 = m3)", ""),
        Axis::new("relative displacement", ""),
    );
    fig.include = vec![[0.8, -1.1], [3.2, 1.1]];
    #[allow(clippy::cast_precision_loss)]
    let shape = |s: [f64; 3]| -> Vec<[f64; 2]> { (0..3).map(|k| [(k + 1) as f64, s[k]]).collect() };
    for i in 0..3 {
        let name = format!("mode {} ({:.2} Hz)", i + 1, m.natural_frequencies_hz[i]);
        let s = fig.line(name, shape(m.mode_shapes[i]));
        s.color = MODE_COLORS[i];
        s.width = 2.0;
        s.marker = Some((Marker::Dot, 4.0));
    }
    if let Some(b) = base {
        for i in 0..3 {
            let s = fig.line(format!("A: mode {}", i + 1), shape(b.mode_shapes[i]));
            s.color = MODE_COLORS[i];
            s.dashed = true;
        }
    }
    let height = (ui.available_height() - 4.0).max(186.0);
    crate::figure::ui::show(ui, &fig, height, |p| p, |_| ());
}
