//! The calibration's model check against data made here by the test's own simulation: the
//! paper's three masses (correct-model data) or the same with an unmodelled 5 kg on a 5e5 N/m
//! spring hanging from m1 (a 50 Hz mode the model does not have); Fa held at 1 kN for 0.1 s then
//! let go, 1 kHz for 3 s, x1 and a1 with 1 % noise, the first-order hold the calibration assumes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng as _;
use rand_distr::{Distribution, Normal};
use stewart_model::calibrate::{
    CalibrationReport, CalibrationSettings, Channel, Measurement, TimeRecord, calibrate,
};
use stewart_model::{ParamName, Parameters};

const HIDDEN_MASS_KG: f64 = 5.0;
const HIDDEN_SPRING_N_PER_M: f64 = 5e5;

/// The four-mass system `M x'' + C x' + K x = e1 Fa` (the fourth mass on `k5` from m1; `k5 = 0`
/// leaves the paper's three), as first-order matrices.
fn four_mass(p: &Parameters, k5: f64) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg, HIDDEN_MASS_KG];
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let k = DMatrix::from_row_slice(
        4,
        4,
        &[
            k1 + k2 + k5,
            -k2,
            0.0,
            -k5,
            -k2,
            k2 + k3,
            -k3,
            0.0,
            0.0,
            -k3,
            k3 + k4,
            0.0,
            -k5,
            0.0,
            0.0,
            k5,
        ],
    );
    let mut a = DMatrix::zeros(8, 8);
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
        for j in 0..4 {
            a[(4 + i, j)] = -k[(i, j)] / m[i];
        }
    }
    a[(4, 4)] = -p.c1_n_s_per_m / m[0];
    let mut b = DVector::zeros(8);
    b[4] = 1.0 / m[0];
    (a, k, b)
}

/// The record, simulated exactly under a first-order hold on Fa from the static state, with
/// 1 % noise (of each channel's spread) drawn from `seed`.
fn record(p: &Parameters, k5: f64, seed: u64) -> TimeRecord {
    let (a, k, b) = four_mass(p, k5);
    let (dt, n) = (1e-3, 3001);
    let fa: Vec<f64> = (0..n).map(|i| if i < 100 { 1000.0 } else { 0.0 }).collect();
    // z = (s, F, slope): F' = slope.
    let mut aug = DMatrix::zeros(10, 10);
    aug.view_mut((0, 0), (8, 8)).copy_from(&a);
    aug.view_mut((0, 8), (8, 1)).copy_from(&b);
    aug[(8, 9)] = 1.0;
    let e = (aug * dt).exp();
    let k_used = if k5 > 0.0 {
        k.clone()
    } else {
        k.view((0, 0), (3, 3)).into_owned()
    };
    let dim = k_used.nrows();
    let mut rhs = DVector::zeros(dim);
    rhs[0] = fa[0];
    let x0 = k_used.lu().solve(&rhs).unwrap();
    let mut s = DVector::zeros(8);
    for i in 0..dim {
        s[i] = x0[i];
    }
    let (mut x1, mut a1) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        x1.push(s[0]);
        a1.push((a.row(4) * &s)[0] + b[4] * fa[i]);
        if i + 1 < n {
            let mut z = DVector::zeros(10);
            z.rows_mut(0, 8).copy_from(&s);
            z[8] = fa[i];
            z[9] = (fa[i + 1] - fa[i]) / dt;
            s = (&e * z).rows(0, 8).into_owned();
        }
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for y in [&mut x1, &mut a1] {
        #[allow(clippy::cast_precision_loss)]
        let mean = y.iter().sum::<f64>() / n as f64;
        #[allow(clippy::cast_precision_loss)]
        let spread = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let noise = Normal::new(0.0, 0.01 * spread).unwrap();
        for v in y.iter_mut() {
            *v += noise.sample(&mut rng);
        }
    }
    #[allow(clippy::cast_precision_loss)]
    TimeRecord {
        t_s: (0..n).map(|i| i as f64 * dt).collect(),
        fa_n: fa,
        channels: vec![(Channel::X1, x1), (Channel::A1, a1)],
    }
}

fn fit(data: TimeRecord) -> CalibrationReport {
    let settings = CalibrationSettings {
        free: vec![ParamName::C1, ParamName::K4],
        ..Default::default()
    };
    calibrate(&Parameters::paper(), &Measurement::Time(data), &settings).unwrap()
}

/// The four-mass system's mode nearest 50 Hz [Hz], from its own eigenvalues.
fn hidden_mode_hz(p: &Parameters) -> f64 {
    let (a, _, _) = four_mass(p, HIDDEN_SPRING_N_PER_M);
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.im.abs() / std::f64::consts::TAU)
        .min_by(|x, y| (x - 50.0).abs().total_cmp(&(y - 50.0).abs()))
        .unwrap()
}

