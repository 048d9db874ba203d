//! The guided lessons: every step opens its view with its scenario, its text carries numbers
//! computed for the model on screen (and they follow an edit), the links `#lesson=N` open their
//! step, a bad step number keeps the page with a notice; every number each step prints equals the
//! model's (modes, static deflection, impacts, loop verdicts), before and after an edit; and a
//! rendered snapshot of step 1.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::kittest::Queryable as _;
use stewart_app::command::AppCommand;
use stewart_app::lessons::LESSONS;
use stewart_app::state::View;
use stewart_model::ParamName;
use stewart_model::modal::ModalAnalysis;

#[test]
fn every_step_opens_its_view_with_computed_text() {
    let mut h = common::view_harness(View::Time, 1280.0, 800.0);
    for (i, l) in LESSONS.iter().enumerate() {
        h.state_mut().run_commands([AppCommand::Lesson(Some(i))]);
        h.run_steps(2);
        let (step, text) = h.state().lesson().map(|(s, t)| (s, t.to_owned())).unwrap();
        assert_eq!(step, i);
        assert_eq!(h.state().persisted().view, l.view, "step {}", i + 1);
        assert!(
            text.len() > 100 && !text.contains("cannot be computed"),
            "step {}: {text}",
            i + 1
        );
        h.get_by_label(&format!(
            "Lesson {} of {}: {}",
            i + 1,
            LESSONS.len(),
            l.title
        ));
    }
    h.state_mut().run_commands([AppCommand::Lesson(None)]);
    h.run_steps(1);
    assert!(h.state().lesson().is_none());
}

#[test]
fn the_numbers_follow_the_model() {
    let mut h = common::view_harness(View::Time, 1280.0, 800.0);
    h.state_mut().run_commands([AppCommand::Lesson(Some(0))]);
    h.run_steps(2);
    let fd = |p: &stewart_model::Parameters| {
        format!(
            "{:.2} Hz",
            ModalAnalysis::new(p).unwrap().damped[0].damped_frequency_hz
        )
    };
    let before = fd(&h.state().scenario().parameters);
    assert!(h.state().lesson().unwrap().1.contains(&before), "{before}");
    h.state_mut()
        .run_commands([AppCommand::SetParameter(ParamName::K1, 3.0e6)]);
    h.run_steps(2);
    let after = fd(&h.state().scenario().parameters);
    assert_ne!(before, after);
    let text = h.state().lesson().unwrap().1.to_owned();
    assert!(
        text.contains(&after) && !text.contains(&before),
        "{after}: {text}"
    );
    // The delayed-impact step against first-order theory's formula, computed here.
    h.state_mut().run_commands([AppCommand::Lesson(Some(4))]);
    h.run_steps(2);
    let d = h.state().scenario().docking;
    let w = (d.contact_stiffness_n_per_m / d.vehicle_mass_kg).sqrt();
    let theory = (1.0 + std::f64::consts::PI * w * (d.delay_s + 0.5 / d.control_rate_hz)).sqrt();
    assert!(
        h.state()
            .lesson()
            .unwrap()
            .1
            .contains(&format!("{theory:.3}"))
    );
    // The compensation step's virtual damping against k (delay + T/2), computed here.
    h.state_mut().run_commands([AppCommand::Lesson(Some(6))]);
    h.run_steps(2);
    let d = h.state().scenario().docking;
    let c_v = d.contact_stiffness_n_per_m * (d.delay_s + 0.5 / d.control_rate_hz);
    let text = h.state().lesson().unwrap().1.to_owned();
    assert!(text.contains(&format!("{c_v:.0} N s/m")), "{c_v}: {text}");
}

#[test]
fn lesson_links_open_their_step_and_bad_ones_keep_the_page() {
    let mut h = common::view_harness(View::Time, 1280.0, 800.0);
    h.state_mut().open_fragment("#lesson=3");
    h.run_steps(2);
    assert_eq!(h.state().lesson().unwrap().0, 2);
    assert_eq!(h.state().persisted().view, View::Frf);
    // The highlighted control: c1 in the parameter panel.
    assert_eq!(LESSONS[2].highlight, Some(ParamName::C1));
    // Each bad link adds its own notice naming the lesson link (notices pile up, so the count
    // is what tells one link's notice from the last one's) and keeps the step.
    for bad in ["#lesson=0", "#lesson=8", "#lesson=abc", "#lesson=100000"] {
        let before = h.state().notices().len();
        h.state_mut().open_fragment(bad);
        h.run_steps(1);
        let notices = h.state().notices();
        assert_eq!(notices.len(), before + 1, "{bad}: {notices:?}");
        let said = notices.last().unwrap().to_lowercase();
        assert!(said.contains("lesson"), "{bad}: {said}");
        assert_eq!(
            h.state().lesson().unwrap().0,
            2,
            "{bad}: a bad link keeps the step"
        );
    }
}

