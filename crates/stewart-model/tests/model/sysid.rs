//! System identification checks: vector fitting on systems with known poles, weighting, the
//! origin pole, noise and bad input; Welch H1 against closed forms and a direct DFT; the full
//! chirp -> estimate -> fit chain against the Table III model.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use num_complex::Complex64;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use stewart_model::input::ChirpSweep;
use stewart_model::motor::{TABLE_III_A, TABLE_III_B, TransferFunction, roots};
use stewart_model::sysid::chirp::{ChirpTest, Records};
use stewart_model::sysid::vectfit::{
    FitData, FitSettings, OriginPole, StartingPoles, Weighting, fit, order_scan,
};
use stewart_model::sysid::welch::{
    Detrend, WelchSettings, Window, estimate_h1, frequency_data_from_csv, frequency_data_to_csv,
};
use stewart_model::sysid::{Session, SysidSettings};

type R = Result<(), Box<dyn std::error::Error>>;

fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Samples of `sum r/(s-p) + d + s e` at j 2 pi f, evaluated directly.
fn pole_residue_data(poles: &[(Complex64, Complex64)], d: f64, e: f64, f: &[f64]) -> FitData {
    let response = f
        .iter()
        .map(|fh| {
            let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * fh);
            let mut v = Complex64::new(d, 0.0) + s * e;
            for (p, r) in poles {
                v += r / (s - p);
                if p.im != 0.0 {
                    v += r.conj() / (s - p.conj());
                }
            }
            v
        })
        .collect();
    FitData {
        frequency_hz: f.to_vec(),
        response,
    }
}

fn table_iii_data(f: &[f64]) -> FitData {
    let tf = TransferFunction::table_iii();
    FitData {
        frequency_hz: f.to_vec(),
        response: tf.frequency_response(f),
    }
}

/// The true poles of a list given with one member per complex pair, expanded.
fn expand(poles: &[(Complex64, Complex64)]) -> Vec<Complex64> {
    let mut out = Vec::new();
    for (p, _) in poles {
        out.push(*p);
        if p.im != 0.0 {
            out.push(p.conj());
        }
    }
    out
}

/// Largest relative distance from each true pole to the nearest fitted one (absolute below `floor`).
fn worst_pole_error(truth: &[Complex64], fitted: &[Complex64], floor: f64) -> f64 {
    assert_eq!(truth.len(), fitted.len(), "pole count");
    truth
        .iter()
        .map(|t| {
            let nearest = fitted
                .iter()
                .map(|p| (p - t).norm())
                .fold(f64::INFINITY, f64::min);
            nearest / t.norm().max(floor)
        })
        .fold(0.0, f64::max)
}

