//! Calibration against values computed another way: the exact simulator, finite differences,
//! known true values, the coverage of the reported standard errors, and closed-form damping.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use stewart_model::calibrate::synth::{
    Experiment, TestForce, synthesize_frequency, synthesize_time,
};
use stewart_model::calibrate::{
    CalibrationSettings, Channel, Measurement, Method, TimeRecord, calibrate, model,
};
use stewart_model::input::InputSignal;
use stewart_model::{ParamName, Parameters};

fn truth() -> Parameters {
    let mut p = Parameters::paper();
    p.c1_n_s_per_m = 2.2e4;
    p.k4_n_per_m = 6.1e4;
    p
}

fn chirp_experiment(noise: f64, seed: u64, samples: usize) -> Experiment {
    Experiment {
        force: TestForce::Signal {
            signal: InputSignal::Chirp {
                amplitude_n: 1000.0,
                f0_hz: 1.0,
                f1_hz: 30.0,
                duration_s: 0.8 * samples as f64 * 1e-3,
                sweep: Default::default(),
            },
        },
        dt_s: 1e-3,
        t_end_s: (samples - 1) as f64 * 1e-3,
        outputs: vec![Channel::X1, Channel::A1],
        noise_fraction: noise,
        noise: Vec::new(),
        seed,
    }
}

/// The calibration's own propagation (first-order hold, 8x8 exponential) against the simulator's.
#[test]
fn the_model_equals_the_simulator() {
    let p = truth();
    for force in [
        TestForce::Release { force_n: 1000.0 },
        chirp_experiment(0.0, 1, 500).force,
    ] {
        let exp = Experiment {
            force,
            outputs: Channel::ALL.to_vec(),
            noise_fraction: 0.0,
            t_end_s: 0.5,
            ..Experiment::default()
        };
        let (rec, _) = synthesize_time(&p, &exp).unwrap();
        let pred = model::predict_time(&p, &rec, &[], false).unwrap();
        for (ci, (c, y)) in rec.channels.iter().enumerate() {
            let scale = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for k in 0..y.len() {
                let err = (pred.outputs[ci][k] - y[k]).abs();
                assert!(
                    err <= 1e-9 * scale,
                    "{c} sample {k}: {} vs {} (scale {scale})",
                    pred.outputs[ci][k],
                    y[k]
                );
            }
        }
    }
}

/// Analytic sensitivities against central differences in ln p, every parameter and channel.
#[test]
fn sensitivities_equal_finite_differences() {
    let p = truth();
    let exp = Experiment {
        outputs: Channel::ALL.to_vec(),
        noise_fraction: 0.0,
        t_end_s: 0.3,
        ..chirp_experiment(0.0, 1, 301)
    };
    let (rec, _) = synthesize_time(&p, &exp).unwrap();
    let free = ParamName::ALL.to_vec();
    let pred = model::predict_time(&p, &rec, &free, true).unwrap();
    for (j, name) in free.iter().enumerate() {
        // Central differences with Richardson extrapolation (truncation O(h^4)): the local modes'
        // phase moves fast with their masses and stiffnesses late in the record.
        let h = 2e-4;
        let shifted = |s: f64| {
            let mut q = p;
            *q.get_mut(*name) *= (s * h).exp();
            model::predict_time(&q, &rec, &[], false).unwrap().outputs
        };
        let (up, down, up2, down2) = (shifted(1.0), shifted(-1.0), shifted(0.5), shifted(-0.5));
        for (ci, (c, _)) in rec.channels.iter().enumerate() {
            // A sensitivity the code computes as all zero is not skipped: there the differences
            // must sit at their floor.
            let scale = pred.sensitivities[ci][j]
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            // The differences' floor: the propagators' rounding (about 1e-12 of the output) over h.
            let out_scale = pred.outputs[ci].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let floor = 1e-12 * out_scale / h;
            for k in 0..rec.t_s.len() {
                let coarse = (up[ci][k] - down[ci][k]) / (2.0 * h);
                let fine = (up2[ci][k] - down2[ci][k]) / h;
                let fd = (4.0 * fine - coarse) / 3.0;
                let err = (fd - pred.sensitivities[ci][j][k]).abs();
                assert!(
                    err <= 1e-5 * scale + floor,
                    "d {c} / d ln {name} at sample {k}: {} vs {fd}",
                    pred.sensitivities[ci][j][k]
                );
            }
        }
        // The frequency response's sensitivities likewise.
        for c in [
            Channel::X1,
            Channel::X3,
            Channel::A2,
            Channel::V1,
            Channel::FSensor,
        ] {
            for f in [1.0, 4.3, 40.0, 300.0] {
                let w = std::f64::consts::TAU * f;
                let (hm, d) = model::response_with_sensitivities(&p, c, w, &free).unwrap();
                let hf = 1e-6;
                let at = |s: f64| {
                    let mut q = p;
                    *q.get_mut(*name) *= (s * hf).exp();
                    model::response_with_sensitivities(&q, c, w, &[]).unwrap().0
                };
                let fd = (at(1.0) - at(-1.0)) / (2.0 * hf);
                assert!(
                    (fd - d[j]).norm() <= 1e-6 * hm.norm().max(d[j].norm()),
                    "FRF d {c} / d ln {name} at {f} Hz: {} vs {fd}",
                    d[j]
                );
            }
        }
    }
}

