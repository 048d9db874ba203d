//! The docking view: the settings with presets, ideal against emulated for every facility, the latched loop's stability, the contact force, vehicle velocity and platform motion over time, and the map as a heat map.

use egui::{Color32, Pos2, Rect, Sense, Stroke, pos2, vec2};
use stewart_model::docking::{
    Configuration, ContactMetrics, DockingMap, DockingSettings, Facility, MapAxis, MapVariable,
};
use stewart_model::names::Named as _;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::figure::{Axis, ColourScale, Figure, HeatMap, Mark, Marker};
use crate::results::docking::DockingData;
use crate::state::MapQuantity;

/// A preset: a name, where its numbers come from, and what it sets (from the defaults).
pub struct Preset {
    /// The menu name.
    pub name: &'static str,
    /// Its sources, and which values are assumed.
    pub source: &'static str,
    /// The settings it gives.
    pub settings: fn() -> DockingSettings,
}

/// The presets, each from the defaults.
pub const PRESETS: [Preset; 6] = [
    Preset {
        name: "IDSS slow approach (the defaults)",
        source: "Closing 0.05 m/s: the low end of the IDSS initial contact conditions (IDD Rev. E). \
                 Servo bandwidth 7 Hz: NASA MSFC's docking test bed (NTRS 19930013120). Vehicle \
                 mass, contact stiffness and damping, gap, control rate and delay: assumed.",
        settings: DockingSettings::default,
    },
    Preset {
        name: "IDSS fast approach",
        source: "Closing 0.10 m/s: the high end of the IDSS initial contact conditions (IDD Rev. E); \
                 the rest as the defaults (assumed values included).",
        settings: || DockingSettings {
            closing_velocity_m_s: 0.10,
            ..DockingSettings::default()
        },
    },
    Preset {
        name: "Soft capture latch",
        source: "Capture stroke 3 mm (assumed): once the halves have pressed 3 mm together the \
                 contact holds both ways, so the latched loop's stability decides the outcome.",
        settings: || DockingSettings {
            capture_stroke_m: 0.003,
            ..DockingSettings::default()
        },
    },
    Preset {
        name: "Raw force sensor (no compensation)",
        source: "The sensor's reading as it is: besides the contact it carries the m2, m3 inertia \
                 and the coil-spring force k4 x3, and behind the delay that loop is unstable even \
                 without contact (the vehicle on the sensed coil spring, slowly; the 208 Hz \
                 sensor mode below about 4 ms). Otherwise the defaults.",
        settings: || DockingSettings {
            sensor_compensation: false,
            ..DockingSettings::default()
        },
    },
    Preset {
        name: "Latched with a 20 ms loop delay",
        source: "Delay 20 ms and a 3 mm capture stroke (both assumed): past the latched loop's \
                 critical delay for this contact (about c/k = 20 ms, less half a control period).",
        settings: || DockingSettings {
            delay_s: 0.02,
            capture_stroke_m: 0.003,
            ..DockingSettings::default()
        },
    },
    Preset {
        name: "Textbook delayed spring",
        source: "The delay facility on an undamped contact, w = 10 rad/s (1000 kg on 1e5 N/m), \
                 T = 1 ms, sampled at 100 kHz: first-order theory gives restitution^2 = 1 + pi w T \
                 (docking.md; Zebenay et al., arXiv 1309.3512).",
        settings: || DockingSettings {
            facility: Facility::Delay,
            contact_damping_n_s_per_m: 0.0,
            delay_s: 0.001,
            control_rate_hz: 1e5,
            t_end_s: 1.0,
            ..DockingSettings::default()
        },
    },
];

const ASSUMED: &str = "assumed: no public source gives it";

/// The docking view's own state (the preset last chosen).
#[derive(Debug, Default)]
pub struct DockingView {
    /// The index of the preset last chosen.
    pub preset: usize,
}

/// "1.2345" or the reason there is no restitution.
pub fn restitution_text(m: &ContactMetrics) -> String {
    match m.restitution {
        Some(e) => format!("{e:.4}"),
        None if m.latched => "latched".to_owned(),
        None if m.first_contact_s.is_none() => "no contact".to_owned(),
        None => "not released".to_owned(),
    }
}

