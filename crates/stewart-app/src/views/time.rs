//! The time response view: x1..x3 with Fa, optional velocities, accelerations, element forces and
//! energies (with the balance check), the input editor, t_end, dt and initial conditions.

use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use stewart_model::Parameters;
use stewart_model::input::{ChirpSweep, InputSignal};
use stewart_model::scenario::Scenario;
use stewart_model::simulation::TimeSeries;
use stewart_model::system::DerivedOutputs;

use crate::app::StewartApp;
use crate::state::PlotToggles;
use crate::units::{Quantity, Units};

/// Points kept per plotted line (min/max per bucket, so peaks survive).
const MAX_POINTS: usize = 2000;

/// One plotted channel: name, quantity, decimated (t, value) in SI.
#[derive(Debug, Clone)]
pub struct Channel {
    /// Legend name.
    pub name: &'static str,
    /// For units.
    pub quantity: Quantity,
    /// (t [s], value [SI]).
    pub points: Vec<[f64; 2]>,
}

/// Every channel the time view can show, computed once per recompute.
#[derive(Debug, Clone, Default)]
pub struct PlotData {
    /// x1, x2, x3.
    pub displacement: Vec<Channel>,
    /// Fa.
    pub force_input: Vec<Channel>,
    /// v1, v2, v3.
    pub velocity: Vec<Channel>,
    /// a1, a2, a3.
    pub acceleration: Vec<Channel>,
    /// k1..k4, c1, base reaction.
    pub forces: Vec<Channel>,
    /// kinetic, potential, dissipated, input work, balance residual.
    pub energy: Vec<Channel>,
    /// Kinetic energy per mass and potential energy per spring.
    pub energy_elements: Vec<Channel>,
}

fn decimate(t: &[f64], y: &[f64]) -> Vec<[f64; 2]> {
    let n = t.len().min(y.len());
    if n <= MAX_POINTS {
        return (0..n).map(|k| [t[k], y[k]]).collect();
    }
    let buckets = MAX_POINTS / 2;
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1).min(n);
        let (mut kmin, mut kmax) = (lo, lo);
        for k in lo..hi {
            if y[k] < y[kmin] {
                kmin = k;
            }
            if y[k] > y[kmax] {
                kmax = k;
            }
        }
        let (a, b2) = if kmin <= kmax {
            (kmin, kmax)
        } else {
            (kmax, kmin)
        };
        out.push([t[a], y[a]]);
        if b2 != a {
            out.push([t[b2], y[b2]]);
        }
    }
    out
}

impl PlotData {
    /// The channels of one plot by its id (`x`, `fa`, `v`, `a`, `forces`, `energy`, `energy_elements`).
    pub fn group(&self, id: &str) -> &[Channel] {
        match id {
            "x" => &self.displacement,
            "fa" => &self.force_input,
            "v" => &self.velocity,
            "a" => &self.acceleration,
            "forces" => &self.forces,
            "energy" => &self.energy,
            "energy_elements" => &self.energy_elements,
            _ => &[],
        }
    }