/// Correct-model data: over 100 seeds the check raises a false alarm at most 8 times (at 5 %),
/// and the standard errors it shows (the white ones when it passes) cover the true k4 within
/// 1.96 of them in at least 88 (nominal 95); a missing mode is claimed at most once.
#[test]
fn the_model_check_keeps_its_false_alarm_rate_on_correct_data() {
    let p = Parameters::paper();
    let (mut alarms, mut covered, mut claims) = (0, 0, 0);
    for seed in 0..100 {
        let r = fit(record(&p, 0.0, seed));
        let check = r.model_check.as_ref().unwrap();
        if check.rejects {
            alarms += 1;
        }
        if r.missing_mode.as_ref().is_some_and(|m| m.explains) {
            claims += 1;
        }
        let k4 = &r.parameters["k4"];
        if (k4.estimate.unwrap() - p.k4_n_per_m).abs() <= 1.96 * k4.std_error.unwrap() {
            covered += 1;
        }
    }
    assert!(alarms <= 8, "{alarms} false alarms in 100");
    assert!(claims <= 1, "a missing mode claimed in {claims} of 100");
    assert!(covered >= 88, "k4 covered in {covered} of 100");
}

/// Data with the unmodelled 50 Hz mode: over 20 seeds the check rejects in at least 19 and
/// names a residual peak within 2 Hz of the hidden mode (from the four-mass eigenvalues) as a
/// mode the model does not have; the standard errors shown are the robust ones, above the white
/// ones. They do not cover the truth: the hidden mass biases k4 by about 6 %, some 35 robust
/// errors, through the model's own low modes, which no error bar can know. So the report says by
/// how much: refitted with a mode at the peak, it finds the hidden mass (within 10 % of 5 kg),
/// on m1, at its own frequency (1 %); the bias it reports is within 10 % of the estimate's
/// actual error, and the refitted k4 is within 3 of its standard errors of the truth in at least
/// 19 of 20.
#[test]
fn the_model_check_finds_the_unmodelled_mode() {
    let p = Parameters::paper();
    let mode = hidden_mode_hz(&p);
    assert!((mode - 50.0).abs() < 5.0, "{mode}");
    let (mut rejected, mut named, mut refit_covers) = (0, 0, 0);
    for seed in 0..20 {
        let r = fit(record(&p, HIDDEN_SPRING_N_PER_M, seed));
        let check = r.model_check.as_ref().unwrap();
        if check.rejects {
            rejected += 1;
        }
        if check.channels.iter().any(|c| {
            c.peaks
                .iter()
                .find(|pk| pk.model_mode_hz.is_none())
                .is_some_and(|pk| (pk.frequency_hz - mode).abs() < 2.0)
        }) {
            named += 1;
        }
        assert_eq!(r.standard_errors_shown, "robust");
        let k4 = &r.parameters["k4"];
        assert_eq!(k4.std_error, k4.std_error_robust);
        assert!(k4.std_error_robust.unwrap() > k4.std_error_white.unwrap());
        assert!(r.warnings.iter().any(|w| w.contains("may be biased")));
        // The refit with a mode at the peak: hung from m1, the hidden mass and its frequency
        // found, the bias it reports close to the three-mass estimate's actual error.
        let mm = r
            .missing_mode
            .as_ref()
            .expect("a refit with the missing mode");
        assert!(mm.explains, "seed {seed}: {mm:?}");
        assert_eq!(mm.attached_to, "m1");
        assert!(
            (mm.mass_kg / HIDDEN_MASS_KG - 1.0).abs() < 0.1,
            "seed {seed}: {mm:?}"
        );
        let own_hz = (HIDDEN_SPRING_N_PER_M / HIDDEN_MASS_KG).sqrt() / std::f64::consts::TAU;
        assert!(
            (mm.frequency_hz / own_hz - 1.0).abs() < 0.01,
            "seed {seed}: {mm:?}"
        );
        let error = k4.estimate.unwrap() - p.k4_n_per_m;
        assert!(
            (mm.bias["k4"] / error - 1.0).abs() < 0.1,
            "seed {seed}: bias {} against an actual error of {error}",
            mm.bias["k4"]
        );
        if (mm.refitted["k4"] - p.k4_n_per_m).abs() <= 3.0 * mm.refitted_std_error["k4"] {
            refit_covers += 1;
        }
        assert!(r.warnings.iter().any(|w| w.starts_with("Refitted with a")));
    }
    assert!(rejected >= 19, "rejected in {rejected} of 20");
    assert!(named >= 19, "the peak named in {named} of 20");
    assert!(
        refit_covers >= 19,
        "the refit covers k4 in {refit_covers} of 20"
    );
}