fn fitted_poles(result: &stewart_model::sysid::vectfit::FitResult) -> Vec<Complex64> {
    result.model.poles.iter().map(|p| (*p).into()).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn table_iii_noiseless_with_the_origin_prescribed_recovers_poles_and_coefficients_to_1e_8() -> R {
    let data = table_iii_data(&log_space(0.01, 1000.0, 400));
    let settings = FitSettings {
        poles: 4,
        origin: OriginPole::Prescribed,
        fit_constant: false,
        ..FitSettings::default()
    };
    let result = fit(&data, &settings)?;
    assert!(result.converged, "iterations {}", result.iterations);
    // Truth from the companion-matrix root finder, not from vector fitting.
    let mut truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    truth.push(Complex64::new(0.0, 0.0));
    let err = worst_pole_error(&truth, &fitted_poles(&result), 1.0);
    assert!(err < 1e-8, "pole error {err:e}");
    assert!(fitted_poles(&result).contains(&Complex64::new(0.0, 0.0)));
    let layout = result.model.table_layout();
    assert!(layout.origin_factor);
    assert_eq!(layout.a.len(), 4);
    assert_eq!(layout.b.len(), 4);
    for i in 0..4 {
        assert!(
            rel(layout.a[i], TABLE_III_A[i]) < 1e-8,
            "a{i}: {} vs {}",
            layout.a[i],
            TABLE_III_A[i]
        );
        assert!(
            rel(layout.b[i], TABLE_III_B[i]) < 1e-8,
            "b{i}: {} vs {}",
            layout.b[i],
            TABLE_III_B[i]
        );
    }
    assert!(result.rms_error < 1e-10, "rms {:e}", result.rms_error);
    Ok(())
}

#[test]
fn table_iii_noiseless_with_every_pole_free_finds_the_integrator() -> R {
    let data = table_iii_data(&log_space(0.01, 1000.0, 400));
    let result = fit(&data, &FitSettings::default())?;
    let poles = fitted_poles(&result);
    let origin = poles.iter().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
    assert!(origin < 1e-6, "origin pole {origin:e} rad/s");
    let truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    let nonzero: Vec<Complex64> = poles.iter().copied().filter(|p| p.norm() > 1e-3).collect();
    let err = worst_pole_error(&truth, &nonzero, 1.0);
    assert!(err < 1e-8, "pole error {err:e}");
    assert!(result.rms_error < 1e-9, "rms {:e}", result.rms_error);
    assert!(result.model.d.abs() < 1e-9, "d {}", result.model.d);
    let layout = result.model.table_layout();
    assert!(
        layout.origin_factor,
        "the near-zero pole is shown as the factor s"
    );
    for i in 0..4 {
        assert!(
            rel(layout.a[i], TABLE_III_A[i]) < 1e-8,
            "a{i}: {}",
            layout.a[i]
        );
        assert!(
            rel(layout.b[i], TABLE_III_B[i]) < 1e-8,
            "b{i}: {}",
            layout.b[i]
        );
    }
    Ok(())
}

#[test]
fn real_poles_spread_over_decades_are_recovered() -> R {
    let sys = [
        (Complex64::new(-2.0, 0.0), Complex64::new(3.0, 0.0)),
        (Complex64::new(-50.0, 0.0), Complex64::new(-40.0, 0.0)),
        (Complex64::new(-800.0, 0.0), Complex64::new(900.0, 0.0)),
    ];
    let data = pole_residue_data(&sys, 0.5, 0.0, &log_space(0.05, 2000.0, 300));
    for starting in [StartingPoles::ComplexLog, StartingPoles::RealLog] {
        let result = fit(
            &data,
            &FitSettings {
                poles: 3,
                starting,
                ..FitSettings::default()
            },
        )?;
        let err = worst_pole_error(&expand(&sys), &fitted_poles(&result), 1.0);
        assert!(err < 1e-8, "{starting:?}: pole error {err:e}");
        assert!(rel(result.model.d, 0.5) < 1e-8);
    }
    Ok(())
}

#[test]
fn lightly_damped_complex_pairs_are_recovered_with_residues() -> R {
    let two_pi = 2.0 * std::f64::consts::PI;
    let pair = |f_hz: f64, zeta: f64| {
        let w = two_pi * f_hz;
        Complex64::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt())
    };
    let sys = [
        (pair(10.0, 0.002), Complex64::new(5.0, 2.0)),
        (pair(80.0, 0.02), Complex64::new(-30.0, 100.0)),
        (Complex64::new(-20.0, 0.0), Complex64::new(7.0, 0.0)),
    ];
    // A dense band around the sharp peak as a measurement would have, plus a log grid.
    let mut f = log_space(1.0, 500.0, 400);
    f.extend((0..60).map(|i| 9.8 + 0.4 * i as f64 / 59.0));
    f.sort_by(f64::total_cmp);
    f.dedup();
    let data = pole_residue_data(&sys, 0.0, 1e-4, &f);
    let result = fit(
        &data,
        &FitSettings {
            poles: 5,
            fit_proportional: true,
            ..FitSettings::default()
        },
    )?;
    let fitted = fitted_poles(&result);
    let err = worst_pole_error(&expand(&sys), &fitted, 1.0);
    assert!(err < 1e-8, "pole error {err:e}");
    // Residue of each true pole: the residue next to the nearest fitted pole.
    for (p, r) in &sys {
        let (i, _) = fitted
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - p).norm().total_cmp(&(b.1 - p).norm()))
            .ok_or("no poles")?;
        let fitted_r: Complex64 = result.model.residues[i].into();
        assert!(
            (fitted_r - r).norm() / r.norm() < 1e-7,
            "residue {fitted_r} vs {r}"
        );
    }
    assert!(rel(result.model.e, 1e-4) < 1e-6, "e {}", result.model.e);
    Ok(())
}

#[test]
fn relative_weighting_fits_every_decade_where_uniform_weighting_fits_only_the_largest() -> R {
    // Table III with one pole too few: no exact fit exists, so the weighting decides what is fitted.
    let data = table_iii_data(&log_space(0.01, 1000.0, 300));
    let rel_fit = fit(
        &data,
        &FitSettings {
            poles: 3,
            weighting: Weighting::Relative,
            ..FitSettings::default()
        },
    )?;
    let uni_fit = fit(
        &data,
        &FitSettings {
            poles: 3,
            weighting: Weighting::Uniform,
            ..FitSettings::default()
        },
    )?;
    // Absolute errors, computed here from the models.
    let abs_err = |r: &stewart_model::sysid::vectfit::FitResult| {
        let fit = r.model.frequency_response(&data.frequency_hz);
        (fit.iter()
            .zip(&data.response)
            .map(|(a, b)| (a - b).norm_sqr())
            .sum::<f64>()
            / data.response.len() as f64)
            .sqrt()
    };
    assert!(
        rel_fit.rms_error < uni_fit.rms_error,
        "relative error: relative weighting {} vs uniform {}",
        rel_fit.rms_error,
        uni_fit.rms_error
    );
    assert!(
        abs_err(&uni_fit) < abs_err(&rel_fit),
        "absolute error: uniform weighting {} vs relative {}",
        abs_err(&uni_fit),
        abs_err(&rel_fit)
    );
    Ok(())
}

