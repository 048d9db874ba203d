//! The docking view's settings: the presets with their sources, and one control per setting.

use stewart_model::docking::{DockingSettings, Facility};

pub use crate::views::field::parse_with_unit;
use crate::views::field::{NumberField, capitalized, in_words};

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

/// The settings, with the preset menu (`preset`: the one last chosen).
#[allow(clippy::too_many_lines)]
pub(super) fn settings_ui(preset: &mut usize, ui: &mut egui::Ui, s: &mut DockingSettings) {
    ui.horizontal_wrapped(|ui| {
        ui.label("facility");
        for f in Facility::ALL {
            ui.radio_value(&mut s.facility, f, f.as_str());
        }
        ui.separator();
        let label = ui.label("preset");
        let mut chosen = None;
        egui::ComboBox::from_id_salt("docking_preset")
            // The preset's name only while the settings are still its own (a lesson or an edit
            // makes them the user's).
            .selected_text(
                PRESETS
                    .get(*preset)
                    .filter(|p| (p.settings)() == *s)
                    .map_or("(own settings)", |p| p.name),
            )
            .show_ui(ui, |ui| {
                for (i, p) in PRESETS.iter().enumerate() {
                    if ui
                        .selectable_label(*preset == i, p.name)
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
            *preset = i;
            *s = (PRESETS[i].settings)();
        }
    });
    if let Some(p) = PRESETS.get(*preset).filter(|p| (p.settings)() == *s) {
        ui.weak(format!("{}: {}", p.name, p.source));
    }
    ui.spacing_mut().slider_width = 90.0;
    // Two sliders a row, one on a narrow screen (a phone).
    let one_column = ui.available_width() < 640.0;
    let mut errors: Vec<String> = Vec::new();
    egui::Grid::new("docking_settings")
        .num_columns(4)
        .spacing([10.0, 4.0])
        .show(ui, |ui| {
            for (i, control) in CONTROLS.iter().enumerate() {
                errors.extend(slider(ui, s, control));
                if i % 2 == 1 || one_column {
                    ui.end_row();
                }
            }
            ui.label("contact on");
            ui.horizontal(|ui| {
                for (m, name) in [(1u8, "m1"), (2, "m2"), (3, "m3")] {
                    ui.radio_value(&mut s.contact_mass, m, name);
                }
            });
            ui.end_row();
        });
    for e in &errors {
        crate::views::field::show_error(ui, Some(e));
    }
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut s.sensor_compensation, "sensor compensation")
            .on_hover_text("subtract the model's m2, m3 inertia and k4 x3 from the sensor reading");
        ui.weak("* assumed: no public source gives it (hover a control for its source).");
    });
}

/// One docking control: its label (words, unit in brackets, "*" when assumed), what it is, where
/// its default comes from, its slider's range and spacing, and the setting it edits.
struct Control {
    label: &'static str,
    what: &'static str,
    source: &'static str,
    range: (f64, f64),
    log: bool,
    field: fn(&mut DockingSettings) -> &mut f64,
}