#[test]
fn step_one_on_screen() {
    let mut h = common::view_harness(View::Time, 1280.0, 800.0);
    h.state_mut().open_fragment("#lesson=1");
    h.run_steps(2);
    h.snapshot("lesson_1");
}

/// A lesson is a sandbox: "Close the lesson" (clicked) puts back everything the user had before
/// it opened (lesson 6's delay facility, 30 ms delay and latch do not stay), whichever steps were
/// visited and whatever was edited in between.
#[test]
fn closing_a_lesson_puts_back_what_the_user_had() {
    let mut h = common::view_harness(View::Frf, 1280.0, 800.0);
    h.state_mut()
        .set_parameter(ParamName::K4, 61_000.0)
        .unwrap();
    h.run_steps(2);
    let before = h.state().persisted().clone();
    h.state_mut().run_commands([AppCommand::Lesson(Some(4))]);
    h.run_steps(2);
    h.get_by_label("Next >").click();
    h.run_steps(2);
    assert_eq!(h.state().lesson().map(|(i, _)| i), Some(5));
    assert_ne!(
        h.state().persisted().scenario.docking,
        before.scenario.docking
    );
    h.state_mut().set_parameter(ParamName::C1, 2e4).unwrap();
    h.run_steps(2);
    h.get_by_label("Close the lesson").click();
    h.run_steps(2);
    assert!(h.state().lesson().is_none());
    assert_eq!(*h.state().persisted(), before);
}

/// On a phone the lesson's text folds away with one tap and comes back with another, the
/// step's buttons staying.
#[test]
fn the_lesson_text_folds_away_on_a_phone() {
    let mut h = common::view_harness(View::Time, 390.0, 844.0);
    h.state_mut().run_commands([AppCommand::Lesson(Some(0))]);
    h.run_steps(2);
    let text = h.state().lesson().map(|(_, t)| t.to_owned()).unwrap();
    let _ = h.get_by_label(&text);
    h.get_by_label("hide the text").click();
    h.run_steps(2);
    assert!(h.query_by_label(&text).is_none());
    let _ = h.get_by_label("Next >");
    h.get_by_label("show the text").click();
    h.run_steps(2);
    let _ = h.get_by_label(&text);
}

/// A first visit opens on the start screen: what this is and three ways in. "Run a docking test"
/// opens the docking view and closes it; "Start here" in the top bar opens it again, and "Begin
/// the lessons" opens lesson 1.
#[test]
fn a_first_visit_starts_on_the_start_screen() {
    let mut h = common::first_visit_harness(1280.0, 800.0);
    h.run_steps(2);
    h.get_by_label("Begin the lessons");
    h.get_by_label("Change the model");
    h.get_by_label("Run a docking test").click();
    h.run_steps(3);
    assert_eq!(h.state().persisted().view, View::Docking);
    assert!(h.query_by_label("Begin the lessons").is_none());
    h.get_by_label("Start here").click();
    h.run_steps(3);
    h.get_by_label("Begin the lessons").click();
    h.run_steps(3);
    assert!(h.query_by_label("Begin the lessons").is_none());
    h.get_by_label_contains("Lesson 1 of");
}

/// Lesson 5 has no latch: its contact loop, unstable behind the 10 ms delay, lasts one touch
/// (shorter than its doubling time), and the docking view says that it adds energy during the
/// touch instead of raising the alarm; lesson 6 (latched) still raises it.
#[test]
fn an_unlatched_unstable_contact_is_explained_not_alarmed() {
    let mut h = common::app_harness(1400.0, 1000.0);
    h.state_mut().run_commands([AppCommand::Lesson(Some(4))]);
    h.run_steps(4);
    assert_eq!(h.state().scenario().docking.capture_stroke_m, 0.0);
    h.get_by_label_contains("adds energy during that touch");
    h.state_mut().run_commands([AppCommand::Lesson(Some(5))]);
    h.run_steps(4);
    assert!(h.state().scenario().docking.capture_stroke_m > 0.0);
    assert!(
        h.query_by_label_contains("adds energy during that touch")
            .is_none()
    );
}

