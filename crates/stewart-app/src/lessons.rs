//! The guided lessons: seven steps through what this model teaches (the stack bouncing on the
//! actuators, the two stiff local modes, what damping does, the coil-spring what-if, why a
//! delayed facility adds energy, when a latched contact goes unstable, and the compensator that
//! takes the delay's energy back out). Each step sets the
//! scenario, the view and the highlighted control; its text is written from numbers the engine
//! computes for the scenario on screen, so it stays true when the model changes.

use stewart_model::ModelError;
use stewart_model::docking::{
    Compensator, Configuration, DockingSettings, Facility, loop_stability, run_facility,
};
use stewart_model::modal::{ModalAnalysis, static_deflection};
use stewart_model::scenario::Scenario;
use stewart_model::{ParamName, Parameters};

use crate::state::View;

/// One step: where it goes and what it says.
pub struct Lesson {
    /// Its title.
    pub title: &'static str,
    /// The view it opens.
    pub view: View,
    /// The parameter it highlights, if any.
    pub highlight: Option<ParamName>,
    /// The scenario it sets.
    pub scenario: fn() -> Scenario,
    /// Its text for the scenario on screen (two or three sentences, numbers computed).
    pub text: fn(&Scenario) -> Result<String, ModelError>,
}

/// The steps, in order (`#lesson=1` is the first).
pub const LESSONS: [Lesson; 7] = [
    Lesson {
        title: "The whole stack bounces on the actuators",
        view: View::Time,
        highlight: Some(ParamName::K1),
        scenario: Scenario::default,
        text: bounce_text,
    },
    Lesson {
        title: "Two stiff local modes",
        view: View::Modes,
        highlight: Some(ParamName::K2),
        scenario: Scenario::default,
        text: local_modes_text,
    },
    Lesson {
        title: "What damping does",
        view: View::Frf,
        highlight: Some(ParamName::C1),
        scenario: Scenario::default,
        text: damping_text,
    },
    Lesson {
        title: "The coil spring k4: a what-if",
        view: View::Whatif,
        highlight: Some(ParamName::K4),
        scenario: Scenario::default,
        text: k4_text,
    },
    Lesson {
        title: "A late force adds energy to an impact",
        view: View::Docking,
        highlight: None,
        scenario: delayed_impact,
        text: delay_text,
    },
    Lesson {
        title: "A latched contact behind a delay can go unstable",
        view: View::Docking,
        highlight: None,
        scenario: latched_contact,
        text: latch_text,
    },
    Lesson {
        title: "A compensator takes the delay's energy back out",
        view: View::Docking,
        highlight: None,
        scenario: compensated_impact,
        text: compensation_text,
    },
];

fn modal(p: &Parameters) -> Result<ModalAnalysis, ModelError> {
    ModalAnalysis::new(p)
}

fn bounce_text(s: &Scenario) -> Result<String, ModelError> {
    let p = &s.parameters;
    let m = modal(p)?;
    let shape = m.mode_shapes[0];
    let spread = shape.iter().fold(f64::INFINITY, |a, v| a.min(*v))
        / shape.iter().fold(f64::NEG_INFINITY, |a, v| a.max(*v));
    let x1 = static_deflection(p)?[0] * 1000.0 * 1e6;
    Ok(format!(
        "Push m1 with a 1 kN step and watch the plot: the three masses move as one (in mode 1 the smallest of x1, x2, x3 is {:.2} % of the largest) and ring at {:.2} Hz ({:.2} Hz without damping). That is the whole stack, {:.0} kg, on the actuators' stiffness k1 = {} N/m (with the coil spring k4 in parallel): sqrt((k1 + k4) / m) / 2 pi gives {:.2} Hz. It settles at x1 = {:.0} um, 1 kN over the springs' static stiffness.",
        100.0 * spread,
        m.damped[0].damped_frequency_hz,
        m.natural_frequencies_hz[0],
        p.m1_kg + p.m2_kg + p.m3_kg,
        short(p.k1_n_per_m),
        ((p.k1_n_per_m + p.k4_n_per_m) / (p.m1_kg + p.m2_kg + p.m3_kg)).sqrt()
            / std::f64::consts::TAU,
        x1
    ))
}