impl DockingView {
    /// Draws the docking view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| self.contents(ctx, ui));
    }

    fn contents(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        // Plots and the map take the view's width, whatever a wide row above would ask for.
        let width = ui.available_width();
        ui.set_max_width(width);
        ui.heading("Docking test: what the facility does to the contact");
        ui.label(
            "A vehicle closes on a unilateral spring-damper contact. The ideal docking is the vehicle \
             against a rigid target; the facility emulates it with hardware in the loop: the \
             platform carries the active half, the sensor k2 (x1 - x2) measures the force, and a \
             computer integrates the vehicle from the sampled, delayed force and commands the \
             platform to follow it. Values marked (assumed) have no public source.",
        );
        let current = ctx.scenario().docking;
        let mut next = current;
        self.settings_ui(ui, &mut next);
        if next != current {
            ctx.send(AppCommand::SetDocking(next));
        }
        ui.separator();
        match &ctx.results.docking {
            Some(Ok(d)) => {
                results_table(ui, d);
                stability_line(ui, d);
                if !ctx.hide_timing {
                    ui.weak(format!("computed in {:.1} ms", d.compute_ms));
                }
                if let Some(t) = plots_ui(ui, d, ctx.playback.t_s) {
                    let mut pb = *ctx.playback;
                    pb.t_s = t;
                    pb.playing = false;
                    ctx.send(AppCommand::SetPlayback(pb));
                }
            }
            Some(Err(e)) => {
                ui.colored_label(super::ERROR_COLOR, format!("The docking did not run: {e}"));
            }
            None => {
                ui.label("computing ...");
            }
        }
        ui.separator();
        map_ui(ctx, ui);
    }

    fn settings_ui(&mut self, ui: &mut egui::Ui, s: &mut DockingSettings) {
        ui.horizontal_wrapped(|ui| {
            ui.label("facility");
            for f in Facility::ALL {
                ui.radio_value(&mut s.facility, f, f.as_str());
            }
            ui.separator();
            let label = ui.label("preset");
            let mut chosen = None;
            egui::ComboBox::from_id_salt("docking_preset")
                .selected_text(PRESETS.get(self.preset).map_or("", |p| p.name))
                .show_ui(ui, |ui| {
                    for (i, p) in PRESETS.iter().enumerate() {
                        if ui
                            .selectable_label(self.preset == i, p.name)
                            .on_hover_text(p.source)
                            .clicked()
                        {
                            chosen = Some(i);
                        }
                    }
                })
                .response
                .labelled_by(label.id);
            if let Some(i) = chosen {
                self.preset = i;
                *s = (PRESETS[i].settings)();
            }
        });
        if let Some(p) = PRESETS.get(self.preset) {
            ui.weak(format!("{}: {}", p.name, p.source));
        }
        ui.spacing_mut().slider_width = 90.0;
        // Two sliders a row, one on a narrow screen (a phone).
        let one_column = ui.available_width() < 640.0;
        egui::Grid::new("docking_settings")
            .num_columns(4)
            .spacing([10.0, 4.0])
            .show(ui, |ui| {
                slider(
                    ui,
                    "closing velocity [m/s]",
                    &mut s.closing_velocity_m_s,
                    0.005..=0.3,
                    false,
                    "IDSS: 0.05-0.10 m/s",
                );
                if one_column {
                    ui.end_row();
                }
                slider(
                    ui,
                    "vehicle mass [kg] *",
                    &mut s.vehicle_mass_kg,
                    10.0..=1e5,
                    true,
                    ASSUMED,
                );
                ui.end_row();
                slider(
                    ui,
                    "contact stiffness [N/m] *",
                    &mut s.contact_stiffness_n_per_m,
                    1e3..=1e7,
                    true,
                    ASSUMED,
                );
                if one_column {
                    ui.end_row();
                }
                slider(
                    ui,
                    "contact damping [N s/m] *",
                    &mut s.contact_damping_n_s_per_m,
                    0.0..=2e4,
                    false,
                    ASSUMED,
                );
                ui.end_row();
                slider(ui, "gap [m] *", &mut s.gap_m, 0.0..=0.02, false, ASSUMED);
                if one_column {
                    ui.end_row();
                }
                slider(
                    ui,
                    "capture stroke [m] *",
                    &mut s.capture_stroke_m,
                    0.0..=0.01,
                    false,
                    "0 = no latch; otherwise assumed",
                );
                ui.end_row();
                slider(
                    ui,
                    "loop delay [s] *",
                    &mut s.delay_s,
                    0.0..=0.05,
                    false,
                    ASSUMED,
                );
                if one_column {
                    ui.end_row();
                }
                slider(
                    ui,
                    "control rate [Hz] *",
                    &mut s.control_rate_hz,
                    100.0..=1e5,
                    true,
                    ASSUMED,
                );
                ui.end_row();
                slider(
                    ui,
                    "servo bandwidth [Hz]",
                    &mut s.servo_bandwidth_hz,
                    0.5..=100.0,
                    true,
                    "7 Hz: NASA MSFC's test bed (NTRS 19930013120)",
                );
                if one_column {
                    ui.end_row();
                }
                slider(
                    ui,
                    "servo damping *",
                    &mut s.servo_damping,
                    0.05..=2.0,
                    false,
                    ASSUMED,
                );
                ui.end_row();
                slider(
                    ui,
                    "simulated time [s]",
                    &mut s.t_end_s,
                    0.2..=10.0,
                    true,
                    "",
                );
                if one_column {
                    ui.end_row();
                }
                ui.label("contact on");
                ui.horizontal(|ui| {
                    for (m, name) in [(1u8, "m1"), (2, "m2"), (3, "m3")] {
                        ui.radio_value(&mut s.contact_mass, m, name);
                    }
                });
                ui.end_row();
            });
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut s.sensor_compensation, "sensor compensation")
                .on_hover_text(
                    "subtract the model's m2, m3 inertia and k4 x3 from the sensor reading",
                );
            ui.weak("* assumed: no public source gives it (hover a control for its source).");
        });
    }
}

