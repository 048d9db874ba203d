//! The time response view: x1..x3 with Fa, optional velocities, accelerations, element forces and
//! energies (with the balance check), the input editor, t_end, dt and initial conditions.

use stewart_model::input::{ChirpSweep, InputSignal};
use stewart_model::scenario::Scenario;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::derived::time_plot::{Channel, PlotData};
use crate::figure::{Axis, Figure, Mark};
use crate::units::{Quantity, Units};
use crate::views::field::{NumberField, in_words, show_error};

/// The title and the quantity of a group of channels.
fn group_title(id: &str) -> (&'static str, &'static str) {
    match id {
        "x" => ("Displacements of the masses", "displacement"),
        "fa" => ("Actuator force Fa", "force"),
        "v" => ("Velocities", "velocity"),
        "a" => ("Accelerations", "acceleration"),
        "forces" => ("Forces in the elements", "force"),
        "energy" => ("Energy balance", "energy"),
        _ => ("Energy in each element", "energy"),
    }
}

/// The figure of one group of channels, baseline A dashed in the colour of the same channel.
pub fn figure(
    id: &str,
    channels: &[Channel],
    baseline: &[Channel],
    units: Units,
    cursor_t: f64,
) -> Option<Figure> {
    let first = channels.first()?;
    let (title, name) = group_title(id);
    let mut fig = Figure::new(
        format!("time_{id}"),
        title,
        Axis::new("t", "s"),
        Axis::new(name, first.quantity.unit(units)),
    );
    let scaled = |c: &Channel| -> Vec<[f64; 2]> {
        let f = c.quantity.factor(units);
        c.points.iter().map(|p| [p[0], p[1] / f]).collect()
    };
    for c in channels {
        fig.line(c.name, scaled(c));
    }
    for c in baseline {
        let color = fig
            .series
            .iter()
            .find(|s| s.name == c.name)
            .map(|s| s.color);
        let s = fig.line(format!("A: {}", c.name), scaled(c));
        s.dashed = true;
        if let Some(color) = color {
            s.color = color;
        }
    }
    fig.mark(Mark::VLine {
        x: cursor_t,
        color: crate::theme::MARKER_COLOR,
        width: 1.0,
    });
    Some(fig)
}

fn plot_ui(ui: &mut egui::Ui, fig: &Figure, height: f32) -> Option<f64> {
    let link = egui::Id::unique("time_plots");
    let response = crate::figure::ui::show(
        ui,
        fig,
        height,
        |p| {
            p.link_axis(link, [true, false])
                .link_cursor(link, [true, false])
        },
        |plot_ui| plot_ui.pointer_coordinate(),
    );
    if response.response.clicked() || response.response.dragged() {
        return response.inner.map(|p| p.x);
    }
    None
}

/// The time view (no state of its own beyond egui's).
#[derive(Debug, Default)]
pub struct TimeView;

impl TimeView {
    /// Draws the time view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        // Open on a desktop; closed at first on a phone, where its fields would push the plots
        // below the screen.
        egui::CollapsingHeader::new("Input and simulation settings")
            .default_open(ui.available_width() >= 560.0)
            .show(ui, |ui| input_editor_ui(ctx, ui));
        ui.horizontal_wrapped(|ui| {
            ui.label("Show:");
            let mut t = ctx.persisted.toggles;
            ui.checkbox(&mut t.velocities, "velocities");
            ui.checkbox(&mut t.accelerations, "accelerations");
            ui.checkbox(&mut t.forces, "element forces");
            ui.checkbox(&mut t.energies, "energies");
            if t != ctx.persisted.toggles {
                ctx.send(AppCommand::SetToggles(t)); // recomputes the channels now shown
            }
        });
        help_ui(ui);
        load_path_ui(ctx, ui);
        let units = ctx.units();
        let toggles = ctx.persisted.toggles;
        let data = &ctx.derived.plot;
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
        #[allow(clippy::cast_precision_loss)]
        let height = ((ui.available_height() - 10.0) / ids.len() as f32 - 8.0).max(146.0);
        let cursor = ctx.playback.t_s;
        let empty = PlotData::default();
        let baseline = ctx.baseline().map_or(&empty, |b| &b.plot);
        let mut new_cursor = None;
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical()).show(ui, |ui| {
            for (i, id) in ids.iter().enumerate() {
                let h = if i == 1 { height * 0.6 } else { height };
                let Some(fig) = figure(id, data.group(id), baseline.group(id), units, cursor)
                else {
                    continue;
                };
                if let Some(t) = plot_ui(ui, &fig, h) {
                    new_cursor = Some(t);
                }
            }
        });
        if let Some(t) = new_cursor {
            let mut pb = *ctx.playback;
            pb.t_s = t;
            pb.playing = false;
            if pb != *ctx.playback {
                ctx.send(AppCommand::SetPlayback(pb));
            }
        }
    }
}

