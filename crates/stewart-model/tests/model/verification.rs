//! The engine checked against values computed another way: closed forms, independent algorithms,
//! energy balances and the paper's printed numbers.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::reference;

use approx::assert_relative_eq;
use num_complex::Complex64;
use reference::*;
use std::f64::consts::PI;
use stewart_model::derivation::{Agreement, Derivation, DerivationInputs, Projection};
use stewart_model::frf::{
    FrequencyGrid, FrequencyResponse, receptance, receptance_lu, resonance_peaks,
};
use stewart_model::modal::ModalAnalysis;
use stewart_model::motor::{TransferFunction, roots};
use stewart_model::simulation::{
    EnergyTracking, InitialConditions, SimulationSettings, Simulator, simulate,
};
use stewart_model::sweep::{Spacing, Sweep};
use stewart_model::system::{mass_matrix, mechanical_energy_j, stiffness_matrix};
use stewart_model::{InputSignal, ParamName, Parameters};

fn undamped() -> Parameters {
    Parameters {
        c1_n_s_per_m: 0.0,
        ..Parameters::paper()
    }
}

#[test]
fn natural_frequencies_match_the_cubic_closed_form() {
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let l = eigenvalues_by_cubic(&p);
    for i in 0..3 {
        assert_relative_eq!(
            m.natural_frequencies_rad_s[i].powi(2),
            l[i],
            max_relative = 1e-8
        );
    }
    // The paper's system: about 4.26, 208.3 and 470.5 Hz.
    assert!((m.natural_frequencies_hz[0] - 4.26).abs() < 0.01);
    assert!((m.natural_frequencies_hz[2] - 470.5).abs() < 0.1);
}

#[test]
fn mode_shapes_are_eigenvectors_and_scaled() {
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let (k, mm) = (stiffness_matrix(&p), mass_matrix(&p));
    for i in 0..3 {
        let phi = nalgebra::Vector3::from(m.mode_shapes[i]);
        let w2 = m.natural_frequencies_rad_s[i].powi(2);
        let residual =
            (k * phi - mm * phi * w2).norm() / (k * phi).norm().max((mm * phi * w2).norm());
        assert!(residual < 1e-10, "mode {i} residual {residual}");
        let max = m.mode_shapes[i].iter().copied().fold(f64::MIN, f64::max);
        assert_relative_eq!(max, 1.0, max_relative = 1e-15);
        // Mass-normalised: phi' M phi = 1 and orthogonality.
        for j in 0..3 {
            let a = nalgebra::Vector3::from(m.mass_normalized_shapes[i]);
            let b = nalgebra::Vector3::from(m.mass_normalized_shapes[j]);
            let g = (a.transpose() * mm * b)[0];
            assert!(
                (g - if i == j { 1.0 } else { 0.0 }).abs() < 1e-10,
                "{i},{j}: {g}"
            );
        }
    }
}

