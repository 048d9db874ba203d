//! The docking view's compensation settings: which compensator the vehicle simulation applies, its gain, and the estimates it works from (the truth unless set apart).

use stewart_model::docking::{Compensator, DockingSettings};

use crate::views::field::{NumberField, in_words};

/// One estimate: its label, words, unit, the setting it lives in and the true value it defaults to.
struct Estimate {
    label: &'static str,
    words: &'static str,
    unit: &'static str,
    what: &'static str,
    field: fn(&mut DockingSettings) -> &mut Option<f64>,
    truth: fn(&DockingSettings) -> f64,
}

const ESTIMATES: [Estimate; 3] = [
    Estimate {
        label: "k_hat [N/m]",
        words: "Stiffness estimate",
        unit: "N/m",
        what: "the contact stiffness the compensator assumes",
        field: |s| &mut s.k_hat_n_per_m,
        truth: |s| s.contact_stiffness_n_per_m,
    },
    Estimate {
        label: "c_hat [N s/m]",
        words: "Damping estimate",
        unit: "N s/m",
        what: "the contact damping the prediction's model assumes",
        field: |s| &mut s.c_hat_n_s_per_m,
        truth: |s| s.contact_damping_n_s_per_m,
    },
    Estimate {
        label: "delay_hat [s]",
        words: "Delay estimate",
        unit: "s",
        what: "the loop delay (force measurement plus command) the compensator assumes",
        field: |s| &mut s.delay_hat_s,
        truth: DockingSettings::loop_delay_s,
    },
];

/// What each compensator does, for its hover.
fn about(c: Compensator) -> &'static str {
    match c {
        Compensator::None => {
            "The vehicle simulation applies the force as measured: sampled and late."
        }
        Compensator::VirtualDamping => {
            "The simulation adds a damping force c_v v while the vehicle is in contact, against \
             the negative damping k T that the delay gives the contact spring: c_v = gain x k_hat \
             x (delay_hat + T/2), T/2 for the sample hold."
        }
        Compensator::Prediction => {
            "The simulation predicts the contact force of now from a contact model (k_hat, c_hat) \
             on the vehicle's own motion, corrected by what the measurement says the model got \
             wrong delay_hat ago (a Smith predictor). With exact estimates only the sampling is \
             left of the delay."
        }
        Compensator::PhaseLead => {
            "A lead filter (1 + a tau s)/(1 + tau s) on the measured force gives back the phase \
             the delay costs at the contact frequency, w (delay_hat + T/2) with \
             w = sqrt(k_hat / m): a and tau are tuned so that the filter's peak phase is that \
             (at most 60 degrees)."
        }
        Compensator::Passivity => {
            "A passivity observer and controller (Hannaford and Ryu): the simulation keeps count \
             of the energy the contact has taken from the vehicle, and when the loop would give \
             back more than it took it adds exactly the damping that brings the count back to \
             zero, never more. The vehicle never leaves faster than it came, at any delay."
        }
        Compensator::VirtualCompliance => {
            "A virtual spring k_v in series with the real contact (the hybrid approach of the DLR \
             docking simulator): the platform is commanded to the vehicle's position less the \
             measured force over k_v. The docking emulated is the contact in series with the \
             spring, k k_v / (k + k_v): a lower contact frequency for the delay to act on."
        }
    }
}