/// Noise-free data: the true c1 and k4 come back to 1e-7 from starts 40 % off.
#[test]
fn recovers_true_values_from_exact_data() {
    let p = truth();
    let (rec, _) = synthesize_time(&p, &chirp_experiment(0.0, 1, 1000)).unwrap();
    let mut start = Parameters::paper();
    start.c1_n_s_per_m = 1.3e4;
    start.k4_n_per_m = 4.0e4;
    let settings = CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        noise: vec![(Channel::X1, 1e-9), (Channel::A1, 1e-6)],
        ..Default::default()
    };
    let r = calibrate(&start, &Measurement::Time(rec), &settings).unwrap();
    assert!(r.converged, "{r:?}");
    for (name, value) in [("c1", p.c1_n_s_per_m), ("k4", p.k4_n_per_m)] {
        let e = r.parameters[name].estimate.unwrap();
        assert!((e / value - 1.0).abs() < 1e-7, "{name}: {e} vs {value}");
    }
    // The frequency response, exact: the same.
    let frf = synthesize_frequency(&p, Channel::X1, 0.5, 200.0, 120, 0.0, 1).unwrap();
    let r = calibrate(&start, &Measurement::Frequency(frf), &settings_frf()).unwrap();
    for (name, value) in [("c1", p.c1_n_s_per_m), ("k4", p.k4_n_per_m)] {
        let e = r.parameters[name].estimate.unwrap();
        assert!((e / value - 1.0).abs() < 1e-7, "FRF {name}: {e} vs {value}");
    }
}

fn settings_frf() -> CalibrationSettings {
    CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        noise: vec![(Channel::X1, 1e-9)],
        ..Default::default()
    }
}

/// Over 200 noise seeds the true values lie within one reported standard error in 60-76 % of the
/// fits and within two in 92-98 % (Gaussian: 68 % and 95 %); the only warnings are the model
/// check's false alarms, at most 16 (8 %; its rate is at most 5 %).
#[test]
fn standard_errors_are_honest() {
    let p = truth();
    let mut start = Parameters::paper();
    start.c1_n_s_per_m = 1.5e4;
    start.k4_n_per_m = 5.0e4;
    let settings = CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        ..Default::default()
    };
    let seeds = 200;
    let (mut within1, mut within2) = ([0usize; 2], [0usize; 2]);
    let mut alarms = 0;
    for seed in 0..seeds {
        let (rec, _) = synthesize_time(&p, &chirp_experiment(0.05, 1000 + seed, 400)).unwrap();
        let r = calibrate(&start, &Measurement::Time(rec), &settings).unwrap();
        let rejects = r.model_check.as_ref().is_some_and(|c| c.rejects);
        alarms += usize::from(rejects);
        // A false alarm says so in two sentences; nothing else may be said.
        let others = r.warnings.len() - if rejects { 2 } else { 0 };
        assert!(r.converged && others == 0, "seed {seed}: {:?}", r.warnings);
        for (i, (name, value)) in [("c1", p.c1_n_s_per_m), ("k4", p.k4_n_per_m)]
            .into_iter()
            .enumerate()
        {
            let e = &r.parameters[name];
            let z = (e.estimate.unwrap() - value).abs() / e.std_error.unwrap();
            within1[i] += usize::from(z <= 1.0);
            within2[i] += usize::from(z <= 2.0);
        }
    }
    assert!(alarms <= 16, "{alarms} false alarms in {seeds}");
    for i in 0..2 {
        let (f1, f2) = (
            within1[i] as f64 / seeds as f64,
            within2[i] as f64 / seeds as f64,
        );
        assert!(
            (0.60..=0.76).contains(&f1),
            "parameter {i}: within 1 SE in {f1}"
        );
        assert!(
            (0.92..=0.98).contains(&f2),
            "parameter {i}: within 2 SE in {f2}"
        );
    }
}

