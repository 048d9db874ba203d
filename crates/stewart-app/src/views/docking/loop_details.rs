//! The docking view's loop details: the command delay apart from the force delay, the force samples' noise and low-pass filter, and the servo's force and rate limits.

use stewart_model::docking::DockingSettings;

use crate::views::field::{NumberField, in_words};

/// One number of the loop: its label, words, unit, hover, and its settings name (read and
/// written by name, range-checked by the model).
struct Number {
    label: &'static str,
    words: &'static str,
    unit: &'static str,
    hover: &'static str,
    name: &'static str,
}

/// A setting that is off unless set: its number, its check box's words, and the value it
/// starts from when switched on.
struct Optional {
    number: Number,
    switch: &'static str,
    field: fn(&mut DockingSettings) -> &mut Option<f64>,
    start: fn(&DockingSettings) -> f64,
}

const COMMAND_DELAY: Number = Number {
    label: "command delay [s]",
    words: "Command delay",
    unit: "s",
    hover: "The delay from the vehicle simulation to the platform's servo, apart from the force \
            measurement's delay: the servo tracks the vehicle as it was this long ago. On the \
            delay facility's perfect platform it adds to the loop delay.",
    name: "command_delay_s",
};

const NOISE: Number = Number {
    label: "sensor noise [N]",
    words: "Sensor noise",
    unit: "N",
    hover: "The standard deviation of the Gaussian noise added to each force sample (0: none).",
    name: "sensor_noise_n",
};

const SEED: Number = Number {
    label: "noise seed",
    words: "Noise seed",
    unit: "",
    hover: "The noise's seed, a whole number: the same seed gives the same noise, sample by \
            sample, in every run, map and export.",
    name: "noise_seed",
};

const OPTIONALS: [Optional; 3] = [
    Optional {
        number: Number {
            label: "cut-off [Hz]",
            words: "Sensor filter cut-off",
            unit: "Hz",
            hover: "A low-pass filter on the force samples (exponential smoothing, one or two \
                    stages), below half the control rate. Its lag is part of the loop: the \
                    verdicts below include it.",
            name: "sensor_filter_hz",
        },
        switch: "sensor filter",
        field: |s| &mut s.sensor_filter_hz,
        start: |s| (0.05 * s.control_rate_hz).min(50.0),
    },
    Optional {
        number: Number {
            label: "force limit [N]",
            words: "Actuator force limit",
            unit: "N",
            hover: "The servo's largest actuator force |Fa|, applied to the held command at each \
                    sample (platform facility). The verdicts hold while it does not act.",
            name: "actuator_force_limit_n",
        },
        switch: "force limit",
        field: |s| &mut s.actuator_force_limit_n,
        start: |_| 1e4,
    },
    Optional {
        number: Number {
            label: "rate limit [N/s]",
            words: "Actuator rate limit",
            unit: "N/s",
            hover: "The servo's largest change of the held actuator force per second, applied at \
                    each sample (platform facility). The verdicts hold while it does not act.",
            name: "actuator_rate_limit_n_per_s",
        },
        switch: "rate limit",
        field: |s| &mut s.actuator_rate_limit_n_per_s,
        start: |_| 1e6,
    },
];

/// The loop's details, folded away until opened (open by itself when one is set).
pub(super) fn loop_details_ui(ui: &mut egui::Ui, s: &mut DockingSettings) {
    let plain = DockingSettings::default();
    let in_use = s.command_delay_s != plain.command_delay_s
        || s.sensor_noise_n != plain.sensor_noise_n
        || s.sensor_filter_hz.is_some()
        || s.actuator_force_limit_n.is_some()
        || s.actuator_rate_limit_n_per_s.is_some();
    let title = if in_use {
        "loop details (in use): command delay, sensor noise and filter, servo limits"
    } else {
        "loop details: command delay, sensor noise and filter, servo limits"
    };
    egui::CollapsingHeader::new(title)
        .id_salt("docking_loop_details")
        .default_open(in_use)
        .show(ui, |ui| {
            let mut errors: Vec<String> = Vec::new();
            egui::Grid::new("docking_loop_details_grid")
                .num_columns(3)
                .spacing([10.0, 4.0])
                .show(ui, |ui| {
                    for n in [&COMMAND_DELAY, &NOISE, &SEED] {
                        ui.label("");
                        errors.extend(number_row(ui, s, n));
                        ui.end_row();
                    }
                    for o in &OPTIONALS {
                        errors.extend(optional_row(ui, s, o));
                        ui.end_row();
                    }
                    if s.sensor_filter_hz.is_some() {
                        ui.label("");
                        ui.label("filter stages");
                        ui.horizontal(|ui| {
                            for order in [1u8, 2] {
                                ui.radio_value(
                                    &mut s.sensor_filter_order,
                                    order,
                                    format!("{order}"),
                                );
                            }
                        });
                        ui.end_row();
                    }
                });
            for e in &errors {
                crate::views::field::show_error(ui, Some(e.as_str()));
            }
        });
}

/// A number's label and field; returns the refusal, if any.
fn number_row(ui: &mut egui::Ui, s: &mut DockingSettings, n: &Number) -> Option<String> {
    let l = ui.label(n.label);
    let base = *s;
    let (name, words) = (n.name, n.words);
    let value = s.get(name).unwrap_or(f64::NAN);
    let out = NumberField::new(("docking loop", n.label), n.words, n.unit)
        .width(72.0)
        .labelled_by(l.id)
        .hover(n.hover)
        .show_remembered(ui, value, move |v| {
            let mut next = base;
            next.set(name, v)
                .and_then(|_| next.validate())
                .map_err(|e| in_words(words, &e))
        });
    if let Some(v) = out.committed {
        let _ = s.set(name, v);
    }
    out.error
}

/// A setting that is off unless set: its check box, and its field while on.
fn optional_row(ui: &mut egui::Ui, s: &mut DockingSettings, o: &Optional) -> Option<String> {
    let mut on = (o.field)(&mut s.clone()).is_some();
    if ui.checkbox(&mut on, o.switch).changed() {
        let value = on.then(|| (o.start)(s));
        let mut next = *s;
        *(o.field)(&mut next) = value;
        if next.validate().is_ok() {
            *s = next;
        }
    }
    if (o.field)(&mut s.clone()).is_some() {
        number_row(ui, s, &o.number)
    } else {
        ui.weak("off");
        ui.label("");
        None
    }
}