#[test]
fn user_weights_favouring_a_band_lower_the_error_there() -> R {
    // Three poles cannot fit Table III: ten times the weight below 1 Hz must buy a smaller error
    // there than plain relative weighting gives, and a larger one elsewhere.
    let data = table_iii_data(&log_space(0.01, 1000.0, 300));
    let base: Vec<f64> = data.response.iter().map(|h| 1.0 / h.norm()).collect();
    let favoured: Vec<f64> = base
        .iter()
        .zip(&data.frequency_hz)
        .map(|(w, f)| if *f < 1.0 { 10.0 * w } else { *w })
        .collect();
    let band_errors = |w: Vec<f64>| -> Result<(f64, f64), Box<dyn std::error::Error>> {
        let r = fit(
            &data,
            &FitSettings {
                poles: 3,
                weighting: Weighting::User(w),
                ..FitSettings::default()
            },
        )?;
        let fit = r.model.frequency_response(&data.frequency_hz);
        let (mut low, mut high) = (0.0, 0.0);
        for ((f, a), b) in data.frequency_hz.iter().zip(&fit).zip(&data.response) {
            let e = (a - b).norm_sqr() / b.norm_sqr();
            if *f < 1.0 {
                low += e;
            } else {
                high += e;
            }
        }
        Ok((low, high))
    };
    let (low_base, high_base) = band_errors(base)?;
    let (low_fav, high_fav) = band_errors(favoured)?;
    assert!(
        low_fav < 0.5 * low_base,
        "below 1 Hz: {low_fav} vs {low_base}"
    );
    assert!(
        high_fav > high_base,
        "above 1 Hz: {high_fav} vs {high_base}"
    );
    Ok(())
}

#[test]
fn zero_user_weights_ignore_corrupted_samples() -> R {
    let mut data = table_iii_data(&log_space(0.01, 1000.0, 300));
    let mut weights: Vec<f64> = data.response.iter().map(|h| 1.0 / h.norm()).collect();
    for i in (10..300).step_by(37) {
        data.response[i] *= Complex64::new(-3.0, 5.0);
        weights[i] = 0.0;
    }
    let result = fit(
        &data,
        &FitSettings {
            poles: 4,
            origin: OriginPole::Prescribed,
            weighting: Weighting::User(weights),
            ..FitSettings::default()
        },
    )?;
    let mut truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    truth.push(Complex64::new(0.0, 0.0));
    let err = worst_pole_error(&truth, &fitted_poles(&result), 1.0);
    assert!(err < 1e-8, "pole error {err:e}");
    Ok(())
}

#[test]
fn the_origin_pole_prescribed_stays_exactly_at_zero_and_a_0_hz_sample_is_refused() -> R {
    let sys = [
        (Complex64::new(0.0, 0.0), Complex64::new(4.0, 0.0)),
        (Complex64::new(-10.0, 0.0), Complex64::new(-2.0, 0.0)),
    ];
    let data = pole_residue_data(&sys, 0.0, 0.0, &log_space(0.1, 100.0, 100));
    let result = fit(
        &data,
        &FitSettings {
            poles: 2,
            origin: OriginPole::Prescribed,
            ..FitSettings::default()
        },
    )?;
    let poles = fitted_poles(&result);
    assert_eq!(
        poles
            .iter()
            .filter(|p| **p == Complex64::new(0.0, 0.0))
            .count(),
        1
    );
    let (i, _) = poles
        .iter()
        .enumerate()
        .find(|(_, p)| p.norm() == 0.0)
        .ok_or("no origin pole")?;
    assert!(rel(result.model.residues[i].re, 4.0) < 1e-9);
    let mut with_dc = data.clone();
    with_dc.frequency_hz[0] = 0.0;
    let e = fit(
        &with_dc,
        &FitSettings {
            poles: 2,
            origin: OriginPole::Prescribed,
            ..FitSettings::default()
        },
    );
    assert!(e.is_err());
    Ok(())
}

fn noisy(data: &FitData, level: f64, seed: u64) -> FitData {
    let normal = Normal::new(0.0, level / std::f64::consts::SQRT_2).expect("normal");
    let mut rng = StdRng::seed_from_u64(seed);
    FitData {
        frequency_hz: data.frequency_hz.clone(),
        response: data
            .response
            .iter()
            .map(|h| h * Complex64::new(1.0 + normal.sample(&mut rng), normal.sample(&mut rng)))
            .collect(),
    }
}

#[test]
fn noisy_samples_give_an_honest_error_and_poles_close_to_the_truth() -> R {
    // 1 % relative complex noise: the RMS error must report about 1 %, not less.
    let data = noisy(&table_iii_data(&log_space(0.01, 1000.0, 400)), 0.01, 7);
    let result = fit(
        &data,
        &FitSettings {
            poles: 4,
            origin: OriginPole::Prescribed,
            ..FitSettings::default()
        },
    )?;
    assert!(
        (0.008..0.012).contains(&result.rms_error),
        "rms {} for 1 % noise",
        result.rms_error
    );
    let mut truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    truth.push(Complex64::new(0.0, 0.0));
    let err = worst_pole_error(&truth, &fitted_poles(&result), 1.0);
    assert!(err < 0.02, "pole error {err}");
    Ok(())
}

#[test]
fn the_order_aid_shows_the_error_falling_to_the_noise_floor_at_the_true_order() -> R {
    let data = table_iii_data(&log_space(0.01, 1000.0, 200));
    let scan = order_scan(
        &data,
        &FitSettings {
            origin: OriginPole::Prescribed,
            ..FitSettings::default()
        },
        6,
    );
    assert_eq!(scan.first().map(|p| p.poles), Some(1));
    let at = |n: usize| {
        scan.iter()
            .find(|p| p.poles == n)
            .map_or(f64::NAN, |p| p.rms_error)
    };
    assert!(at(3) > 1e-3, "three poles cannot fit: {}", at(3));
    assert!(at(4) < 1e-9, "four poles fit exactly: {}", at(4));
    Ok(())
}

