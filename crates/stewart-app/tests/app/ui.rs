//! The app driven as a user would, natively (egui_kittest): typing, rejecting, resetting, presets,
//! units, play/pause; and rendered snapshots (CPU Vulkan).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use stewart_app::StewartApp;
use stewart_app::command::AppCommand;
use stewart_app::state::Persisted;
use stewart_model::modal::ModalAnalysis;
use stewart_model::{ParamName, Parameters};

fn harness() -> Harness<'static, StewartApp> {
    common::app_harness(1280.0, 800.0)
}

#[test]
fn typing_a_value_applies_it_and_recomputes() {
    let mut h = harness();
    h.run_steps(2);
    field_replace(&mut h, "k4", "60k");
    let p = h.state().scenario().parameters;
    assert_eq!(p.k4_n_per_m, 60_000.0);
    // The modal analysis shown follows the engine's for the same parameters.
    let expected = ModalAnalysis::new(&p).unwrap().natural_frequencies_hz;
    assert_eq!(
        h.state()
            .derived
            .analysis
            .as_ref()
            .unwrap()
            .modal
            .natural_frequencies_hz,
        expected
    );
}

/// Types `new` into the field labelled `label` (select all, type, Enter), as a user would.
fn field_replace(h: &mut Harness<'static, StewartApp>, label: &str, new: &str) {
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, label)
        .click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run_steps(1);
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, label)
        .type_text(new);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

#[test]
fn an_invalid_value_is_rejected_with_its_message_and_not_applied() {
    let mut h = harness();
    h.run_steps(2);
    field_replace(&mut h, "m1", "-5");
    assert_eq!(
        h.state().scenario().parameters.m1_kg,
        Parameters::paper().m1_kg
    );
    let msg = h.state().views.params.fields.state[0]
        .error
        .clone()
        .unwrap_or_default();
    assert!(msg.contains("m1") && msg.contains("kg"), "{msg}");
    h.get_by_label_contains("is out of range");
    field_replace(&mut h, "m1", "abc");
    assert!(
        h.state().views.params.fields.state[0]
            .error
            .clone()
            .unwrap_or_default()
            .contains("not a number")
    );
}

#[test]
fn reset_preset_and_units() {
    let mut h = harness();
    h.run_steps(2);
    h.state_mut().set_parameter(ParamName::K4, 1e5).unwrap();
    h.run_steps(1);
    h.get_by_label("Reset to paper").click();
    h.run_steps(2);
    assert_eq!(h.state().scenario().parameters, Parameters::paper());
    h.get_by_label("Presets").click();
    h.run_steps(2);
    h.get_by_label("Stiff coil spring").click();
    h.run_steps(2);
    assert_eq!(h.state().scenario().parameters.k4_n_per_m, 507_870.0);
    h.get_by_label("US customary").click();
    h.run_steps(2);
    // m1 = 2167.079 kg = 4777.6 lb (0.45359237 kg per lb, computed here independently).
    let lb = format!("{:.1}", 2167.079 / 0.453_592_37);
    let shown = h.state().views.params.fields.state[0].text.clone();
    assert!(shown.starts_with(&lb[..5]), "{shown} vs {lb}");
    assert!(
        h.get_all_by_label_contains("lbf/in").count() >= 4,
        "k1..k4 fields show lbf/in"
    );
}

#[test]
fn play_and_pause_move_the_cursor() {
    let mut h = harness();
    h.run_steps(2);
    let t0 = h.state().playback().t_s;
    h.run_steps(5);
    assert!(h.state().playback().t_s > t0, "playing advances time");
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let t1 = h.state().playback().t_s;
    h.run_steps(5);
    assert_eq!(h.state().playback().t_s, t1, "paused holds time");
    h.get_by_label("Play").click();
    h.run_steps(3);
    assert!(h.state().playback().t_s > t1);
}