/// Every number a text prints, in order: a run of digits (with a point and an exponent) that is
/// not part of a name such as `k1` or `x3`, or the sentence's closing point.
fn printed_numbers(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_digit()
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() {
            let c = chars[j];
            let next_digit = chars.get(j + 1).is_some_and(char::is_ascii_digit);
            let exponent = c == 'e'
                && (next_digit
                    || (chars.get(j + 1) == Some(&'-')
                        && chars.get(j + 2).is_some_and(char::is_ascii_digit)));
            if c.is_ascii_digit() || (c == '.' && next_digit) || exponent {
                j += if exponent && chars[j + 1] == '-' {
                    2
                } else {
                    1
                };
            } else {
                break;
            }
        }
        out.push(chars[i..j].iter().collect());
        i = j;
    }
    out
}

/// Whether `printed` is `value` to the digits printed: within half a unit of its last digit
/// (`12.34` within 0.005, `1.2e-5` within 0.05e-5, `50787` within 0.5).
fn shows(printed: &str, value: f64) -> bool {
    let (mantissa, exponent) = match printed.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap()),
        None => (printed, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    let half_unit = 0.5 * 10f64.powi(exponent - decimals as i32);
    let shown: f64 = printed.parse().unwrap();
    (shown - value).abs() <= half_unit * (1.0 + 1e-9) + 1e-12 * value.abs()
}

/// What each step must print, in order, for the scenario on screen: the fixed numbers of its
/// sentences (mode 1, 1 kN, 2 pi, ...) and every computed one, computed here. The modes from
/// `ModalAnalysis`, the static deflection by Cramer's rule on K, the ideal impacts from their
/// closed forms, the emulated restitutions from `simulate_docking`, the critical delay from the
/// continuous-time crossing less half a period and the latched radius from the stability
/// analysis.
fn expected_numbers(step: usize, s: &stewart_model::scenario::Scenario) -> Vec<f64> {
    use stewart_model::docking::{Compensator, Configuration, loop_stability, simulate_docking};
    let p = &s.parameters;
    let (k1, k2, k3, k4, c1) = (
        p.k1_n_per_m,
        p.k2_n_per_m,
        p.k3_n_per_m,
        p.k4_n_per_m,
        p.c1_n_s_per_m,
    );
    let modal = |q: &stewart_model::Parameters| ModalAnalysis::new(q).unwrap();
    let m = modal(p);
    let d = s.docking;
    let emulated = |c: Compensator| {
        let settings = stewart_model::docking::DockingSettings {
            compensator: c,
            ..d
        };
        simulate_docking(p, &settings, None)
            .unwrap()
            .emulated
            .restitution
            .unwrap()
    };
    // Undamped contact, no delay: the ideal impact gives back all its energy.
    let lossless = |c: f64| {
        assert_eq!(c, 0.0, "the lesson's contact has no damper");
        1.0
    };
    match step {
        0 => {
            let shape = m.mode_shapes[0];
            let lo = shape.iter().fold(f64::INFINITY, |a, v| a.min(*v));
            let hi = shape.iter().fold(f64::NEG_INFINITY, |a, v| a.max(*v));
            let mass = p.m1_kg + p.m2_kg + p.m3_kg;
            let det = (k1 + k2) * ((k2 + k3) * (k3 + k4) - k3 * k3) - k2 * k2 * (k3 + k4);
            let x1_um = 1000.0 * ((k2 + k3) * (k3 + k4) - k3 * k3) / det * 1e6;
            vec![
                1.0,
                1.0,
                100.0 * lo / hi,
                m.damped[0].damped_frequency_hz,
                m.natural_frequencies_hz[0],
                mass,
                k1,
                2.0,
                ((k1 + k4) / mass).sqrt() / std::f64::consts::TAU,
                x1_um,
                1.0,
            ]
        }
        1 => {
            let f = m.natural_frequencies_hz;
            vec![
                f[1],
                k2,
                f[2],
                k3,
                f[1] / f[0],
                f[2] / f[0],
                1.0,
                k2 / k1,
                k3 / k1,
                2.0,
            ]
        }
        2 => {
            let z = m.damping_ratios;
            let mut doubled = *p;
            doubled.c1_n_s_per_m = 2.0 * c1;
            vec![
                c1,
                1.0,
                z[0],
                1.0,
                2.0,
                1.0 / (2.0 * z[0]),
                modal(&doubled).damping_ratios[0],
                2.0,
                3.0,
                z[1],
                z[2],
            ]
        }
        3 => {
            let f_at = |k: f64| {
                let mut q = *p;
                q.k4_n_per_m = k;
                modal(&q).natural_frequencies_hz[0]
            };
            vec![
                k4,
                100.0 * k4 / k1,
                1.0,
                f_at(k4),
                1e3,
                1e7,
                1.0,
                f_at(1e3),
                f_at(1e7),
            ]
        }
        4 => {
            let w = (d.contact_stiffness_n_per_m / d.vehicle_mass_kg).sqrt();
            let t = d.delay_s + 0.5 / d.control_rate_hz;
            vec![
                d.vehicle_mass_kg,
                d.closing_velocity_m_s,
                d.contact_stiffness_n_per_m,
                lossless(d.contact_damping_n_s_per_m),
                1e3 * d.delay_s,
                d.control_rate_hz,
                emulated(Compensator::None),
                2.0,
                1.0,
                w * t,
                (1.0 + std::f64::consts::PI * w * t).sqrt(),
            ]
        }
        5 => {
            // m x'' + (c x' + k x) delayed by T: the crossing w_c^2 = (c^2 + sqrt(c^4 +
            // 4 m^2 k^2)) / (2 m^2), T_c = atan(c w_c / k) / w_c; the hold takes half a period.
            let (mass, k, c) = (
                d.vehicle_mass_kg,
                d.contact_stiffness_n_per_m,
                d.contact_damping_n_s_per_m,
            );
            let wc = ((c * c + (c.powi(4) + 4.0 * mass * mass * k * k).sqrt())
                / (2.0 * mass * mass))
                .sqrt();
            let critical = (c * wc / k).atan() / wc - 0.5 / d.control_rate_hz;
            let latched = loop_stability(p, &d).unwrap();
            let radius = latched
                .configuration(Configuration::Latched)
                .unwrap()
                .spectral_radius;
            vec![
                1e3 * d.capture_stroke_m,
                1e3 * critical,
                1e3 * d.delay_s,
                radius,
                1.0,
            ]
        }
        6 => vec![
            lossless(d.contact_damping_n_s_per_m),
            emulated(Compensator::None),
            1e3 * d.delay_s,
            d.contact_stiffness_n_per_m * (d.delay_s + 0.5 / d.control_rate_hz),
            emulated(Compensator::VirtualDamping),
            emulated(Compensator::Prediction),
        ],
        _ => unreachable!("seven steps"),
    }
}