fn local_modes_text(s: &Scenario) -> Result<String, ModelError> {
    let p = &s.parameters;
    let m = modal(p)?;
    let f = m.natural_frequencies_hz;
    Ok(format!(
        "The other two modes are local: at {:.0} Hz m2 (carrying m3) moves against m1 across the force sensors k2 = {} N/m, and at {:.0} Hz m3 moves against m2 across the crossbeam k3 = {} N/m. They are {:.0} and {:.0} times faster than mode 1, because k2 and k3 are {:.0} and {:.0} times stiffer than k1 and the masses they move are small. Press 'animate mode 2' to see it.",
        f[1],
        short(p.k2_n_per_m),
        f[2],
        short(p.k3_n_per_m),
        f[1] / f[0],
        f[2] / f[0],
        p.k2_n_per_m / p.k1_n_per_m,
        p.k3_n_per_m / p.k1_n_per_m
    ))
}

fn damping_text(s: &Scenario) -> Result<String, ModelError> {
    let p = &s.parameters;
    let m = modal(p)?;
    let z = m.damping_ratios;
    let mut doubled = *p;
    doubled.c1_n_s_per_m *= 2.0;
    let z2 = modal(&doubled)?.damping_ratios[0];
    let assumed = if s.source_of(ParamName::C1).is_some() {
        "calibrated"
    } else {
        "assumed: the paper does not give it"
    };
    Ok(format!(
        "c1 = {} N s/m ({assumed}) gives mode 1 a damping ratio of {:.3}, so the resonance peak of x1 per Fa is about 1 / (2 zeta) = {:.1} times its static value. Double c1 and zeta becomes {:.3}: the peak halves. Modes 2 and 3 get almost none ({:.1e} and {:.1e}): c1 acts at m1, which those modes barely move. The Calibrate view finds c1 from a test.",
        short(p.c1_n_s_per_m),
        z[0],
        1.0 / (2.0 * z[0]),
        z2,
        z[1],
        z[2]
    ))
}

fn k4_text(s: &Scenario) -> Result<String, ModelError> {
    let p = &s.parameters;
    let f_at = |k4: f64| -> Result<f64, ModelError> {
        let mut q = *p;
        q.k4_n_per_m = k4;
        Ok(modal(&q)?.natural_frequencies_hz[0])
    };
    let (lo, now, hi) = (f_at(1e3)?, f_at(p.k4_n_per_m)?, f_at(1e7)?);
    Ok(format!(
        "The coil spring is the part a test engineer changes. Today k4 = {} N/m is {:.1} % of k1, and mode 1 is at {:.3} Hz. Over the sweep from 1e3 to 1e7 N/m, mode 1 goes from {:.3} Hz to {:.3} Hz: a soft spring hardly matters; only a k4 comparable with k1 stiffens the stack. Freeze a baseline (A) and move k4 to compare.",
        short(p.k4_n_per_m),
        100.0 * p.k4_n_per_m / p.k1_n_per_m,
        now,
        lo,
        hi
    ))
}

fn delayed_impact() -> Scenario {
    Scenario {
        docking: DockingSettings {
            facility: Facility::Delay,
            contact_damping_n_s_per_m: 0.0,
            delay_s: 0.01,
            ..DockingSettings::default()
        },
        ..Scenario::default()
    }
}

fn delay_text(s: &Scenario) -> Result<String, ModelError> {
    let d = &s.docking;
    let p = &s.parameters;
    let ideal = run_facility(p, d, Facility::Ideal, None)?.metrics;
    let late = run_facility(p, d, Facility::Delay, None)?.metrics;
    let w = (d.contact_stiffness_n_per_m / d.vehicle_mass_kg).sqrt();
    let t = d.delay_s + 0.5 / d.control_rate_hz;
    let e =
        |r: Option<f64>| r.map_or_else(|| "none (no separation)".to_owned(), |v| format!("{v:.3}"));
    Ok(format!(
        "A {:.0} kg vehicle closes at {} m/s on a spring contact of {} N/m (no damper, so a real impact gives back all its energy: restitution {}). The facility feeds the measured force to the vehicle simulation {:.0} ms late (plus half a {:.0} Hz sample): the vehicle leaves at {} times its closing speed. The late force pushes longer on the way out than on the way in; first-order theory, restitution^2 = 1 + pi w T (for small w T, here {:.3}), gives {:.3}. Move the delay slider and watch it grow.",
        d.vehicle_mass_kg,
        d.closing_velocity_m_s,
        short(d.contact_stiffness_n_per_m),
        e(ideal.restitution),
        1e3 * d.delay_s,
        d.control_rate_hz,
        e(late.restitution),
        w * t,
        (1.0 + std::f64::consts::PI * w * t).sqrt()
    ))
}