#[test]
fn bad_fit_input_is_refused_with_a_named_field() {
    let good = table_iii_data(&log_space(0.01, 1000.0, 50));
    let s = FitSettings::default();
    let cases: Vec<(FitData, FitSettings, &str)> = vec![
        (
            FitData {
                frequency_hz: vec![1.0, 2.0],
                response: vec![Complex64::new(1.0, 0.0); 2],
            },
            s.clone(),
            "number of samples",
        ),
        (
            {
                let mut d = good.clone();
                d.response[3] = Complex64::new(f64::NAN, 0.0);
                d
            },
            s.clone(),
            "sample 4",
        ),
        (
            {
                let mut d = good.clone();
                d.frequency_hz[5] = d.frequency_hz[4];
                d
            },
            s.clone(),
            "twice",
        ),
        (
            good.clone(),
            FitSettings {
                poles: 0,
                ..s.clone()
            },
            "poles",
        ),
        (
            good.clone(),
            FitSettings {
                poles: 500,
                ..s.clone()
            },
            "poles",
        ),
        (
            good.clone(),
            FitSettings {
                weighting: Weighting::User(vec![1.0; 3]),
                ..s.clone()
            },
            "weights",
        ),
        (
            good.clone(),
            FitSettings {
                weighting: Weighting::User(vec![-1.0; 50]),
                ..s.clone()
            },
            "weight of sample 1",
        ),
        (
            {
                let mut d = good.clone();
                d.response[0] = Complex64::new(0.0, 0.0);
                d
            },
            s.clone(),
            "non-zero",
        ),
    ];
    for (data, settings, needle) in cases {
        match fit(&data, &settings) {
            Ok(_) => panic!("accepted bad input ({needle})"),
            Err(e) => assert!(e.to_string().contains(needle), "'{e}' lacks '{needle}'"),
        }
    }
}

// --- Welch / H1 -------------------------------------------------------------------------------

fn white_records(n: usize, fs: f64, seed: u64, output: impl Fn(&[f64]) -> Vec<f64>) -> Records {
    let normal = Normal::new(0.0, 1.0).expect("normal");
    let mut rng = StdRng::seed_from_u64(seed);
    let u: Vec<f64> = (0..n).map(|_| normal.sample(&mut rng)).collect();
    let y = output(&u);
    Records {
        time_s: (0..n).map(|k| k as f64 / fs).collect(),
        input: u,
        output: y,
    }
}

#[test]
fn welch_psd_of_white_noise_integrates_to_its_variance() -> R {
    let fs = 1000.0;
    let rec = white_records(1 << 16, fs, 3, |u| u.to_vec());
    let est = estimate_h1(
        &rec,
        &WelchSettings {
            segment_len: 1024,
            detrend: Detrend::Mean,
            ..WelchSettings::default()
        },
    )?;
    let df = est.frequency_hz[1] - est.frequency_hz[0];
    let power: f64 = est.input_psd.iter().sum::<f64>() * df;
    let var = rec.input.iter().map(|v| v * v).sum::<f64>() / rec.input.len() as f64;
    assert!(rel(power, var) < 0.03, "{power} vs {var}");
    // White: flat at var / (fs / 2) within the estimator's spread (127 segments: about 9 %).
    let mid = est.input_psd[100..400].iter().sum::<f64>() / 300.0;
    assert!(rel(mid, 2.0 * var / fs) < 0.03);
    Ok(())
}

#[test]
fn h1_of_a_known_filter_matches_its_closed_form_and_coherence_follows_the_noise() -> R {
    let fs = 1000.0;
    // y[k] = u[k] + 0.5 u[k-1] - 0.25 u[k-2]: H(f) = 1 + 0.5 z^-1 - 0.25 z^-2.
    let filter = |u: &[f64]| -> Vec<f64> {
        (0..u.len())
            .map(|k| {
                u[k] + if k >= 1 { 0.5 * u[k - 1] } else { 0.0 }
                    - if k >= 2 { 0.25 * u[k - 2] } else { 0.0 }
            })
            .collect()
    };
    let h_true = |f: f64| {
        let z1 = Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * f / fs);
        1.0 + 0.5 * z1 - 0.25 * z1 * z1
    };
    let rec = white_records(1 << 16, fs, 11, filter);
    let est = estimate_h1(
        &rec,
        &WelchSettings {
            segment_len: 512,
            ..WelchSettings::default()
        },
    )?;
    for (k, f) in est.frequency_hz.iter().enumerate().skip(1).step_by(7) {
        let err = (est.h1[k] - h_true(*f)).norm() / h_true(*f).norm();
        assert!(err < 1e-2, "H1 at {f} Hz off by {err}");
        assert!(
            est.coherence[k] > 0.999,
            "coherence {} at {f}",
            est.coherence[k]
        );
    }
    // Output noise of variance sn2: coherence = 1 / (1 + sn2 / (|H|^2 su2)).
    let sn = 0.5;
    let normal = Normal::new(0.0, sn).expect("normal");
    let mut rng = StdRng::seed_from_u64(5);
    let mut noisy = rec.clone();
    for y in &mut noisy.output {
        *y += normal.sample(&mut rng);
    }
    let est = estimate_h1(
        &noisy,
        &WelchSettings {
            segment_len: 512,
            ..WelchSettings::default()
        },
    )?;
    let mut worst = 0.0_f64;
    let mut count = 0;
    for (k, f) in est.frequency_hz.iter().enumerate().skip(5).take(240) {
        let expected = 1.0 / (1.0 + sn * sn / h_true(*f).norm_sqr());
        worst = worst.max((est.coherence[k] - expected).abs());
        count += 1;
    }
    assert!(count > 200);
    // 255 segments (50 % overlap): the coherence estimate scatters by a few hundredths.
    assert!(worst < 0.08, "coherence off by {worst}");
    Ok(())
}

