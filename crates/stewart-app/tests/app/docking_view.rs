//! The docking view driven natively: its numbers are the engine's for the same scenario, the
//! delay moves the emulated restitution the way delay theory says, the map fills in over frames
//! and a click on a cell loads it, bad settings keep what there was; and a rendered snapshot.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::Harness;
use stewart_app::StewartApp;
use stewart_app::command::AppCommand;
use stewart_app::state::View;
use stewart_model::Parameters;
use stewart_model::docking::{DockingSettings, Facility, run_facility};

fn harness() -> Harness<'static, StewartApp> {
    common::view_harness(View::Docking, 1400.0, 1700.0)
}

fn shown(h: &Harness<'static, StewartApp>) -> stewart_app::derived::docking::DockingData {
    match &h.state().derived.docking {
        Some(Ok(d)) => d.clone(),
        other => panic!("no docking results: {other:?}"),
    }
}

#[test]
fn the_view_shows_the_engines_runs_for_its_settings() {
    let h = harness();
    let d = shown(&h);
    let p = Parameters::paper();
    let s = DockingSettings::default();
    assert_eq!(d.settings, s);
    // Each facility's metrics equal a separate metrics-only run of the engine (events do not
    // depend on the output step, so the series run and the metrics run agree exactly).
    for (f, m) in &d.facilities {
        let alone = run_facility(&p, &s, *f, None).unwrap().metrics;
        assert_eq!(m.restitution, alone.restitution, "{f}");
        assert_eq!(m.touches, alone.touches, "{f}");
        assert!(
            (m.peak_contact_force_n - alone.peak_contact_force_n).abs()
                <= 1e-9 * alone.peak_contact_force_n
        );
    }
    let series = d.run.series.as_ref().unwrap();
    assert_eq!(series.len(), 2001);
    assert_eq!(series.ideal_contact_force_n.len(), series.len());
}

#[test]
fn a_longer_delay_raises_the_emulated_restitution_as_delay_theory_says() {
    // The delay facility on an undamped contact sampled fast: restitution^2 ~ 1 + pi w T, the
    // first-order term within a few per cent for w T <= 0.02 (docking.md).
    let mut h = harness();
    let base = DockingSettings {
        facility: Facility::Delay,
        contact_damping_n_s_per_m: 0.0,
        control_rate_hz: 1e5,
        t_end_s: 1.0,
        ..DockingSettings::default()
    };
    let w = (base.contact_stiffness_n_per_m / base.vehicle_mass_kg).sqrt();
    let mut last = 0.0;
    for delay in [0.0005, 0.001, 0.002] {
        let s = DockingSettings {
            delay_s: delay,
            ..base
        };
        h.state_mut().run_commands([AppCommand::SetDocking(s)]);
        h.run_steps(2);
        let e = shown(&h).run.emulated.restitution.unwrap();
        // The zero-order hold adds half a control period to the delay.
        let t = delay + 0.5 / base.control_rate_hz;
        let first_order = (1.0 + std::f64::consts::PI * w * t).sqrt();
        assert!(
            (e - first_order).abs() < 0.05 * (first_order - 1.0),
            "T = {delay}: {e} vs {first_order}"
        );
        assert!(e > last);
        last = e;
    }
}

#[test]
fn bad_settings_keep_the_last_run_and_say_why() {
    let mut h = harness();
    let before = shown(&h);
    let bad = DockingSettings {
        delay_s: 5.0,
        ..DockingSettings::default()
    };
    h.state_mut().run_commands([AppCommand::SetDocking(bad)]);
    h.run_steps(2);
    assert_eq!(h.state().scenario().docking, DockingSettings::default());
    assert_eq!(shown(&h).settings, before.settings);
    let notices = h.state().notices().join(" | ");
    assert!(notices.contains("delay_s"), "{notices}");
    let nan = DockingSettings {
        vehicle_mass_kg: f64::NAN,
        ..DockingSettings::default()
    };
    h.state_mut().run_commands([AppCommand::SetDocking(nan)]);
    h.run_steps(2);
    assert!(h.state().notices().join(" ").contains("vehicle_mass_kg"));
}

