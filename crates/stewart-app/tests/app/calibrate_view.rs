//! The calibrate view driven natively: a loaded test is fitted (the true values come back within
//! the reported uncertainty), "apply to model" puts the estimates in with their source and undo
//! takes them out, a hand edit drops the source, bad text keeps what was loaded, a made
//! experiment hides its truth until revealed; and a rendered snapshot.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use stewart_app::StewartApp;
use stewart_app::command::{AppCommand, CalibrationCommand};
use stewart_app::state::View;
use stewart_model::calibrate::synth::{Experiment, TestForce, synthesize_time};
use stewart_model::calibrate::{CalibrationSettings, Channel, Measurement, calibrate};
use stewart_model::input::InputSignal;
use stewart_model::{ParamName, Parameters};

fn truth() -> Parameters {
    let mut p = Parameters::paper();
    p.c1_n_s_per_m = 2.6e4;
    p.k4_n_per_m = 5.8e4;
    p
}

fn test_csv() -> String {
    let exp = Experiment {
        force: TestForce::Signal {
            signal: InputSignal::Chirp {
                amplitude_n: 1000.0,
                f0_hz: 1.0,
                f1_hz: 30.0,
                duration_s: 1.6,
                sweep: Default::default(),
            },
        },
        outputs: vec![Channel::X1, Channel::A1],
        noise_fraction: 0.02,
        seed: 11,
        ..Experiment::default()
    };
    synthesize_time(&truth(), &exp).unwrap().0.to_csv()
}

fn loaded() -> Harness<'static, StewartApp> {
    let mut h = common::view_harness(View::Time, 1400.0, 1500.0);
    h.state_mut().run_commands([AppCommand::LoadText {
        name: "bench-test.csv".to_owned(),
        text: test_csv(),
    }]);
    h.run_steps(2);
    h
}

fn run(h: &mut Harness<'static, StewartApp>) -> stewart_model::calibrate::CalibrationReport {
    h.state_mut()
        .run_commands([AppCommand::Calibration(CalibrationCommand::Run)]);
    h.run_steps(2);
    match &h.state().sessions.calibration.as_ref().unwrap().run {
        Some(Ok(r)) => r.report.clone(),
        other => panic!("no run: {other:?}"),
    }
}

#[test]
fn a_loaded_test_is_fitted_and_the_truth_lies_within_the_reported_error() {
    let mut h = loaded();
    assert_eq!(
        h.state().persisted().view,
        View::Calibrate,
        "a t,Fa,x1 file opens the calibrate view"
    );
    let report = run(&mut h);
    // The engine called directly on the same file and settings gives the same report.
    let data = Measurement::from_csv(&test_csv(), None).unwrap();
    let settings = CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        ..Default::default()
    };
    let direct = calibrate(&Parameters::paper(), &data, &settings).unwrap();
    assert_eq!(report, direct);
    for (name, t) in [("c1", truth().c1_n_s_per_m), ("k4", truth().k4_n_per_m)] {
        let e = &report.parameters[name];
        let (v, se) = (e.estimate.unwrap(), e.std_error.unwrap());
        assert!((v - t).abs() < 3.0 * se, "{name}: {v} +- {se} vs {t}");
    }
}