/// An unmodelled signal in its own band (a 50 Hz hum in a1, five times the noise, on
/// correct-model data): the check rejects and names its band as a signal the model does not
/// have (and a refit with a mode there does not explain it); the hum, far from the model's modes,
/// hardly biases the fit, and the robust errors shown
/// (above the white ones) cover the truth: k4 within 3 of them in at least 9 of 10 seeds.
#[test]
fn an_unmodelled_hum_is_named_and_the_robust_errors_cover_the_truth() {
    let p = Parameters::paper();
    let mut back = 0;
    for seed in 0..10 {
        let mut rec = record(&p, 0.0, seed);
        let a1 = &mut rec.channels[1].1;
        #[allow(clippy::cast_precision_loss)]
        let n = a1.len() as f64;
        let mean = a1.iter().sum::<f64>() / n;
        let spread = (a1.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        for (i, v) in a1.iter_mut().enumerate() {
            #[allow(clippy::cast_precision_loss)]
            let t = i as f64 * 1e-3;
            *v += 0.05 * spread * (std::f64::consts::TAU * 50.0 * t + 0.3).sin();
        }
        let r = fit(rec);
        let check = r.model_check.as_ref().unwrap();
        assert!(check.rejects, "seed {seed}");
        assert!(
            check
                .peak_bands_hz()
                .iter()
                .any(|(lo, hi)| *lo < 50.0 && *hi > 50.0),
            "seed {seed}: {:?}",
            check.peak_bands_hz()
        );
        // A hum is no mode: the refit with one at 50 Hz leaves the peak, and says so.
        if let Some(mm) = &r.missing_mode {
            assert!(!mm.explains, "seed {seed}: {mm:?}");
            assert!(r.warnings.iter().any(|w| w.contains("does not explain")));
        }
        let k4 = &r.parameters["k4"];
        let se = k4.std_error.unwrap();
        assert_eq!(k4.std_error, k4.std_error_robust);
        if (k4.estimate.unwrap() - p.k4_n_per_m).abs() <= 3.0 * se {
            back += 1;
        }
    }
    assert!(back >= 9, "back to the truth in {back} of 10");
}

/// The distributions the check's p-values come from, against printed tables: the chi-square
/// upper 5 % points for 1, 20 and 50 degrees of freedom (3.841, 31.410, 67.505), the 1 % point
/// for 20 (37.566), and the normal's two-sided 5 % and 1 % points (1.960, 2.576), each to 1e-3
/// relative of its tail.
#[test]
fn the_check_p_values_match_the_tables() {
    use stewart_model::calibrate::adequacy::{chi_square_sf, normal_two_sided};
    for (x, dof, tail) in [
        (3.841, 1.0, 0.05),
        (31.410, 20.0, 0.05),
        (67.505, 50.0, 0.05),
        (37.566, 20.0, 0.01),
    ] {
        let p = chi_square_sf(x, dof);
        assert!((p / tail - 1.0).abs() < 1e-3, "chi2({dof}) at {x}: {p}");
    }
    for (z, tail) in [(1.959_964, 0.05), (2.575_829, 0.01)] {
        let p = normal_two_sided(z);
        assert!((p / tail - 1.0).abs() < 1e-4, "normal at {z}: {p}");
    }
}

/// Issue 40, item 2 (its Ljung-Box part): `ljung_box` against statsmodels' `acorr_ljungbox` on
/// the fixed series `scripts/ljung_box_compare.py` wrote with its results
/// (`tests/model/reference/ljung_box.json`, statsmodels and numpy versions in the file): white
/// noise, AR(1) at 0.5 and 0.9 and a 50 Hz hum in noise, 500 samples, lags 1 to 40. Q to 1e-10
/// relative, p to 1e-8 relative or 1e-300 absolute (the tail of an AR(1) at 0.9 underflows).
#[test]
fn ljung_box_matches_statsmodels_on_the_committed_series() {
    use stewart_model::calibrate::adequacy::ljung_box;
    let text = include_str!("reference/ljung_box.json");
    let doc: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let x: Vec<f64> = case["series"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (i, lag) in case["lags"].as_array().unwrap().iter().enumerate() {
            let h = usize::try_from(lag.as_u64().unwrap()).unwrap();
            let (q, p) = ljung_box(&x, h);
            let q_ref = case["q"][i].as_f64().unwrap();
            let p_ref = case["p"][i].as_f64().unwrap();
            assert!(
                (q - q_ref).abs() <= 1e-10 * q_ref.abs(),
                "{name}, {h} lags: Q {q} against statsmodels' {q_ref}"
            );
            assert!(
                (p - p_ref).abs() <= 1e-8 * p_ref.abs() + 1e-300,
                "{name}, {h} lags: p {p} against statsmodels' {p_ref}"
            );
        }
    }
}