#[test]
fn the_map_fills_over_frames_and_equals_single_runs() {
    let mut h = harness();
    common::compute_map(&mut h, 6, 4);
    let state = h.state().sessions.docking_map.as_ref().unwrap();
    assert!(state.done && state.error.is_none());
    let map = state.map().clone();
    assert_eq!((map.x.len(), map.y.len()), (6, 4));
    let p = Parameters::paper();
    for (r, c) in [(0, 0), (3, 5), (2, 1)] {
        let s = DockingSettings {
            delay_s: map.x[c],
            contact_stiffness_n_per_m: map.y[r],
            ..DockingSettings::default()
        };
        let alone = run_facility(&p, &s, Facility::Platform, None)
            .unwrap()
            .metrics;
        assert_eq!(map.restitution[r][c], alone.restitution, "cell {r},{c}");
    }
    h.snapshot("docking_view");
}

/// One case, one answer, through the app too: a touch exactly on a control sample (2 mm at
/// 0.05 m/s is 40 periods at 1 kHz) gives the app the metrics-only engine run's figures to 1e-12.
#[test]
fn a_touch_on_a_sample_gives_the_app_the_engines_answer() {
    let p = Parameters::paper();
    for facility in [Facility::Delay, Facility::Platform] {
        let s = DockingSettings {
            facility,
            gap_m: 0.002,
            delay_s: 0.0025,
            ..DockingSettings::default()
        };
        let d = stewart_app::derived::docking::DockingData::compute(&p, &s).unwrap();
        let alone = run_facility(&p, &s, facility, None).unwrap().metrics;
        let (a, b) = (
            d.run.emulated.restitution.unwrap(),
            alone.restitution.unwrap(),
        );
        assert!((a - b).abs() < 1e-12, "{facility}: app {a} vs engine {b}");
        assert_eq!(d.run.emulated.touches, alone.touches);
    }
}

/// A map computed for an older model says so, naming what changed (with the values it was
/// computed for, which the test knows from the engine's defaults), and its "Recompute the map"
/// button starts a map of the model on screen. A map of the current model says nothing.
#[test]
fn a_map_of_an_older_model_says_what_changed_and_recomputes_on_one_click() {
    use egui_kittest::kittest::{NodeT as _, Queryable};
    let mut h = harness();
    common::compute_map(&mut h, 3, 2);
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("This map was computed before")
            .is_none(),
        "a current map is not stale"
    );
    let k4_then = Parameters::paper().k4_n_per_m;
    h.state_mut()
        .set_parameter(stewart_model::ParamName::K4, 60_000.0)
        .unwrap();
    h.run_steps(2);
    let node = h.get_by_label_contains("This map was computed before");
    let stale = node
        .accesskit_node()
        .label()
        .or_else(|| node.value())
        .unwrap_or_default();
    assert!(
        stale.contains(&format!("k4 {k4_then} -> 60000 N/m")),
        "{stale}"
    );
    h.get_by_label("Recompute the map").click();
    h.run_steps(1);
    let state = h.state().sessions.docking_map.as_ref().unwrap();
    assert_eq!(state.parameters.k4_n_per_m, 60_000.0);
    common::compute_map(&mut h, 3, 2);
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("This map was computed before")
            .is_none()
    );
}

/// Typing into a docking field applies nothing until Enter: "500" typed into the control rate
/// (1000 Hz) never runs 5 or 50 Hz on the way; Enter applies 500 Hz. A value with its unit
/// ("5ms" in the delay, seconds) is read as 5 ms; trailing junk ("2e5x") is refused.
#[test]
fn a_typed_docking_value_applies_on_enter_only_with_units() {
    use egui_kittest::kittest::{By, Queryable as _};
    let mut h = harness();
    // The value box in the same row as a label, right of it.
    let value_box = |h: &Harness<'static, StewartApp>, label: &str, value: &str| {
        let l = h
            .query_all_by_label(label)
            .map(|n| n.rect())
            .min_by(|a, b| a.left().total_cmp(&b.left()))
            .unwrap();
        let b = h
            .query_all(By::new().value(value))
            .map(|n| n.rect())
            .filter(|r| r.center().y > l.top() && r.center().y < l.bottom() && r.left() > l.right())
            .min_by(|a, b| a.left().total_cmp(&b.left()))
            .unwrap_or_else(|| panic!("no '{value}' box beside '{label}'"));
        b.center()
    };
    let at = value_box(&h, "control rate [Hz] *", "1000");
    h.event(egui::Event::PointerMoved(at));
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    for c in ["5", "0", "0"] {
        h.event(egui::Event::Text(c.to_owned()));
        h.run_steps(1);
        assert_eq!(
            h.state().persisted().scenario.docking.control_rate_hz,
            1000.0,
            "applied while typing"
        );
    }
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    assert_eq!(
        h.state().persisted().scenario.docking.control_rate_hz,
        500.0
    );
    assert_eq!(
        stewart_app::views::docking::parse_with_unit("5ms", "s"),
        Some(0.005)
    );
    assert_eq!(
        stewart_app::views::docking::parse_with_unit("50.8k N/m", "N/m"),
        Some(50_800.0)
    );
    assert_eq!(
        stewart_app::views::docking::parse_with_unit("2e5x", "N/m"),
        None
    );
}