    /// Derives and decimates the channels the toggles ask for from a simulated history.
    pub fn new(p: &Parameters, s: &TimeSeries, toggles: PlotToggles) -> Self {
        let t = &s.t_s;
        let ch = |name, quantity, y: &[f64]| Channel {
            name,
            quantity,
            points: decimate(t, y),
        };
        let mut out = Self {
            displacement: vec![
                ch("x1", Quantity::Displacement, &s.x_m[0]),
                ch("x2", Quantity::Displacement, &s.x_m[1]),
                ch("x3", Quantity::Displacement, &s.x_m[2]),
            ],
            force_input: vec![ch("Fa", Quantity::Force, &s.fa_n)],
            ..Self::default()
        };
        if toggles.velocities {
            out.velocity = vec![
                ch("v1", Quantity::Velocity, &s.v_m_per_s[0]),
                ch("v2", Quantity::Velocity, &s.v_m_per_s[1]),
                ch("v3", Quantity::Velocity, &s.v_m_per_s[2]),
            ];
        }
        if !(toggles.accelerations || toggles.forces || toggles.energies) {
            return out;
        }
        let n = s.len();
        let mut cols: Vec<Vec<f64>> = (0..21).map(|_| Vec::with_capacity(n)).collect();
        let e0 = if n > 0 {
            let d = DerivedOutputs::new(
                p,
                &[s.x_m[0][0], s.x_m[1][0], s.x_m[2][0]],
                &[s.v_m_per_s[0][0], s.v_m_per_s[1][0], s.v_m_per_s[2][0]],
                0.0,
            );
            d.kinetic_total_j() + d.potential_total_j()
        } else {
            0.0
        };
        for k in 0..n {
            let x = [s.x_m[0][k], s.x_m[1][k], s.x_m[2][k]];
            let v = [s.v_m_per_s[0][k], s.v_m_per_s[1][k], s.v_m_per_s[2][k]];
            let d = DerivedOutputs::new(p, &x, &v, s.fa_n[k]);
            let f = d.forces.as_array();
            let (ke, pe) = (d.kinetic_total_j(), d.potential_total_j());
            let (diss, work) = (
                s.dissipated_j.get(k).copied().unwrap_or(0.0),
                s.work_j.get(k).copied().unwrap_or(0.0),
            );
            let values = [
                d.acceleration_m_per_s2[0],
                d.acceleration_m_per_s2[1],
                d.acceleration_m_per_s2[2],
                f[0],
                f[1],
                f[2],
                f[3],
                f[4],
                d.base_reaction_n,
                ke,
                pe,
                diss,
                work,
                work - (ke + pe - e0) - diss,
                d.kinetic_j[0],
                d.kinetic_j[1],
                d.kinetic_j[2],
                d.potential_j[0],
                d.potential_j[1],
                d.potential_j[2],
                d.potential_j[3],
            ];
            for (c, v) in cols.iter_mut().zip(values) {
                c.push(v);
            }
        }
        if toggles.accelerations {
            out.acceleration = vec![
                ch("a1", Quantity::Acceleration, &cols[0]),
                ch("a2", Quantity::Acceleration, &cols[1]),
                ch("a3", Quantity::Acceleration, &cols[2]),
            ];
        }
        if toggles.forces {
            out.forces = vec![
                ch("k1 x1", Quantity::Force, &cols[3]),
                ch("k2 (x1-x2)", Quantity::Force, &cols[4]),
                ch("k3 (x2-x3)", Quantity::Force, &cols[5]),
                ch("k4 x3", Quantity::Force, &cols[6]),
                ch("c1 v1", Quantity::Force, &cols[7]),
                ch("base reaction", Quantity::Force, &cols[8]),
            ];
        }
        if toggles.energies {
            out.energy = vec![
                ch("kinetic", Quantity::Energy, &cols[9]),
                ch("potential", Quantity::Energy, &cols[10]),
                ch("dissipated by c1", Quantity::Energy, &cols[11]),
                ch("work by Fa", Quantity::Energy, &cols[12]),
                ch("balance residual", Quantity::Energy, &cols[13]),
            ];
            out.energy_elements = vec![
                ch("kinetic m1", Quantity::Energy, &cols[14]),
                ch("kinetic m2", Quantity::Energy, &cols[15]),
                ch("kinetic m3", Quantity::Energy, &cols[16]),
                ch("potential k1", Quantity::Energy, &cols[17]),
                ch("potential k2", Quantity::Energy, &cols[18]),
                ch("potential k3", Quantity::Energy, &cols[19]),
                ch("potential k4", Quantity::Energy, &cols[20]),
            ];
        }
        out
    }
}