/// k1 and k4 seen through x1: the upper stack is nearly rigid (k2, k3 are hundreds of times
/// stiffer), so the two springs act in parallel and only k1 + k4 is determined; neither is reported.
#[test]
fn an_unidentifiable_pair_is_reported() {
    let p = truth();
    let exp = Experiment {
        outputs: vec![Channel::X1],
        noise_fraction: 0.01,
        dt_s: 2e-3,
        t_end_s: 2.0,
        ..Experiment::default()
    };
    let (rec, _) = synthesize_time(&p, &exp).unwrap();
    let settings = CalibrationSettings {
        free: vec![ParamName::K1, ParamName::K4],
        ..Default::default()
    };
    let r = calibrate(&p, &Measurement::Time(rec), &settings).unwrap();
    assert!(
        r.parameters["k1"].estimate.is_none() && r.parameters["k4"].estimate.is_none(),
        "{r:?}"
    );
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("k1") && w.contains("k4")),
        "{:?}",
        r.warnings
    );
    // The same data determine c1 alone.
    let ok = calibrate(
        &p,
        &Measurement::Time(synthesize_time(&p, &exp).unwrap().0),
        &CalibrationSettings::default(),
    )
    .unwrap();
    assert!(
        ok.parameters["c1"].estimate.is_some() && ok.warnings.is_empty(),
        "{:?}",
        ok.warnings
    );
}

/// The quick methods on the three-mass model: c1 within 1 % of the truth (mode 1 is nearly a
/// single mode: the others are two decades up).
#[test]
fn quick_methods_find_c1_on_the_three_mass_model() {
    // Light damping (zeta1 about 0.04): the half-power formula's own error grows as zeta^2.
    let mut p = truth();
    p.c1_n_s_per_m = 5e3;
    let exp = Experiment {
        outputs: vec![Channel::X1],
        noise_fraction: 0.0,
        t_end_s: 3.0,
        ..Experiment::default()
    };
    let (rec, _) = synthesize_time(&p, &exp).unwrap();
    let mut start = p;
    start.c1_n_s_per_m = 1e4;
    let settings = CalibrationSettings {
        method: Method::LogDecrement,
        ..Default::default()
    };
    let r = calibrate(&start, &Measurement::Time(rec), &settings).unwrap();
    let c1 = r.parameters["c1"].estimate.unwrap();
    assert!(
        (c1 / p.c1_n_s_per_m - 1.0).abs() < 0.01,
        "log decrement: {c1}"
    );
    let frf = synthesize_frequency(&p, Channel::X1, 2.0, 8.0, 400, 0.0, 1).unwrap();
    for method in [Method::HalfPower, Method::Circle] {
        let settings = CalibrationSettings {
            method,
            ..Default::default()
        };
        let r = calibrate(&start, &Measurement::Frequency(frf.clone()), &settings).unwrap();
        let c1 = r.parameters["c1"].estimate.unwrap();
        assert!((c1 / p.c1_n_s_per_m - 1.0).abs() < 0.01, "{method:?}: {c1}");
    }
}