/// Every number every step prints, against the values computed in `expected_numbers`, on the
/// step's own scenario and after an edit (k1, c1 and k4 changed for the structure's steps, the
/// delay for the docking ones), so no number is a constant that happens to fit.
#[test]
fn every_number_each_step_prints_is_the_models() {
    use stewart_model::docking::DockingSettings;
    let mut h = common::view_harness(View::Time, 1280.0, 800.0);
    for step in 0..LESSONS.len() {
        for edited in [false, true] {
            h.state_mut().run_commands([AppCommand::Lesson(Some(step))]);
            h.run_steps(2);
            if edited {
                if step < 4 {
                    h.state_mut().run_commands([
                        AppCommand::SetParameter(ParamName::K1, 3.0e6),
                        AppCommand::SetParameter(ParamName::C1, 2.5e4),
                        AppCommand::SetParameter(ParamName::K4, 4.0e5),
                    ]);
                } else {
                    let d = h.state().scenario().docking;
                    // Lesson 6 to a delay below its critical one: the other verdict.
                    let delay_s = if step == 5 { 0.012 } else { 0.02 };
                    h.state_mut()
                        .run_commands([AppCommand::SetDocking(DockingSettings { delay_s, ..d })]);
                }
                h.run_steps(2);
            }
            let (at, text) = h.state().lesson().map(|(s, t)| (s, t.to_owned())).unwrap();
            assert_eq!(at, step, "the edit kept the lesson open");
            let printed = printed_numbers(&text);
            let expected = expected_numbers(step, h.state().scenario());
            assert_eq!(
                printed.len(),
                expected.len(),
                "step {} (edited {edited}) prints {printed:?}, expected {expected:?}: {text}",
                step + 1
            );
            if step == 5 {
                // The verdict's words follow the radius (unstable at the step's 30 ms, stable
                // at 12 ms).
                let unstable = expected[3] > 1.0;
                assert_eq!(text.contains("unstable"), unstable, "{text}");
                assert_eq!(edited, !unstable, "both verdicts are seen");
            }
            for (k, (shown, want)) in printed.iter().zip(&expected).enumerate() {
                assert!(
                    shows(shown, *want),
                    "step {} (edited {edited}), number {}: prints {shown}, the model gives {want}: {text}",
                    step + 1,
                    k + 1
                );
            }
        }
    }
}
