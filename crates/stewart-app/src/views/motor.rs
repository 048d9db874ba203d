//! The motor view: the Table III transfer function's Bode plot, step response, and poles and zeros
//! with its right-half-plane zeros pointed out.

use egui_plot::{Legend, Line, MarkerShape, Plot, PlotPoints, Points, Text, VLine};
use stewart_model::motor::{MotorReport, TABLE_III_A, TABLE_III_B, TransferFunction};

use crate::app::StewartApp;

/// Everything the motor view draws, computed once (Table III does not change).
#[derive(Debug, Clone)]
pub struct MotorData {
    /// Poles, zeros and the note on the typo.
    pub report: MotorReport,
    /// log10 of the Bode frequencies [Hz].
    pub log_f: Vec<f64>,
    /// |T| at each frequency.
    pub magnitude: Vec<f64>,
    /// Unwrapped phase [deg].
    pub phase_deg: Vec<f64>,
    /// (t [s], encoder position) for a 1 N m torque step.
    pub step: Vec<[f64; 2]>,
    /// The same step through T(s) without the integrator, i.e. the velocity [per s].
    pub step_velocity: Vec<[f64; 2]>,
}

/// The Bode band [Hz].
pub const MOTOR_BAND_HZ: (f64, f64) = (1e-3, 1e4);

impl MotorData {
    /// Computes the view's data.
    pub fn new() -> Result<Self, String> {
        let tf = TransferFunction::table_iii();
        let report = MotorReport::new(&tf).map_err(|e| e.to_string())?;
        let n = 600;
        let f: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64;
                10f64.powf(MOTOR_BAND_HZ.0.log10() * (1.0 - t) + MOTOR_BAND_HZ.1.log10() * t)
            })
            .collect();
        let h = tf.frequency_response(&f);
        let bode = stewart_model::frf::bode_of(&h);
        let dt = 4e-4;
        let steps = 25_000;
        let ss = tf.state_space().map_err(|e| e.to_string())?;
        let y = ss
            .simulate_foh(&vec![1.0; steps], dt)
            .map_err(|e| e.to_string())?;
        // Velocity: the same numerator over the denominator without the factor s.
        let velocity_tf = TransferFunction {
            num: tf.num.clone(),
            den: tf.den[..tf.den.len() - 1].to_vec(),
        };
        let v = velocity_tf
            .state_space()
            .and_then(|s| s.simulate_foh(&vec![1.0; steps], dt))
            .map_err(|e| e.to_string())?;
        let pick = |y: &[f64]| -> Vec<[f64; 2]> {
            y.iter()
                .enumerate()
                .step_by(10)
                .map(|(k, y)| [k as f64 * dt, *y])
                .collect()
        };
        Ok(Self {
            report,
            log_f: f.iter().map(|v| v.log10()).collect(),
            magnitude: bode.magnitude,
            phase_deg: bode.phase_deg,
            step: pick(&y),
            step_velocity: pick(&v),
        })
    }
}

/// The pole-zero plot's coordinates: (Re, Im) in rad/s.
fn complex_points(v: &[stewart_model::modal::ComplexValue]) -> Vec<[f64; 2]> {
    v.iter().map(|c| [c.re, c.im]).collect()
}

/// Draws the motor view (scrollable: the pole-zero table is below the plots).
pub fn motor_view_ui(app: &mut StewartApp, ui: &mut egui::Ui) {
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| motor_contents(app, ui));
}