#[allow(clippy::too_many_arguments)]
fn slider(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    log: bool,
    note: &str,
) {
    let l = ui.label(label);
    let r = ui
        .add(
            egui::Slider::new(value, range)
                .logarithmic(log)
                .clamping(egui::SliderClamping::Never)
                .max_decimals(6),
        )
        .labelled_by(l.id);
    if !note.is_empty() {
        r.on_hover_text(note);
    }
}

fn results_table(ui: &mut egui::Ui, d: &DockingData) {
    ui.strong("Ideal against emulated, every facility (the same settings)");
    let ideal = &d.run.ideal;
    egui::ScrollArea::horizontal()
        .id_salt("docking_table_scroll")
        .show(ui, |ui| {
            egui::Grid::new("docking_table")
                .striped(true)
                .num_columns(7)
                .spacing([14.0, 3.0])
                .show(ui, |ui| {
                    for h in [
                        "facility",
                        "restitution",
                        "peak [N]",
                        "duration [s]",
                        "energy out/in",
                        "touches",
                        "first touch [s]",
                    ] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for (f, m) in &d.facilities {
                        let name = if *f == d.settings.facility {
                            format!("{f} *")
                        } else {
                            f.to_string()
                        };
                        ui.label(name);
                        let text = restitution_text(m);
                        match (m.restitution, ideal.restitution) {
                            (Some(e), Some(i)) if *f != Facility::Ideal && e > i + 1e-6 => ui
                                .colored_label(
                                    super::ERROR_COLOR,
                                    format!("{text} (+{:.4})", e - i),
                                ),
                            (Some(e), Some(i)) if *f != Facility::Ideal => {
                                ui.label(format!("{text} ({:+.4})", e - i))
                            }
                            _ => ui.label(text),
                        };
                        ui.label(format!("{:.1}", m.peak_contact_force_n));
                        ui.label(format!("{:.4}", m.contact_duration_s));
                        ui.label(format!("{:.4}", m.energy_ratio));
                        ui.label(format!(
                            "{}{}",
                            m.touches,
                            if m.diverged { " (diverged)" } else { "" }
                        ));
                        ui.label(
                            m.first_contact_s
                                .map_or("-".to_owned(), |t| format!("{t:.4}")),
                        );
                        ui.end_row();
                    }
                });
        });
    ui.weak(
        "* the facility shown. Restitution: the vehicle's separation over its closing velocity \
         (above the ideal's: the facility created energy); in brackets, emulated minus ideal. \
         Energy out/in: the vehicle's energy after the impact over before.",
    );
}