/// A run whose loop is unstable (lesson 6's latch behind 30 ms) gets a verdict in words in the
/// table, not figures: the engine says it grows (or diverged), and the table says so.
#[test]
fn an_unstable_emulation_gets_a_verdict_not_figures() {
    use egui_kittest::kittest::Queryable as _;
    let mut h = harness();
    let s = DockingSettings {
        facility: Facility::Delay,
        capture_stroke_m: 0.002,
        delay_s: 0.03,
        ..DockingSettings::default()
    };
    h.state_mut().run_commands([AppCommand::SetDocking(s)]);
    h.run_steps(2);
    let d = shown(&h);
    let grows = d
        .run
        .growth_rate_per_s
        .is_some_and(|g| (g * s.t_end_s).exp() >= 2.0);
    let diverged = d.run.emulated.diverged;
    assert!(grows || diverged, "the engine calls this loop unstable");
    let verdict = if diverged {
        "the emulation diverged"
    } else {
        "grows without bound"
    };
    let _ = h.get_by_label(verdict);
    let _ = h.get_by_label("delay (shown)");
}

/// The preset menu names a preset only while the settings are that preset's: an edit (a lesson's,
/// or the user's) makes them "(own settings)", and choosing the settings back gives the name back.
#[test]
fn the_preset_menu_names_a_preset_only_while_its_settings_are_unchanged() {
    use egui_kittest::kittest::{By, Queryable as _};
    const DEFAULTS: &str = "IDSS slow approach (the defaults)";
    let shows = |h: &Harness<'static, StewartApp>, text: &str| {
        h.query_all(By::new().label_contains(text))
            .chain(h.query_all(By::new().value(text)))
            .next()
            .is_some()
    };
    let mut h = harness();
    assert!(shows(&h, DEFAULTS), "the defaults are not named");
    assert!(!shows(&h, "(own settings)"));
    let defaults = h.state().persisted().scenario.docking;
    let edited = DockingSettings {
        delay_s: 0.03,
        ..defaults
    };
    h.state_mut().run_commands([AppCommand::SetDocking(edited)]);
    h.run_steps(2);
    assert!(
        shows(&h, "(own settings)"),
        "an edited setting kept the preset's name"
    );
    assert!(!shows(&h, DEFAULTS));
    h.state_mut()
        .run_commands([AppCommand::SetDocking(defaults)]);
    h.run_steps(2);
    assert!(shows(&h, DEFAULTS));
    assert!(!shows(&h, "(own settings)"));
}