fn plot_ui(
    ui: &mut egui::Ui,
    id: &str,
    channels: &[Channel],
    baseline: &[Channel],
    units: Units,
    height: f32,
    cursor_t: f64,
) -> Option<f64> {
    let first = channels.first()?;
    let q = first.quantity;
    let link = egui::Id::unique("time_plots");
    let response = Plot::new(id)
        .height(height)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .link_cursor(link, [true, false])
        .x_axis_label("t [s]")
        .y_axis_label(q.unit(units))
        .show(ui, |plot_ui| {
            for c in channels {
                let f = c.quantity.factor(units);
                let pts: Vec<[f64; 2]> = c.points.iter().map(|p| [p[0], p[1] / f]).collect();
                plot_ui.line(Line::new(c.name, PlotPoints::from(pts)));
            }
            for c in baseline {
                let f = c.quantity.factor(units);
                let pts: Vec<[f64; 2]> = c.points.iter().map(|p| [p[0], p[1] / f]).collect();
                plot_ui.line(
                    Line::new(format!("A: {}", c.name), PlotPoints::from(pts))
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            plot_ui.vline(VLine::new("", cursor_t).color(egui::Color32::from_rgb(240, 190, 60)));
            plot_ui.pointer_coordinate()
        });
    if response.response.clicked() || response.response.dragged() {
        return response.inner.map(|p| p.x);
    }
    None
}

/// Draws the time view.
pub fn time_view_ui(app: &mut StewartApp, ui: &mut egui::Ui) {
    egui::CollapsingHeader::new("Input and simulation settings")
        .default_open(true)
        .show(ui, |ui| input_editor_ui(app, ui));
    ui.horizontal_wrapped(|ui| {
        ui.label("Show:");
        let t = &mut app.persisted.toggles;
        let before = *t;
        ui.checkbox(&mut t.velocities, "velocities");
        ui.checkbox(&mut t.accelerations, "accelerations");
        ui.checkbox(&mut t.forces, "element forces");
        ui.checkbox(&mut t.energies, "energies");
        if *t != before {
            app.mark_changed(); // recompute the channels now shown
        }
    });
    help_ui(ui);
    load_path_ui(app, ui);
    let units = app.persisted.units;
    let toggles = app.persisted.toggles;
    let data = &app.results.plot;
    let mut ids = vec!["x", "fa"];
    if toggles.velocities {
        ids.push("v");
    }
    if toggles.accelerations {
        ids.push("a");
    }
    if toggles.forces {
        ids.push("forces");
    }
    if toggles.energies {
        ids.push("energy");
        ids.push("energy_elements");
    }
    let groups: Vec<(&str, &[Channel])> = ids.iter().map(|id| (*id, data.group(id))).collect();
    #[allow(clippy::cast_precision_loss)]
    let height = ((ui.available_height() - 10.0) / groups.len() as f32 - 8.0).max(120.0);
    let cursor = app.playback.t_s;
    let empty = PlotData::default();
    let baseline = app.baseline.as_ref().map_or(&empty, |b| &b.plot);
    let mut new_cursor = None;
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (i, (id, channels)) in groups.iter().enumerate() {
            let h = if i == 1 { height * 0.6 } else { height };
            let base: &[Channel] = baseline.group(id);
            if let Some(t) = plot_ui(ui, id, channels, base, units, h, cursor) {
                new_cursor = Some(t);
            }
        }
    });
    if let Some(t) = new_cursor {
        app.playback.t_s = t;
        app.playback.playing = false;
    }
}

/// The load path: the peak force in each spring, the damper and the base reaction, ranked.
fn load_path_ui(app: &StewartApp, ui: &mut egui::Ui) {
    let Some(a) = &app.results.analysis else {
        return;
    };
    let units = app.persisted.units;
    let fq = Quantity::Force;
    egui::CollapsingHeader::new("Load path: peak forces, ranked").show(ui, |ui| {
        let p = &a.time_peaks;
        let mut rows: Vec<(&str, (f64, f64))> = vec![
            ("k1 (actuators)", p.element_n[0]),
            ("k2 (force sensors)", p.element_n[1]),
            ("k3 (crossbeam)", p.element_n[2]),
            ("k4 (coil spring)", p.element_n[3]),
            ("c1 (joints, lead screw)", p.element_n[4]),
            ("base reaction", p.base_reaction_n),
        ];
        rows.sort_by(|x, y| y.1.0.abs().total_cmp(&x.1.0.abs()));
        egui::Grid::new("load_path").striped(true).show(ui, |ui| {
            ui.strong("element");
            ui.strong(format!("peak |force| [{}]", fq.unit(units)));
            ui.strong("at t [s]");
            ui.end_row();
            for (name, (f, t)) in rows {
                ui.label(name);
                ui.label(crate::units::format_eng(fq.to_display(units, f.abs())));
                ui.label(format!("{t:.5}"));
                ui.end_row();
            }
        });
    });
}

fn help_ui(ui: &mut egui::Ui) {
    egui::CollapsingHeader::new("About this view").show(ui, |ui| {
        ui.label("The three masses respond to the actuator force Fa on m1:");
        ui.monospace("m1 x1'' + c1 x1' + k1 x1 + k2 (x1 - x2) = Fa");
        ui.monospace("m2 x2'' + k2 (x2 - x1) + k3 (x2 - x3) = 0");
        ui.monospace("m3 x3'' + k3 (x3 - x2) + k4 x3 = 0");
        ui.label("The response is exact at the samples (matrix exponential of the system with the input generated alongside); chirps and CSV forces are held linearly between samples. Energy balance: work by Fa = kinetic + potential + dissipated; the residual plot shows how well it holds. Click a plot to move the time cursor.");
    });
}