fn motor_contents(app: &mut StewartApp, ui: &mut egui::Ui) {
    ui.heading("Motor transfer function (the paper's Table III)");
    if app.motor.is_none() {
        app.motor = Some(MotorData::new());
    }
    let data = match &app.motor {
        Some(Ok(d)) => d,
        Some(Err(e)) => {
            ui.colored_label(egui::Color32::from_rgb(220, 60, 60), e);
            return;
        }
        None => return,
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
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.set_width(w);
            let link = egui::Id::unique("motor_bode");
            Plot::new("motor_mag")
                .height(h / 2.0 - 4.0)
                .link_axis(link, [true, false])
                .x_grid_spacer(egui_plot::log_grid_spacer(10))
                .custom_x_axes(vec![crate::plot_axes::decades_x()])
                .y_grid_spacer(egui_plot::log_grid_spacer(10))
                .custom_y_axes(vec![crate::plot_axes::decades_y()])
                .x_axis_label("frequency [Hz]")
                .y_axis_label("|T| (log)")
                .show(ui, |plot_ui| {
                    let pts: Vec<[f64; 2]> = data
                        .log_f
                        .iter()
                        .zip(&data.magnitude)
                        .map(|(x, m)| [*x, m.log10()])
                        .collect();
                    plot_ui.line(Line::new("|T|", PlotPoints::from(pts)));
                    for p in &data.report.poles {
                        let f = p.re.hypot(p.im) / (2.0 * std::f64::consts::PI);
                        if f > 0.0 {
                            plot_ui.vline(
                                VLine::new("pole", f.log10())
                                    .color(egui::Color32::from_rgb(120, 120, 200)),
                            );
                        }
                    }
                });
            Plot::new("motor_phase")
                .height(h / 2.0 - 4.0)
                .link_axis(link, [true, false])
                .x_grid_spacer(egui_plot::log_grid_spacer(10))
                .custom_x_axes(vec![crate::plot_axes::decades_x()])
                .x_axis_label("frequency [Hz]")
                .y_axis_label("phase [deg]")
                .show(ui, |plot_ui| {
                    let pts: Vec<[f64; 2]> = data
                        .log_f
                        .iter()
                        .zip(&data.phase_deg)
                        .map(|(x, p)| [*x, *p])
                        .collect();
                    plot_ui.line(Line::new("phase", PlotPoints::from(pts)));
                });
        });
        ui.vertical(|ui| {
            ui.set_width(w);
            Plot::new("motor_step")
                .height(h / 2.0 - 4.0)
                .legend(Legend::default())
                .x_axis_label("time [s]")
                .y_axis_label("response to a 1 N m step")
                .show(ui, |plot_ui| {
                    plot_ui.line(Line::new(
                        "position (ramps: the integrator)",
                        PlotPoints::from(data.step.clone()),
                    ));
                    plot_ui.line(Line::new(
                        "velocity [per s]",
                        PlotPoints::from(data.step_velocity.clone()),
                    ));
                });
            let extent = data
                .report
                .zeros
                .iter()
                .chain(&data.report.poles)
                .map(|c| c.re.abs().max(c.im.abs()))
                .fold(1.0, f64::max)
                * 1.25;
            Plot::new("motor_pz")
                .height(h / 2.0 - 4.0)
                .legend(Legend::default().position(egui_plot::Corner::LeftBottom))
                .include_x(-extent)
                .include_x(extent)
                .include_y(-extent)
                .include_y(extent)
                .x_axis_label("Re [rad/s]")
                .y_axis_label("Im [rad/s]")
                .show(ui, |plot_ui| {
                    plot_ui.points(
                        Points::new("poles", complex_points(&data.report.poles))
                            .shape(MarkerShape::Cross)
                            .radius(6.0),
                    );
                    let lhp: Vec<_> = data
                        .report
                        .zeros
                        .iter()
                        .filter(|z| z.re <= 0.0)
                        .copied()
                        .collect();
                    plot_ui.points(
                        Points::new("zeros", complex_points(&lhp))
                            .shape(MarkerShape::Circle)
                            .filled(false)
                            .radius(6.0),
                    );
                    plot_ui.points(
                        Points::new(
                            "right-half-plane zeros",
                            complex_points(&data.report.right_half_plane_zeros),
                        )
                        .shape(MarkerShape::Circle)
                        .filled(false)
                        .radius(7.0)
                        .color(egui::Color32::from_rgb(230, 70, 50)),
                    );
                    if let Some(z) = data.report.right_half_plane_zeros.first() {
                        plot_ui.text(Text::new(
                            "",
                            egui_plot::PlotPoint::new(z.re, z.im.abs() * 1.12),
                            "RHP zeros (non-minimum phase)",
                        ));
                    }
                    plot_ui.vline(VLine::new("", 0.0).color(egui::Color32::GRAY));
                });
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