/// Choosing a compensator (a click on its radio button) runs the shown facility compensated and
/// adds its row beside the plain facilities, which stay as they are; the row's restitution is a
/// separate engine run of the same settings. A typed k_hat is the estimate in use, "use the
/// truth" takes it back, and a negative one is refused under the field, the settings kept.
#[test]
fn a_compensator_chosen_on_screen_runs_beside_the_plain_facilities() {
    use egui_kittest::kittest::Queryable as _;
    use stewart_model::docking::Compensator;
    let mut h = harness();
    let plain = shown(&h);
    h.get_by_label("prediction").click();
    h.run_steps(3);
    let s = h.state().persisted().scenario.docking;
    assert_eq!(s.compensator, Compensator::Prediction);
    let d = shown(&h);
    let p = Parameters::paper();
    let alone = run_facility(&p, &s, Facility::Platform, None)
        .unwrap()
        .metrics;
    assert_eq!(d.run.emulated.restitution, alone.restitution);
    for ((f, a), (_, b)) in d.facilities.iter().zip(&plain.facilities) {
        assert_eq!(
            a.restitution, b.restitution,
            "{f} changed with the compensator"
        );
    }
    assert!(h.query_by_label("platform + prediction (shown)").is_some());
    // Closer to the ideal than the plain platform (0.8148 against 0.7441 at the defaults).
    let ideal = d.run.ideal.restitution.unwrap();
    let err = |e: Option<f64>| (e.unwrap() - ideal).abs();
    assert!(err(d.run.emulated.restitution) < 0.2 * err(plain.run.emulated.restitution));

    type_into(&mut h, "k_hat [N/m]", "120k");
    assert_eq!(
        h.state().persisted().scenario.docking.k_hat_n_per_m,
        Some(1.2e5)
    );
    h.run_steps(3);
    h.snapshot("docking_compensated");
    type_into(&mut h, "k_hat [N/m]", "-5");
    assert_eq!(
        h.state().persisted().scenario.docking.k_hat_n_per_m,
        Some(1.2e5)
    );
    assert!(
        h.query_by_label_contains("Stiffness estimate must be")
            .is_some(),
        "no message under the field"
    );
    h.get_by_label("use the truth").click();
    h.run_steps(3);
    assert_eq!(h.state().persisted().scenario.docking.k_hat_n_per_m, None);
}

