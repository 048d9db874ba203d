//! The frequency response view: Bode magnitude and phase of X1, X2, X3 per Fa and of the
//! base-reaction transmissibility on log axes, resonance markers, and the operating deflection
//! shape in the stack at a clicked frequency.

use crate::command::{AppCommand, StackMotion};
use crate::context::ViewCtx;
use crate::derived::analysis::Analysis;
use crate::figure::{Anchor, Axis, Figure, Mark};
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
    let Some(a) = ctx.derived.analysis.as_ref() else {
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
    let half = ((ui.available_height() - 12.0) / 2.0).max(176.0);
    let baseline = ctx.baseline().map(|b| &b.analysis);
    let names = ["X1/Fa", "X2/Fa", "X3/Fa", "transmissibility"];
    let x_axis = Axis::new("frequency", "Hz").log10();
    let y_mag = if db {
        Axis::new("magnitude", format!("dB re 1 {mag_unit}"))
            .labelled(format!("dB re 1 {mag_unit} (transmissibility: dB re 1)"))
    } else {
        Axis::new("|X/Fa|", mag_unit.clone())
            .log10()
            .labelled(format!("|X/Fa| [{mag_unit}], |T| [-]"))
    };
    let t_unit = if db { "dB re 1" } else { "-" };
    let mut mag = Figure::new(
        "frf_mag",
        "Frequency response: magnitude",
        x_axis.clone(),
        y_mag,
    );
    let mut phase = Figure::new(
        "frf_phase",
        "Frequency response: phase",
        x_axis,
        Axis::new("phase", "deg"),
    );
    let add = |fig: &mut Figure, a: &Analysis, prefix: &str, magnitude: bool| {
        let lx: Vec<f64> = a.frf.frequency_hz.iter().map(|v| v.log10()).collect();
        for (i, name) in names.iter().enumerate() {
            let Some(bode) = a.bode.get(i) else {
                continue;
            };
            let pts: Vec<[f64; 2]> = if magnitude {
                let scale = if i < 3 { rec } else { 1.0 };
                lx.iter()
                    .zip(&bode.magnitude)
                    .map(|(x, m)| [*x, to_y(*m, scale)])
                    .collect()
            } else {
                lx.iter()
                    .zip(&bode.phase_deg)
                    .map(|(x, p)| [*x, *p])
                    .collect()
            };
            let color = fig.series.get(i).map(|s| s.color);
            let s = fig.line(format!("{prefix}{name}"), pts);
            if i == 3 && magnitude {
                s.unit = Some(t_unit.to_owned());
            }
            if let Some(c) = color.filter(|_| !prefix.is_empty()) {
                s.color = c;
                s.dashed = true;
            }
        }
    };
    add(&mut mag, a, "", true);
    add(&mut phase, a, "", false);
    if let Some(b) = baseline {
        add(&mut mag, b, "A: ", true);
        add(&mut phase, b, "A: ", false);
    }
    // A label in the right half of the band ends at its peak, so it stays inside the plot.
    let f = &a.frf.frequency_hz;
    let mid = f
        .first()
        .zip(f.last())
        .map_or(0.0, |(lo, hi)| 0.5 * (lo.log10() + hi.log10()));
    for (mode, d) in a.modal.damped.iter().enumerate() {
        let (fp, m3) = a.peaks[mode][2];
        if fp > 0.0 && m3 > 0.0 {
            mag.mark(Mark::Text {
                x: fp.log10(),
                y: to_y(m3, rec),
                text: format!(
                    "{:.2} Hz, zeta {:.1e}",
                    d.natural_frequency_hz, d.damping_ratio
                ),
                anchor: if fp.log10() > mid {
                    Anchor::End
                } else {
                    Anchor::Start
                },
            });
        }
    }
    // Words for a screen reader: each resonance, its frequency and damping.
    for mode in 0..3 {
        let f = a.modal.natural_frequencies_hz[mode];
        let z = a.modal.damping_ratios[mode];
        let (fp, m3) = a.peaks[mode][2];
        mag.facts.push(format!(
            "Resonance: mode {} at {} Hz (undamped natural frequency), damping ratio {}; |X3/Fa| peaks at {} Hz with {} m/N.",
            mode + 1,
            crate::figure::text::num(f),
            crate::units::format_number(z, crate::units::Style::Scientific),
            crate::figure::text::num(fp),
            crate::units::format_number(m3, crate::units::Style::Scientific),
        ));
    }
    if let Some(x) = marker {
        for fig in [&mut mag, &mut phase] {
            fig.mark(Mark::VLine {
                x,
                color: crate::theme::MARKER_COLOR,
                width: 1.0,
            });
        }
    }
    let mut clicked = None;
    for fig in [&mag, &phase] {
        let r = crate::figure::ui::show(
            ui,
            fig,
            half,
            |p| {
                let p = p
                    .link_axis(link, [true, false])
                    .link_cursor(link, [true, false]);
                if db && fig.id == "frf_mag" {
                    p.y_axis_formatter(|m, _| format!("{:.0}", m.value))
                } else {
                    p
                }
            },
            |plot_ui| plot_ui.pointer_coordinate(),
        );
        if r.response.clicked() {
            clicked = r.inner.map(|p| p.x);
        }
    }
    if let Some(x) = clicked {
        let fr = 10f64.powf(x).clamp(
            crate::derived::analysis::FRF_BAND_HZ.0,
            crate::derived::analysis::FRF_BAND_HZ.1,
        );
        let mut pb = *ctx.playback;
        pb.motion = StackMotion::Frequency(fr);
        pb.playing = true;
        ctx.send(AppCommand::SetPlayback(pb));
    }
}