#[test]
fn a_bad_fragment_keeps_a_working_app() {
    let mut app = StewartApp::new(Persisted::default());
    app.open_fragment("#scenario=%%%garbage");
    assert_eq!(app.notices().len(), 1);
    assert_eq!(app.scenario().parameters, Parameters::paper());
    let link = {
        let mut s = app.scenario().clone();
        s.parameters.k4_n_per_m = 12_345.0;
        s.to_fragment(Some("time"))
    };
    app.open_fragment(&link);
    assert_eq!(app.scenario().parameters.k4_n_per_m, 12_345.0);
    assert!(Persisted::from_storage_text("{not json").is_err());
}

#[test]
fn snapshot_time_view() {
    let mut h = harness();
    common::pause(&mut h);
    h.run_steps(3);
    h.snapshot("time_view");
}

#[test]
fn snapshot_us_units_with_every_plot() {
    let mut h = harness();
    common::pause(&mut h);
    let mut t = h.state().persisted().toggles;
    t.velocities = true;
    t.accelerations = true;
    t.forces = true;
    t.energies = true;
    h.state_mut().run_commands([
        AppCommand::SetUnits(stewart_app::units::Units::Us),
        AppCommand::SetToggles(t),
    ]);
    h.run_steps(3);
    // The energy balance the plot shows holds (work = kinetic + potential + dissipated).
    let residual = &h.state().derived.plot.energy[4].points;
    let work = &h.state().derived.plot.energy[3].points;
    let scale = work.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    assert!(
        residual.iter().all(|p| p[1].abs() <= 1e-9 * scale),
        "energy balance residual"
    );
    h.snapshot("time_view_us_all_plots");
}

#[test]
fn snapshot_impact_preset_in_the_stack() {
    let mut h = harness();
    let s = stewart_app::views::params::preset("docking_impact").unwrap();
    h.state_mut()
        .run_commands([AppCommand::SetScenario(Box::new(s))]);
    common::edit_playback(&mut h, |p| {
        p.playing = false;
        p.t_s = 0.012;
    });
    h.run_steps(3);
    h.snapshot("docking_impact");
}

#[test]
fn the_frame_that_makes_an_edit_draws_its_results() {
    // Regression: an edit marked the results dirty, and the frame that made it drew the old ones
    // (the parameter panel is drawn before the view). Now the app redraws that frame at once.
    let mut h = common::view_harness(stewart_app::state::View::Modes, 1400.0, 900.0);
    let f1 = |k4: f64| {
        let p = Parameters::paper().with(ParamName::K4, k4).unwrap();
        format!(
            "{:.4}",
            ModalAnalysis::new(&p).unwrap().natural_frequencies_hz[0]
        )
    };
    let (edited, paper) = (f1(60_000.0), f1(50_787.0));
    assert_ne!(edited, paper);
    h.state_mut()
        .set_parameter(ParamName::K4, 60_000.0)
        .unwrap();
    h.run_steps(2);
    h.get_by_label(&edited);
    h.get_by_label("Reset to paper").click();
    h.step(); // exactly one frame: the one in which the edit is made
    assert_eq!(h.state().scenario().parameters, Parameters::paper());
    h.get_by_label(&paper);
    assert!(
        h.query_by_label(&edited).is_none(),
        "the old f1 is still drawn"
    );
}

#[test]
fn a_change_from_outside_a_frame_asks_for_one() {
    // Regression: the web handle's request_repaint borrowed the app and repainted nothing.
    let mut h = common::view_harness(stewart_app::state::View::Modes, 800.0, 600.0);
    h.run_steps(3);
    assert!(!h.ctx.has_requested_repaint(), "paused and idle");
    h.state().request_repaint();
    assert!(h.ctx.has_requested_repaint());
}