fn latched_contact() -> Scenario {
    Scenario {
        docking: DockingSettings {
            facility: Facility::Delay,
            capture_stroke_m: 0.002,
            delay_s: 0.03,
            ..DockingSettings::default()
        },
        ..Scenario::default()
    }
}

fn latch_text(s: &Scenario) -> Result<String, ModelError> {
    let d = &s.docking;
    let all = loop_stability(&s.parameters, d)?;
    let st = all
        .configuration(Configuration::Latched)
        .ok_or_else(|| ModelError::Numerical("no latched loop verdict".to_owned()))?;
    let critical = st.critical_delay_s.map_or_else(
        || "none below the searched range".to_owned(),
        |c| format!("{:.1} ms", 1e3 * c),
    );
    Ok(format!(
        "With a soft-capture latch (after {:.0} mm of stroke) the two halves stay joined, and the loop is a spring and damper behind a delay. Below a critical delay of {critical} it is stable; at {:.0} ms the loop's spectral radius is {:.3} ({}): every sample multiplies a disturbance by that much. Move the delay below and above the critical value.",
        1e3 * d.capture_stroke_m,
        1e3 * d.delay_s,
        st.spectral_radius,
        if st.stable {
            "below 1: stable"
        } else {
            "above 1: it grows, unstable"
        }
    ))
}

fn compensated_impact() -> Scenario {
    let mut s = delayed_impact();
    s.docking.compensator = Compensator::VirtualDamping;
    s
}

fn compensation_text(s: &Scenario) -> Result<String, ModelError> {
    let d = &s.docking;
    let p = &s.parameters;
    let with = |c: Compensator| -> Result<Option<f64>, ModelError> {
        let settings = DockingSettings {
            compensator: c,
            ..*d
        };
        Ok(run_facility(p, &settings, d.facility, None)?
            .metrics
            .restitution)
    };
    let ideal = run_facility(p, d, Facility::Ideal, None)?
        .metrics
        .restitution;
    let e = |r: Option<f64>| r.map_or_else(|| "none".to_owned(), |v| format!("{v:.3}"));
    let damping = DockingSettings {
        compensator: Compensator::VirtualDamping,
        ..*d
    };
    Ok(format!(
        "The same late impact (ideal restitution {}, {} with the {:.0} ms delay alone). The delayed spring acts like a spring with a negative damper of k T, so the vehicle simulation can add a positive one while the vehicle is in contact: virtual damping of {} N s/m gives restitution {}. A prediction from a contact model (a Smith predictor: the model's force of now, corrected by what the measurement says it got wrong a delay ago) gives {}. Choose a compensator in the row under the settings, then set k_hat apart from the truth and see how much each relies on the model.",
        e(ideal),
        e(with(Compensator::None)?),
        1e3 * d.delay_s,
        short(damping.virtual_damping_n_s_per_m()),
        e(with(Compensator::VirtualDamping)?),
        e(with(Compensator::Prediction)?),
    ))
}

/// A value in the short form the lesson sentences use (`1.667e6`, `50787`).
fn short(v: f64) -> String {
    crate::units::format_number(v, crate::units::Style::Short)
}

/// The text of step `i` (0-based) for the scenario on screen, or why it cannot be computed.
pub fn text(i: usize, s: &Scenario) -> String {
    match LESSONS.get(i) {
        Some(l) => (l.text)(s).unwrap_or_else(|e| {
            format!("(This step's numbers cannot be computed for the current model: {e}.)")
        }),
        None => String::new(),
    }
}
