//! The guided lessons: every step opens its view with its scenario, its text carries numbers
//! computed for the model on screen (and they follow an edit), the links `#lesson=N` open their
//! step, a bad step number keeps the page with a notice; and a rendered snapshot of step 1.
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