#[test]
fn apply_puts_the_estimates_in_with_their_source_and_undo_takes_them_out() {
    let mut h = loaded();
    let report = run(&mut h);
    h.state_mut()
        .run_commands([AppCommand::Calibration(CalibrationCommand::Apply)]);
    h.run_steps(2);
    let s = h.state().scenario().clone();
    assert_eq!(
        s.parameters.c1_n_s_per_m,
        report.parameters["c1"].estimate.unwrap()
    );
    assert_eq!(
        s.parameters.k4_n_per_m,
        report.parameters["k4"].estimate.unwrap()
    );
    let src = s.source_of(ParamName::C1).unwrap();
    assert!(
        src.starts_with("calibrated from bench-test.csv (least squares"),
        "{src}"
    );
    // The parameter panel says so, and the link carries it.
    assert!(h.query_all_by_label("c1 (calibrated)").count() >= 1);
    let fragment = h.state().link_fragment();
    let back = stewart_model::scenario::parse_fragment(&fragment)
        .unwrap()
        .scenario
        .unwrap();
    assert_eq!(back.source_of(ParamName::C1), Some(src));
    // Undo: the paper's assumed c1 again, no source.
    h.state_mut().run_commands([AppCommand::UndoApply]);
    h.run_steps(2);
    assert_eq!(h.state().scenario().parameters.c1_n_s_per_m, 1e4);
    assert!(h.state().scenario().sources.is_empty());
    assert!(h.query_all_by_label("c1 (assumed)").count() >= 1);
    // A hand edit after an apply drops that parameter's source only.
    h.state_mut()
        .run_commands([AppCommand::Calibration(CalibrationCommand::Apply)]);
    h.state_mut()
        .run_commands([AppCommand::SetParameter(ParamName::C1, 1.5e4)]);
    h.run_steps(2);
    assert_eq!(h.state().scenario().source_of(ParamName::C1), None);
    assert!(h.state().scenario().source_of(ParamName::K4).is_some());
}

#[test]
fn bad_text_keeps_what_was_loaded() {
    let mut h = loaded();
    let before = h
        .state()
        .sessions
        .calibration
        .as_ref()
        .unwrap()
        .data
        .clone();
    h.state_mut().run_commands([AppCommand::LoadText {
        name: "broken.csv".to_owned(),
        text: "t,Fa,x1\n0,0,0\n0.001,0,abc\n".to_owned(),
    }]);
    h.run_steps(2);
    assert_eq!(
        h.state().sessions.calibration.as_ref().unwrap().data,
        before
    );
    let notices = h.state().notices().join("\n");
    assert!(
        notices.contains("broken.csv was not loaded") && notices.contains("line 3"),
        "{notices}"
    );
}

#[test]
fn a_made_experiment_hides_its_truth_until_revealed() {
    let mut h = common::view_harness(View::Calibrate, 1400.0, 1500.0);
    h.state_mut()
        .run_commands([AppCommand::Calibration(CalibrationCommand::MakeExperiment(
            42,
        ))]);
    h.run_steps(2);
    let truth = h
        .state()
        .sessions
        .calibration
        .as_ref()
        .unwrap()
        .truth
        .unwrap();
    assert!(!h.state().sessions.calibration.as_ref().unwrap().revealed);
    assert!((4e3..=4e4).contains(&truth.c1_n_s_per_m));
    let report = run(&mut h);
    for name in [ParamName::C1, ParamName::K4] {
        let e = &report.parameters[name.as_str()];
        assert!(
            (e.estimate.unwrap() - truth.get(name)).abs() < 4.0 * e.std_error.unwrap(),
            "{name}: {e:?} vs {}",
            truth.get(name)
        );
    }
    // On screen: the true values are nowhere before Reveal, and beside the estimates after.
    let shown = |h: &Harness<'static, StewartApp>, name: ParamName| {
        use stewart_app::units::{Style, format_number};
        let text = format_number(truth.get(name), Style::Scientific);
        h.query_all(egui_kittest::kittest::By::new().label_contains(&text))
            .count()
    };
    for name in [ParamName::C1, ParamName::K4] {
        assert_eq!(shown(&h, name), 0, "{name}'s truth shown before Reveal");
    }
    assert!(h.query_by_label("true value").is_none());
    h.get_by_label("Reveal the true values").click();
    h.run_steps(2);
    h.get_by_label("true value");
    for name in [ParamName::C1, ParamName::K4] {
        assert_eq!(shown(&h, name), 1, "{name}'s truth after Reveal");
    }
    // Two renderings of this view have been seen from run to run, 242 pixels apart (all under
    // a colour threshold of 0.6, along the dense noisy curves): up to 400 such pixels of the
    // 2.1 million are let through; anything a person would see still fails.
    h.snapshot_options(
        "calibrate_view",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(400),
    );
}

