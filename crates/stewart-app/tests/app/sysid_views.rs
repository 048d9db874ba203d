//! The motor and system identification views driven natively: the chirp test runs and fits near
//! the Table III poles, bad CSV keeps what was there, loaded data are fitted, rendered snapshots.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use num_complex::Complex64;
use stewart_app::StewartApp;
use stewart_app::command::{AppCommand, SysidCommand};
use stewart_app::sessions::sysid::SysidRun;
use stewart_app::state::View;
use stewart_model::sysid::DataSource;

fn harness(view: View) -> Harness<'static, StewartApp> {
    common::view_harness(view, 1500.0, 1000.0)
}

/// Roots of a polynomial (descending coefficients) by Durand-Kerner, independent of the model.
fn durand_kerner(c: &[f64]) -> Vec<Complex64> {
    let n = c.len() - 1;
    let lead = c[0];
    let p = |z: Complex64| {
        c.iter()
            .fold(Complex64::new(0.0, 0.0), |acc, &x| acc * z + x / lead)
    };
    let scale = c.iter().map(|v| (v / lead).abs()).fold(1.0, f64::max);
    let mut r: Vec<Complex64> = (0..n)
        .map(|k| {
            Complex64::from_polar(
                scale,
                0.4 + 2.0 * std::f64::consts::PI * k as f64 / n as f64,
            )
        })
        .collect();
    for _ in 0..2000 {
        for i in 0..n {
            let mut den = Complex64::new(1.0, 0.0);
            for j in 0..n {
                if i != j {
                    den *= r[i] - r[j];
                }
            }
            let step = p(r[i]) / den;
            r[i] -= step;
        }
    }
    r
}

const A: [f64; 4] = [3.789479e5, 8.5989e3, -17.6187, 1.87467e-2];
const B: [f64; 3] = [4.17849e4, 3.34462e4, 788.3805];

fn table_iii_poles() -> Vec<Complex64> {
    let mut p = durand_kerner(&[1.0, B[2], B[1], B[0]]);
    p.push(Complex64::new(0.0, 0.0));
    p
}

fn worst(truth: &[Complex64], fitted: &[Complex64]) -> f64 {
    truth
        .iter()
        .map(|t| {
            fitted
                .iter()
                .map(|p| (p - t).norm())
                .fold(f64::INFINITY, f64::min)
                / t.norm().max(1.0)
        })
        .fold(0.0, f64::max)
}