/// Review findings: an exact fit (zero residual) with three free parameters neither hangs nor
/// calls them undetermined; a start at the top of the allowed range works; wrong given noise
/// levels are said to be wrong; the log decrement reads a release whose measured Fa is noisy.
#[test]
fn edge_cases_found_in_review() {
    let p = truth();
    let frf = synthesize_frequency(&p, Channel::X1, 1.0, 100.0, 200, 0.0, 1).unwrap();
    let settings = CalibrationSettings {
        free: vec![ParamName::K1, ParamName::K4, ParamName::C1],
        ..Default::default()
    };
    let r = calibrate(&p, &Measurement::Frequency(frf), &settings).unwrap();
    for name in ["k1", "k4", "c1"] {
        let e = &r.parameters[name];
        assert!(
            (e.estimate.unwrap() / e.initial - 1.0).abs() < 1e-9,
            "{name}: {e:?}"
        );
    }
    assert!(
        !r.warnings.iter().any(|w| w.contains("do not depend")),
        "{:?}",
        r.warnings
    );
    // A start at 1e13 (the top of the range): exp(ln 1e13) must not fall outside it.
    let mut stiff = p;
    stiff.k2_n_per_m = 1e13;
    let (rec, _) = synthesize_time(&stiff, &chirp_experiment(0.01, 3, 400)).unwrap();
    let r = calibrate(
        &stiff,
        &Measurement::Time(rec),
        &CalibrationSettings {
            free: vec![ParamName::K2, ParamName::C1],
            ..Default::default()
        },
    );
    assert!(r.is_ok(), "{r:?}");
    // Given noise ten times too small: said so.
    let (rec, sig) = synthesize_time(&p, &chirp_experiment(0.02, 4, 400)).unwrap();
    let noise = vec![(Channel::X1, sig[0] / 10.0), (Channel::A1, sig[1] / 10.0)];
    let r = calibrate(
        &p,
        &Measurement::Time(rec),
        &CalibrationSettings {
            free: vec![ParamName::C1],
            noise,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("given noise levels do not match")),
        "{:?}",
        r.warnings
    );
    // A release whose measured Fa carries load-cell noise at every sample.
    let mut lightly = p;
    lightly.c1_n_s_per_m = 5e3;
    let exp = Experiment {
        outputs: vec![Channel::X1],
        noise_fraction: 0.0,
        t_end_s: 3.0,
        ..Experiment::default()
    };
    let (mut rec, _) = synthesize_time(&lightly, &exp).unwrap();
    for (k, f) in rec.fa_n.iter_mut().enumerate() {
        *f += if k % 2 == 0 { 0.5 } else { -0.5 };
    }
    let r = calibrate(
        &p,
        &Measurement::Time(rec),
        &CalibrationSettings {
            method: Method::LogDecrement,
            ..Default::default()
        },
    )
    .unwrap();
    let c1 = r.parameters["c1"].estimate.unwrap();
    assert!((c1 / 5e3 - 1.0).abs() < 0.02, "{c1}");
}