/// A calibration run from an older starting model says so, naming what changed; after "apply"
/// the model holds the run's estimates and nothing is stale; "Run it again" starts from the model
/// on screen.
#[test]
fn a_calibration_from_an_older_model_says_what_changed() {
    const STALE: &str = "This calibration was computed before";
    let mut h = loaded();
    let report = run(&mut h);
    assert!(h.query_by_label_contains(STALE).is_none());
    h.state_mut().set_parameter(ParamName::M1, 2000.0).unwrap();
    h.run_steps(2);
    let _ = h.get_by_label_contains(STALE);
    h.get_by_label("Run it again").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains(STALE).is_none());
    let start = h
        .state()
        .sessions
        .calibration
        .as_ref()
        .and_then(|s| s.run.as_ref())
        .and_then(|r| r.as_ref().ok())
        .map(|r| r.start.m1_kg);
    assert_eq!(start, Some(2000.0));
    h.state_mut()
        .run_commands([AppCommand::Calibration(CalibrationCommand::Apply)]);
    h.run_steps(2);
    assert!(h.query_by_label_contains(STALE).is_none(), "{report:?}");
}

/// The model check on screen: a test with a 50 Hz hum added to a1 (a signal the model does not
/// have) is rejected in words, the estimates carry the robust errors (the header says so, both
/// errors beside), and the residual autocorrelation and spectrum are drawn with the hum named.
#[test]
fn the_model_check_is_shown_with_the_hum_it_finds() {
    let exp = Experiment {
        outputs: vec![Channel::X1, Channel::A1],
        noise_fraction: 0.01,
        seed: 3,
        ..Experiment::default()
    };
    let (mut rec, _) = synthesize_time(&truth(), &exp).unwrap();
    let dt = rec.dt_s();
    let a1 = &mut rec.channels[1].1;
    #[allow(clippy::cast_precision_loss)]
    let n = a1.len() as f64;
    let mean = a1.iter().sum::<f64>() / n;
    let spread = (a1.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    for (i, v) in a1.iter_mut().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        let t = i as f64 * dt;
        *v += 0.05 * spread * (std::f64::consts::TAU * 50.0 * t).sin();
    }
    let mut h = common::view_harness(View::Time, 1400.0, 2200.0);
    h.state_mut().run_commands([AppCommand::LoadText {
        name: "hum.csv".to_owned(),
        text: rec.to_csv(),
    }]);
    h.run_steps(2);
    let report = run(&mut h);
    h.run_steps(3);
    let check = report.model_check.as_ref().expect("a model check");
    assert!(check.rejects, "{}", check.verdict);
    assert_eq!(report.standard_errors_shown, "robust");
    // In the model check's section and among the warnings.
    assert!(
        h.query_all(egui_kittest::kittest::By::new().label_contains("The model check rejects"))
            .count()
            >= 2
    );
    assert!(
        h.query_by_label_contains("estimate ± 1 std error (robust)")
            .is_some()
    );
    assert!(h.query_by_label("white / robust std error").is_some());
    let drawn = h.state().figures_drawn();
    for id in [
        "calibrate_residual_autocorrelation",
        "calibrate_residual_spectrum",
    ] {
        assert!(drawn.iter().any(|d| d == id), "{id} not drawn: {drawn:?}");
    }
    assert!(
        check.channels[1]
            .peaks
            .iter()
            .any(|p| p.model_mode_hz.is_none() && (p.frequency_hz - 50.0).abs() < 1.5),
        "{:?}",
        check.channels[1].peaks
    );
    h.snapshot_options(
        "calibrate_model_check",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(400),
    );
}