fn input_editor_ui(app: &mut StewartApp, ui: &mut egui::Ui) {
    let units = app.persisted.units;
    let mut s = app.persisted.scenario.clone();
    let fq = Quantity::Force;
    ui.horizontal_wrapped(|ui| {
        let kinds = [
            "none", "step", "impulse", "ramp", "sine", "chirp", "pulse", "table",
        ];
        let mut kind = s.input.kind_name();
        egui::ComboBox::new("input_kind", "input Fa")
            .selected_text(kind)
            .show_ui(ui, |ui| {
                for k in kinds {
                    ui.selectable_value(&mut kind, k, k);
                }
            });
        if kind != s.input.kind_name() {
            s.input = default_input(kind, &s.input);
        }
        let f = fq.factor(units);
        let drag = |ui: &mut egui::Ui, v: &mut f64, factor: f64, suffix: &str, speed: f64| {
            let mut d = *v / factor;
            let r = ui.add(
                egui::DragValue::new(&mut d)
                    .speed(speed)
                    .suffix(format!(" {suffix}")),
            );
            if r.changed() {
                *v = d * factor;
            }
        };
        match &mut s.input {
            InputSignal::None => {}
            InputSignal::Step { amplitude_n } => drag(ui, amplitude_n, f, fq.unit(units), 10.0),
            InputSignal::Impulse { impulse_n_s } => {
                drag(
                    ui,
                    impulse_n_s,
                    Quantity::Impulse.factor(units),
                    Quantity::Impulse.unit(units),
                    0.1,
                );
            }
            InputSignal::Ramp { rate_n_per_s } => {
                drag(ui, rate_n_per_s, f, &format!("{}/s", fq.unit(units)), 10.0)
            }
            InputSignal::Sine {
                amplitude_n,
                frequency_hz,
            } => {
                drag(ui, amplitude_n, f, fq.unit(units), 10.0);
                drag(ui, frequency_hz, 1.0, "Hz", 0.1);
            }
            InputSignal::Chirp {
                amplitude_n,
                f0_hz,
                f1_hz,
                duration_s,
                sweep,
            } => {
                drag(ui, amplitude_n, f, fq.unit(units), 10.0);
                drag(ui, f0_hz, 1.0, "Hz (start)", 0.1);
                drag(ui, f1_hz, 1.0, "Hz (end)", 1.0);
                drag(ui, duration_s, 1.0, "s", 0.01);
                ui.selectable_value(sweep, ChirpSweep::Linear, "linear");
                ui.selectable_value(sweep, ChirpSweep::Logarithmic, "log");
            }
            InputSignal::Pulse { peak_n, duration_s } => {
                drag(ui, peak_n, f, &format!("{} peak", fq.unit(units)), 10.0);
                drag(ui, duration_s, 1.0, "s", 0.001);
            }
            InputSignal::Table { t_s, .. } => {
                ui.label(format!(
                    "{} rows from a CSV (drop a t,Fa file on the window to replace)",
                    t_s.len()
                ));
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("t_end");
        ui.add(
            egui::DragValue::new(&mut s.simulation.t_end_s)
                .speed(0.01)
                .range(1e-4..=1e3)
                .suffix(" s"),
        );
        ui.label("dt");
        ui.add(
            egui::DragValue::new(&mut s.simulation.dt_s)
                .speed(1e-6)
                .range(1e-7..=1.0)
                .suffix(" s"),
        );
        let samples = s.simulation.t_end_s / s.simulation.dt_s;
        ui.label(format!("({samples:.0} steps)"));
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("Initial x");
        let dq = Quantity::Displacement;
        for i in 0..3 {
            let mut d = dq.to_display(units, s.initial.x_m[i]);
            if ui
                .add(
                    egui::DragValue::new(&mut d)
                        .speed(1.0)
                        .prefix(format!("x{}: ", i + 1))
                        .suffix(format!(" {}", dq.unit(units))),
                )
                .changed()
            {
                s.initial.x_m[i] = dq.to_si(units, d);
            }
        }
        ui.label("v");
        let vq = Quantity::Velocity;
        for i in 0..3 {
            let mut d = vq.to_display(units, s.initial.v_m_per_s[i]);
            if ui
                .add(
                    egui::DragValue::new(&mut d)
                        .speed(0.1)
                        .prefix(format!("v{}: ", i + 1))
                        .suffix(format!(" {}", vq.unit(units))),
                )
                .changed()
            {
                s.initial.v_m_per_s[i] = vq.to_si(units, d);
            }
        }
    });
    if s != app.persisted.scenario {
        apply_scenario_edit(app, s);
    }
    handle_dropped_files(app, ui.ctx());
}

/// Applies an edited scenario if it is valid; otherwise a notice, and the old one stays.
fn apply_scenario_edit(app: &mut StewartApp, s: Scenario) {
    match s.validate() {
        Ok(()) => app.set_scenario(s),
        Err(e) => {
            let msg = format!("Not applied: {e}");
            if app.notices.last() != Some(&msg) {
                app.notices.push(msg);
            }
        }
    }
}

fn default_input(kind: &str, current: &InputSignal) -> InputSignal {
    match kind {
        "none" => InputSignal::None,
        "impulse" => InputSignal::Impulse { impulse_n_s: 10.0 },
        "ramp" => InputSignal::Ramp {
            rate_n_per_s: 1000.0,
        },
        "sine" => InputSignal::Sine {
            amplitude_n: 100.0,
            frequency_hz: 4.26,
        },
        "chirp" => InputSignal::Chirp {
            amplitude_n: 100.0,
            f0_hz: 1.0,
            f1_hz: 500.0,
            duration_s: 2.0,
            sweep: ChirpSweep::Linear,
        },
        "pulse" => InputSignal::Pulse {
            peak_n: 10_000.0,
            duration_s: 0.02,
        },
        "table" => match current {
            InputSignal::Table { .. } => current.clone(),
            _ => InputSignal::Table {
                t_s: vec![0.0, 0.1, 0.5],
                fa_n: vec![0.0, 1000.0, 1000.0],
            },
        },
        _ => InputSignal::Step {
            amplitude_n: 1000.0,
        },
    }
}

/// Loads a dropped or pasted text: a scenario JSON or a `t,Fa` CSV force history.
pub fn load_text(app: &mut StewartApp, what: &str, text: &str) {
    let trimmed = text.trim_start();
    if stewart_model::chirp::csv_kind(text) != stewart_model::chirp::CsvKind::Other {
        // Records or response data for system identification.
        let settings = app.persisted.sysid.clone();
        match app.sysid.load_text(text, &settings) {
            Ok(msg) => {
                app.notices.push(format!("{msg} (from {what})"));
                app.set_view(crate::state::View::Sysid);
            }
            Err(e) => app.notices.push(format!("{what} was not loaded: {e}")),
        }
    } else if trimmed.starts_with('{') {
        match Scenario::from_json(text) {
            Ok(s) => {
                app.set_scenario(s);
                app.notices
                    .push(format!("Loaded the scenario from {what}."));
            }
            Err(e) => app.notices.push(format!("{what} was not loaded: {e}")),
        }
    } else {
        match InputSignal::from_csv(text) {
            Ok(input) => {
                let mut s = app.persisted.scenario.clone();
                s.input = input;
                apply_scenario_edit(app, s);
                app.notices
                    .push(format!("Loaded the force history from {what}."));
            }
            Err(e) => app.notices.push(format!("{what} was not loaded: {e}")),
        }
    }
}

fn handle_dropped_files(app: &mut StewartApp, ctx: &egui::Context) {
    for (name, text) in crate::platform::dropped_texts(ctx) {
        match text {
            Ok(t) => load_text(app, &name, &t),
            Err(e) => app
                .notices
                .push(format!("{name} could not be read as text: {e}")),
        }
    }
}

/// The CSV of what the time plot shows (every sample, SI units).
pub fn csv_of_series(app: &StewartApp) -> String {
    let s = &app.results.series;
    let p = app.persisted.scenario.parameters;
    let mut out = String::from(
        "t_s,x1_m,x2_m,x3_m,v1_m_per_s,v2_m_per_s,v3_m_per_s,fa_n,base_reaction_n,dissipated_j,work_j\n",
    );
    for k in 0..s.len() {
        let x = [s.x_m[0][k], s.x_m[1][k], s.x_m[2][k]];
        let v = [s.v_m_per_s[0][k], s.v_m_per_s[1][k], s.v_m_per_s[2][k]];
        let d = DerivedOutputs::new(&p, &x, &v, s.fa_n[k]);
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            s.t_s[k],
            x[0],
            x[1],
            x[2],
            v[0],
            v[1],
            v[2],
            s.fa_n[k],
            d.base_reaction_n,
            s.dissipated_j.get(k).copied().unwrap_or(0.0),
            s.work_j.get(k).copied().unwrap_or(0.0)
        ));
    }
    out
}