fn stability_line(ui: &mut egui::Ui, d: &DockingData) {
    let s = &d.run.stability;
    if let Some(g) = d.run.growth_rate_per_s {
        let t = d.settings.t_end_s;
        let factor = (g * t).exp();
        let text = if factor >= 2.0 {
            format!(
                "This emulation grows without bound ({g:.3} per second: a factor {factor:.3e} over its {t} s): its figures are not a docking result."
            )
        } else {
            format!(
                "This emulation grows slowly without bound ({g:.4} per second: a factor {factor:.3} over its {t} s run, more in a longer one)."
            )
        };
        ui.colored_label(super::ERROR_COLOR, text);
    }
    if s.stable {
        ui.label(&s.verdict);
    } else {
        ui.colored_label(super::ERROR_COLOR, &s.verdict);
    }
    if d.settings.facility == Facility::Ideal {
        return;
    }
    let ms = |v: f64| format!("{:.3}", v * 1e3);
    for c in &s.configurations {
        if c.configuration == Configuration::Latched && !c.allowed {
            continue;
        }
        let mode = c.limiting.as_ref().map_or_else(String::new, |m| {
            m.doubling_time_s.map_or_else(
                || format!("; limited by {}", m.description),
                |dt| {
                    format!(
                        "; grows through {}, doubling every {dt:.3} s",
                        m.description
                    )
                },
            )
        });
        let intervals: Vec<String> = c
            .stable_delay_intervals_s
            .iter()
            .map(|i| format!("{} to {} ms", ms(i[0]), ms(i[1])))
            .collect();
        let text = format!(
            "{}: spectral radius {:.9} per period, {}{mode}; stable delays {}.",
            c.configuration.heading(),
            c.spectral_radius,
            if c.stable { "stable" } else { "UNSTABLE" },
            if intervals.is_empty() {
                "none".to_owned()
            } else {
                intervals.join(", ")
            }
        );
        if c.stable {
            ui.label(text);
        } else {
            ui.colored_label(super::ERROR_COLOR, text);
        }
    }
}

fn series_points(t: &[f64], v: &[f64], scale: f64) -> Vec<[f64; 2]> {
    t.iter().zip(v).map(|(&t, &v)| [t, v * scale]).collect()
}

/// The three figures over time: contact force, vehicle velocity, platform motion.
pub fn figures(d: &DockingData, cursor_t: f64) -> Option<[Figure; 3]> {
    let s = d.run.series.as_ref()?;
    let f = d.settings.facility;
    let t = Axis::new("t", "s");
    let cursor = Mark::VLine {
        x: cursor_t,
        color: super::MARKER_COLOR,
        width: 1.0,
    };
    let mut force = Figure::new(
        "docking_force",
        "Contact force",
        t.clone(),
        Axis::new("contact force", "N"),
    );
    force.line(
        format!("{f}"),
        series_points(&s.t_s, &s.contact_force_n, 1.0),
    );
    force
        .line(
            "ideal",
            series_points(&s.t_s, &s.ideal_contact_force_n, 1.0),
        )
        .dashed = true;
    force.line(
        "force on the vehicle",
        series_points(&s.t_s, &s.vehicle_force_n, -1.0),
    );
    let mut velocity = Figure::new(
        "docking_velocity",
        "Vehicle velocity",
        t.clone(),
        Axis::new("vehicle velocity", "m/s"),
    );
    velocity.line(
        format!("{f}"),
        series_points(&s.t_s, &s.vehicle_velocity_m_s, 1.0),
    );
    if let Some(i) = &d.run.ideal_series {
        velocity
            .line("ideal", series_points(&i.t_s, &i.vehicle_velocity_m_s, 1.0))
            .dashed = true;
    }
    let mut motion = Figure::new(
        "docking_motion",
        "Platform motion",
        t,
        Axis::new("position", "mm"),
    );
    motion
        .line("vehicle", series_points(&s.t_s, &s.vehicle_position_m, 1e3))
        .dashed = true;
    for (k, x) in s.x_m.iter().enumerate() {
        motion.line(format!("x{}", k + 1), series_points(&s.t_s, x, 1e3));
    }
    for fig in [&mut force, &mut velocity, &mut motion] {
        fig.mark(cursor.clone());
    }
    Some([force, velocity, motion])
}

/// The three plots; returns a time the user clicked.
fn plots_ui(ui: &mut egui::Ui, d: &DockingData, cursor_t: f64) -> Option<f64> {
    let figs = figures(d, cursor_t)?;
    let link = egui::Id::unique("docking_plots");
    let mut clicked = None;
    for fig in &figs {
        let r = crate::figure_ui::show(
            ui,
            fig,
            176.0,
            |p| {
                p.link_axis(link, [true, false])
                    .link_cursor(link, [true, false])
            },
            |p| p.pointer_coordinate(),
        );
        if r.response.clicked() || r.response.dragged() {
            clicked = r.inner.map(|p| p.x);
        }
    }
    ui.weak(
        "The force on the vehicle (sign turned to compare) is what the vehicle simulation applies: \
         the sensor's reading, sampled and late. Click a plot to move the stack's time cursor.",
    );
    clicked
}