#[test]
fn motor_view_points_out_the_right_half_plane_zeros() {
    let mut h = harness(View::Motor);
    h.get_by_label_contains("Right-half-plane zeros at");
    let zeros = durand_kerner(&[A[3], A[2], A[1], A[0]]);
    let rhp: Vec<Complex64> = zeros.into_iter().filter(|z| z.re > 0.0).collect();
    assert_eq!(rhp.len(), 2);
    let data = h.state().derived.motor.clone().unwrap().unwrap();
    assert_eq!(data.report.right_half_plane_zeros.len(), 2);
    // One to one: each reported zero takes its own root (a zero reported twice would find the
    // second root already taken).
    let mut taken = [false; 2];
    for z in &data.report.right_half_plane_zeros {
        let z = Complex64::new(z.re, z.im);
        let (k, d) = rhp
            .iter()
            .enumerate()
            .filter(|(k, _)| !taken[*k])
            .map(|(k, r)| (k, (r - z).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a root left for it");
        assert!(
            d < 1e-8 * z.norm(),
            "{z} not among the roots left of {rhp:?}"
        );
        taken[k] = true;
    }
    // The step response ramps at the integrator's gain a0 / b0 per N m per s.
    let (t1, y1) = (
        data.step[data.step.len() - 1][0],
        data.step[data.step.len() - 1][1],
    );
    let (t0, y0) = (
        data.step[data.step.len() - 200][0],
        data.step[data.step.len() - 200][1],
    );
    let slope = (y1 - y0) / (t1 - t0);
    assert!(
        (slope - A[0] / B[0]).abs() < 1e-3 * A[0] / B[0],
        "slope {slope}"
    );
    h.run_steps(2);
    h.snapshot("motor_view");
}

#[test]
fn sysid_view_runs_the_chirp_test_and_fits_near_the_table_iii_poles() {
    let mut h = harness(View::Sysid);
    h.run_steps(2);
    let fitted = {
        let run = sysid_run(&h);
        assert_eq!(run.session.source, DataSource::Simulated);
        let fit = run.fitted().unwrap();
        fit.result
            .model
            .poles
            .iter()
            .map(|p| Complex64::new(p.re, p.im))
            .collect::<Vec<_>>()
    };
    let err = worst(&table_iii_poles(), &fitted);
    assert!(err < 2e-3, "chain pole error {err}");
    h.get_by_label_contains("Fit: 4 poles");
    h.snapshot("sysid_view");
    // Three poles cannot follow the data: the error reported grows.
    let rms4 = fit_rms(&h);
    let mut settings = h.state().persisted().sysid.clone();
    settings.fit.poles = 3;
    h.state_mut().run_commands([
        AppCommand::SetSysidSettings(Box::new(settings)),
        AppCommand::Sysid(SysidCommand::Refit),
    ]);
    assert!(fit_rms(&h) > 10.0 * rms4);
    // The exported JSON carries the poles.
    let json: serde_json::Value =
        serde_json::from_str(&sysid_run(&h).report().unwrap().to_json()).unwrap();
    assert_eq!(json["poles"].as_array().unwrap().len(), 3);
}

fn sysid_run<'a>(h: &'a Harness<'static, StewartApp>) -> &'a SysidRun {
    h.state().sessions.sysid.as_ref().unwrap().as_ref().unwrap()
}

fn fit_rms(h: &Harness<'static, StewartApp>) -> f64 {
    sysid_run(h).fitted().unwrap().result.rms_error
}

fn load(h: &mut Harness<'static, StewartApp>, name: &str, text: &str) {
    h.state_mut().run_commands([AppCommand::LoadText {
        name: name.to_owned(),
        text: text.to_owned(),
    }]);
}

/// Runs the chirp test with these settings, as the view's button does; the notice it left, if any.
fn run_with(
    h: &mut Harness<'static, StewartApp>,
    settings: stewart_model::sysid::SysidSettings,
) -> Option<String> {
    let before = h.state().notices().len();
    h.state_mut().run_commands([
        AppCommand::SetSysidSettings(Box::new(settings)),
        AppCommand::Sysid(SysidCommand::Run),
    ]);
    (h.state().notices().len() > before)
        .then(|| h.state().notices().last().cloned().unwrap_or_default())
}

#[test]
fn a_broken_csv_keeps_the_run_and_names_its_line_and_response_data_are_fitted() {
    let mut h = harness(View::Sysid);
    h.run_steps(1);
    load(&mut h, "pasted text", "t,input,output\n0,1,2\n0.001,x,3\n");
    let notice = h.state().notices().last().cloned().unwrap_or_default();
    assert!(notice.contains("line 3"), "{notice}");
    assert_eq!(sysid_run(&h).session.source, DataSource::Simulated);
    // A test too long for the page is refused with a sentence; the run shown stays.
    let good = h.state().persisted().sysid.clone();
    let mut long = good.clone();
    long.chirp.duration_s = 600.0;
    long.chirp.sample_rate_hz = 20_000.0;
    let e = run_with(&mut h, long).unwrap();
    assert!(e.contains("samples"), "{e}");
    assert_eq!(sysid_run(&h).session.source, DataSource::Simulated);
    // So is an aliasing chirp (f1 above half the rate), with the model's message.
    let mut alias = good.clone();
    alias.chirp.f1_hz = 1500.0;
    let e = run_with(&mut h, alias).unwrap();
    assert!(e.contains("f1_hz"), "{e}");
    assert_eq!(sysid_run(&h).session.source, DataSource::Simulated);
    h.state_mut()
        .run_commands([AppCommand::SetSysidSettings(Box::new(good))]);
    // Table III sampled directly, as frequency_hz,re,im: fitted to the printed poles.
    let mut csv = String::from("frequency_hz,re,im\n");
    for i in 0..300 {
        let f = 10f64.powf(-2.0 + 5.0 * f64::from(i) / 299.0);
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        let hval = (((s * A[3] + A[2]) * s + A[1]) * s + A[0])
            / ((((s + B[2]) * s + B[1]) * s + B[0]) * s);
        csv.push_str(&format!("{f},{},{}\n", hval.re, hval.im));
    }
    load(&mut h, "dropped t3.csv", &csv);
    h.run_steps(2);
    assert_eq!(h.state().persisted().view, View::Sysid);
    let run = sysid_run(&h);
    assert_eq!(run.session.source, DataSource::Response);
    let fit = run.fitted().unwrap();
    let fitted: Vec<Complex64> = fit
        .result
        .model
        .poles
        .iter()
        .map(|p| Complex64::new(p.re, p.im))
        .collect();
    let err = worst(&table_iii_poles(), &fitted);
    assert!(err < 1e-8, "pole error {err:e}");
}

/// An identification whose settings changed since it ran says which, and a new estimate makes
/// it current again; a simulated run whose chirp test changed says so too.
#[test]
fn an_identification_with_changed_settings_says_which() {
    const STALE: &str = "This identification was computed before";
    let mut h = harness(View::Sysid);
    h.run_steps(2);
    assert!(h.query_by_label_contains(STALE).is_none());
    let mut s = h.state().persisted().sysid.clone();
    s.welch.overlap = 0.25;
    h.state_mut()
        .run_commands([AppCommand::SetSysidSettings(Box::new(s.clone()))]);
    h.run_steps(2);
    let _ = h.get_by_label_contains("the estimate's settings");
    h.state_mut()
        .run_commands([AppCommand::Sysid(SysidCommand::Reestimate)]);
    h.run_steps(2);
    assert!(h.query_by_label_contains(STALE).is_none());
    s.chirp.seed += 1;
    h.state_mut()
        .run_commands([AppCommand::SetSysidSettings(Box::new(s))]);
    h.run_steps(2);
    let _ = h.get_by_label_contains("the chirp test's settings");
}
