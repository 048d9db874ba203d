//! The motor view: the Table III transfer function's Bode plot, step response, and poles and zeros
//! with its right-half-plane zeros pointed out.

use stewart_model::motor::{TABLE_III_A, TABLE_III_B};

use crate::context::ViewCtx;
use crate::figure::{Anchor, Axis, Figure, Mark, Marker};

/// The pole-zero plot's coordinates: (Re, Im) in rad/s.
fn complex_points(v: &[stewart_model::modal::ComplexValue]) -> Vec<[f64; 2]> {
    v.iter().map(|c| [c.re, c.im]).collect()
}

/// The motor view (its data are computed once by the app, in `derived.motor`).
#[derive(Debug, Default)]
pub struct MotorView;

impl MotorView {
    /// Draws the motor view (scrollable: the pole-zero table is below the plots).
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
            .auto_shrink([false, false])
            .show(ui, |ui| motor_contents(ctx, ui));
    }
}

fn motor_contents(ctx: &ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("Motor transfer function (the paper's Table III)");
    let data = match &ctx.derived.motor {
        Some(Ok(d)) => d,
        Some(Err(e)) => {
            ui.colored_label(crate::theme::error(ui.visuals()), e);
            return;
        }
        None => {
            ui.label("Computing the motor's data...");
            return;
        }
    };
    let a = TABLE_III_A;
    let b = TABLE_III_B;
    ui.label(format!(
        "T(s) = ({:.6e} s^3 + {:.4} s^2 + {:.4e} s + {:.6e}) / ((s^3 + {:.4} s^2 + {:.5e} s + {:.5e}) s)   torque [N m] to encoder position",
        a[3], a[2], a[1], a[0], b[2], b[1], b[0]
    ));
    ui.label(format!(
        "{} Identified by the authors from a chirp test by vector fitting; the System ID view repeats that pipeline.",
        data.report.note
    ));
    let rhp: Vec<String> = data
        .report
        .right_half_plane_zeros
        .iter()
        .map(|z| format!("{:.1} {:+.1}j", z.re, z.im))
        .collect();
    if !rhp.is_empty() {
        ui.colored_label(
            egui::Color32::from_rgb(220, 80, 60),
            format!(
                "Right-half-plane zeros at {} rad/s ({:.0} Hz): the motor is non-minimum phase, so its phase falls by an extra 360 deg near that frequency and a fast controller cannot invert it.",
                rhp.join(", "),
                data.report.right_half_plane_zeros[0].re.hypot(data.report.right_half_plane_zeros[0].im)
                    / (2.0 * std::f64::consts::PI)
            ),
        );
    }
    let h = ((ui.available_height() - 30.0) / 2.0).max(160.0);
    let w = (ui.available_width() / 2.0 - 8.0).max(200.0);
    let freq = Axis::new("frequency", "Hz").log10();
    let mut mag = Figure::new(
        "motor_mag",
        "Motor T(s): magnitude (lines: the poles' frequencies)",
        freq.clone(),
        Axis::new("|T|", "encoder units / N m").log10(),
    );
    mag.line(
        "|T|",
        data.log_f
            .iter()
            .zip(&data.magnitude)
            .map(|(x, m)| [*x, m.log10()])
            .collect(),
    );
    for p in &data.report.poles {
        let f = p.re.hypot(p.im) / (2.0 * std::f64::consts::PI);
        if f > 0.0 {
            mag.mark(Mark::VLine {
                x: f.log10(),
                color: egui::Color32::from_rgb(120, 120, 200),
                width: 1.0,
            });
        }
    }
    let mut phase = Figure::new(
        "motor_phase",
        "Motor T(s): phase",
        freq,
        Axis::new("phase", "deg"),
    );
    phase.line(
        "phase",
        data.log_f
            .iter()
            .zip(&data.phase_deg)
            .map(|(x, p)| [*x, *p])
            .collect(),
    );
    let mut step = Figure::new(
        "motor_step",
        "Motor T(s): response to a 1 N m step (u: encoder units)",
        Axis::new("time", "s"),
        Axis::new("response", "").labelled("position [u], velocity [u/s]"),
    );
    step.line("position (ramps: the integrator)", data.step.clone())
        .unit = Some("encoder units".to_owned());
    step.line("velocity", data.step_velocity.clone()).unit = Some("encoder units/s".to_owned());
    let extent = data
        .report
        .zeros
        .iter()
        .chain(&data.report.poles)
        .map(|c| c.re.abs().max(c.im.abs()))
        .fold(1.0, f64::max)
        * 1.25;
    let mut pz = Figure::new(
        "motor_pz",
        "Motor T(s): poles and zeros",
        Axis::new("Re", "rad/s"),
        Axis::new("Im", "rad/s"),
    );
    pz.include = vec![[-extent, -extent], [extent, extent]];
    pz.points(
        "poles",
        complex_points(&data.report.poles),
        Marker::Cross,
        6.0,
    );
    let lhp: Vec<_> = data
        .report
        .zeros
        .iter()
        .filter(|z| z.re <= 0.0)
        .copied()
        .collect();
    pz.points("zeros", complex_points(&lhp), Marker::Ring, 6.0);
    pz.points(
        "right-half-plane zeros",
        complex_points(&data.report.right_half_plane_zeros),
        Marker::Ring,
        7.0,
    )
    .color = egui::Color32::from_rgb(230, 70, 50);
    if let Some(z) = data.report.right_half_plane_zeros.first() {
        pz.mark(Mark::Text {
            x: z.re,
            y: z.im.abs() * 1.12,
            text: "RHP zeros (non-minimum phase)".to_owned(),
            anchor: Anchor::End,
        });
    }
    pz.mark(Mark::VLine {
        x: 0.0,
        color: egui::Color32::GRAY,
        width: 1.0,
    });
    let ph = h / 2.0 - 4.0;
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.set_width(w);
            let link = egui::Id::unique("motor_bode");
            crate::figure::ui::show(ui, &mag, ph, |p| p.link_axis(link, [true, false]), |_| ());
            crate::figure::ui::show(ui, &phase, ph, |p| p.link_axis(link, [true, false]), |_| ());
        });
        ui.vertical(|ui| {
            ui.set_width(w);
            crate::figure::ui::show(ui, &step, ph, |p| p, |_| ());
            crate::figure::ui::show(ui, &pz, ph, |p| p, |_| ());
        });
    });
    egui::CollapsingHeader::new("Poles and zeros")
        .default_open(true)
        .show(ui, |ui| {
            egui::Grid::new("motor_pz_table")
                .striped(true)
                .show(ui, |ui| {
                    ui.strong("");
                    ui.strong("value [rad/s]");
                    ui.strong("|s| [Hz]");
                    ui.strong("");
                    ui.end_row();
                    for (kind, list) in [("pole", &data.report.poles), ("zero", &data.report.zeros)]
                    {
                        for c in list.iter() {
                            ui.label(kind);
                            ui.label(format!("{:.6} {:+.6}j", c.re, c.im));
                            ui.label(format!(
                                "{:.4}",
                                c.re.hypot(c.im) / (2.0 * std::f64::consts::PI)
                            ));
                            ui.label(if kind == "zero" && c.re > 0.0 {
                                "right half plane"
                            } else if kind == "pole" && c.re == 0.0 && c.im == 0.0 {
                                "integrator"
                            } else {
                                ""
                            });
                            ui.end_row();
                        }
                    }
                });
        });
}