/// Data from a richer structure (a 5 kg on 5e5 N/m hanging from m1, a 50 Hz mode the model
/// lacks) on screen: the check rejects, and the refit with a mode at the residual peak is shown
/// in words (hung from m1, it explains the peak) with each estimate beside its refitted value
/// and the bias between them; snapshot looked at.
#[test]
fn the_refit_with_the_missing_mode_is_shown() {
    use stewart_model::calibrate::missing_mode::simulate_with_mode;
    let exp = |noise_fraction| Experiment {
        outputs: vec![Channel::X1, Channel::A1],
        noise_fraction,
        seed: 5,
        ..Experiment::default()
    };
    let (mut rec, _) = synthesize_time(&truth(), &exp(0.01)).unwrap();
    let (clean, _) = synthesize_time(&truth(), &exp(0.0)).unwrap();
    let richer = simulate_with_mode(&truth(), 0, 5.0, 5e5, &rec).unwrap();
    for ((c, (_, noisy)), (_, plain)) in richer.iter().zip(&mut rec.channels).zip(&clean.channels) {
        for ((y, m), p) in noisy.iter_mut().zip(c).zip(plain) {
            *y = m + (*y - p);
        }
    }
    let mut h = common::view_harness(View::Time, 1400.0, 2600.0);
    h.state_mut().run_commands([AppCommand::LoadText {
        name: "richer.csv".to_owned(),
        text: rec.to_csv(),
    }]);
    h.run_steps(2);
    let report = run(&mut h);
    h.run_steps(3);
    let mm = report.missing_mode.as_ref().expect("a refit with the mode");
    assert!(mm.explains, "{mm:?}");
    assert_eq!(mm.attached_to, "m1");
    assert!(
        h.query_by_label("Refit with the missing mode (how far off the estimates are)")
            .is_some()
    );
    assert!(
        h.query_all(egui_kittest::kittest::By::new().label_contains("Refitted with a"))
            .count()
            >= 2,
        "the sentence in the section and among the warnings"
    );
    assert!(h.query_by_label("refitted with the mode").is_some());
    h.snapshot_options(
        "calibrate_missing_mode",
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(400),
    );
}

/// docs/app.md: the app fits at most 800,000 measured values x starts x free parameters at
/// once. A record of 4,001 samples of two channels with c1 and k4 free: 50 starts (800,400) is
/// refused in words naming the limit and keeps what was there; 49 starts (784,098) runs.
#[test]
fn the_fit_size_limit_is_where_the_docs_put_it() {
    use stewart_app::sessions::calibration::BROWSER_MAX_WORK;
    assert_eq!(BROWSER_MAX_WORK, 800_000, "docs/app.md states 800,000");
    let exp = Experiment {
        force: TestForce::Signal {
            signal: InputSignal::Chirp {
                amplitude_n: 1000.0,
                f0_hz: 1.0,
                f1_hz: 30.0,
                duration_s: 3.5,
                sweep: Default::default(),
            },
        },
        dt_s: 1e-3,
        t_end_s: 4.0,
        outputs: vec![Channel::X1, Channel::A1],
        noise_fraction: 0.02,
        seed: 3,
        ..Experiment::default()
    };
    let data = synthesize_time(&truth(), &exp).unwrap().0;
    assert_eq!((data.t_s.len(), data.channels.len()), (4001, 2));
    let mut h = common::view_harness(View::Time, 1400.0, 1500.0);
    h.state_mut().run_commands([AppCommand::LoadText {
        name: "long.csv".to_owned(),
        text: data.to_csv(),
    }]);
    h.run_steps(2);
    let with_starts = |h: &mut Harness<'static, StewartApp>, starts: usize| {
        let mut c = h.state().persisted().calibration.clone();
        c.free = vec![ParamName::C1, ParamName::K4];
        c.starts = starts;
        h.state_mut().run_commands([
            AppCommand::SetCalibrationChoices(c),
            AppCommand::Calibration(CalibrationCommand::Run),
        ]);
        h.run_steps(2);
    };
    with_starts(&mut h, 50);
    let said = h.state().notices().join(" ");
    assert!(
        said.contains("8002 measured values x 50 starts x 2 free parameters is more than the app fits at once (800000"),
        "{said}"
    );
    assert!(
        h.state()
            .sessions
            .calibration
            .as_ref()
            .unwrap()
            .run
            .is_none()
    );
    with_starts(&mut h, 49);
    assert!(
        matches!(
            h.state().sessions.calibration.as_ref().unwrap().run,
            Some(Ok(_))
        ),
        "49 starts should run"
    );
}