/// Types `text` into the field named `label` (as a screen reader reads it) with a click, select
/// all, the text and Enter.
fn type_into(h: &mut Harness<'static, StewartApp>, label: &str, text: &str) {
    use egui_kittest::kittest::Queryable as _;
    let field = h
        .query_all(
            egui_kittest::kittest::By::new()
                .label(label)
                .role(egui::accesskit::Role::TextInput),
        )
        .map(|n| n.rect())
        .next()
        .unwrap_or_else(|| panic!("no field named {label}"))
        .center();
    h.event(egui::Event::PointerMoved(field));
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: field,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.event(egui::Event::Text(text.to_owned()));
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

/// The loop's details on screen: the filter switched on with its check box starts at 50 Hz, a
/// cut-off above Nyquist is refused in the field's words (the last good one kept), the command
/// delay typed with its prefix is taken, and the run shown is the engine's for those settings.
/// The virtual compliance shows its spring, and the plots draw the facility without the
/// compensator beside the compensated run.
#[test]
fn the_loop_details_and_the_virtual_compliance_work_on_screen() {
    use egui_kittest::kittest::Queryable as _;
    use stewart_model::docking::Compensator;
    let mut h = harness();
    h.get_by_label_contains("loop details").click();
    h.run_steps(3);
    h.get_by_label("sensor filter").click();
    h.run_steps(3);
    assert_eq!(
        h.state().persisted().scenario.docking.sensor_filter_hz,
        Some(50.0)
    );
    type_into(&mut h, "cut-off [Hz]", "600");
    assert_eq!(
        h.state().persisted().scenario.docking.sensor_filter_hz,
        Some(50.0)
    );
    assert!(
        h.query_by_label_contains("Sensor filter cut-off").is_some(),
        "no message under the field"
    );
    type_into(&mut h, "cut-off [Hz]", "20");
    type_into(&mut h, "command delay [s]", "2m");
    let s = h.state().persisted().scenario.docking;
    assert_eq!(s.sensor_filter_hz, Some(20.0));
    assert!((s.command_delay_s - 0.002).abs() < 1e-15);
    h.run_steps(3);
    let d = shown(&h);
    let alone = run_facility(&Parameters::paper(), &s, Facility::Platform, None)
        .unwrap()
        .metrics;
    assert_eq!(d.run.emulated.restitution, alone.restitution);
    h.get_by_label("virtual compliance").click();
    h.run_steps(4);
    assert_eq!(
        h.state().persisted().scenario.docking.compensator,
        Compensator::VirtualCompliance
    );
    assert!(
        h.query_all(
            egui_kittest::kittest::By::new()
                .label("virtual spring k_v [N/m]")
                .role(egui::accesskit::Role::TextInput)
        )
        .next()
        .is_some()
    );
    let d = shown(&h);
    let plain = d
        .uncompensated_series
        .as_ref()
        .expect("the plain run's series");
    assert_eq!(plain.len(), d.run.series.as_ref().unwrap().len());
    // The legends of the force and the velocity plots name both runs.
    for name in [
        "platform + virtual compliance",
        "platform without compensator",
    ] {
        let legends = h
            .query_all(egui_kittest::kittest::By::new().label(name))
            .count();
        assert!(legends >= 2, "{name}: {legends}");
    }
    // Two renderings have been seen from a fresh build to an incremental one, 32 pixels apart
    // (one above a colour threshold of 0.6, along the dense curves): up to 200 such pixels of the
    // 2.4 million are let through; anything a person would see still fails.
    h.snapshot_options(
        "docking_loop_details",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(200),
    );
}

/// The dispersion section: run from its button over frames, the report equal to the engine's
/// for the same inputs (the presets, Sobol, 40 samples), the capture probability and the
/// histogram on screen, and "Load the worst case" puts its inputs into the docking settings;
/// snapshot looked at.
#[test]
fn the_dispersion_runs_over_frames_and_loads_its_worst_case() {
    use egui_kittest::kittest::Queryable as _;
    use stewart_app::state::DispersionChoices;
    use stewart_model::docking::dispersion::{
        DispersionSettings, Sampling, presets, run_dispersion,
    };
    let mut h = common::view_harness(View::Docking, 1400.0, 3400.0);
    let choices = DispersionChoices {
        samples: 40,
        ..DispersionChoices::default()
    };
    h.state_mut()
        .run_commands([AppCommand::SetDispersion(choices)]);
    h.run_steps(2);
    h.get_by_label("Run dispersion").click();
    h.run_steps(3);
    let running = h.state().sessions.dispersion.as_ref().unwrap();
    assert!(running.progress().0 > 0, "it advances over frames");
    h.state_mut().sessions.dispersion.as_mut().unwrap().finish();
    h.run_steps(3);
    let state = h.state().sessions.dispersion.as_ref().unwrap();
    assert!(state.error.is_none(), "{:?}", state.error);
    let report = state.report.clone().unwrap();
    let s = DockingSettings::default();
    let alone = run_dispersion(
        &Parameters::paper(),
        &s,
        &DispersionSettings {
            inputs: presets(&s),
            samples: 40,
            sampling: Sampling::Sobol,
            seed: 1,
            ..DispersionSettings::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(report, alone);
    assert!(
        h.query_by_label_contains("Capture (the latch closing) in 0 of 40 samples")
            .is_some()
    );
    let drawn = h.state().figures_drawn();
    assert!(
        drawn.iter().any(|d| d == "docking_dispersion_histogram"),
        "{drawn:?}"
    );
    h.snapshot_options(
        "docking_dispersion",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(400),
    );
    h.get_by_label("Load the worst case").click();
    h.run_steps(2);
    let worst = report.worst.unwrap();
    let d = h.state().persisted().scenario.docking;
    assert_eq!(d.closing_velocity_m_s, worst.inputs["closing_velocity_m_s"]);
    assert_eq!(
        d.contact_stiffness_n_per_m,
        worst.inputs["contact_stiffness_n_per_m"]
    );
}

/// "Click a cell to load it": a real click (pointer events at screen coordinates) at the centre
/// of one cell of a computed 4 x 3 map puts that cell's delay and contact stiffness into the
/// docking settings.
#[test]
fn a_click_on_a_map_cell_loads_its_two_values() {
    let mut h = common::view_harness(View::Docking, 1400.0, 3400.0);
    common::compute_map(&mut h, 4, 3);
    h.run_steps(3);
    let map = h
        .state()
        .sessions
        .docking_map
        .as_ref()
        .unwrap()
        .map()
        .clone();
    let rect = stewart_app::figure::ui::placed_rect(&h.ctx, "docking_map").expect("drawn");
    let (c, r) = (2, 1);
    let (cw, ch) = (rect[2] / 4.0, rect[3] / 3.0);
    #[allow(clippy::cast_precision_loss)]
    let at = egui::pos2(
        rect[0] + (c as f32 + 0.5) * cw,
        rect[1] + rect[3] - (r as f32 + 0.5) * ch,
    );
    assert_ne!(
        h.state().persisted().scenario.docking.delay_s,
        map.x[c],
        "the cell differs from the settings before the click"
    );
    h.event(egui::Event::PointerMoved(at));
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.run_steps(1);
    }
    h.run_steps(2);
    let d = h.state().persisted().scenario.docking;
    assert_eq!(d.delay_s, map.x[c]);
    assert_eq!(d.contact_stiffness_n_per_m, map.y[r]);
}

/// The Sobol indices, the loop's stability per sample and the capture envelope, chosen on
/// screen: the report is the engine's for the same settings, and the view says each in words
/// and draws the envelope; an envelope without both of its inputs varied is refused by name.
#[test]
fn the_envelope_sobol_indices_and_stability_run_from_the_view() {
    use egui_kittest::kittest::Queryable as _;
    use stewart_app::state::DispersionChoices;
    use stewart_model::docking::dispersion::{
        DispersionSettings, EnvelopeSpec, Sampling, Sensitivity, presets, run_dispersion,
    };
    let mut h = common::view_harness(View::Docking, 1400.0, 3800.0);
    let s = DockingSettings {
        capture_stroke_m: 0.0045,
        ..DockingSettings::default()
    };
    h.state_mut().run_commands([AppCommand::SetDocking(s)]);
    let refused = DispersionChoices {
        contact: false,
        envelope_points: 5,
        ..DispersionChoices::default()
    };
    h.state_mut().run_commands([
        AppCommand::SetDispersion(refused),
        AppCommand::RunDispersion(true),
    ]);
    let said = h.state().notices().join(" ");
    assert!(
        said.contains("closing rate and the contact stiffness"),
        "{said}"
    );
    assert!(h.state().sessions.dispersion.is_none());
    let choices = DispersionChoices {
        samples: 16,
        sobol_indices: true,
        stability: true,
        envelope_points: 5,
        ..DispersionChoices::default()
    };
    h.state_mut()
        .run_commands([AppCommand::SetDispersion(choices)]);
    h.run_steps(2);
    h.get_by_label("Run dispersion").click();
    h.run_steps(2);
    h.state_mut().sessions.dispersion.as_mut().unwrap().finish();
    h.run_steps(3);
    let state = h.state().sessions.dispersion.as_ref().unwrap();
    assert!(state.error.is_none(), "{:?}", state.error);
    let report = state.report.clone().unwrap();
    let alone = run_dispersion(
        &Parameters::paper(),
        &s,
        &DispersionSettings {
            inputs: presets(&s),
            samples: 16,
            sampling: Sampling::Sobol,
            seed: 1,
            sensitivity: Sensitivity::Sobol,
            stability: true,
            envelope: Some(EnvelopeSpec {
                x: "closing_velocity_m_s".to_owned(),
                y: "contact_stiffness_n_per_m".to_owned(),
                points: 5,
            }),
            ..DispersionSettings::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(report, alone);
    let envelope = alone.envelope.as_ref().unwrap();
    let captured = envelope.captured.iter().flatten().filter(|c| **c).count();
    assert!(
        captured > 0 && captured < 25 && !envelope.boundary.is_empty(),
        "the envelope should cross its boundary: {envelope:?}"
    );
    assert!(
        h.query_by_label_contains(&format!(
            "Capture envelope over 5 x 5 settings (the other inputs at their medians): captured in {captured} of 25"
        ))
        .is_some()
    );
    let stable = alone.stable_probability.as_ref().unwrap();
    assert!(
        h.query_by_label_contains(&format!(
            "A stable loop in {} of 16 samples",
            stable.successes
        ))
        .is_some()
    );
    assert!(
        h.query_by_label_contains("first-order and total Sobol index of each input")
            .is_some()
    );
    // The indices themselves, with their intervals, as the report has them.
    let peak = &alone.sensitivity["peak_contact_force_n"];
    let (name, index) = peak.iter().next().unwrap();
    let (f, t) = (index.first.unwrap(), index.total.unwrap());
    let shown = format!(
        "{name} {:+.2} ({:+.2} to {:+.2}), total {:+.2} ({:+.2} to {:+.2})",
        f.estimate, f.interval[0], f.interval[1], t.estimate, t.interval[0], t.interval[1]
    );
    assert!(h.query_by_label_contains(&shown).is_some(), "{shown}");
    let drawn = h.state().figures_drawn();
    assert!(
        drawn.iter().any(|d| d == "docking_dispersion_envelope"),
        "{drawn:?}"
    );
    h.snapshot_options(
        "docking_dispersion_envelope",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(400),
    );
}