#[test]
fn the_fft_path_equals_a_direct_dft_of_the_windowed_detrended_segments() -> R {
    // A power of two (radix 4) and a length that is not (Bluestein).
    for len in [32, 30] {
        fft_matches_dft(len)?;
    }
    Ok(())
}

fn fft_matches_dft(len: usize) -> R {
    let fs = 100.0;
    let n = 3 * len;
    let rec = Records {
        time_s: (0..n).map(|k| k as f64 / fs).collect(),
        input: (0..n)
            .map(|k| ((k * 7 % 13) as f64 - 6.0) + 0.01 * k as f64)
            .collect(),
        output: (0..n)
            .map(|k| ((k * 5 % 11) as f64).sin() + 0.03 * k as f64)
            .collect(),
    };
    let settings = WelchSettings {
        segment_len: len,
        overlap: 0.5,
        window: Window::Hann,
        detrend: Detrend::Linear,
    };
    let est = estimate_h1(&rec, &settings)?;
    // Direct DFT with its own detrend (normal equations for a line).
    let line_fit = |x: &[f64]| -> Vec<f64> {
        let m = x.len() as f64;
        let (st, sx, stt, stx) = x
            .iter()
            .enumerate()
            .fold((0.0, 0.0, 0.0, 0.0), |a, (i, v)| {
                let t = i as f64;
                (a.0 + t, a.1 + v, a.2 + t * t, a.3 + t * v)
            });
        let slope = (m * stx - st * sx) / (m * stt - st * st);
        let icpt = (sx - slope * st) / m;
        x.iter()
            .enumerate()
            .map(|(i, v)| v - icpt - slope * i as f64)
            .collect()
    };
    let dft = |x: &[f64], k: usize| -> Complex64 {
        x.iter()
            .enumerate()
            .map(|(i, v)| {
                let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / len as f64).cos();
                Complex64::from_polar(
                    v * w,
                    -2.0 * std::f64::consts::PI * (k * i) as f64 / len as f64,
                )
            })
            .sum()
    };
    assert_eq!(est.segments, 5);
    for k in 1..len / 2 {
        let mut suu = 0.0;
        let mut suy = Complex64::new(0.0, 0.0);
        for seg in 0..5 {
            let a = seg * len / 2;
            let u = line_fit(&rec.input[a..a + len]);
            let y = line_fit(&rec.output[a..a + len]);
            let (uk, yk) = (dft(&u, k), dft(&y, k));
            suu += uk.norm_sqr();
            suy += uk.conj() * yk;
        }
        let h = suy / suu;
        assert!(
            (est.h1[k] - h).norm() <= 1e-10 * h.norm(),
            "bin {k}: {} vs {h}",
            est.h1[k]
        );
    }
    Ok(())
}

// --- Chirp test and the whole chain --------------------------------------------------------------

#[test]
fn the_chirp_torque_stays_within_its_amplitude_and_rises_in_frequency() -> R {
    let test = ChirpTest::default();
    let rec = test.run(&TransferFunction::table_iii())?;
    assert_eq!(rec.time_s.len(), 240_001);
    assert!(rec.input.iter().all(|u| u.abs() <= 10.0 + 1e-12));
    assert!(rec.input.iter().any(|u| u.abs() > 9.99));
    // Zero crossings per second: about 2 f, with f = f0 (f1 / f0)^(t / T) computed here.
    let crossings = |a: usize, b: usize| {
        rec.input[a..b]
            .windows(2)
            .filter(|w| w[0] * w[1] < 0.0)
            .count() as f64
            / ((b - a) as f64 / 2000.0)
    };
    let f_at = |t: f64| 0.05 * (200.0f64 / 0.05).powf(t / 120.0);
    // 40 to 50 s (about 1.6 Hz, some 33 crossings) and the last second (about 195 Hz).
    let early = crossings(80_000, 100_000);
    let f_early = 0.5 * (f_at(40.0) + f_at(50.0));
    assert!(
        rel(early, 2.0 * f_early) < 0.1,
        "{early} crossings/s near {f_early} Hz"
    );
    let late = crossings(238_000, 240_000);
    let f_late = f_at(119.5);
    assert!(
        rel(late, 2.0 * f_late) < 0.05,
        "{late} crossings/s at {f_late} Hz"
    );
    Ok(())
}

