//! The docking view's settings: the presets with their sources, and one control per setting.

use stewart_model::docking::{DockingSettings, Facility};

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
            .selected_text(PRESETS.get(*preset).map_or("", |p| p.name))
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
    if let Some(p) = PRESETS.get(*preset) {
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
            .on_hover_text("subtract the model's m2, m3 inertia and k4 x3 from the sensor reading");
        ui.weak("* assumed: no public source gives it (hover a control for its source).");
    });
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
    // The unit in the label's brackets, which a typed value may carry ("5ms", "50.8k N/m").
    let unit = label
        .split_once('[')
        .and_then(|(_, u)| u.split_once(']'))
        .map_or("", |(u, _)| u)
        .to_owned();
    let r = ui
        .add(
            egui::Slider::new(value, range)
                .logarithmic(log)
                .clamping(egui::SliderClamping::Never)
                .max_decimals(6)
                // Typed values apply on Enter or when the field loses focus, never half typed.
                .update_while_editing(false)
                .custom_parser(move |text| parse_with_unit(text, &unit)),
        )
        .labelled_by(l.id);
    if !note.is_empty() {
        r.on_hover_text(note);
    }
}

/// A typed value in plain or engineering notation, with or without the field's unit
/// (`5ms` in seconds is 0.005, `50.8k N/m` is 50,800); anything else is refused (`None`: the
/// field keeps its value).
pub fn parse_with_unit(text: &str, unit: &str) -> Option<f64> {
    let t = text.trim();
    let t = if unit.is_empty() {
        t
    } else {
        t.strip_suffix(unit).map_or(t, str::trim_end)
    };
    stewart_model::input::parse_number(t)
}
