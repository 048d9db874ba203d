//! The docking view's runs: ideal against emulated for every facility, the loop's stability per
//! configuration, and the contact force, vehicle velocity and platform motion over time.

use stewart_model::docking::{Configuration, ContactMetrics, Facility};

use crate::derived::docking::DockingData;
use crate::figure::{Axis, Figure, Mark};

/// "1.2345" or the reason there is no restitution.
pub fn restitution_text(m: &ContactMetrics) -> String {
    match m.restitution {
        Some(e) => format!("{e:.4}"),
        None if m.latched => "latched".to_owned(),
        None if m.first_contact_s.is_none() => "no contact".to_owned(),
        None => "not released".to_owned(),
    }
}

pub(super) fn results_table(ui: &mut egui::Ui, d: &DockingData) {
    ui.strong("Ideal against emulated, every facility (the same settings)");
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
                    let compensation = d.run.compensation.as_ref();
                    let shown = d.settings.facility;
                    for (f, m) in &d.facilities {
                        let name = if *f == shown && compensation.is_none() {
                            format!("{f} (shown)")
                        } else {
                            f.to_string()
                        };
                        // A run that diverged or grows without bound has no docking figures.
                        let growth = if *f != shown {
                            None
                        } else if let Some(c) = compensation {
                            c.uncompensated.growth_rate_per_s
                        } else {
                            d.run.growth_rate_per_s
                        };
                        table_row(ui, d, &name, *f, m, growth);
                    }
                    if let Some(c) = compensation {
                        let name = format!("{shown} + {} (shown)", c.compensator.words());
                        table_row(ui, d, &name, shown, &d.run.emulated, None);
                    }
                });
        });
    ui.weak(
        "Restitution: the vehicle's separation over its closing velocity once nothing acts on it \
         (above the ideal's: the facility created energy); in brackets, emulated minus ideal. \
         Energy out/in: the vehicle's energy after the impact over before. A run that diverged \
         or grows without bound has no figures: its numbers are not a docking result.",
    );
    after_release_ui(ui, d);
}

/// What acted on the vehicle after the contact's last force sample reached it, where anything
/// did (above 1e-6 of the approach's momentum), and whether it still acts at the end.
fn after_release_ui(ui: &mut egui::Ui, d: &DockingData) {
    let momentum = d.settings.vehicle_mass_kg * d.settings.closing_velocity_m_s;
    let shown = d.settings.facility;
    let mut runs: Vec<(String, &ContactMetrics)> = d
        .facilities
        .iter()
        .filter(|(f, _)| *f != Facility::Ideal)
        .map(|(f, m)| (f.to_string(), m))
        .collect();
    if let Some(c) = d.run.compensation.as_ref() {
        runs.push((
            format!("{shown} + {}", c.compensator.words()),
            &d.run.emulated,
        ));
    }
    for (name, m) in runs {
        let Some(impulse) = m.impulse_after_release_n_s else {
            continue;
        };
        if impulse.abs() <= 1e-6 * momentum && !m.acted_on_at_end {
            continue;
        }
        let still = if m.acted_on_at_end {
            ", and a force still acts at the end of the run: the restitution is its velocity then"
        } else {
            ""
        };
        ui.colored_label(
            crate::theme::notice(ui.visuals()),
            format!(
                "{name}: after the docking the vehicle simulation applied {impulse:.3} N s to the \
                 vehicle (the sensor or the compensator, with no contact force){still}."
            ),
        );
    }
}

/// One row of the table: a facility's run, or a verdict in words when its figures are not a
/// docking result (`growth`: the run's growth rate, when it grows).
fn table_row(
    ui: &mut egui::Ui,
    d: &DockingData,
    name: &str,
    f: Facility,
    m: &ContactMetrics,
    growth: Option<f64>,
) {
    let ideal = &d.run.ideal;
    ui.label(name);
    let grows = growth.is_some_and(|g| (g * d.settings.t_end_s).exp() >= 2.0);
    if let Some(verdict) = verdict(m, grows) {
        ui.colored_label(crate::theme::error(ui.visuals()), verdict);
        for _ in 0..4 {
            ui.label("-");
        }
        ui.label(
            m.first_contact_s
                .map_or("-".to_owned(), |t| format!("{t:.4}")),
        );
        ui.end_row();
        return;
    }
    let text = restitution_text(m);
    match (m.restitution, ideal.restitution) {
        (Some(e), Some(i)) if f != Facility::Ideal && e > i + 1e-6 => ui.colored_label(
            crate::theme::error(ui.visuals()),
            format!("{text} (+{:.4})", e - i),
        ),
        (Some(e), Some(i)) if f != Facility::Ideal => ui.label(format!("{text} ({:+.4})", e - i)),
        _ => ui.label(text),
    };
    ui.label(format!("{:.1}", m.peak_contact_force_n));
    ui.label(format!("{:.4}", m.contact_duration_s));
    ui.label(format!("{:.4}", m.energy_ratio));
    ui.label(m.touches.to_string());
    ui.label(
        m.first_contact_s
            .map_or("-".to_owned(), |t| format!("{t:.4}")),
    );
    ui.end_row();
}