#[test]
fn the_sub_step_torque_sequence_equals_the_chirp_formula() {
    for sweep in [ChirpSweep::Logarithmic, ChirpSweep::Linear] {
        let test = ChirpTest {
            sweep,
            ..ChirpTest::default()
        };
        let h = 1.0 / 2000.0 / 16.0;
        let mut seq = test.torque_sequence(h);
        let mut worst = 0.0_f64;
        for j in 0..240_001 * 16 {
            let t = j as f64 * h;
            // The formula written out here: 10 sin(phase(t)).
            let phase = match sweep {
                ChirpSweep::Logarithmic => {
                    let k = (200.0f64 / 0.05).ln() / 120.0;
                    2.0 * std::f64::consts::PI * 0.05 / k * ((k * t).exp() - 1.0)
                }
                ChirpSweep::Linear => {
                    2.0 * std::f64::consts::PI * (0.05 * t + 0.5 * (200.0 - 0.05) * t * t / 120.0)
                }
            };
            worst = worst.max((seq(j) - 10.0 * phase.sin()).abs());
        }
        assert!(worst < 1e-6, "{sweep:?}: torque off by {worst:e} N m");
    }
}

#[test]
fn the_chirp_noise_is_seeded_and_has_its_standard_deviation() -> R {
    let base = ChirpTest {
        duration_s: 5.0,
        ..ChirpTest::default()
    };
    let clean = base.run(&TransferFunction::table_iii())?;
    let noisy_test = ChirpTest {
        noise_std: 0.01,
        seed: 42,
        ..base.clone()
    };
    let a = noisy_test.run(&TransferFunction::table_iii())?;
    let b = noisy_test.run(&TransferFunction::table_iii())?;
    assert_eq!(a, b, "same seed, same record");
    let c = ChirpTest {
        seed: 43,
        ..noisy_test
    }
    .run(&TransferFunction::table_iii())?;
    assert_ne!(a.output, c.output);
    let n = clean.output.len() as f64;
    let var = a
        .output
        .iter()
        .zip(&clean.output)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        / n;
    assert!(rel(var.sqrt(), 0.01) < 0.02, "noise std {}", var.sqrt());
    Ok(())
}

#[test]
fn the_chain_chirp_estimate_fit_lands_near_the_table_iii_poles() -> R {
    let mut truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    truth.push(Complex64::new(0.0, 0.0));
    // (noise std, origin, tolerance on the worst relative pole error); docs/identification.md quotes these.
    let cases = [
        (0.0, OriginPole::Prescribed, 2e-3),
        (1e-5, OriginPole::Prescribed, 3e-2),
        (1e-4, OriginPole::Prescribed, 6e-2),
        (0.0, OriginPole::Fitted, 6e-2),
    ];
    for (noise, origin, tolerance) in cases {
        let settings = SysidSettings {
            chirp: ChirpTest {
                noise_std: noise,
                ..ChirpTest::default()
            },
            fit: FitSettings {
                poles: 4,
                origin,
                ..FitSettings::default()
            },
            ..SysidSettings::default()
        };
        let id = Session::simulate(&settings)?.fit(&settings)?;
        let err = worst_pole_error(&truth, &fitted_poles(&id.result), 1.0);
        eprintln!(
            "chain noise {noise} {origin:?}: worst pole error {err:.2e}, rms {:.2e}, {} samples",
            id.result.rms_error,
            id.data.frequency_hz.len()
        );
        assert!(
            err < tolerance,
            "noise {noise}, {origin:?}: pole error {err}"
        );
    }
    Ok(())
}

#[test]
fn the_fit_samples_span_the_whole_band_and_keep_to_the_count() -> R {
    let rec = ChirpTest::default().run(&TransferFunction::table_iii())?;
    let est = estimate_h1(&rec, &WelchSettings::default())?;
    for max_points in [50, 400, 1000] {
        let data = est.select(&stewart_model::sysid::welch::Selection {
            f_min_hz: 0.25,
            f_max_hz: 180.0,
            max_points,
            ..Default::default()
        })?;
        let n = data.frequency_hz.len();
        assert!(
            n <= max_points && n >= max_points * 9 / 10,
            "{n} of {max_points}"
        );
        let top = data.frequency_hz[n - 1];
        assert!(top >= 0.95 * 180.0, "{max_points} points end at {top} Hz");
        assert!(data.frequency_hz[0] <= 0.25 * 1.1);
    }
    Ok(())
}

// --- CSV ----------------------------------------------------------------------------------------

#[test]
fn records_and_frequency_data_survive_csv_and_both_layouts_agree() -> R {
    let rec = ChirpTest {
        duration_s: 1.0,
        ..ChirpTest::default()
    }
    .run(&TransferFunction::table_iii())?;
    let back = Records::from_csv(&rec.to_csv())?;
    assert_eq!(back, rec);
    let data = table_iii_data(&log_space(0.1, 100.0, 20));
    let (read, _) = frequency_data_from_csv(&frequency_data_to_csv(&data))?;
    assert_eq!(read, data);
    let mut polar = String::from("frequency_hz,magnitude,phase_deg\n");
    for (f, h) in data.frequency_hz.iter().zip(&data.response) {
        polar.push_str(&format!("{f},{},{}\n", h.norm(), h.arg().to_degrees()));
    }
    let (read, _) = frequency_data_from_csv(&polar)?;
    for (a, b) in read.response.iter().zip(&data.response) {
        assert!((a - b).norm() <= 1e-12 * b.norm());
    }
    Ok(())
}