fn axis_ui(ui: &mut egui::Ui, name: &str, a: &mut MapAxis) {
    let l = ui.label(format!("{name} axis"));
    egui::ComboBox::from_id_salt(format!("map_axis_{name}"))
        .selected_text(a.variable.as_str())
        .show_ui(ui, |ui| {
            for v in MapVariable::ALL {
                ui.selectable_value(&mut a.variable, v, v.as_str());
            }
        })
        .response
        .labelled_by(l.id);
    let speed = |v: f64| (v.abs() * 0.01).max(1e-6);
    let (slo, shi) = (speed(a.lo), speed(a.hi));
    let l = ui.label("from");
    ui.add(egui::DragValue::new(&mut a.lo).speed(slo).max_decimals(6))
        .labelled_by(l.id);
    let l = ui.label("to");
    ui.add(egui::DragValue::new(&mut a.hi).speed(shi).max_decimals(6))
        .labelled_by(l.id);
    let l = ui.label("points");
    ui.add(egui::DragValue::new(&mut a.points).range(1..=201))
        .labelled_by(l.id);
    ui.checkbox(&mut a.log, "log");
    ui.end_row();
}

fn map_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.strong("Map: one facility against the ideal docking over two settings");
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
        let running = ctx.results.docking_map.as_ref().is_some_and(|m| !m.done);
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
        if let Some(m) = &ctx.results.docking_map {
            let (done, total) = m.progress();
            #[allow(clippy::cast_precision_loss)]
            let share = done as f32 / total.max(1) as f32;
            let timing = if ctx.hide_timing {
                String::new()
            } else {
                format!(", {:.0} ms", m.compute_ms)
            };
            ui.add(
                egui::ProgressBar::new(share)
                    .desired_width(160.0)
                    .text(format!("{done} / {total} cells{timing}")),
            );
        }
    });
    if next != current {
        ctx.send(AppCommand::SetDockingMap(next));
    }
    let Some(state) = &ctx.results.docking_map else {
        ui.weak("Press \"Compute map\" to fill it (it runs a few cells per frame).");
        return;
    };
    if let Some(e) = &state.error {
        ui.colored_label(super::ERROR_COLOR, format!("The map stopped: {e}"));
    }
    let map = state.map();
    let here = ctx.scenario().docking;
    if state.settings.facility != here.facility {
        ui.colored_label(
            super::NOTICE_COLOR,
            format!(
                "This map is of the {} facility; the settings now use {}.",
                state.settings.facility, here.facility
            ),
        );
    }
    let axes = (axis_of(&map.x), axis_of(&map.y));
    let intervals = ctx
        .results
        .docking
        .as_ref()
        .and_then(|d| d.as_ref().ok())
        .map(|d| d.run.stability.stable_delay_intervals_s.clone())
        .unwrap_or_default();
    if let Some(cell) = heat_map(ui, map, &axes, next.quantity, &here, &intervals) {
        let mut s = here;
        let (Ok(xv), Ok(yv)) = (
            MapVariable::parse(&map.x_name),
            MapVariable::parse(&map.y_name),
        ) else {
            return;
        };
        let ok = xv.apply(&mut s, map.x[cell.0]).is_ok() && yv.apply(&mut s, map.y[cell.1]).is_ok();
        if ok {
            s.facility = state.settings.facility;
            ctx.send(AppCommand::SetDocking(s));
        }
    }
}

/// An axis of a computed map: its values and whether they are log spaced (told from the values).
struct AxisView {
    values: Vec<f64>,
    log: bool,
}

fn axis_of(values: &[f64]) -> AxisView {
    let values = values.to_vec();
    let log = values.len() >= 3 && values.iter().all(|v| *v > 0.0) && {
        let r0 = values[1] / values[0];
        let r1 = values[2] / values[1];
        let d0 = values[1] - values[0];
        let d1 = values[2] - values[1];
        (r0 - r1).abs() < 1e-9 * r0 && (d0 - d1).abs() > 1e-9 * d0.abs()
    };
    AxisView { values, log }
}