/// The keyboard: Escape puts back the model's value (nothing applied), Enter applies, Tab moves
/// on from a field to the next control and the focus is on it.
#[test]
fn escape_reverts_a_field_and_enter_applies_it() {
    let mut h = harness();
    h.run_steps(2);
    let field = |h: &Harness<'static, StewartApp>| {
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, "k4")
            .value()
            .unwrap_or_default()
    };
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "k4")
        .click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "k4")
        .type_text("123");
    h.run_steps(1);
    assert_eq!(field(&h), "123");
    h.key_press(egui::Key::Escape);
    h.run_steps(3);
    assert_eq!(
        h.state().scenario().parameters.k4_n_per_m,
        50_787.0,
        "Escape applies nothing"
    );
    assert_eq!(field(&h), "50787", "Escape puts back the model's value");
    field_replace(&mut h, "k4", "70000");
    assert_eq!(h.state().scenario().parameters.k4_n_per_m, 70_000.0);
    // Tab from the m1 field: the focus leaves it for the next control.
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "m1")
        .click();
    h.run_steps(1);
    assert!(
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, "m1")
            .is_focused()
    );
    h.key_press(egui::Key::Tab);
    h.run_steps(2);
    assert!(
        !h.get_by_role_and_label(egui::accesskit::Role::TextInput, "m1")
            .is_focused()
    );
}

/// Tab through every parameter field (and past them) changes nothing: the paper's m2 =
/// 221.42487 and m3 = 9.023637933 stay bit for bit, though the fields show 7 digits unfocused;
/// a focused field shows the value in full.
#[test]
fn tabbing_through_the_parameters_changes_nothing() {
    let mut h = common::view_harness(stewart_app::state::View::Time, 1400.0, 900.0);
    let before = h.state().persisted().scenario.parameters;
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "m1")
        .click();
    h.run_steps(2);
    let mut saw_full_m2 = false;
    for _ in 0..30 {
        h.key_press(egui::Key::Tab);
        h.run_steps(1);
        saw_full_m2 |= h.state().views.params.fields.state[1].text == "221.42487";
    }
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert_eq!(h.state().persisted().scenario.parameters, before);
    assert_eq!(h.state().persisted().scenario.parameters.m2_kg, 221.42487);
    assert!(
        saw_full_m2,
        "m2's field shows its value in full while focused"
    );
}

/// A press with no pointer move before it (eframe's web touchstart) gets one at its place; a
/// press where the pointer already is, and everything else, is left as it came.
#[test]
fn a_press_without_a_move_gets_one_at_its_place() {
    let p = egui::pos2(190.0, 309.0);
    let press = egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    };
    let mut touch_start = vec![press.clone()];
    stewart_app::app::pointer_at_presses(&mut touch_start);
    assert_eq!(
        touch_start,
        vec![egui::Event::PointerMoved(p), press.clone()]
    );
    let mut mouse = vec![egui::Event::PointerMoved(p), press.clone()];
    stewart_app::app::pointer_at_presses(&mut mouse);
    assert_eq!(mouse, vec![egui::Event::PointerMoved(p), press]);
}

/// Tabbing through the stack's controls changes nothing: the exaggeration field, focused and
/// left, used to commit its shown digits (13.228 for 13.2283) as an edit and turn "auto" off.
/// A real edit still does.
#[test]
fn tabbing_past_the_exaggeration_keeps_it_automatic() {
    let mut h = common::view_harness(stewart_app::state::View::Time, 1280.0, 800.0);
    assert_eq!(h.state().playback().exaggeration, None, "auto at the start");
    h.get_by_label("exaggeration").focus();
    h.run_steps(2);
    assert!(h.get_by_label("exaggeration").is_focused());
    h.key_press(egui::Key::Tab);
    h.run_steps(2);
    assert!(!h.get_by_label("exaggeration").is_focused(), "Tab moved on");
    assert_eq!(
        h.state().playback().exaggeration,
        None,
        "tabbing past the field kept auto"
    );
    // Typing a value is an edit: auto goes off, the factor is the one typed.
    h.get_by_label("exaggeration").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("exaggeration").type_text("50");
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    let px_per_m = h
        .state()
        .playback()
        .exaggeration
        .expect("an edit turns auto off");
    assert!((px_per_m / 3780.0 - 50.0).abs() < 1e-9, "{px_per_m}");
}