#[test]
fn broken_csv_is_refused_with_its_line() {
    let cases = [
        ("t,input,output\n0,1,2\n0.1,x,3\n", "line 3"),
        ("t,input,output\n0,1\n", "line 2"),
        ("", "no data rows"),
        ("t,input,output\n0,0,0\n0.001,0,0\n", "at least 16"),
    ];
    for (text, needle) in cases {
        match Records::from_csv(text) {
            Ok(_) => panic!("accepted {text:?}"),
            Err(e) => assert!(e.to_string().contains(needle), "'{e}' lacks '{needle}'"),
        }
    }
    let mut uneven = String::from("t,input,output\n");
    for k in 0..20 {
        let t = if k == 10 {
            0.0105
        } else {
            f64::from(k) * 0.001
        };
        uneven.push_str(&format!("{t},0,0\n"));
    }
    let e = Records::from_csv(&uneven)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("uniformly"), "{e}");
    let bad_frd = [
        ("frequency_hz,gain\n1,2\n", "expected 3 columns"),
        ("frequency_hz,foo,bar\n1,2,3\n", "neither"),
        ("frequency_hz,re,im\n-1,2,3\n", "frequency_hz"),
        ("frequency_hz,magnitude,phase_deg\n1,-2,3\n", "magnitude"),
    ];
    for (text, needle) in bad_frd {
        match frequency_data_from_csv(text) {
            Ok(_) => panic!("accepted {text:?}"),
            Err(e) => assert!(e.to_string().contains(needle), "'{e}' lacks '{needle}'"),
        }
    }
    // Chirp settings out of range.
    for (test, needle) in [
        (
            ChirpTest {
                f1_hz: 0.05,
                ..ChirpTest::default()
            },
            "f1_hz",
        ),
        (
            ChirpTest {
                f1_hz: 5000.0,
                ..ChirpTest::default()
            },
            "half the sample rate",
        ),
        (
            ChirpTest {
                amplitude_n_m: f64::NAN,
                ..ChirpTest::default()
            },
            "amplitude_n_m",
        ),
        (
            ChirpTest {
                noise_std: -1.0,
                ..ChirpTest::default()
            },
            "noise_std",
        ),
        (
            ChirpTest {
                duration_s: 1e9,
                ..ChirpTest::default()
            },
            "too large",
        ),
        (
            ChirpTest {
                sweep: ChirpSweep::Linear,
                sample_rate_hz: 0.0,
                ..ChirpTest::default()
            },
            "sample_rate_hz",
        ),
    ] {
        match test.validate() {
            Ok(()) => panic!("accepted {needle}"),
            Err(e) => assert!(e.to_string().contains(needle), "'{e}' lacks '{needle}'"),
        }
    }
}

/// docs/identification.md: "user weights 1/|H| give the relative fit". They must give the same model as the
/// relative weighting, here on an order too low (three poles for Table III's four), where the
/// weighting decides what is fitted, and with a uniform fit as the control that it does.
#[test]
fn user_weights_of_one_over_h_give_the_relative_fit() -> R {
    let data = table_iii_data(&log_space(0.01, 1000.0, 300));
    let settings = |weighting| FitSettings {
        poles: 3,
        weighting,
        ..FitSettings::default()
    };
    let relative = fit(&data, &settings(Weighting::Relative))?;
    let inverse: Vec<f64> = data.response.iter().map(|h| 1.0 / h.norm()).collect();
    let user = fit(&data, &settings(Weighting::User(inverse)))?;
    let uniform = fit(&data, &settings(Weighting::Uniform))?;
    let (pr, pu, pn) = (
        fitted_poles(&relative),
        fitted_poles(&user),
        fitted_poles(&uniform),
    );
    assert_eq!(pr.len(), pu.len());
    let err = worst_pole_error(&pr, &pu, 1.0);
    assert!(err < 1e-9, "user 1/|H| vs relative: poles {err:e} apart");
    assert!(rel(user.rms_error, relative.rms_error) < 1e-9);
    for (a, b) in user.model.residues.iter().zip(&relative.model.residues) {
        let (a, b): (Complex64, Complex64) = ((*a).into(), (*b).into());
        assert!((a - b).norm() <= 1e-8 * b.norm(), "residue {a} vs {b}");
    }
    // The weighting matters on this order: the uniform fit's poles are elsewhere.
    let control = worst_pole_error(&pr, &pn, 1.0);
    assert!(control > 1e-3, "uniform vs relative only {control:e} apart");
    Ok(())
}