#[test]
fn damped_eigenvalues_solve_the_quadratic_pencil() {
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let (k, mm) = (stiffness_matrix(&p), mass_matrix(&p));
    for d in &m.damped {
        let l = Complex64::new(d.eigenvalue.re, d.eigenvalue.im);
        let u: Vec<Complex64> = d.shape.iter().map(|c| Complex64::new(c.re, c.im)).collect();
        let mut worst = 0.0_f64;
        for r in 0..3 {
            let mut acc = Complex64::new(0.0, 0.0);
            let mut scale = 0.0;
            for c in 0..3 {
                let q = l * l * mm[(r, c)]
                    + k[(r, c)]
                    + if r == 0 && c == 0 {
                        l * p.c1_n_s_per_m
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                acc += q * u[c];
                scale += (l * l * mm[(r, c)]).norm() * u[c].norm() + k[(r, c)].abs() * u[c].norm();
            }
            worst = worst.max(acc.norm() / scale.max(1e-300));
        }
        assert!(worst < 1e-12, "pencil residual {worst}");
    }
    // The engine finds them by Schur of the balanced first-order matrix, polished by Newton with
    // tr(Q^-1 Q'). Independently: Newton on det(lambda^2 M + lambda C + K) itself, expanded by
    // the tridiagonal recurrence (with its derivative), from the undamped +j w_i.
    let det = |l: Complex64| {
        let q = |m: f64, c: f64, k: f64| (l * l * m + l * c + k, l * 2.0 * m + c);
        let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
        let (a1, da1) = q(p.m1_kg, p.c1_n_s_per_m, k1 + k2);
        let (a2, da2) = q(p.m2_kg, 0.0, k2 + k3);
        let (a3, da3) = q(p.m3_kg, 0.0, k3 + k4);
        // d2 = a1 a2 - k2^2, d3 = a3 d2 - k3^2 a1
        let (d2, dd2) = (a1 * a2 - k2 * k2, da1 * a2 + a1 * da2);
        (a3 * d2 - k3 * k3 * a1, da3 * d2 + a3 * dd2 - k3 * k3 * da1)
    };
    let mut roots = Vec::new();
    for i in 0..3 {
        let mut l = Complex64::new(0.0, m.natural_frequencies_rad_s[i]);
        for _ in 0..100 {
            let (f, df) = det(l);
            let step = f / df;
            l -= step;
            if step.norm() <= 1e-16 * l.norm() {
                break;
            }
        }
        roots.push(l);
    }
    for (i, (r, d)) in roots.iter().zip(&m.damped).enumerate() {
        let e = Complex64::new(d.eigenvalue.re, d.eigenvalue.im);
        assert!((r - e).norm() <= 1e-10 * r.norm(), "mode {i}: {r} vs {e}");
        let zeta = -r.re / r.norm();
        assert_relative_eq!(m.damping_ratios[i], zeta, max_relative = 1e-8);
    }
    // Three distinct eigenvalues (not one found three times), and the printed zeta1.
    for i in 0..3 {
        for j in 0..i {
            assert!(
                (roots[i] - roots[j]).norm() > 0.1 * roots[j].norm(),
                "{} and {}",
                roots[i],
                roots[j]
            );
        }
    }
    assert_eq!(
        format!("{:.6e}", -roots[0].re / roots[0].norm()),
        "7.790890e-2"
    );
}

#[test]
fn light_damping_matches_first_order_perturbation() {
    // zeta_i ~ phi_i' C phi_i / (2 w_i) with mass-normalised phi, to O(zeta^2) plus coupling.
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    for i in 1..3 {
        let phi = m.mass_normalized_shapes[i];
        let estimate = p.c1_n_s_per_m * phi[0] * phi[0] / (2.0 * m.natural_frequencies_rad_s[i]);
        assert_relative_eq!(m.damping_ratios[i], estimate, max_relative = 1e-2);
    }
    assert!(
        m.damping_ratios[2] < 1e-6 && m.damping_ratios[2] > 1e-8,
        "mode 3 zeta {}",
        m.damping_ratios[2]
    );
}

#[test]
fn decoupled_single_mass_limit() {
    // k2 = 0: m1 on k1 and c1 alone, w = sqrt(k1/m1), zeta = c1 / (2 sqrt(k1 m1)).
    let p = Parameters {
        k2_n_per_m: 0.0,
        ..Parameters::paper()
    };
    let m = ModalAnalysis::new(&p).unwrap();
    let w = (p.k1_n_per_m / p.m1_kg).sqrt();
    let i = (0..3)
        .min_by(|&a, &b| {
            (m.natural_frequencies_rad_s[a] - w)
                .abs()
                .total_cmp(&(m.natural_frequencies_rad_s[b] - w).abs())
        })
        .unwrap();
    assert_relative_eq!(m.natural_frequencies_rad_s[i], w, max_relative = 1e-12);
    assert_relative_eq!(
        m.damping_ratios[i],
        p.c1_n_s_per_m / (2.0 * (p.k1_n_per_m * p.m1_kg).sqrt()),
        max_relative = 1e-9
    );
    // The m2-m3 pair on k3, k4: a 2x2 closed form.
    let (a, b, c) = (
        p.k3_n_per_m / p.m2_kg,
        (p.k3_n_per_m + p.k4_n_per_m) / p.m3_kg,
        p.k3_n_per_m / (p.m2_kg * p.m3_kg).sqrt(),
    );
    let mean = 0.5 * (a + b);
    let disc = (0.25 * (a - b).powi(2) + c * c).sqrt();
    let mut pair = [(mean - disc).sqrt(), (mean + disc).sqrt()];
    pair.sort_by(f64::total_cmp);
    let others: Vec<f64> = (0..3)
        .filter(|&j| j != i)
        .map(|j| m.natural_frequencies_rad_s[j])
        .collect();
    assert_relative_eq!(others[0], pair[0], max_relative = 1e-9);
    assert_relative_eq!(others[1], pair[1], max_relative = 1e-9);
}

#[test]
fn static_deflection_matches_the_spring_network() {
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let net = static_deflection_by_network(&p);
    for i in 0..3 {
        assert_relative_eq!(m.static_deflection_m_per_n[i], net[i], max_relative = 1e-12);
    }
}

#[test]
fn step_settles_on_the_static_deflection() {
    // Heavier damping to settle mode 3 (zeta ~ 1e-7 at the paper's c1) within the run.
    let p = Parameters {
        c1_n_s_per_m: 2e5,
        ..Parameters::paper()
    };
    let settings = SimulationSettings {
        t_end_s: 40.0,
        dt_s: 1e-4,
    };
    let input = InputSignal::Step {
        amplitude_n: 1000.0,
    };
    let ts = simulate(&p, &input, &InitialConditions::default(), &settings).unwrap();
    let net = static_deflection_by_network(&p);
    for i in 0..3 {
        // Modes 1 and 2 have died out by t = 39 s; mode 3 (zeta ~ 3e-6 here) still rings at a few
        // ppm, so average it out over the last second (470 periods).
        let tail = &ts.x_m[i][ts.len() - 10_000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert_relative_eq!(mean, 1000.0 * net[i], max_relative = 1e-8);
    }
}

#[test]
fn frf_at_zero_frequency_is_the_static_deflection_and_transmissibility_one() {
    let p = Parameters::paper();
    let r = FrequencyResponse::new(&p, vec![1e-6]).unwrap();
    let net = static_deflection_by_network(&p);
    for i in 0..3 {
        assert_relative_eq!(r.x[i][0].norm(), net[i], max_relative = 1e-9);
    }
    assert_relative_eq!(r.transmissibility[0].norm(), 1.0, max_relative = 1e-9);
}

#[test]
fn frf_direct_solve_matches_pivoted_lu() {
    let p = Parameters::paper();
    for f in [0.1, 4.26, 50.0, 208.3, 300.0, 470.49478, 1e4] {
        let w = 2.0 * PI * f;
        let a = receptance(&p, w);
        let b = receptance_lu(&p, w);
        for i in 0..3 {
            assert!(
                (a[i] - b[i]).norm() <= 1e-9 * b[i].norm(),
                "f {f} x{}: {} vs {}",
                i + 1,
                a[i],
                b[i]
            );
        }
    }
}

#[test]
fn refined_grid_resolves_the_lightly_damped_peak() {
    // For a light mode, |X| peaks near 1 / (2 zeta w^2 m_modal) |phi_1 phi_3| ...: compare the
    // refined grid's maximum with the golden-section peak (an independent search).
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let peaks = resonance_peaks(&p, &m);
    let grid = FrequencyGrid::Refined {
        f_min_hz: 1.0,
        f_max_hz: 1000.0,
        points: 1000,
        per_mode: 201,
    };
    let r = FrequencyResponse::on_grid(&p, &grid).unwrap();
    let max3 = r.x[2].iter().map(|c| c.norm()).fold(0.0, f64::max);
    assert_relative_eq!(max3, peaks[2][2].1, max_relative = 1e-3);
    // A plain log grid of the same size misses it by orders of magnitude.
    let plain = FrequencyResponse::on_grid(
        &p,
        &FrequencyGrid::Log {
            f_min_hz: 1.0,
            f_max_hz: 1000.0,
            points: 1603,
        },
    )
    .unwrap();
    let plain_max = plain
        .frequency_hz
        .iter()
        .zip(&plain.x[2])
        .filter(|(f, _)| (400.0..500.0).contains(*f))
        .map(|(_, c)| c.norm())
        .fold(0.0, f64::max);
    assert!(
        plain_max < 0.01 * max3,
        "log grid {plain_max} vs refined {max3}"
    );
    // The modal estimate of the mode-3 peak of x3: phi31 phi33 / (2 zeta w^2) (mass-normalised).
    let phi = m.mass_normalized_shapes[2];
    let w = m.natural_frequencies_rad_s[2];
    let estimate = (phi[0] * phi[2]).abs() / (2.0 * m.damping_ratios[2] * w * w);
    assert_relative_eq!(peaks[2][2].1, estimate, max_relative = 2e-2);
}

#[test]
fn energy_is_conserved_without_damping_over_a_million_steps() {
    let p = undamped();
    let ic = InitialConditions {
        x_m: [1e-4, 2e-4, -1e-4],
        v_m_per_s: [0.0, 0.01, 0.02],
    };
    let settings = SimulationSettings {
        t_end_s: 10.0,
        dt_s: 1e-5,
    };
    let sim = Simulator::new(
        &p,
        &InputSignal::None {},
        &ic,
        &settings,
        EnergyTracking::Off,
    )
    .unwrap();
    assert_eq!(sim.sample_count(), 1_000_001);
    let e0 = mechanical_energy_j(&p, &ic.x_m, &ic.v_m_per_s);
    let mut worst = 0.0_f64;
    sim.run(|s| worst = worst.max((mechanical_energy_j(&p, &s.x_m, &s.v_m_per_s) - e0).abs() / e0))
        .unwrap();
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
}

#[test]
fn energy_balance_holds_for_every_input() {
    let p = Parameters::paper();
    let ic = InitialConditions {
        x_m: [1e-5, 0.0, 0.0],
        v_m_per_s: [0.0, 0.0, 1e-3],
    };
    let inputs = [
        InputSignal::Step {
            amplitude_n: 1000.0,
        },
        InputSignal::Impulse { impulse_n_s: 5.0 },
        InputSignal::Ramp {
            rate_n_per_s: 2000.0,
        },
        InputSignal::Sine {
            amplitude_n: 500.0,
            frequency_hz: 208.0,
        },
        InputSignal::Pulse {
            peak_n: 3000.0,
            duration_s: 0.01234,
        },
        InputSignal::Chirp {
            amplitude_n: 100.0,
            f0_hz: 1.0,
            f1_hz: 300.0,
            duration_s: 0.3,
            sweep: Default::default(),
        },
        InputSignal::Table {
            t_s: vec![0.0, 0.1, 0.2],
            fa_n: vec![0.0, 1000.0, -500.0],
        },
    ];
    let settings = SimulationSettings {
        t_end_s: 0.5,
        dt_s: 1e-4,
    };
    let e0 = mechanical_energy_j(&p, &ic.x_m, &ic.v_m_per_s);
    for input in &inputs {
        let ts = simulate(&p, input, &ic, &settings).unwrap();
        let mut worst = 0.0_f64;
        let mut scale = e0;
        for k in 0..ts.len() {
            let s = ts.sample(k).unwrap();
            let e = mechanical_energy_j(&p, &s.x_m, &s.v_m_per_s);
            scale = scale.max(s.work_j.abs()).max(e).max(s.dissipated_j);
            worst = worst.max((s.work_j - (e - e0) - s.dissipated_j).abs());
        }
        assert!(
            worst / scale < 1e-9,
            "{}: balance error {:e} of {scale:e} J",
            input.kind_name(),
            worst
        );
    }
}

/// Undamped modal superposition for a force at m1: x(t) = sum phi phi1 g(w, t).
fn modal_sum(p: &Parameters, t: f64, g: impl Fn(f64, f64) -> f64) -> [f64; 3] {
    let m = ModalAnalysis::new(p).unwrap();
    let mut x = [0.0; 3];
    for i in 0..3 {
        let phi = m.mass_normalized_shapes[i];
        let w = m.natural_frequencies_rad_s[i];
        for r in 0..3 {
            x[r] += phi[r] * phi[0] * g(w, t);
        }
    }
    x
}

#[test]
fn modal_superposition_equals_the_time_simulation() {
    let p = undamped();
    let settings = SimulationSettings {
        t_end_s: 0.3,
        dt_s: 1e-4,
    };
    let (f, j, r, a, wf) = (1000.0, 2.0, 5000.0, 300.0, 2.0 * PI * 37.0);
    let cases: Vec<(InputSignal, Box<dyn Fn(f64, f64) -> f64>)> = vec![
        (
            InputSignal::Step { amplitude_n: f },
            Box::new(move |w, t| f * (1.0 - (w * t).cos()) / (w * w)),
        ),
        (
            InputSignal::Impulse { impulse_n_s: j },
            Box::new(move |w, t| j * (w * t).sin() / w),
        ),
        (
            InputSignal::Ramp { rate_n_per_s: r },
            Box::new(move |w, t| r * (t / (w * w) - (w * t).sin() / (w * w * w))),
        ),
        (
            InputSignal::Sine {
                amplitude_n: a,
                frequency_hz: 37.0,
            },
            Box::new(move |w, t| a * ((wf * t).sin() - wf / w * (w * t).sin()) / (w * w - wf * wf)),
        ),
    ];
    for (input, g) in cases {
        let ts = simulate(&p, &input, &InitialConditions::default(), &settings).unwrap();
        let peak = ts.x_m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
        for k in (0..ts.len()).step_by(97) {
            let x = modal_sum(&p, ts.t_s[k], &g);
            for i in 0..3 {
                assert!(
                    rel(ts.x_m[i][k], x[i], peak) < 1e-9,
                    "{} x{} at t={}: {} vs {}",
                    input.kind_name(),
                    i + 1,
                    ts.t_s[k],
                    ts.x_m[i][k],
                    x[i]
                );
            }
        }
    }
}

#[test]
fn samples_do_not_depend_on_the_step_for_exact_inputs() {
    let p = Parameters::paper();
    let inputs = [
        InputSignal::Step {
            amplitude_n: 1000.0,
        },
        InputSignal::Impulse { impulse_n_s: 1.0 },
        InputSignal::Ramp {
            rate_n_per_s: 100.0,
        },
        InputSignal::Sine {
            amplitude_n: 100.0,
            frequency_hz: 470.0,
        },
        InputSignal::Pulse {
            peak_n: 1000.0,
            duration_s: 0.0123,
        },
    ];
    for input in &inputs {
        let coarse = simulate(
            &p,
            input,
            &InitialConditions::default(),
            &SimulationSettings {
                t_end_s: 0.2,
                dt_s: 1e-3,
            },
        )
        .unwrap();
        let fine = simulate(
            &p,
            input,
            &InitialConditions::default(),
            &SimulationSettings {
                t_end_s: 0.2,
                dt_s: 1e-3 / 7.0,
            },
        )
        .unwrap();
        let peak = coarse
            .x_m
            .iter()
            .flatten()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        for k in 0..coarse.len() {
            for i in 0..3 {
                let d = rel(coarse.x_m[i][k], fine.x_m[i][7 * k], peak);
                assert!(
                    d < 1e-9,
                    "{} x{} at {}: {d:e}",
                    input.kind_name(),
                    i + 1,
                    coarse.t_s[k]
                );
            }
        }
    }
}

#[test]
fn table_input_equals_the_exact_ramp_and_chirp_converges() {
    let p = Parameters::paper();
    let settings = SimulationSettings {
        t_end_s: 0.1,
        dt_s: 1e-4,
    };
    let ramp = simulate(
        &p,
        &InputSignal::Ramp { rate_n_per_s: 1e4 },
        &InitialConditions::default(),
        &settings,
    )
    .unwrap();
    let table = simulate(
        &p,
        &InputSignal::Table {
            t_s: vec![0.0, 0.2],
            fa_n: vec![0.0, 2000.0],
        },
        &InitialConditions::default(),
        &settings,
    )
    .unwrap();
    let peak = ramp.x_m[2].iter().map(|v| v.abs()).fold(0.0, f64::max);
    for k in 0..ramp.len() {
        assert!(rel(ramp.x_m[2][k], table.x_m[2][k], peak) < 1e-9);
    }
    // First-order hold converges as dt^2 on a chirp: the order fitted by least squares to the
    // error at five steps (each halving the last), over every sample the grids share and each
    // coordinate, against a run 16 times finer than the finest; a zero-order hold would give 1.
    let chirp = InputSignal::Chirp {
        amplitude_n: 100.0,
        f0_hz: 1.0,
        f1_hz: 100.0,
        duration_s: 0.1,
        sweep: Default::default(),
    };
    let run = |dt: f64| {
        simulate(
            &p,
            &chirp,
            &InitialConditions::default(),
            &SimulationSettings {
                t_end_s: 0.1,
                dt_s: dt,
            },
        )
        .unwrap()
    };
    let coarsest = 8e-4;
    let steps: Vec<f64> = (0..5).map(|i| coarsest / f64::from(1 << i)).collect();
    let fine_ratio: u32 = 16 * (1 << 4);
    let reference = run(coarsest / f64::from(fine_ratio));
    let common = run(coarsest).len(); // samples at multiples of the coarsest step
    let peak = reference
        .x_m
        .iter()
        .flatten()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    // RMS and worst error over the shared samples, per step.
    let errors: Vec<(f64, f64)> = steps
        .iter()
        .enumerate()
        .map(|(level, &dt)| {
            let ts = run(dt);
            let (stride, ref_stride) = (1usize << level, fine_ratio as usize);
            let (mut sum, mut worst, mut n) = (0.0, 0.0_f64, 0.0);
            for k in 1..common {
                for i in 0..3 {
                    let e = (ts.x_m[i][k * stride] - reference.x_m[i][k * ref_stride]) / peak;
                    sum += e * e;
                    worst = worst.max(e.abs());
                    n += 1.0;
                }
            }
            ((sum / n).sqrt(), worst)
        })
        .collect();
    let order = |e: &[f64]| {
        // Least-squares slope of log e against log dt.
        let x: Vec<f64> = steps.iter().map(|d| d.ln()).collect();
        let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
        let (mx, my) = (x.iter().sum::<f64>() / 5.0, y.iter().sum::<f64>() / 5.0);
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
        sxy / sxx
    };
    let rms: Vec<f64> = errors.iter().map(|e| e.0).collect();
    let worst: Vec<f64> = errors.iter().map(|e| e.1).collect();
    for (what, e) in [("RMS", &rms), ("worst", &worst)] {
        let q = order(e);
        assert!(
            (1.9..2.1).contains(&q),
            "FOH {what} error should fall as dt^2, fitted order {q:.3}: {e:?}"
        );
        // Each halving on its own, too (4x, within 10 %).
        for w in e.windows(2) {
            assert!((3.6..4.4).contains(&(w[0] / w[1])), "{what}: {e:?}");
        }
    }
}

#[test]
fn frequency_sensitivities_match_finite_differences() {
    let p = Parameters::paper();
    let m = ModalAnalysis::new(&p).unwrap();
    let mut resolved = 0;
    for (j, name) in ParamName::ALL.into_iter().enumerate() {
        if name == ParamName::C1 {
            // The undamped frequencies do not depend on c1.
            assert!((0..3).all(|i| m.frequency_sensitivity[i][j] == 0.0));
            continue;
        }
        // The differences are taken on the bisection reference (each w^2 to full relative
        // precision): the engine's own lowest frequency carries its eigensolver's rounding,
        // eps lambda_3 / lambda_1 ~ 3e-12 relative, which over h = 1e-6 p is noise of 1e-6.
        let h = p.get(name) * 1e-5;
        let f_of = |v: f64| {
            eigenvalues_by_bisection(&p.with(name, v).unwrap()).map(|l| l.sqrt() / (2.0 * PI))
        };
        let (up, down) = (f_of(p.get(name) + h), f_of(p.get(name) - h));
        for i in 0..3 {
            let fd = (up[i] - down[i]) / (2.0 * h);
            let an = m.frequency_sensitivity[i][j];
            // In elasticities (p / f) df/dp. The central difference's truncation is (h/p)^2 =
            // 1e-10 of the value; its rounding is the reference's (the inertia count rounds
            // the pivots at eps times the stiffnesses, a few 1e-14 of the lowest w^2) over
            // 2 h / p: measured up to 7e-10 in elasticity.
            let scale = m.natural_frequencies_hz[i] / p.get(name);
            let (fd_e, an_e) = (fd / scale, an / scale);
            assert!(
                (fd_e - an_e).abs() <= 3e-9 + 1e-6 * fd_e.abs(),
                "mode {i} {name}: elasticity {fd_e:e} vs {an_e:e}"
            );
            // Where the difference is resolved (ten times that floor), the sign must agree: a
            // small cross-sensitivity of the wrong sign would pass an absolute bound.
            if fd_e.abs() > 3e-8 {
                assert_eq!(
                    fd_e.signum(),
                    an_e.signum(),
                    "mode {i} {name}: sign of {fd_e:e} vs {an_e:e}"
                );
                resolved += 1;
            }
        }
    }
    // 7 parameters x 3 modes: all but one resolved with the paper's values.
    assert!(resolved >= 20, "only {resolved} sensitivities resolved");
}

#[test]
fn derivation_reproduces_the_paper_and_flags_its_discrepancies() {
    let d = Derivation::new(&DerivationInputs::paper(), 1e4).unwrap();
    let paper = Parameters::paper();
    for name in ParamName::ALL {
        if name == ParamName::C1 {
            continue;
        }
        // Printed to 4-10 significant digits: k1 1.667e6 (the chain gives 1.666872e6).
        assert_relative_eq!(d.parameters.get(name), paper.get(name), max_relative = 1e-4);
    }
    let verdict = |k: &str| d.step(k).unwrap().agreement;
    assert_eq!(verdict("k_eq_bend"), Agreement::Disagrees);
    assert_eq!(verdict("k_bc_bend"), Agreement::Disagrees);
    for k in [
        "k_ls_bend",
        "k_bend_y",
        "k1_single",
        "k1",
        "k2",
        "a1",
        "i2",
        "i_total_in4",
        "i_total",
        "k3",
        "m1",
        "m2",
        "m3",
    ] {
        assert_eq!(verdict(k), Agreement::Agrees, "{k}");
    }
    // Independent arithmetic of the paper's k_LS,bend line.
    let k_ls = 12.0 * 200e9 * PI * 0.063_f64.powi(4) / (64.0 * 1.477158_f64.powi(3));
    assert_relative_eq!(
        d.step("k_ls_bend").unwrap().value,
        k_ls,
        max_relative = 1e-14
    );
    // Without the inferred element, k1 follows from the printed inputs alone. The default inputs
    // carry an element back-solved from the printed k1, so the comparison above is partly built
    // in; these are not. By hand: each cylinder 12 E pi d^4 / (64 L^3), in series, projected by
    // cos and sin of 51.7 deg, in series again, six in parallel.
    let inputs = DerivationInputs {
        extra_bending_stiffness_n_per_m: None,
        ..DerivationInputs::paper()
    };
    let alone = Derivation::new(&inputs, 1e4).unwrap();
    let bend = |d: f64, l: f64| 12.0 * 200e9 * PI * d.powi(4) / (64.0 * l.powi(3));
    let (k_ls_hand, k_bc_hand) = (bend(0.063, 1.477158), bend(0.0316, 0.0277));
    let theta = 51.7_f64.to_radians();
    let k_bend_y_hand = theta.cos() / (1.0 / k_ls_hand + 1.0 / k_bc_hand);
    let k_comp_y_hand = 2.9288e8 * theta.sin();
    let k1_hand = 6.0 / (1.0 / k_bend_y_hand + 1.0 / k_comp_y_hand);
    assert_relative_eq!(alone.parameters.k1_n_per_m, k1_hand, max_relative = 1e-12);
    assert_eq!(
        format!("{k1_hand:.2e}"),
        "2.14e6",
        "docs/engine.md's figure"
    );
    // k_BottomCyl,bend: 5.527e9 by hand, against the printed 5.513e9 (0.25 % apart: disagrees).
    assert_relative_eq!(
        d.step("k_bc_bend").unwrap().value,
        k_bc_hand,
        max_relative = 1e-12
    );
    assert_eq!(format!("{k_bc_hand:.3e}"), "5.527e9");
    assert!(((k_bc_hand - 5.513e9) / 5.513e9 - 2.5e-3).abs() < 1e-4);
    // k_eq,comp-y: 2.9288e8 sin 51.7 deg = 2.298453e8, which rounds to 2.2985e8; the paper
    // prints 2.2984e8, one unit off in its last digit (less than one unit away: truncated), so
    // "last digit", neither "agrees" nor "does not follow".
    assert_eq!(format!("{k_comp_y_hand:.6e}"), "2.298453e8");
    assert_eq!(format!("{k_comp_y_hand:.4e}"), "2.2985e8");
    let last_unit = 1e4;
    assert!((k_comp_y_hand - 2.2984e8).abs() > 0.5 * last_unit);
    assert!((k_comp_y_hand - 2.2984e8).abs() < last_unit);
    let comp_y = d.step("k_comp_y").unwrap();
    assert_eq!(comp_y.agreement, Agreement::LastDigit);
    assert_relative_eq!(comp_y.value, k_comp_y_hand, max_relative = 1e-14);
    assert_relative_eq!(
        comp_y.line_relative_error.unwrap(),
        (k_comp_y_hand - 2.2984e8) / 2.2984e8,
        max_relative = 1e-9
    );
    // The inclined-strut alternative: n (k_comp sin^2 + k_bend cos^2).
    let strut = Derivation::new(
        &DerivationInputs {
            projection: Projection::InclinedStrut,
            ..DerivationInputs::paper()
        },
        1e4,
    )
    .unwrap();
    let t = 51.7_f64.to_radians();
    let expected = 6.0 * (2.9288e8 * t.sin().powi(2) + 4.48786e5 * t.cos().powi(2));
    assert_relative_eq!(strut.parameters.k1_n_per_m, expected, max_relative = 1e-5);
    // Changing the crossbeam length changes k3 as 1/l^3.
    let longer = Derivation::new(
        &DerivationInputs {
            crossbeam_length_m: 2.0 * 1.172,
            ..DerivationInputs::paper()
        },
        1e4,
    )
    .unwrap();
    assert_relative_eq!(
        longer.parameters.k3_n_per_m,
        d.parameters.k3_n_per_m / 8.0,
        max_relative = 1e-12
    );
}

#[test]
fn motor_poles_and_zeros_match_an_independent_root_finder() {
    // Durand-Kerner (Weierstrass) iteration, independent of the companion-matrix method.
    fn durand_kerner(c: &[f64]) -> Vec<Complex64> {
        let n = c.len() - 1;
        let lead = c[0];
        let eval = |z: Complex64| {
            c.iter()
                .fold(Complex64::new(0.0, 0.0), |acc, &x| acc * z + x / lead)
        };
        let mut z: Vec<Complex64> = (0..n)
            .map(|k| Complex64::from_polar(500.0, 0.4 + 2.0 * PI * k as f64 / n as f64))
            .collect();
        for _ in 0..2000 {
            for i in 0..n {
                let mut den = Complex64::new(1.0, 0.0);
                for j in 0..n {
                    if i != j {
                        den *= z[i] - z[j];
                    }
                }
                let step = eval(z[i]) / den;
                z[i] -= step;
            }
        }
        z
    }
    let tf = TransferFunction::table_iii();
    let check = |ours: Vec<Complex64>, theirs: Vec<Complex64>| {
        assert_eq!(ours.len(), theirs.len());
        for t in theirs {
            let best = ours.iter().map(|o| (o - t).norm()).fold(f64::MAX, f64::min);
            assert!(
                best <= 1e-8 * t.norm().max(1.0),
                "root {t} not found: {best:e}"
            );
        }
    };
    check(tf.zeros().unwrap(), durand_kerner(&tf.num));
    let poles = tf.poles().unwrap();
    assert!(
        poles.iter().any(|p| p.norm() == 0.0),
        "the integrator pole at s = 0"
    );
    check(
        poles.into_iter().filter(|p| p.norm() > 0.0).collect(),
        durand_kerner(&tf.den[..4]),
    );
    // Two zeros in the right half plane.
    assert_eq!(tf.zeros().unwrap().iter().filter(|z| z.re > 0.0).count(), 2);
    assert_eq!(
        roots(&[1.0, -3.0, 2.0])
            .unwrap()
            .iter()
            .map(|r| r.re.round() as i64)
            .collect::<Vec<_>>(),
        vec![1, 2]
    );
}

#[test]
fn motor_state_space_matches_the_transfer_function() {
    let tf = TransferFunction::table_iii();
    let ss = tf.state_space().unwrap();
    for f in [0.01, 1.0, 10.0, 100.0, 1000.0] {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let n = ss.order();
        let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            Complex64::new(if i == j { 1.0 } else { 0.0 }, 0.0) * s - ss.a[(i, j)]
        });
        let b = nalgebra::DVector::from_fn(n, |i, _| Complex64::new(ss.b[i], 0.0));
        let x = a.lu().solve(&b).unwrap();
        let h: Complex64 = (0..n).map(|i| x[i] * ss.c[i]).sum::<Complex64>() + ss.d;
        let direct = tf.eval(s);
        assert!(
            (h - direct).norm() <= 1e-9 * direct.norm(),
            "f {f}: {h} vs {direct}"
        );
    }
    // Step response by FOH vs a fine RK4 of the same state space.
    let dt = 1e-3;
    let u = vec![1.0; 501];
    let y = ss.simulate_foh(&u, dt).unwrap();
    let n = ss.order();
    let mut x = nalgebra::DVector::<f64>::zeros(n);
    let h = dt / 200.0;
    let f = |x: &nalgebra::DVector<f64>| &ss.a * x + &ss.b;
    for k in 0..500 {
        for _ in 0..200 {
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (h / 2.0)));
            let k3 = f(&(&x + &k2 * (h / 2.0)));
            let k4 = f(&(&x + &k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        let yk = ss.c.dot(&x) + ss.d;
        assert!(
            (yk - y[k + 1]).abs() <= 1e-7 * yk.abs().max(1e-6),
            "t {}: {} vs {}",
            (k + 1) as f64 * dt,
            y[k + 1],
            yk
        );
    }
}

#[test]
fn sweep_over_k4_matches_pointwise_analyses() {
    let p = Parameters::paper();
    let s = Sweep::new(&p, ParamName::K4, 1e3, 1e7, 9, Spacing::Logarithmic).unwrap();
    assert_eq!(s.values.len(), 9);
    assert_relative_eq!(s.values[4], 1e5, max_relative = 1e-12);
    for (k, v) in s.values.iter().enumerate() {
        let l = eigenvalues_by_cubic(&p.with(ParamName::K4, *v).unwrap());
        for i in 0..3 {
            assert_relative_eq!(
                s.natural_frequencies_hz[k][i],
                l[i].sqrt() / (2.0 * PI),
                max_relative = 1e-8
            );
        }
        let net = static_deflection_by_network(&p.with(ParamName::K4, *v).unwrap());
        assert_relative_eq!(
            s.static_deflection_m_per_n[k][2],
            net[2],
            max_relative = 1e-12
        );
    }
    // A stiffer coil spring raises every natural frequency.
    for k in 1..9 {
        for i in 0..3 {
            assert!(s.natural_frequencies_hz[k][i] >= s.natural_frequencies_hz[k - 1][i]);
        }
    }
}

#[test]
fn reused_buffers_give_the_same_series_as_fresh_ones() {
    let p = Parameters::paper();
    let long = SimulationSettings {
        t_end_s: 0.5,
        dt_s: 1e-4,
    };
    let short = SimulationSettings {
        t_end_s: 0.1,
        dt_s: 3e-4,
    };
    let input = InputSignal::Sine {
        amplitude_n: 10.0,
        frequency_hz: 200.0,
    };
    let ic = InitialConditions::default();
    let mut buffers = simulate(&p, &InputSignal::Step { amplitude_n: 1.0 }, &ic, &long).unwrap();
    let sim = Simulator::new(&p, &input, &ic, &short, EnergyTracking::On).unwrap();
    sim.run_into(&mut buffers).unwrap();
    assert_eq!(buffers, simulate(&p, &input, &ic, &short).unwrap());
    assert_eq!(buffers.len(), short.step_count() + 1);
}