/// The compensator's row and, when one is chosen, its gain and estimates; refused entries are
/// explained under the rows in the label's words.
pub(super) fn compensation_ui(ui: &mut egui::Ui, s: &mut DockingSettings) {
    ui.horizontal_wrapped(|ui| {
        ui.label("compensator");
        for c in Compensator::ALL {
            ui.radio_value(&mut s.compensator, c, c.words())
                .on_hover_text(about(c));
        }
    });
    if s.compensator == Compensator::None {
        return;
    }
    let mut errors: Vec<String> = Vec::new();
    egui::Grid::new("docking_compensation")
        .num_columns(3)
        .spacing([10.0, 4.0])
        .show(ui, |ui| {
            if s.compensator == Compensator::VirtualDamping {
                let l = ui.label("damping gain");
                let base = *s;
                let out = NumberField::new("docking damping gain", "Damping gain", "")
                    .width(72.0)
                    .labelled_by(l.id)
                    .hover("The gain on k_hat (delay_hat + T/2); 1 is first-order theory.")
                    .show_remembered(ui, s.damping_gain, move |v| {
                        let next = DockingSettings {
                            damping_gain: v,
                            ..base
                        };
                        next.validate().map_err(|e| in_words("Damping gain", &e))
                    });
                if let Some(v) = out.committed {
                    s.damping_gain = v;
                }
                errors.extend(out.error);
                ui.weak(format!("c_v = {:.4e} N s/m", s.virtual_damping_n_s_per_m()));
                ui.end_row();
            }
            // The estimates this compensator works from (the passivity controller needs none).
            let used: &[&str] = match s.compensator {
                Compensator::VirtualDamping | Compensator::PhaseLead => {
                    &["k_hat [N/m]", "delay_hat [s]"]
                }
                Compensator::Prediction => &["k_hat [N/m]", "c_hat [N s/m]", "delay_hat [s]"],
                Compensator::VirtualCompliance if s.virtual_stiffness_n_per_m.is_none() => {
                    &["k_hat [N/m]"]
                }
                Compensator::None | Compensator::Passivity | Compensator::VirtualCompliance => &[],
            };
            if s.compensator == Compensator::VirtualCompliance {
                errors.extend(virtual_spring_row(ui, s));
                ui.end_row();
            }
            if s.compensator == Compensator::PhaseLead {
                let (a, tau) = s.lead_filter();
                ui.label("lead filter");
                ui.weak(format!("a = {a:.4}, tau = {:.4} ms", 1e3 * tau));
                ui.weak(
                    if s.lead_ratio.is_none() && s.lead_time_constant_s.is_none() {
                        "(tuned)"
                    } else {
                        "(as set)"
                    },
                );
                ui.end_row();
            }
            for e in ESTIMATES.iter().filter(|e| used.contains(&e.label)) {
                errors.extend(estimate_row(ui, s, e));
                ui.end_row();
            }
        });
    for e in &errors {
        crate::views::field::show_error(ui, Some(e.as_str()));
    }
    ui.weak(if s.loop_analysed() {
        "The loop verdicts below are the compensated loop's."
    } else {
        "The loop verdicts below are the uncompensated loop's: the compensated loop is not \
         analysed yet."
    });
}

/// The virtual compliance's spring: its field (three times k_hat unless set), the series
/// stiffness the docking emulated has, and a button back to the default.
fn virtual_spring_row(ui: &mut egui::Ui, s: &mut DockingSettings) -> Option<String> {
    let l = ui.label("virtual spring k_v [N/m]");
    let base = *s;
    let out = NumberField::new("docking virtual spring", "Virtual spring", "N/m")
        .width(72.0)
        .labelled_by(l.id)
        .hover(
            "The virtual spring in series with the real contact; three times k_hat unless you \
             type another value (the loop through it is stable at any delay while k < k_v).",
        )
        .show_remembered(ui, s.virtual_stiffness(), move |v| {
            let next = DockingSettings {
                virtual_stiffness_n_per_m: Some(v),
                ..base
            };
            next.validate().map_err(|e| in_words("Virtual spring", &e))
        });
    if let Some(v) = out.committed {
        s.virtual_stiffness_n_per_m = Some(v);
    }
    let (k, kv) = (s.k_hat(), s.virtual_stiffness());
    ui.horizontal(|ui| {
        ui.weak(format!(
            "emulates the series contact {:.4e} N/m",
            k * kv / (k + kv)
        ));
        if s.virtual_stiffness_n_per_m.is_some() {
            if ui
                .add(crate::theme::small_button(
                    ui,
                    egui::Button::new("3 k_hat").small(),
                ))
                .on_hover_text("The virtual spring back to three times k_hat")
                .clicked()
            {
                s.virtual_stiffness_n_per_m = None;
            }
        } else {
            ui.weak("(3 k_hat)");
        }
    });
    out.error
}

/// An estimate's field (its value in use) and whether it is the truth, with a button back to it.
fn estimate_row(ui: &mut egui::Ui, s: &mut DockingSettings, e: &Estimate) -> Option<String> {
    let l = ui.label(e.label);
    let truth = (e.truth)(s);
    let mut copy = *s;
    let value = (*(e.field)(&mut copy)).unwrap_or(truth);
    let base = *s;
    let field = e.field;
    let words = e.words;
    let out = NumberField::new(("docking estimate", e.label), e.words, e.unit)
        .width(72.0)
        .labelled_by(l.id)
        .hover(format!(
            "{}: {}. The truth unless you type another value.",
            e.words, e.what
        ))
        .show_remembered(ui, value, move |v| {
            let mut next = base;
            *field(&mut next) = Some(v);
            next.validate().map_err(|err| in_words(words, &err))
        });
    if let Some(v) = out.committed {
        *(e.field)(s) = Some(v);
    }
    if (e.field)(s).is_some() {
        if ui
            .add(crate::theme::small_button(
                ui,
                egui::Button::new("use the truth").small(),
            ))
            .on_hover_text(format!("{} back to the true value", e.words))
            .clicked()
        {
            *(e.field)(s) = None;
        }
    } else {
        ui.weak("(the truth)");
    }
    out.error
}