impl AxisView {
    /// Where a value falls, 0 at the first cell's centre, n - 1 at the last's.
    fn index_of(&self, v: f64) -> Option<f64> {
        let n = self.values.len();
        if n < 2 {
            return (n == 1).then_some(0.0);
        }
        let (a, b) = (self.values[0], self.values[n - 1]);
        let f = if self.log {
            (v.ln() - a.ln()) / (b.ln() - a.ln())
        } else {
            (v - a) / (b - a)
        };
        #[allow(clippy::cast_precision_loss)]
        let i = f * (n - 1) as f64;
        i.is_finite().then_some(i)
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
/// 90th percentile of the distance from the centre, so a few diverged cells do not wash out
/// the rest (cells beyond are drawn at the end colour).
fn colour_scale(map: &DockingMap, q: MapQuantity) -> (f64, f64) {
    let centre = if q == MapQuantity::RestitutionError {
        0.0
    } else {
        1.0
    };
    let mut d: Vec<f64> = (0..map.y.len())
        .flat_map(|r| (0..map.x.len()).map(move |c| (r, c)))
        .filter_map(|(r, c)| quantity_of(map, q, r, c))
        .filter(|v| v.is_finite())
        .map(|v| (v - centre).abs())
        .collect();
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

/// A map variable's axis: its name and unit, log10 when the values are log spaced.
fn map_axis(name: &str, view: &AxisView) -> Axis {
    let (quantity, unit) = match MapVariable::parse(name) {
        Ok(MapVariable::Delay) => ("delay", "s"),
        Ok(MapVariable::ContactStiffness) => ("contact stiffness", "N/m"),
        Ok(MapVariable::VehicleMass) => ("vehicle mass", "kg"),
        Ok(MapVariable::ClosingVelocity) => ("closing velocity", "m/s"),
        Ok(MapVariable::ServoBandwidth) => ("servo bandwidth", "Hz"),
        Err(_) => (name, ""),
    };
    let axis = Axis::new(quantity, unit);
    if view.log { axis.log10() } else { axis }
}

/// The heat map as a figure: its cells with their values and colours, the unstable cells and
/// the current case as markers.
fn map_figure(
    map: &DockingMap,
    axes: &(AxisView, AxisView),
    q: MapQuantity,
    here: &DockingSettings,
) -> Figure {
    let (xa, ya) = (
        map_axis(&map.x_name, &axes.0),
        map_axis(&map.y_name, &axes.1),
    );
    let coord = |a: &Axis, v: f64| {
        if a.scale == crate::figure::Scale::Log10 {
            v.log10()
        } else {
            v
        }
    };
    let (lo, hi) = colour_scale(map, q);
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let mut values = Vec::new();
    let mut colors = Vec::new();
    let mut unstable = Vec::new();
    for r in 0..map.y.len() {
        for c in 0..map.x.len() {
            let v = quantity_of(map, q, r, c).filter(|v| v.is_finite());
            values.push(v);
            colors.push(v.map_or(Color32::from_gray(70), |v| diverging((v - mid) / half)));
            if !map.stable[r][c] {
                unstable.push([coord(&xa, map.x[c]), coord(&ya, map.y[r])]);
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
        x: map.x.iter().map(|v| coord(&xa, *v)).collect(),
        y: map.y.iter().map(|v| coord(&ya, *v)).collect(),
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
    // The latched loop's stability boundary: every edge between a stable and an unstable cell,
    // one segment each (separated by a gap in the series).
    let xs: Vec<f64> = map.x.iter().map(|v| coord(&xa, *v)).collect();
    let ys: Vec<f64> = map.y.iter().map(|v| coord(&ya, *v)).collect();
    let half = |c: &[f64], i: usize| {
        let n = c.len();
        let d = if n > 1 {
            (c[n - 1] - c[0]) / (n - 1) as f64
        } else {
            1.0
        };
        (c[i] - d / 2.0, c[i] + d / 2.0)
    };
    let mut boundary = Vec::new();
    for r in 0..map.y.len() {
        for c in 0..map.x.len() {
            let (x0, x1) = half(&xs, c);
            let (y0, y1) = half(&ys, r);
            if c + 1 < map.x.len() && map.stable[r][c] != map.stable[r][c + 1] {
                boundary.extend([[x1, y0], [x1, y1], [f64::NAN, f64::NAN]]);
            }
            if r + 1 < map.y.len() && map.stable[r][c] != map.stable[r + 1][c] {
                boundary.extend([[x0, y1], [x1, y1], [f64::NAN, f64::NAN]]);
            }
        }
    }
    let b = fig.line(BOUNDARY, boundary);
    b.color = Color32::BLACK;
    b.width = 2.5;
    fig.points(UNSTABLE, unstable, Marker::Dot, 2.0).color = Color32::from_gray(20);
    if let (Some(xv), Some(yv)) = (map_value(&map.x_name, here), map_value(&map.y_name, here)) {
        fig.points(
            "current case",
            vec![[coord(&xa, xv), coord(&ya, yv)]],
            Marker::Ring,
            6.0,
        )
        .color = super::MARKER_COLOR;
    }
    fig
}

/// The heat map's legend names of its markers.
const UNSTABLE: &str = "unstable loop (free or in contact)";
const BOUNDARY: &str = "stability boundary";
const CURRENT: &str = "current case";

/// The current settings' value of a map variable.
fn map_value(name: &str, here: &DockingSettings) -> Option<f64> {
    match MapVariable::parse(name) {
        Ok(MapVariable::Delay) => Some(here.delay_s),
        Ok(MapVariable::ContactStiffness) => Some(here.contact_stiffness_n_per_m),
        Ok(MapVariable::VehicleMass) => Some(here.vehicle_mass_kg),
        Ok(MapVariable::ClosingVelocity) => Some(here.closing_velocity_m_s),
        Ok(MapVariable::ServoBandwidth) => Some(here.servo_bandwidth_hz),
        Err(_) => None,
    }
}

/// The heat map; returns the (column, row) clicked.
fn heat_map(
    ui: &mut egui::Ui,
    map: &DockingMap,
    axes: &(AxisView, AxisView),
    q: MapQuantity,
    here: &DockingSettings,
    intervals: &[[f64; 2]],
) -> Option<(usize, usize)> {
    let (cols, rows) = (map.x.len(), map.y.len());
    if cols == 0 || rows == 0 {
        return None;
    }
    // The figure is what is painted: its cells' colours and its colour bar.
    let fig = map_figure(map, axes, q, here);
    let hidden = crate::figure_ui::header(ui, &fig);
    let (Some(cells), Some(scale)) = (
        fig.heat_map.as_ref(),
        fig.heat_map.as_ref().and_then(|h| h.scale.as_ref()),
    ) else {
        return None;
    };
    let show_unstable = !hidden.iter().any(|n| n == UNSTABLE);
    let show_current = !hidden.iter().any(|n| n == CURRENT);
    let show_boundary = !hidden.iter().any(|n| n == BOUNDARY);
    let width = ui.available_width().clamp(300.0, 640.0);
    let (response, painter) = ui.allocate_painter(vec2(width, 340.0), Sense::click());
    let outer = response.rect;
    let plot = Rect::from_min_max(outer.min + vec2(70.0, 20.0), outer.max - vec2(90.0, 46.0));
    #[allow(clippy::cast_precision_loss)]
    let (cw, ch) = (plot.width() / cols as f32, plot.height() / rows as f32);
    let cell_rect = |c: usize, r: usize| {
        #[allow(clippy::cast_precision_loss)]
        let x0 = plot.left() + cw * c as f32;
        // Row 0 (the first y value) at the bottom.
        #[allow(clippy::cast_precision_loss)]
        let y1 = plot.bottom() - ch * r as f32;
        Rect::from_min_max(pos2(x0, y1 - ch), pos2(x0 + cw, y1))
    };
    let (lo, hi) = (scale.lo, scale.hi);
    let mid = 0.5 * (lo + hi);
    for r in 0..rows {
        for c in 0..cols {
            let colour = cells
                .colors
                .get(r * cols + c)
                .copied()
                .unwrap_or(Color32::from_gray(70));
            painter.rect_filled(cell_rect(c, r), 0.0, colour);
            if show_unstable && !map.stable[r][c] {
                painter.circle_filled(
                    cell_rect(c, r).center(),
                    (cw.min(ch) * 0.15).max(1.0),
                    Color32::from_gray(20),
                );
            }
        }
    }
    // The stability boundary: every edge between a stable and an unstable cell.
    let edge = Stroke::new(2.5, Color32::BLACK);
    for r in (0..rows).filter(|_| show_boundary) {
        for c in 0..cols {
            let rect = cell_rect(c, r);
            if c + 1 < cols && map.stable[r][c] != map.stable[r][c + 1] {
                painter.line_segment([rect.right_top(), rect.right_bottom()], edge);
            }
            if r + 1 < rows && map.stable[r][c] != map.stable[r + 1][c] {
                painter.line_segment([rect.left_top(), rect.right_top()], edge);
            }
        }
    }
    let ink = Color32::from_gray(210);
    let font = egui::FontId::proportional(11.0);
    // Axis values at the ends and the middle, and the names.
    let label_at = |i: usize, n: usize| [0, n / 2, n - 1].contains(&i);
    for c in 0..cols {
        if label_at(c, cols) {
            painter.text(
                pos2(cell_rect(c, 0).center().x, plot.bottom() + 4.0),
                egui::Align2::CENTER_TOP,
                short(map.x[c]),
                font.clone(),
                ink,
            );
        }
    }
    for r in 0..rows {
        if label_at(r, rows) {
            painter.text(
                pos2(plot.left() - 4.0, cell_rect(0, r).center().y),
                egui::Align2::RIGHT_CENTER,
                short(map.y[r]),
                font.clone(),
                ink,
            );
        }
    }
    painter.text(
        pos2(plot.center().x, plot.bottom() + 22.0),
        egui::Align2::CENTER_TOP,
        format!("{}{}", map.x_name, if axes.0.log { " (log)" } else { "" }),
        font.clone(),
        ink,
    );
    painter.text(
        pos2(outer.left() + 2.0, plot.top() - 2.0),
        egui::Align2::LEFT_BOTTOM,
        format!("{}{}", map.y_name, if axes.1.log { " (log)" } else { "" }),
        font.clone(),
        ink,
    );
    // The colour bar.
    let bar = Rect::from_min_max(
        pos2(plot.right() + 14.0, plot.top()),
        pos2(plot.right() + 28.0, plot.bottom()),
    );
    #[allow(clippy::cast_precision_loss)]
    let step = bar.height() / scale.ramp.len().max(1) as f32;
    for (i, colour) in scale.ramp.iter().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        let y0 = bar.bottom() - step * i as f32;
        let r = Rect::from_min_max(pos2(bar.left(), y0 - step), pos2(bar.right(), y0));
        painter.rect_filled(r, 0.0, *colour);
    }
    for (v, y) in [(hi, bar.top()), (mid, bar.center().y), (lo, bar.bottom())] {
        painter.text(
            pos2(bar.right() + 3.0, y),
            egui::Align2::LEFT_CENTER,
            format!("{v:.3}"),
            font.clone(),
            ink,
        );
    }
    // The current case.
    if let (Some(xv), Some(yv)) = (map_value(&map.x_name, here), map_value(&map.y_name, here))
        && let (Some(xi), Some(yi)) = (axes.0.index_of(xv), axes.1.index_of(yv))
    {
        #[allow(clippy::cast_possible_truncation)]
        let p = Pos2::new(
            plot.left() + cw * (xi as f32 + 0.5),
            plot.bottom() - ch * (yi as f32 + 0.5),
        );
        if show_current && plot.expand(2.0).contains(p) {
            painter.circle_stroke(p, 6.0, Stroke::new(2.0, super::MARKER_COLOR));
            painter.circle_stroke(p, 8.0, Stroke::new(1.0, Color32::BLACK));
        }
    }
    // The current settings' stable delays along the delay axis: a green bar under the plot
    // (x is the delay) or beside it (y is the delay).
    let green = Color32::from_rgb(40, 170, 80);
    for (axis, is_x) in [(&axes.0, true), (&axes.1, false)] {
        let name = if is_x { &map.x_name } else { &map.y_name };
        if MapVariable::parse(name) != Ok(MapVariable::Delay) {
            continue;
        }
        for i in intervals {
            let (Some(a), Some(b)) = (axis.index_of(i[0]), axis.index_of(i[1])) else {
                continue;
            };
            #[allow(clippy::cast_possible_truncation)]
            let (a, b) = (a as f32 + 0.5, b as f32 + 0.5);
            let bar = if is_x {
                Rect::from_min_max(
                    pos2((plot.left() + cw * a).max(plot.left()), plot.bottom() + 1.0),
                    pos2(
                        (plot.left() + cw * b).min(plot.right()),
                        plot.bottom() + 4.0,
                    ),
                )
            } else {
                Rect::from_min_max(
                    pos2(plot.left() - 4.0, (plot.bottom() - ch * b).max(plot.top())),
                    pos2(
                        plot.left() - 1.0,
                        (plot.bottom() - ch * a).min(plot.bottom()),
                    ),
                )
            };
            if bar.width() > 0.0 && bar.height() > 0.0 {
                painter.rect_filled(bar, 0.0, green);
            }
        }
    }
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
    if let Some((c, r)) = hovered {
        let text = format!(
            "{} = {}\n{} = {}\nrestitution {}\nerror {}\npeak force ratio {}\nloop {}\nclick to load this case",
            map.x_name,
            short(map.x[c]),
            map.y_name,
            short(map.y[r]),
            map.restitution[r][c].map_or("-".to_owned(), |v| format!("{v:.4}")),
            map.restitution_error[r][c].map_or("-".to_owned(), |v| format!("{v:+.4}")),
            map.peak_force_ratio[r][c].map_or("-".to_owned(), |v| format!("{v:.4}")),
            if map.stable[r][c] {
                "stable"
            } else {
                "unstable"
            },
        );
        response.clone().on_hover_text_at_pointer(text);
    }
    ui.weak(
        "Black line: the stability boundary; dotted cells: the loop is unstable there (free or in \
         contact). Green bar on the delay axis: the delays at which the current settings' loop is \
         stable. Grey: no restitution (latched, no contact, or not released). Ring: the current case.",
    );
    if response.clicked() {
        return response.interact_pointer_pos().and_then(cell_at);
    }
    None
}

/// A compact number for axis labels.
fn short(v: f64) -> String {
    if v == 0.0 {
        "0".to_owned()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}