/// Bad files: each error names its line.
#[test]
fn bad_files_name_the_line() {
    let cases = [
        ("t,Fa,x1\n0,0,0\n0.001,0,1e-6\n0.001,0,2e-6\n", "line 4"),
        ("t,Fa,x1\n0,0,0\n0.001,0,NaN\n", "line 3"),
        ("t,Fa,x1\n0,0,0\n0.001,0\n", "line 3"),
        ("t,Fa,x9\n0,0,0\n", "line 1"),
        ("t,x1\n0,0\n", "line 1"),
        (
            "t,Fa,x1\n0,0,0\n0.001,0,0\n0.003,0,0\n0.004,0,0\n",
            "line 4",
        ),
        ("t,Fa,x1\n0,0,0\n0.001,abc,0\n", "line 3"),
    ];
    for (text, line) in cases {
        let e = TimeRecord::from_csv(text).unwrap_err().to_string();
        assert!(e.contains(line), "{text:?}: {e}");
    }
    let e = Measurement::from_csv("frequency_hz,re,im\n1,1,0\n0.5,1,0\n", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3"), "{e}");
}

mod hostile_input {
    use proptest::prelude::*;
    use stewart_model::calibrate::{CalibrationSettings, Measurement, Method, calibrate};
    use stewart_model::{ParamName, Parameters};

    fn field() -> impl Strategy<Value = String> {
        prop_oneof![
            Just("NaN".to_owned()),
            Just("inf".to_owned()),
            Just("".to_owned()),
            Just("1e308".to_owned()),
            Just("-0".to_owned()),
            Just("abc".to_owned()),
            (-1e3f64..1e3).prop_map(|v| v.to_string()),
            (0u32..50).prop_map(|k| (f64::from(k) * 1e-3).to_string()),
        ]
    }

    /// Finite values up to `scale`, and hostile ones: huge, tiny, zero.
    fn hostile(scale: f64) -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -scale..scale,
            1 => Just(1e300),
            1 => Just(-1e300),
            1 => Just(1e-300),
            1 => Just(0.0),
        ]
    }

    proptest! {
        #![proptest_config(crate::proptest_config(300))]
        /// Any text, and any mix of good and bad fields under a valid header, is read or refused
        /// with an error: never a panic. What is accepted calibrates or errors, never panics.
        #[test]
        fn no_csv_panics(
            header in prop_oneof![Just("t,Fa,x1"), Just("t,Fa,x1,a1,f_sensor"), Just("frequency_hz,re,im"), Just("frequency_hz,magnitude,phase_deg"), Just("t,x1"), Just("")],
            rows in proptest::collection::vec(proptest::collection::vec(field(), 0..6), 0..40),
            junk in ".{0,200}",
            method in 0usize..4,
        ) {
            let mut text = format!("{header}\n");
            for r in &rows {
                text.push_str(&r.join(","));
                text.push('\n');
            }
            let _ = Measurement::from_csv(&junk, None);
            if let Ok(data) = Measurement::from_csv(&text, None) {
                let settings = CalibrationSettings {
                    method: Method::ALL[method],
                    free: vec![ParamName::C1, ParamName::K4],
                    ..Default::default()
                };
                let _ = calibrate(&Parameters::paper(), &data, &settings);
            }
        }

        /// Uniformly sampled records of arbitrary finite values (hostile magnitudes among them:
        /// 1e300, 1e-300, zeros), any free set and method: a report whose every number is finite
        /// (estimates, standard errors, correlations within +-1, residuals, noise levels, the model
        /// check's statistics and p-values in [0, 1]) or an error, never a panic.
        #[test]
        fn no_calibration_panics(
            values in proptest::collection::vec((hostile(1e4), hostile(1e-2), hostile(1e3)), 8..60),
            free_mask in 1u8..=255,
            method in 0usize..4,
            dt in prop_oneof![Just(1e-3), Just(1e-5), Just(0.5)],
        ) {
            let mut text = String::from("t,Fa,x1,a1\n");
            for (k, (f, x, a)) in values.iter().enumerate() {
                text.push_str(&format!("{},{f},{x},{a}\n", k as f64 * dt));
            }
            // A value whose square overflows is refused by name when read; the rest calibrate.
            let huge = values.iter().any(|(f, x, a)| [f, x, a].iter().any(|v| v.abs() > 1e100));
            let data = match Measurement::from_csv(&text, None) {
                Ok(d) => {
                    prop_assert!(!huge, "a value beyond 1e100 was read");
                    d
                }
                Err(e) => {
                    let e = e.to_string();
                    prop_assert!(huge && e.contains("sample") && e.contains("1e100"), "{e}");
                    return Ok(());
                }
            };
            let free: Vec<ParamName> = ParamName::ALL.into_iter().enumerate().filter(|(i, _)| free_mask & (1 << i) != 0).map(|(_, p)| p).collect();
            let settings = CalibrationSettings { method: Method::ALL[method], free, max_iterations: 30, ..Default::default() };
            let result = calibrate(&Parameters::paper(), &data, &settings);
            if let Ok(r) = result {
                // Every optimum inside the bounds: 1000 times either side of the start.
                for e in r.parameters.values() {
                    prop_assert!(e.best_fit >= e.initial * 0.999e-3 && e.best_fit <= e.initial * 1.001e3, "{e:?}");
                    for v in [e.estimate, e.std_error, e.std_error_white, e.std_error_robust].into_iter().flatten() {
                        prop_assert!(v.is_finite(), "{e:?}");
                    }
                }
                for c in r.correlation.iter().flatten().flatten() {
                    prop_assert!(c.is_finite() && c.abs() <= 1.0 + 1e-9, "correlation {c}");
                }
                for v in r.rms_residual.values().chain(r.noise.values()) {
                    prop_assert!(v.is_finite(), "{:?} {:?}", r.rms_residual, r.noise);
                }
                if let Some(check) = &r.model_check {
                    for c in &check.channels {
                        prop_assert!(c.ljung_box_q.is_finite() || c.ljung_box_q == f64::INFINITY, "{c:?}");
                        for p in [c.ljung_box_p, c.input_cross_correlation_p] {
                            prop_assert!((0.0..=1.0).contains(&p), "p-value {p}");
                        }
                    }
                }
                prop_assert!(r.calibrated.validate().is_ok());
            }
        }
    }
}