/// When the only unstable loop is the contact's, there is no latch and the run separated within
/// one touch shorter than the growth's doubling time: the sentence that says what that
/// instability does (it adds energy during the touch), else `None`.
fn touch_only_instability(d: &DockingData) -> Option<String> {
    let s = &d.run.stability;
    if s.stable || d.settings.capture_stroke_m > 0.0 {
        return None;
    }
    let unstable: Vec<_> = s
        .configurations
        .iter()
        .filter(|c| c.allowed && !c.stable)
        .collect();
    let [contact] = unstable.as_slice() else {
        return None;
    };
    if contact.configuration != Configuration::Contact {
        return None;
    }
    let doubling = contact.limiting.as_ref()?.doubling_time_s?;
    let (_, m) = d
        .facilities
        .iter()
        .find(|(f, _)| *f == d.settings.facility)?;
    if m.touches != 1 || m.contact_duration_s >= doubling || m.restitution.is_none() {
        return None;
    }
    Some(format!(
        "The loop in contact is unstable at this delay (held in contact it would grow, doubling \
         every {doubling:.3} s), but with no latch the halves touch once, for {:.3} s, and part: \
         the instability adds energy during that touch (the restitution above the ideal's) \
         instead of running away.",
        m.contact_duration_s
    ))
}

/// Why a facility's run has no docking figures, if it has none: it diverged, it grows without
/// bound, or its numbers are unphysical (the vehicle moving on through the contact, or an energy
/// gain no contact can give).
fn verdict(m: &ContactMetrics, grows: bool) -> Option<&'static str> {
    if m.diverged {
        Some("the emulation diverged")
    } else if grows {
        Some("grows without bound")
    } else if m.restitution.is_some_and(|e| e < 0.0) || m.energy_ratio > 100.0 {
        Some("unphysical: not a docking result")
    } else {
        None
    }
}

pub(super) fn stability_line(ui: &mut egui::Ui, d: &DockingData) {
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
        ui.colored_label(crate::theme::error(ui.visuals()), text);
    }
    // Without a latch an unstable contact loop lasts one touch: shorter than its doubling time,
    // it adds energy (the restitution above) instead of running away, so it is said so, in the
    // notice colour, not as an alarm.
    let touch_only = touch_only_instability(d);
    if s.stable {
        ui.label(&s.verdict);
    } else if let Some(sentence) = &touch_only {
        ui.colored_label(crate::theme::notice(ui.visuals()), sentence);
    } else {
        ui.colored_label(crate::theme::error(ui.visuals()), &s.verdict);
    }
    if d.settings.facility == Facility::Ideal {
        return;
    }
    let ms = |v: f64| format!("{:.3}", v * 1e3);
    for c in &s.configurations {
        if c.configuration == Configuration::Latched && !c.allowed {
            continue;
        }
        let none = if c.has_feedback {
            String::new()
        } else {
            "; no feedback: the force sample does not depend on this loop's state, so no delay \
             changes it"
                .to_owned()
        };
        let mode = c.limiting.as_ref().map_or(none, |m| {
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
        } else if touch_only.is_some() {
            ui.colored_label(crate::theme::notice(ui.visuals()), text);
        } else {
            ui.colored_label(crate::theme::error(ui.visuals()), text);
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
        color: crate::theme::MARKER_COLOR,
        width: 1.0,
    };
    let mut force = Figure::new(
        "docking_force",
        "Contact force",
        t.clone(),
        Axis::new("contact force", "N"),
    );
    // With a compensator the run shown is the compensated one, the plain facility beside it.
    let shown = d.run.compensation.as_ref().map_or_else(
        || format!("{f}"),
        |c| format!("{f} + {}", c.compensator.words()),
    );
    let plain = d.uncompensated_series.as_ref();
    let without = format!("{f} without compensator");
    force.line(
        shown.clone(),
        series_points(&s.t_s, &s.contact_force_n, 1.0),
    );
    if let Some(u) = plain {
        force
            .line(
                without.clone(),
                series_points(&u.t_s, &u.contact_force_n, 1.0),
            )
            .dashed = true;
    }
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
    velocity.line(shown, series_points(&s.t_s, &s.vehicle_velocity_m_s, 1.0));
    if let Some(u) = plain {
        velocity
            .line(without, series_points(&u.t_s, &u.vehicle_velocity_m_s, 1.0))
            .dashed = true;
    }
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
    // Words for a screen reader: the ideal docking against the emulated one.
    let (ideal, emulated) = (&d.run.ideal, &d.run.emulated);
    let restitution = |m: &stewart_model::docking::ContactMetrics| {
        m.restitution.map_or_else(
            || "none (the contact did not release)".to_owned(),
            crate::figure::text::num,
        )
    };
    force.facts.push(format!(
        "Ideal against emulated: peak contact force {} N against {} N; restitution {} against {}.",
        crate::figure::text::num(ideal.peak_contact_force_n),
        crate::figure::text::num(emulated.peak_contact_force_n),
        restitution(ideal),
        restitution(emulated),
    ));
    Some([force, velocity, motion])
}

/// The three plots; returns a time the user clicked.
pub(super) fn plots_ui(ui: &mut egui::Ui, d: &DockingData, cursor_t: f64) -> Option<f64> {
    let figs = figures(d, cursor_t)?;
    let link = egui::Id::unique("docking_plots");
    let mut clicked = None;
    for fig in &figs {
        let r = crate::figure::ui::show(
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
