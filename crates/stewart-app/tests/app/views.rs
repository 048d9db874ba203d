//! The analysis views driven natively: baseline and difference table, "apply to model", mode and
//! frequency animations, and a rendered snapshot of each view.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use stewart_app::StewartApp;
use stewart_app::command::{AppCommand, StackMotion};
use stewart_app::state::View;
use stewart_model::modal::ModalAnalysis;
use stewart_model::{ParamName, Parameters};

fn harness(view: View) -> Harness<'static, StewartApp> {
    common::view_harness(view, 1400.0, 900.0)
}

#[test]
fn freeze_baseline_then_change_k4_shows_the_engines_difference() {
    let mut h = harness(View::Whatif);
    h.get_by_label("Freeze baseline").click();
    h.run_steps(2);
    h.state_mut().set_parameter(ParamName::K4, 2e5).unwrap();
    h.run_steps(2);
    let app = h.state();
    let rows = stewart_app::views::whatif::difference_rows(
        app.derived.analysis.as_ref(),
        app.sessions.baseline.as_ref(),
        app.persisted().units,
    );
    let (name, a, b, _) = &rows[0];
    assert_eq!(name, "f1 [Hz]");
    let fa = ModalAnalysis::new(&Parameters::paper())
        .unwrap()
        .natural_frequencies_hz[0];
    let fb = ModalAnalysis::new(&Parameters::paper().with(ParamName::K4, 2e5).unwrap())
        .unwrap()
        .natural_frequencies_hz[0];
    assert_eq!((*a, *b), (fa, fb));
    // The table is on screen with the change in percent.
    let pct = format!("{:+.3} %", 100.0 * (fb - fa) / fa);
    h.get_by_label(&pct);
    h.snapshot("whatif_with_baseline");
}

#[test]
fn apply_to_model_changes_k3_when_the_ibeam_length_changes_and_undo_restores() {
    let mut h = harness(View::Derive);
    let mut s = h.state().scenario().clone();
    s.derivation.crossbeam_length_m = 1.5;
    h.state_mut()
        .run_commands([AppCommand::SetScenario(Box::new(s))]);
    h.run_steps(2);
    h.get_by_label("Apply to model").click();
    h.run_steps(2);
    // 192 E I / l^3 with the I-beam's inertia by parallel axes, computed here from the inputs.
    let (b1, h1, b2, h2) = (3.332_f64, 0.359_f64, 0.232_f64, 5.282_f64);
    let d = h1 / 2.0 + h2 / 2.0;
    let i_in4 = 2.0 * (b1 * h1.powi(3) / 12.0 + b1 * h1 * d * d) + b2 * h2.powi(3) / 12.0;
    let k3 = 192.0 * 69e9 * i_in4 * 0.0254_f64.powi(4) / 1.5_f64.powi(3);
    let got = h.state().scenario().parameters.k3_n_per_m;
    assert!((got - k3).abs() <= 1e-9 * k3, "{got} vs {k3}");
    h.get_by_label("Undo apply").click();
    h.run_steps(2);
    assert_eq!(h.state().scenario().parameters, Parameters::paper());
    h.snapshot("derive_view");
}

#[test]
fn modes_view_animates_a_mode() {
    let mut h = harness(View::Modes);
    h.get_by_label("animate mode 3").click();
    h.run_steps(3);
    assert_eq!(h.state().playback().motion, StackMotion::Mode(2));
    common::edit_playback(&mut h, |p| {
        p.playing = false;
        p.phase_rad = 0.6;
    });
    h.run_steps(2);
    h.snapshot("modes_view");
}

#[test]
fn frf_view_snapshot() {
    let mut h = harness(View::Frf);
    h.run_steps(2);
    h.snapshot("frf_view");
}

#[test]
fn every_view_draws_without_panicking() {
    for view in View::ALL {
        let mut h = harness(view);
        h.run_steps(3);
        assert_eq!(h.state().persisted().view, view);
    }
}

#[test]
fn time_peaks_match_the_engines_derived_outputs() {
    use stewart_model::system::DerivedOutputs;
    let s = stewart_model::scenario::Scenario::default();
    let series =
        stewart_model::simulation::simulate(&s.parameters, &s.input, &s.initial, &s.simulation)
            .unwrap();
    let peaks = stewart_model::peaks::ResponsePeaks::of_series(&s.parameters, &series);
    let mut base = 0.0_f64;
    for k in 0..series.len() {
        let d = DerivedOutputs::new(
            &s.parameters,
            &[series.x_m[0][k], series.x_m[1][k], series.x_m[2][k]],
            &[
                series.v_m_per_s[0][k],
                series.v_m_per_s[1][k],
                series.v_m_per_s[2][k],
            ],
            series.fa_n[k],
        );
        base = base.max(d.base_reaction_n.abs());
    }
    assert!((peaks.base_reaction_n.value.abs() - base).abs() <= 1e-12 * base);
}

/// A notice lies over the page: the control under the pointer stays where it was (a second
/// click lands where the first did), the notice can be dismissed, and it fades by itself after
/// its time on screen.
#[test]
fn a_notice_moves_no_control_and_fades() {
    let mut h = common::view_harness(View::Frf, 1280.0, 800.0);
    let before = h.get_by_label("magnitude in dB").rect();
    h.state_mut().run_commands([AppCommand::Notice(
        "Downloading stewart-frf_mag.png.".to_owned(),
    )]);
    h.run_steps(2);
    let _ = h.get_by_label_contains("Downloading stewart-frf_mag.png.");
    assert_eq!(h.get_by_label("magnitude in dB").rect(), before);
    // Faded after its time (steps of the harness's frame time, a little over NOTICE_SECONDS).
    let dt = f64::from(h.ctx.input(|i| i.stable_dt)).max(1e-3);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (stewart_app::app::NOTICE_SECONDS / dt).ceil() as usize + 5;
    h.run_steps(steps);
    assert!(h.state().notices().is_empty(), "{:?}", h.state().notices());
}
