//! The frequency response view: Bode magnitude and phase of X1, X2, X3 per Fa and of the
//! base-reaction transmissibility on log axes, resonance markers, and the operating deflection
//! shape in the stack at a clicked frequency.

use egui_plot::{Legend, Line, Plot, PlotPoints, Text, VLine};

use crate::command::{AppCommand, StackMotion};
use crate::context::ViewCtx;
use crate::plot_axes::decade_label as log_ticks;
use crate::units::Quantity;

/// The FRF view (no state of its own).
#[derive(Debug, Default)]
pub struct FrfView;

impl FrfView {
    /// Draws the FRF view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        frf_view_ui(ctx, ui);
    }
}

fn frf_view_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("Frequency response");
    egui::CollapsingHeader::new("About this view").show(ui, |ui| {
        ui.label("X_i / Fa from a direct complex solve of (K - w^2 M + j w C) X = e1 at each frequency (never through polynomials), on a grid packed around each resonance so the mode with zeta ~ 1e-7 is resolved. Transmissibility: (k1 X1 + j w c1 X1 + k4 X3) / Fa, the force into the ground and frame per unit actuator force. Click a plot to animate the stack at that frequency.");
    });
    let Some(a) = ctx.results.analysis.as_ref() else {
        ui.label("No response: the parameters cannot be analysed.");
        return;
    };
    let units = ctx.units();
    ui.horizontal(|ui| {
        let mut db = ctx.persisted.frf_db;
        ui.checkbox(&mut db, "magnitude in dB");
        if db != ctx.persisted.frf_db {
            ctx.send(AppCommand::SetFrfDb(db));
        }
        if let StackMotion::Frequency(f) = ctx.playback.motion {
            ui.label(format!("stack: operating deflection shape at {f:.3} Hz"));
            if ui.button("back to the time response").clicked() {
                let mut pb = *ctx.playback;
                pb.motion = StackMotion::Time;
                ctx.send(AppCommand::SetPlayback(pb));
            }
        }
    });
    let db = ctx.persisted.frf_db;
    let f = &a.frf.frequency_hz;
    let lx: Vec<f64> = f.iter().map(|v| v.log10()).collect();
    // Receptance in display units per display force: m/N -> (display length)/(display force).
    let rec = Quantity::Displacement.factor(units) / Quantity::Force.factor(units);
    let mag_unit = format!(
        "{} / {}",
        Quantity::Displacement.unit(units),
        Quantity::Force.unit(units)
    );
    let to_y = |m: f64, scale: f64| {
        if db {
            20.0 * (m / scale).log10()
        } else {
            (m / scale).log10()
        }
    };
    let marker = match ctx.playback.motion {
        StackMotion::Frequency(fr) => Some(fr.log10()),
        _ => None,
    };
    let link = egui::Id::unique("frf_plots");
    let half = ((ui.available_height() - 20.0) / 2.0).max(150.0);
    let baseline = ctx.baseline().map(|b| &b.analysis);
    let mut clicked = None;
    let names = ["X1/Fa", "X2/Fa", "X3/Fa", "transmissibility"];
    let mag = Plot::new("frf_mag")
        .height(half)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .link_cursor(link, [true, false])
        .x_axis_formatter(|m, _| log_ticks(m))
        .y_axis_formatter(move |m, _| {
            if db {
                format!("{:.0}", m.value)
            } else {
                log_ticks(m)
            }
        })
        .x_axis_label("frequency [Hz]")
        .y_axis_label(if db {
            format!("dB re 1 {mag_unit} (transmissibility: dB re 1)")
        } else {
            format!("|X/Fa| [{mag_unit}], |T| [-]")
        })
        .show(ui, |plot_ui| {
            for (i, name) in names.iter().enumerate() {
                let scale = if i < 3 { rec } else { 1.0 };
                let pts: Vec<[f64; 2]> = lx
                    .iter()
                    .zip(&a.bode[i].magnitude)
                    .map(|(x, m)| [*x, to_y(*m, scale)])
                    .collect();
                plot_ui.line(Line::new(*name, PlotPoints::from(pts)));
            }
            if let Some(b) = baseline {
                let bx: Vec<f64> = b.frf.frequency_hz.iter().map(|v| v.log10()).collect();
                for (i, name) in names.iter().enumerate() {
                    let scale = if i < 3 { rec } else { 1.0 };
                    let pts: Vec<[f64; 2]> = bx
                        .iter()
                        .zip(&b.bode[i].magnitude)
                        .map(|(x, m)| [*x, to_y(*m, scale)])
                        .collect();
                    plot_ui.line(
                        Line::new(format!("A: {name}"), PlotPoints::from(pts))
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
                }
            }
            for (mode, d) in a.modal.damped.iter().enumerate() {
                let (fp, m3) = a.peaks[mode][2];
                if fp > 0.0 && m3 > 0.0 {
                    plot_ui.text(Text::new(
                        "",
                        egui_plot::PlotPoint::new(fp.log10(), to_y(m3, rec)),
                        format!(
                            "{:.2} Hz, zeta {:.1e}",
                            d.natural_frequency_hz, d.damping_ratio
                        ),
                    ));
                }
            }
            if let Some(x) = marker {
                plot_ui.vline(VLine::new("", x).color(super::MARKER_COLOR));
            }
            plot_ui.pointer_coordinate()
        });
    if mag.response.clicked() {
        clicked = mag.inner.map(|p| p.x);
    }
    let phase = Plot::new("frf_phase")
        .height(half)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .link_cursor(link, [true, false])
        .x_axis_formatter(|m, _| log_ticks(m))
        .x_axis_label("frequency [Hz]")
        .y_axis_label("phase [deg]")
        .show(ui, |plot_ui| {
            for (i, name) in names.iter().enumerate() {
                let pts: Vec<[f64; 2]> = lx
                    .iter()
                    .zip(&a.bode[i].phase_deg)
                    .map(|(x, p)| [*x, *p])
                    .collect();
                plot_ui.line(Line::new(*name, PlotPoints::from(pts)));
            }
            if let Some(b) = baseline {
                let bx: Vec<f64> = b.frf.frequency_hz.iter().map(|v| v.log10()).collect();
                for (i, name) in names.iter().enumerate() {
                    let pts: Vec<[f64; 2]> = bx
                        .iter()
                        .zip(&b.bode[i].phase_deg)
                        .map(|(x, p)| [*x, *p])
                        .collect();
                    plot_ui.line(
                        Line::new(format!("A: {name}"), PlotPoints::from(pts))
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
                }
            }
            if let Some(x) = marker {
                plot_ui.vline(VLine::new("", x).color(super::MARKER_COLOR));
            }
            plot_ui.pointer_coordinate()
        });
    if phase.response.clicked() {
        clicked = phase.inner.map(|p| p.x);
    }
    if let Some(x) = clicked {
        let fr = 10f64.powf(x).clamp(
            crate::results::analysis::FRF_BAND_HZ.0,
            crate::results::analysis::FRF_BAND_HZ.1,
        );
        let mut pb = *ctx.playback;
        pb.motion = StackMotion::Frequency(fr);
        pb.playing = true;
        ctx.send(AppCommand::SetPlayback(pb));
    }
}