/// The slider-and-field controls, two a row (one on a phone), in this order.
const CONTROLS: [Control; 11] = [
    Control {
        label: "closing velocity [m/s]",
        what: "the speed at which the vehicle approaches the docking mechanism",
        source: "IDSS: 0.05-0.10 m/s",
        range: (0.005, 0.3),
        log: false,
        field: |s| &mut s.closing_velocity_m_s,
    },
    Control {
        label: "vehicle mass [kg] *",
        what: "the mass of the emulated vehicle that the facility's computer simulates",
        source: ASSUMED,
        range: (10.0, 1e5),
        log: true,
        field: |s| &mut s.vehicle_mass_kg,
    },
    Control {
        label: "contact stiffness [N/m] *",
        what: "the stiffness of the contact between the two docking halves",
        source: ASSUMED,
        range: (1e3, 1e7),
        log: true,
        field: |s| &mut s.contact_stiffness_n_per_m,
    },
    Control {
        label: "contact damping [N s/m] *",
        what: "the damping of the contact between the two halves",
        source: ASSUMED,
        range: (0.0, 2e4),
        log: false,
        field: |s| &mut s.contact_damping_n_s_per_m,
    },
    Control {
        label: "gap [m] *",
        what: "the distance the vehicle travels before the halves touch",
        source: ASSUMED,
        range: (0.0, 0.02),
        log: false,
        field: |s| &mut s.gap_m,
    },
    Control {
        label: "capture stroke [m] *",
        what: "how far the halves press together before the capture latch holds them both ways",
        source: "0 = no latch; otherwise assumed",
        range: (0.0, 0.01),
        log: false,
        field: |s| &mut s.capture_stroke_m,
    },
    Control {
        label: "loop delay [s] *",
        what: "the time from a force measurement to the platform's response to it",
        source: ASSUMED,
        range: (0.0, 0.05),
        log: false,
        field: |s| &mut s.delay_s,
    },
    Control {
        label: "control rate [Hz] *",
        what: "how often the facility's computer samples the force and commands the platform",
        source: ASSUMED,
        range: (100.0, 1e5),
        log: true,
        field: |s| &mut s.control_rate_hz,
    },
    Control {
        label: "servo bandwidth [Hz]",
        what: "how fast the platform's position servo follows its command",
        source: "7 Hz: NASA MSFC's test bed (NTRS 19930013120)",
        range: (0.5, 100.0),
        log: true,
        field: |s| &mut s.servo_bandwidth_hz,
    },
    Control {
        label: "servo damping *",
        what: "the damping ratio of the platform's position servo",
        source: ASSUMED,
        range: (0.05, 2.0),
        log: false,
        field: |s| &mut s.servo_damping,
    },
    Control {
        label: "simulated time [s]",
        what: "how long each docking run lasts",
        source: "",
        range: (0.2, 10.0),
        log: true,
        field: |s| &mut s.t_end_s,
    },
];

/// A slider to drag and a field to type the control's setting of `s` into; a typed value is
/// checked with the other settings and refused in the label's words (the message returned, for
/// the caller to show under the grid: one inside a grid cell would widen its column).
fn slider(ui: &mut egui::Ui, s: &mut DockingSettings, control: &Control) -> Option<String> {
    let &Control {
        label,
        what,
        source,
        range,
        log,
        field,
    } = control;
    let l = ui.label(label);
    // The label's words ("control rate") and the unit in its brackets ("Hz"), which a typed
    // value may carry ("5ms", "50.8k N/m").
    let (words, unit) = match label.split_once('[') {
        Some((w, rest)) => (w.trim(), rest.split_once(']').map_or("", |(u, _)| u)),
        None => (label.trim_end_matches(" *").trim(), ""),
    };
    let hover = match source {
        "" => format!("{}: {what}.", capitalized(words)),
        ASSUMED => format!(
            "{}: {what}. Its value is assumed: no public source gives it.",
            capitalized(words)
        ),
        _ => format!("{}: {what}. Source: {source}.", capitalized(words)),
    };
    let base = *s;
    let check = move |v: f64| {
        let mut next = base;
        *field(&mut next) = v;
        next.validate().map_err(|e| in_words(words, &e))
    };
    let value = field(s);
    let mut error = None;
    ui.horizontal(|ui| {
        let r = ui
            .add(
                egui::Slider::new(&mut *value, range.0..=range.1)
                    .logarithmic(log)
                    .clamping(egui::SliderClamping::Never)
                    .show_value(false),
            )
            .labelled_by(l.id);
        r.on_hover_text(&hover);
        let out = NumberField::new(("docking field", label), words, unit)
            .width(72.0)
            .labelled_by(l.id)
            .hover(format!(
                "{hover} Type a value (e.g. 1.5k or 5ms) and press Enter."
            ))
            .show_remembered(ui, *value, check);
        if let Some(v) = out.committed {
            *value = v;
        }
        error = out.error;
    });
    error
}