/// docs/identification.md: "3.6 % for the seed of the scikit-rf comparison". The data set is the one
/// scripts/vf_compare.py writes for "4. Motor (data set 1)" with 1 % noise: Table III at 400 log
/// points 0.01 to 1000 Hz times (1 + 0.01 e), e ~ CN(0, 1) from numpy's default_rng(12345), in
/// the script's own CSV layout (%.17g); the script fits it with `stewart fit --poles 4 --weight
/// relative --origin-pole prescribed`. The figure is pinned to the digits printed.
#[test]
fn the_scikit_rf_comparison_seed_gives_the_printed_3_6_percent() -> R {
    let text = include_str!("data/vf_compare_motor_noisy_seed12345.csv");
    let (data, _) = frequency_data_from_csv(text)?;
    assert_eq!(data.frequency_hz.len(), 400);
    // The file holds Table III with 1 % noise, not something else: the relative deviation from
    // the exact response has an RMS of 1 % (to the sampling spread of 400 draws).
    let exact = TransferFunction::table_iii().frequency_response(&data.frequency_hz);
    let noise_rms = (data
        .response
        .iter()
        .zip(&exact)
        .map(|(h, t)| ((h - t) / t).norm_sqr())
        .sum::<f64>()
        / 400.0)
        .sqrt();
    assert!((0.0093..0.0107).contains(&noise_rms), "noise {noise_rms}");
    let result = fit(
        &data,
        &FitSettings {
            poles: 4,
            origin: OriginPole::Prescribed,
            weighting: Weighting::Relative,
            ..FitSettings::default()
        },
    )?;
    let mut truth = roots(&[1.0, TABLE_III_B[2], TABLE_III_B[1], TABLE_III_B[0]])?;
    truth.push(Complex64::new(0.0, 0.0));
    let err = worst_pole_error(&truth, &fitted_poles(&result), 1.0);
    assert!(
        (0.0355..0.0365).contains(&err),
        "worst pole error {err} (docs/identification.md: 3.6 %)"
    );
    // The table beside it in docs/identification.md: relative RMS error 1.0e-2 against the data.
    assert!(
        (0.0095..0.0105).contains(&result.rms_error),
        "rms {}",
        result.rms_error
    );
    Ok(())
}

/// docs/identification.md: sixteen held sub-steps per sample keep the chirp simulation's hold error below
/// 2e-4 up to 200 Hz, where one held step per sample would bend the response by sinc^2 (0.8 %
/// at 100 Hz). Measured as the gain the held simulation gives a (nearly) pure tone at f,
/// fitted by least squares to its last 5 s, against T(j 2 pi f) evaluated directly; the
/// closed form of a linear hold's error, (pi f h)^2 / 3 with h the hold step, is checked too.
#[test]
fn the_chirp_hold_error_stays_below_2e_4_up_to_200_hz() -> R {
    let plant = TransferFunction::table_iii();
    let ss = plant.state_space()?;
    let fs = 2000.0;
    let gain_error = |f: f64, substeps: usize| -> Result<f64, Box<dyn std::error::Error>> {
        // A linear chirp from f to f (1 + 1e-9): a tone, through the chirp test's own torque.
        let test = ChirpTest {
            sweep: ChirpSweep::Linear,
            amplitude_n_m: 1.0,
            f0_hz: f,
            f1_hz: f * (1.0 + 1e-9),
            duration_s: 20.0,
            sample_rate_hz: fs,
            noise_std: 0.0,
            seed: 1,
        };
        let n = 40_001;
        let dt = 1.0 / fs;
        let h = dt / substeps as f64;
        let y = ss.simulate_oversampled(test.torque_sequence(h), n, dt, substeps)?;
        // Least squares on [sin phi, cos phi, 1] over the last 5 s (the slowest pole, -1.29
        // rad/s, has decayed by e^-19; the integrator leaves a constant).
        let phase = |t: f64| {
            stewart_model::input::chirp_phase_rad(
                test.f0_hz,
                test.f1_hz,
                20.0,
                ChirpSweep::Linear,
                t,
            )
        };
        let mut ata = [[0.0; 3]; 3];
        let mut aty = [0.0; 3];
        for (k, yk) in y.iter().enumerate().skip(30_000) {
            let ph = phase(k as f64 * dt);
            let row = [ph.sin(), ph.cos(), 1.0];
            for r in 0..3 {
                for c in 0..3 {
                    ata[r][c] += row[r] * row[c];
                }
                aty[r] += row[r] * yk;
            }
        }
        let x = nalgebra::Matrix3::from_fn(|r, c| ata[r][c])
            .lu()
            .solve(&nalgebra::Vector3::from(aty))
            .ok_or("singular")?;
        // y = Im(T e^{j phi}) = Re T sin phi + Im T cos phi.
        let measured = Complex64::new(x[0], x[1]);
        let t = plant.eval(Complex64::new(0.0, 2.0 * std::f64::consts::PI * f));
        Ok((measured - t).norm() / t.norm())
    };
    for f in [20.0, 50.0, 100.0, 150.0, 200.0] {
        let e = gain_error(f, stewart_model::sysid::chirp::SUBSTEPS)?;
        assert!(e < 2e-4, "{f} Hz: hold error {e:e}");
        let h = 1.0 / fs / stewart_model::sysid::chirp::SUBSTEPS as f64;
        let predicted = (std::f64::consts::PI * f * h).powi(2) / 3.0;
        assert!(
            (e - predicted).abs() <= 0.02 * predicted + 1e-8,
            "{f} Hz: {e:e} against the linear hold's {predicted:e}"
        );
    }
    // One held step per sample: docs/identification.md's 0.8 % at 100 Hz.
    let one = gain_error(100.0, 1)?;
    assert!(
        (0.0075..0.0090).contains(&one),
        "one step per sample: {one:e}"
    );
    Ok(())
}