/// The receptance `Z(w)^-1 e1` of the three masses, `Z = K - w^2 M + j w C`, by Cramer's rule
/// from matrices written here from the equations (not the engine's).
fn cramer_receptance(p: &Parameters, w: f64) -> [num_complex::Complex64; 3] {
    use num_complex::Complex64 as C;
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let z = [
        [
            C::new(k1 + k2 - w * w * p.m1_kg, w * p.c1_n_s_per_m),
            C::new(-k2, 0.0),
            C::new(0.0, 0.0),
        ],
        [
            C::new(-k2, 0.0),
            C::new(k2 + k3 - w * w * p.m2_kg, 0.0),
            C::new(-k3, 0.0),
        ],
        [
            C::new(0.0, 0.0),
            C::new(-k3, 0.0),
            C::new(k3 + k4 - w * w * p.m3_kg, 0.0),
        ],
    ];
    let c11 = z[1][1] * z[2][2] - z[1][2] * z[2][1];
    let c12 = -(z[1][0] * z[2][2] - z[1][2] * z[2][0]);
    let c13 = z[1][0] * z[2][1] - z[1][1] * z[2][0];
    let det = z[0][0] * c11 + z[0][1] * c12 + z[0][2] * c13;
    // x = adj(Z) e1 / det: the first column of the adjugate is the first row's cofactors.
    [c11 / det, c12 / det, c13 / det]
}

/// The frequency response of every one of the ten outputs (x, v, a of each mass, the sensor
/// force) against Cramer's receptance times 1, j w, -w^2 or k2 (x1 - x2), to 1e-12 of its
/// magnitude, over 1 to 1000 Hz; and c1 and k4 recovered from a receptance made that other way
/// (to 1e-6, no noise).
#[test]
fn every_frequency_response_equals_the_cramer_receptance() {
    use num_complex::Complex64;
    use stewart_model::calibrate::FrequencyRecord;
    use stewart_model::calibrate::data::ChannelKind;
    let p = truth();
    for f in [1.0, 4.3, 17.0, 60.0, 208.0, 470.0, 1000.0] {
        let w = std::f64::consts::TAU * f;
        let x = cramer_receptance(&p, w);
        for c in Channel::ALL {
            let want = match c.kind() {
                ChannelKind::Displacement(i) => x[i],
                ChannelKind::Velocity(i) => x[i] * Complex64::new(0.0, w),
                ChannelKind::Acceleration(i) => x[i] * (-w * w),
                ChannelKind::SensorForce => (x[0] - x[1]) * p.k2_n_per_m,
            };
            let (got, _) = model::response_with_sensitivities(&p, c, w, &[]).unwrap();
            assert!(
                (got - want).norm() <= 1e-12 * want.norm(),
                "{c} at {f} Hz: {got} against {want}"
            );
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let frequency_hz: Vec<f64> = (0..120)
        .map(|i| 10f64.powf(i as f64 / 119.0 * 2.7))
        .collect();
    let record = FrequencyRecord {
        output: Channel::X1,
        response: frequency_hz
            .iter()
            .map(|f| cramer_receptance(&p, std::f64::consts::TAU * f)[0])
            .collect(),
        frequency_hz,
    };
    let settings = CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        ..Default::default()
    };
    let report = calibrate(
        &Parameters::paper(),
        &Measurement::Frequency(record),
        &settings,
    )
    .unwrap();
    for name in [ParamName::C1, ParamName::K4] {
        let e = report.parameters[name.as_str()].best_fit;
        assert!(
            (e / p.get(name) - 1.0).abs() < 1e-6,
            "{name}: {e} against {}",
            p.get(name)
        );
    }
}