/// The load path: the peak force in each spring, the damper and the base reaction, ranked.
fn load_path_ui(ctx: &ViewCtx<'_>, ui: &mut egui::Ui) {
    let Some(a) = &ctx.derived.analysis else {
        return;
    };
    let units = ctx.units();
    let fq = Quantity::Force;
    egui::CollapsingHeader::new("Load path: peak forces, ranked").show(ui, |ui| {
        let p = &a.time_peaks;
        let mut rows: Vec<(&str, (f64, f64))> = [
            ("k1 (actuators)", p.element_n[0]),
            ("k2 (force sensors)", p.element_n[1]),
            ("k3 (crossbeam)", p.element_n[2]),
            ("k4 (coil spring)", p.element_n[3]),
            ("c1 (joints, lead screw)", p.element_n[4]),
            ("base reaction", p.base_reaction_n),
        ]
        .map(|(n, peak)| (n, (peak.value, peak.t_s)))
        .to_vec();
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

/// The input, t_end, dt and initial conditions; a changed one is sent as a new scenario (the
/// app validates it; a tabulated input is never copied per frame).
fn input_editor_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    let units = ctx.units();
    let current = ctx.scenario();
    let table_rows = match &current.input {
        InputSignal::Table { t_s, .. } => Some(t_s.len()),
        _ => None,
    };
    // Edited copies: the input only when it is small (not a table), the rest is Copy.
    let mut input = match table_rows {
        Some(_) => None,
        None => Some(current.input.clone()),
    };
    let mut simulation = current.simulation;
    let mut initial = current.initial;
    let mut new_kind = None;
    let fq = Quantity::Force;
    let mut errors: Vec<String> = Vec::new();
    ui.horizontal_wrapped(|ui| {
        let kinds = [
            "none", "step", "impulse", "ramp", "sine", "chirp", "pulse", "table",
        ];
        let mut kind = current.input.kind_name();
        egui::ComboBox::new("input_kind", "actuator force Fa")
            .selected_text(kind)
            .show_ui(ui, |ui| {
                for k in kinds {
                    ui.selectable_value(&mut kind, k, k);
                }
            });
        if kind != current.input.kind_name() {
            new_kind = Some(default_input(kind, &current.input));
        }
        let f = fq.factor(units);
        let force = fq.unit(units);
        let impulse = Quantity::Impulse;
        match input.as_mut() {
            None | Some(InputSignal::None {}) => {}
            Some(InputSignal::Table { .. }) => {}
            Some(InputSignal::Step { amplitude_n }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("step", "amplitude"),
                    amplitude_n,
                    (force, f),
                    &|s, v| {
                        if let InputSignal::Step { amplitude_n } = &mut s.input {
                            *amplitude_n = v;
                        }
                    },
                );
            }
            Some(InputSignal::Impulse { impulse_n_s }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("impulse", "impulse"),
                    impulse_n_s,
                    (impulse.unit(units), impulse.factor(units)),
                    &|s, v| {
                        if let InputSignal::Impulse { impulse_n_s } = &mut s.input {
                            *impulse_n_s = v;
                        }
                    },
                );
            }
            Some(InputSignal::Ramp { rate_n_per_s }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("ramp", "rate"),
                    rate_n_per_s,
                    (&format!("{force}/s"), f),
                    &|s, v| {
                        if let InputSignal::Ramp { rate_n_per_s } = &mut s.input {
                            *rate_n_per_s = v;
                        }
                    },
                );
            }
            Some(InputSignal::Sine {
                amplitude_n,
                frequency_hz,
            }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("sine", "amplitude"),
                    amplitude_n,
                    (force, f),
                    &|s, v| {
                        if let InputSignal::Sine { amplitude_n, .. } = &mut s.input {
                            *amplitude_n = v;
                        }
                    },
                );
                number(
                    &mut errors,
                    ui,
                    current,
                    ("sine", "frequency"),
                    frequency_hz,
                    ("Hz", 1.0),
                    &|s, v| {
                        if let InputSignal::Sine { frequency_hz, .. } = &mut s.input {
                            *frequency_hz = v;
                        }
                    },
                );
            }
            Some(InputSignal::Chirp {
                amplitude_n,
                f0_hz,
                f1_hz,
                duration_s,
                sweep,
            }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("chirp", "amplitude"),
                    amplitude_n,
                    (force, f),
                    &|s, v| {
                        if let InputSignal::Chirp { amplitude_n, .. } = &mut s.input {
                            *amplitude_n = v;
                        }
                    },
                );
                number(
                    &mut errors,
                    ui,
                    current,
                    ("chirp", "from"),
                    f0_hz,
                    ("Hz", 1.0),
                    &|s, v| {
                        if let InputSignal::Chirp { f0_hz, .. } = &mut s.input {
                            *f0_hz = v;
                        }
                    },
                );
                number(
                    &mut errors,
                    ui,
                    current,
                    ("chirp", "to"),
                    f1_hz,
                    ("Hz", 1.0),
                    &|s, v| {
                        if let InputSignal::Chirp { f1_hz, .. } = &mut s.input {
                            *f1_hz = v;
                        }
                    },
                );
                number(
                    &mut errors,
                    ui,
                    current,
                    ("chirp", "over"),
                    duration_s,
                    ("s", 1.0),
                    &|s, v| {
                        if let InputSignal::Chirp { duration_s, .. } = &mut s.input {
                            *duration_s = v;
                        }
                    },
                );
                ui.selectable_value(sweep, ChirpSweep::Linear, "linear");
                ui.selectable_value(sweep, ChirpSweep::Logarithmic, "log");
            }
            Some(InputSignal::Pulse { peak_n, duration_s }) => {
                number(
                    &mut errors,
                    ui,
                    current,
                    ("pulse", "peak"),
                    peak_n,
                    (force, f),
                    &|s, v| {
                        if let InputSignal::Pulse { peak_n, .. } = &mut s.input {
                            *peak_n = v;
                        }
                    },
                );
                number(
                    &mut errors,
                    ui,
                    current,
                    ("pulse", "lasting"),
                    duration_s,
                    ("s", 1.0),
                    &|s, v| {
                        if let InputSignal::Pulse { duration_s, .. } = &mut s.input {
                            *duration_s = v;
                        }
                    },
                );
            }
        }
        if let Some(rows) = table_rows {
            ui.label(format!(
                "{rows} rows from a CSV (drop a t,Fa file on the window to replace)"
            ));
        }
    });
    ui.horizontal_wrapped(|ui| {
        number(
            &mut errors,
            ui,
            current,
            ("simulation", "end time t_end"),
            &mut simulation.t_end_s,
            ("s", 1.0),
            &|s, v| s.simulation.t_end_s = v,
        );
        number(
            &mut errors,
            ui,
            current,
            ("simulation", "time step dt"),
            &mut simulation.dt_s,
            ("s", 1.0),
            &|s, v| s.simulation.dt_s = v,
        );
        let samples = simulation.t_end_s / simulation.dt_s;
        ui.label(format!("({samples:.0} steps)"));
    });
    let dq = Quantity::Displacement;
    let vq = Quantity::Velocity;
    ui.horizontal_wrapped(|ui| {
        ui.label("at t = 0:");
        for (i, words) in ["x1", "x2", "x3"].into_iter().enumerate() {
            number(
                &mut errors,
                ui,
                current,
                ("initial", words),
                &mut initial.x_m[i],
                (dq.unit(units), dq.factor(units)),
                &|s, v| s.initial.x_m[i] = v,
            );
        }
        for (i, words) in ["v1", "v2", "v3"].into_iter().enumerate() {
            number(
                &mut errors,
                ui,
                current,
                ("initial", words),
                &mut initial.v_m_per_s[i],
                (vq.unit(units), vq.factor(units)),
                &|s, v| s.initial.v_m_per_s[i] = v,
            );
        }
    });
    for e in &errors {
        show_error(ui, Some(e));
    }
    let edited = new_kind.is_some()
        || simulation != current.simulation
        || initial != current.initial
        || input.as_ref().is_some_and(|i| *i != current.input);
    if edited {
        let mut s = current.clone();
        if let Some(i) = new_kind.or(input) {
            s.input = i;
        }
        s.simulation = simulation;
        s.initial = initial;
        ctx.send(AppCommand::SetScenario(Box::new(s)));
    }
}

/// A labelled number field for one setting of the scenario (`si`, shown divided by `factor` in
/// `unit`): a typed value is checked with the rest of the scenario (`edit` puts it in a copy) and
/// refused in the label's words. Its message goes to `errors`, shown under the rows (a message
/// inside a wrapped row would break it).
fn number(
    errors: &mut Vec<String>,
    ui: &mut egui::Ui,
    current: &Scenario,
    (group, words): (&str, &str),
    si: &mut f64,
    (unit, factor): (&str, f64),
    edit: &dyn Fn(&mut Scenario, f64),
) {
    let label = ui.label(words);
    let out = NumberField::new(("time view", group, words), words, unit)
        .width(84.0)
        .labelled_by(label.id)
        .show_remembered(ui, *si / factor, |v| {
            let mut s = current.clone();
            edit(&mut s, v * factor);
            s.validate().map_err(|e| in_words(words, &e))
        });
    ui.label(unit);
    if let Some(v) = out.committed {
        *si = v * factor;
    }
    errors.extend(out.error);
}

fn default_input(kind: &str, current: &InputSignal) -> InputSignal {
    match kind {
        "none" => InputSignal::None {},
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
