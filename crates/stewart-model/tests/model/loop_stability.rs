//! The loop verdicts against a discrete-time analysis written here from the equations: its own
//! zero-order-hold discretisation with fractional delays (block exponentials), the explicit
//! shift-register matrix's eigenvalues, and the exact crossing of the unit circle solved by
//! Newton on the return difference; plus one answer per case on every code path.

#![allow(clippy::unwrap_used, clippy::expect_used)]
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64 as C;
use proptest::prelude::*;
use stewart_model::docking::{
    Configuration, DockingSettings, Facility, MapAxis, docking_map, loop_stability, run_facility,
    simulate_docking,
};
use stewart_model::params::Parameters;

/// A continuous plant `x' = A x + bu u + bfa Fa` with `Fa = kf x` held from each sample and
/// the sampled output `u = c x`, delayed by `tau` and held.
pub(crate) struct Plant {
    /// Which states are positions (scaled by the fastest frequency before the exponential).
    positions: Vec<usize>,
    a: DMatrix<f64>,
    bu: DVector<f64>,
    bfa: DVector<f64>,
    kf: DVector<f64>,
    c: DVector<f64>,
}

/// The loop over one period: `x+ = phi x + ga u_(k-n-1) + gb u_(k-n)`.
pub(crate) struct Discrete {
    phi: DMatrix<f64>,
    ga: DVector<f64>,
    gb: DVector<f64>,
    c: DVector<f64>,
    n: usize,
}

/// `exp(A h)` and the integrals of `exp(A s)` times both inputs, from one block exponential
/// (positions times the fastest frequency `w` first, so that its entries are alike in size).
fn zoh(p: &Plant, h: f64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    zoh_once(p, h)
}

fn zoh_once(p: &Plant, h: f64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let m = p.a.nrows();
    let w = p.a.iter().map(|v| v.abs()).fold(1.0f64, f64::max).sqrt();
    let scale: Vec<f64> = (0..m)
        .map(|i| if p.positions.contains(&i) { w } else { 1.0 })
        .collect();
    let mut big = DMatrix::zeros(m + 2, m + 2);
    for i in 0..m {
        for j in 0..m {
            big[(i, j)] = p.a[(i, j)] * h * scale[i] / scale[j];
        }
        big[(i, m)] = p.bu[i] * h * scale[i];
        big[(i, m + 1)] = p.bfa[i] * h * scale[i];
    }
    let e = big.exp();
    let phi = DMatrix::from_fn(m, m, |i, j| e[(i, j)] * scale[j] / scale[i]);
    let gu = DVector::from_fn(m, |i, _| e[(i, m)] / scale[i]);
    let gfa = DVector::from_fn(m, |i, _| e[(i, m + 1)] / scale[i]);
    (phi, gu, gfa)
}

pub(crate) fn discretise(p: &Plant, period: f64, tau: f64) -> Discrete {
    let ratio = tau / period;
    let mut n = (ratio + 1e-12).floor();
    if n < 0.0 {
        n = 0.0;
    }
    let f = (tau - n * period).max(0.0);
    let (e_t, _, gfa) = zoh(p, period);
    let phi = &e_t + &gfa * p.kf.transpose();
    let (_, gu_f, _) = zoh(p, f);
    let (e_rest, gu_rest, _) = zoh(p, period - f);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Discrete {
        phi,
        ga: &e_rest * gu_f,
        gb: gu_rest,
        c: p.c.clone(),
        n: n as usize,
    }
}

impl Discrete {
    /// The explicit matrix on `(x_k, u_(k-1) .. u_(k-n-1))`.
    fn matrix(&self) -> DMatrix<f64> {
        let m = self.phi.nrows();
        let n = self.n;
        let size = m + n + 1;
        let mut a = DMatrix::zeros(size, size);
        a.view_mut((0, 0), (m, m)).copy_from(&self.phi);
        for i in 0..m {
            a[(i, m + n)] += self.ga[i];
            if n >= 1 {
                a[(i, m + n - 1)] += self.gb[i];
            } else {
                for j in 0..m {
                    a[(i, j)] += self.gb[i] * self.c[j];
                }
            }
        }
        for j in 0..m {
            a[(m, j)] = self.c[j];
        }
        for r in 1..=n {
            a[(m + r, m + r - 1)] = 1.0;
        }
        a
    }

    /// Every eigenvalue (of the matrix balanced first: its rows and columns differ by ten
    /// orders of magnitude, N/m against s^2/kg).
    fn eigenvalues(&self) -> Vec<C> {
        let a = self.matrix();
        // nalgebra's Schur iteration has no bound of its own: bounded here.
        let schur = nalgebra::linalg::Schur::try_new(balanced(a.clone()), 1e-15, 100_000)
            .or_else(|| nalgebra::linalg::Schur::try_new(a, 1e-15, 100_000))
            .expect("the explicit matrix's Schur form");
        schur
            .complex_eigenvalues()
            .iter()
            .map(|z| C::new(z.re, z.im))
            .collect()
    }

    /// `1 - c (zI - phi)^-1 (ga + z gb) z^-(n+1)`: zero at a closed-loop eigenvalue.
    fn return_difference(&self, z: C) -> C {
        let m = self.phi.nrows();
        let mut a = DMatrix::<C>::zeros(m, m);
        for i in 0..m {
            for j in 0..m {
                a[(i, j)] = C::new(-self.phi[(i, j)], 0.0);
            }
            a[(i, i)] += z;
        }
        let g = DVector::<C>::from_fn(m, |i, _| C::new(self.ga[i], 0.0) + z * self.gb[i]);
        let Some(x) = a.lu().solve(&g) else {
            return C::new(f64::NAN, f64::NAN);
        };
        let cx: C = (0..m).map(|i| x[i] * self.c[i]).sum();
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let zn = z.powi(-((self.n + 1) as i32));
        C::new(1.0, 0.0) - cx * zn
    }
}

/// Parlett-Reinsch balancing: a diagonal similarity by powers of 2 (exact: the eigenvalues are
/// unchanged) that evens out row and column norms.
fn balanced(mut a: DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let s = c + r;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc > rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * s {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    a
}

/// The delay facility's vehicle (deviation from the latched rest): `d'' = -u / m`,
/// `u = k d + c d'` (or nothing, free).
fn delay_plant(s: &DockingSettings, contact: bool) -> Plant {
    let m = s.vehicle_mass_kg;
    let (k, c) = if contact {
        (s.contact_stiffness_n_per_m, s.contact_damping_n_s_per_m)
    } else {
        (0.0, 0.0)
    };
    Plant {
        positions: vec![0],
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        bu: DVector::from_vec(vec![0.0, -1.0 / m]),
        bfa: DVector::zeros(2),
        kf: DVector::zeros(2),
        c: DVector::from_vec(vec![k, c]),
    }
}

/// The platform facility from the paper's equations, the contact on m3, the position servo of
/// `ServoModel`'s documentation (`Fa = Kp (r1 - x1) + Kd (r1' - v1) + (p + v T/2 + c1 s1 v) / s3`,
/// `r1 = s1 / s3 p`, `s = K^-1 e1`, `Kp = M w^2`, `Kd = 2 zeta M w`) and the sensor `k2 (x1 - x2)`,
/// compensated: minus `m2 x2'' + m3 x3'' + k4 x3`, which leaves the contact force.
/// State: p, v, x1, x2, x3, v1, v2, v3.
fn platform_plant(p: &Parameters, s: &DockingSettings, contact: bool) -> Plant {
    assert_eq!(s.contact_mass, 3);
    let (m1, m2, m3) = (p.m1_kg, p.m2_kg, p.m3_kg);
    let (k1, k2, k3, k4, c1) = (
        p.k1_n_per_m,
        p.k2_n_per_m,
        p.k3_n_per_m,
        p.k4_n_per_m,
        p.c1_n_s_per_m,
    );
    let (kc, cc) = if contact {
        (s.contact_stiffness_n_per_m, s.contact_damping_n_s_per_m)
    } else {
        (0.0, 0.0)
    };
    let mut a = DMatrix::zeros(8, 8);
    a[(0, 1)] = 1.0;
    for i in 0..3 {
        a[(2 + i, 5 + i)] = 1.0;
    }
    // m1 x1'' = -c1 v1 - k1 x1 - k2 (x1 - x2) + Fa
    a[(5, 2)] = -(k1 + k2) / m1;
    a[(5, 3)] = k2 / m1;
    a[(5, 5)] = -c1 / m1;
    // m2 x2'' = -k2 (x2 - x1) - k3 (x2 - x3)
    a[(6, 2)] = k2 / m2;
    a[(6, 3)] = -(k2 + k3) / m2;
    a[(6, 4)] = k3 / m2;
    // m3 x3'' = -k3 (x3 - x2) - k4 x3 - (kc x3 + cc v3)
    a[(7, 3)] = k3 / m3;
    a[(7, 4)] = -(k3 + k4 + kc) / m3;
    a[(7, 7)] = -cc / m3;
    let mut bu = DVector::zeros(8);
    bu[1] = -1.0 / s.vehicle_mass_kg;
    let mut bfa = DVector::zeros(8);
    bfa[5] = 1.0 / m1;
    // The static shape s = K^-1 e1 by Cramer's rule on the tridiagonal K.
    let det = (k1 + k2) * ((k2 + k3) * (k3 + k4) - k3 * k3) - k2 * k2 * (k3 + k4);
    let s1 = ((k2 + k3) * (k3 + k4) - k3 * k3) / det;
    let s3 = k2 * k3 / det;
    let mass = m1 + m2 + m3;
    let w = std::f64::consts::TAU * s.servo_bandwidth_hz;
    let (kp, kd) = (mass * w * w, 2.0 * s.servo_damping * mass * w);
    let t = 1.0 / s.control_rate_hz;
    let mut kf = DVector::zeros(8);
    kf[0] = kp * s1 / s3 + 1.0 / s3;
    kf[1] = kd * s1 / s3 + (0.5 * t + c1 * s1) / s3;
    kf[2] = -kp;
    kf[5] = -kd;
    let mut c = DVector::zeros(8);
    if s.sensor_compensation {
        c[4] = kc;
        c[7] = cc;
    } else {
        c[2] = k2;
        c[3] = -k2;
    }
    Plant {
        positions: vec![0, 2, 3, 4],
        a,
        bu,
        bfa,
        kf,
        c,
    }
}

pub(crate) fn plant(p: &Parameters, s: &DockingSettings, contact: bool) -> Plant {
    match s.facility {
        Facility::Platform => platform_plant(p, s, contact),
        _ => delay_plant(s, contact),
    }
}

/// The largest eigenvalue modulus and its angle, eigenvalues within 1e-3 rad/s x T of z = 1
/// (free flight) set apart.
pub(crate) fn dominant(d: &Discrete, period: f64) -> (f64, f64) {
    d.eigenvalues()
        .into_iter()
        .filter(|z| (z - 1.0).norm() > 1e-3 * period)
        .map(|z| (z.norm(), z.arg().abs()))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

/// The delay at which a root crosses the unit circle near `(theta0, tau0)`: Newton on the real
/// and imaginary parts of the return difference at `z = e^(j theta)` over `(theta, tau)`.
fn crossing(p: &Plant, period: f64, theta0: f64, tau0: f64) -> Option<(f64, f64)> {
    let g = |theta: f64, tau: f64| {
        discretise(p, period, tau).return_difference(C::from_polar(1.0, theta))
    };
    let (mut th, mut tau) = (theta0, tau0);
    for _ in 0..60 {
        let f = g(th, tau);
        if f.norm() < 1e-13 {
            return Some((th, tau));
        }
        let (hth, htau) = (1e-7 * th.abs().max(1e-9), 1e-7 * tau.abs().max(period));
        let dth = (g(th + hth, tau) - g(th - hth, tau)) / (2.0 * hth);
        let dtau = (g(th, tau + htau) - g(th, tau - htau)) / (2.0 * htau);
        // Solve [dth dtau] [a b]' = -f (real 2x2).
        let det = dth.re * dtau.im - dtau.re * dth.im;
        let a = (-f.re * dtau.im + dtau.re * f.im) / det;
        let b = (-dth.re * f.im + f.re * dth.im) / det;
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        th += a;
        tau += b;
    }
    (g(th, tau).norm() < 1e-9).then_some((th, tau))
}

/// The continuous delayed contact's crossing (docking.md): `w_c`, `T_c`.
fn continuous_crossing(s: &DockingSettings) -> (f64, f64) {
    let (m, k, c) = (
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
    );
    let wc = ((c * c + (c.powi(4) + 4.0 * m * m * k * k).sqrt()) / (2.0 * m * m)).sqrt();
    (wc, (c * wc / k).atan() / wc)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The contact loop's critical delay against the exact crossing, at every rate the issue names;
/// at the lower rates the explicit matrix is stable just below it and unstable just above.
fn check_critical(s: &DockingSettings, start: (f64, f64), check_eig: bool) {
    let p = Parameters::paper();
    let t = 1.0 / s.control_rate_hz;
    let pl = plant(&p, s, true);
    let (theta, tau) = crossing(&pl, t, start.0 * t, start.1).unwrap_or_else(|| {
        panic!(
            "{} at {} Hz: no crossing found",
            s.facility, s.control_rate_hz
        )
    });
    let st = loop_stability(&p, s).unwrap();
    let contact = st.configuration(Configuration::Contact).unwrap();
    let crit = contact.critical_delay_s.unwrap_or(f64::NAN);
    assert!(
        rel(crit, tau) < 1e-6,
        "{} at {} Hz, compensation {}: critical delay {crit} vs the crossing {tau} (at {} Hz)",
        s.facility,
        s.control_rate_hz,
        s.sensor_compensation,
        theta / (std::f64::consts::TAU * t)
    );
    // No window of stability at these settings: one interval, from 0 to the crossing.
    assert_eq!(
        contact.stable_delay_intervals_s.len(),
        1,
        "{:?}",
        contact.stable_delay_intervals_s
    );
    assert_eq!(contact.stable_delay_intervals_s[0][0], 0.0);
    if check_eig {
        let below = dominant(&discretise(&pl, t, 0.99 * tau), t).0;
        let above = dominant(&discretise(&pl, t, 1.01 * tau), t).0;
        assert!(below < 1.0 && above > 1.0, "{below} {above}");
    }
}

#[test]
fn delay_facility_critical_delay_is_the_exact_crossing_from_100_hz_to_100_khz() {
    for rate in [100.0, 1e3, 1e4, 1e5] {
        let s = DockingSettings {
            facility: Facility::Delay,
            control_rate_hz: rate,
            ..DockingSettings::default()
        };
        let (wc, tc) = continuous_crossing(&s);
        // The hold adds about half a period.
        check_critical(&s, (wc, tc - 0.5 / rate), rate <= 1e4);
    }
}

#[test]
fn platform_critical_delay_is_the_exact_crossing_at_1_to_20_khz() {
    for comp in [true, false] {
        for rate in [1e3, 5e3, 1e4, 2e4] {
            let s = DockingSettings {
                facility: Facility::Platform,
                control_rate_hz: rate,
                sensor_compensation: comp,
                ..DockingSettings::default()
            };
            let (wc, tc) = continuous_crossing(&s);
            // Uncompensated, the vehicle also feels the coil spring: a stiffer, earlier crossing.
            let start = if comp {
                (wc, tc - 0.5 / rate)
            } else {
                (1.12 * wc, 0.77 * tc)
            };
            check_critical(&s, start, rate <= 5e3);
        }
    }
}

/// Without contact the loop still closes through the sensor: its spectral radius and the
/// limiting mode's frequency at 2, 3.75 and 5 ms, with and without compensation.
#[test]
fn free_loop_radius_and_limiting_mode_match_the_explicit_matrix() {
    let p = Parameters::paper();
    for comp in [true, false] {
        for delay in [0.002, 0.00375, 0.005] {
            let s = DockingSettings {
                delay_s: delay,
                sensor_compensation: comp,
                ..DockingSettings::default()
            };
            let t = 1.0 / s.control_rate_hz;
            let (rho, angle) = dominant(&discretise(&plant(&p, &s, false), t, delay), t);
            let st = loop_stability(&p, &s).unwrap();
            let free = st.configuration(Configuration::Free).unwrap();
            assert!(
                (free.spectral_radius - rho).abs() < 1e-9,
                "comp {comp}, delay {delay}: {} vs {rho}",
                free.spectral_radius
            );
            assert_eq!(free.stable, rho < 1.0, "comp {comp}, delay {delay}");
            let f_ref = angle / (std::f64::consts::TAU * t);
            let f = free.limiting.as_ref().unwrap().frequency_hz;
            assert!(
                (f - f_ref).abs() < 1e-6 * f_ref.max(1.0),
                "comp {comp}, delay {delay}: {f} Hz vs {f_ref} Hz"
            );
            // The top-level verdict needs every allowed configuration.
            let contact = st.configuration(Configuration::Contact).unwrap();
            assert_eq!(st.stable, free.stable && contact.stable);
        }
    }
    // The case: uncompensated at 3.75 ms the 208 Hz sensor mode grows by 1.0038 a period.
    let s = DockingSettings {
        delay_s: 0.00375,
        sensor_compensation: false,
        ..DockingSettings::default()
    };
    let free = loop_stability(&p, &s).unwrap();
    let free = free.configuration(Configuration::Free).unwrap().clone();
    let mode = free.limiting.unwrap();
    assert!((mode.frequency_hz - 208.6).abs() < 1.0, "{mode:?}");
    assert!(
        mode.description.contains("sensor mode"),
        "{}",
        mode.description
    );
}

/// A run that keeps visiting an unstable loop is said to grow, at that loop's rate: the sensed
/// force's envelope over the run grows as fast.
#[test]
fn a_run_through_an_unstable_free_loop_is_said_to_grow() {
    let p = Parameters::paper();
    let s = DockingSettings {
        delay_s: 0.00375,
        sensor_compensation: false,
        t_end_s: 4.0,
        ..DockingSettings::default()
    };
    let run = simulate_docking(&p, &s, Some(1e-4)).unwrap();
    let report = run.report();
    assert!(report.emulated.grows && !report.stability.stable);
    let g = report.emulated.growth_rate_per_s.unwrap();
    let t = 1.0 / s.control_rate_hz;
    let (rho, _) = dominant(&discretise(&plant(&p, &s, false), t, s.delay_s), t);
    assert!(rel(g, rho.ln() / t) < 1e-6, "{g} vs {}", rho.ln() / t);
    // The envelope of |vehicle force| grows over the run.
    let series = run.series.unwrap();
    let peak = |a: f64, b: f64| {
        series
            .t_s
            .iter()
            .zip(&series.vehicle_force_n)
            .filter(|(t, _)| (a..b).contains(*t))
            .map(|(_, f)| f.abs())
            .fold(0.0, f64::max)
    };
    assert!(peak(3.0, 4.0) > 2.0 * peak(1.0, 2.0));
    // And the defaults (compensated) do not grow.
    let calm = simulate_docking(&p, &DockingSettings::default(), None).unwrap();
    assert!(calm.growth_rate_per_s.is_none() && calm.stability.stable);
}

/// The intervals are sorted, disjoint and inside the search range, and the verdict at the
/// settings' delay is whether that delay lies in one.
fn check_intervals(s: &DockingSettings) {
    let p = Parameters::paper();
    let st = loop_stability(&p, s).unwrap();
    let iv = &st.stable_delay_intervals_s;
    for i in iv {
        assert!(
            0.0 <= i[0] && i[0] < i[1] && i[1] <= st.searched_up_to_s,
            "{iv:?}"
        );
    }
    for w in iv.windows(2) {
        assert!(w[0][1] < w[1][0], "{iv:?}");
    }
    let inside = iv.iter().any(|i| i[0] <= s.delay_s && s.delay_s < i[1]);
    assert_eq!(st.stable, inside, "{s:?}: {iv:?}");
    if let Some(c) = st.critical_delay_s {
        assert_eq!(st.stable, s.delay_s < c, "{s:?}");
    }
}

proptest! {
    #![proptest_config(crate::proptest_config(24))]
    /// `stable` is "the delay lies in a stable interval", and every case agrees with the
    /// explicit matrix's eigenvalues built here: the delay facility in contact, the platform free
    /// and in contact (loops up to 80 eigenvalues).
    #[test]
    fn stable_is_the_delay_inside_a_stable_interval(
        platform in any::<bool>(),
        comp in any::<bool>(),
        rate in 200.0f64..5000.0,
        periods in 0.0f64..40.0,
        damping in 0.0f64..5000.0,
        stiffness in 1e4f64..1e6,
    ) {
        let delay = periods / rate;
        let s = DockingSettings {
            facility: if platform { Facility::Platform } else { Facility::Delay },
            sensor_compensation: comp,
            control_rate_hz: rate,
            delay_s: delay,
            contact_damping_n_s_per_m: damping,
            contact_stiffness_n_per_m: stiffness,
            ..DockingSettings::default()
        };
        check_intervals(&s);
        // Every case against the test's own loop (issue 40, item 6): the delay facility in
        // contact, the platform free and in contact (its plant from the paper's equations).
        let t = 1.0 / rate;
        let st = loop_stability(&Parameters::paper(), &s).unwrap();
        let configurations: &[Configuration] = if platform {
            &[Configuration::Free, Configuration::Contact]
        } else {
            &[Configuration::Contact]
        };
        for &configuration in configurations {
            let contact = configuration == Configuration::Contact;
            let d = discretise(&plant(&Parameters::paper(), &s, contact), t, delay);
            // A sample that reads nothing (the compensated sensor, free): the block-triangular
            // roots, which a Schur iteration on the whole matrix may not reach.
            let rho = if d.c.iter().all(|&v| v == 0.0) {
                open_loop_roots(&d).iter().map(|z| z.norm()).fold(0.0, f64::max)
            } else {
                dominant(&d, t).0
            };
            let engine = st.configuration(configuration).unwrap();
            if (rho - 1.0).abs() > 1e-9 {
                prop_assert_eq!(engine.stable, rho < 1.0, "{:?}: rho {}", configuration, rho);
            }
            prop_assert!((engine.spectral_radius - rho).abs() < 1e-8 * rho.max(1e-3),
                "{:?}: {} vs {}", configuration, engine.spectral_radius, rho);
        }
    }
}

/// One case, one answer: metrics only, with series, in a map cell, for a touch off and exactly on
/// a control sample (2 mm at 0.05 m/s is 40 periods at 1 kHz).
#[test]
fn one_case_gives_one_answer_on_every_path() {
    let p = Parameters::paper();
    for facility in [Facility::Delay, Facility::Platform] {
        for gap in [0.002, 0.00203] {
            for delay in [0.0025, 0.0075, 0.0123] {
                let s = DockingSettings {
                    facility,
                    gap_m: gap,
                    delay_s: delay,
                    ..DockingSettings::default()
                };
                let bare = run_facility(&p, &s, facility, None).unwrap().metrics;
                let with = run_facility(&p, &s, facility, Some(1e-4)).unwrap().metrics;
                let x = MapAxis::parse(&format!("delay_s={delay}:{delay}:1")).unwrap();
                let y = MapAxis::parse(&format!("gap_m={gap}:{gap}:1"));
                // gap_m is not a map variable: vary the closing velocity by nothing instead.
                let y = y.unwrap_or_else(|_| {
                    let v = s.closing_velocity_m_s;
                    MapAxis::parse(&format!("closing_velocity_m_s={v}:{v}:1")).unwrap()
                });
                let map = docking_map(&p, &s, &x, &y).unwrap();
                let (a, b, c) = (
                    bare.restitution.unwrap(),
                    with.restitution.unwrap(),
                    map.restitution[0][0].unwrap(),
                );
                let what = format!("{facility} gap {gap} delay {delay}");
                // The platform's restitution is its velocity after 2 s: whole periods and
                // pieces round apart over the compensated sensor's residue after the release
                // (1.6e-12 seen at 12.3 ms).
                let limit = if facility == Facility::Platform {
                    1e-11
                } else {
                    1e-12
                };
                assert!((a - b).abs() < limit, "{what}: {a} vs {b} with series");
                assert!((a - c).abs() < limit, "{what}: {a} vs {c} in a map cell");
                assert!(
                    (bare.peak_contact_force_n - with.peak_contact_force_n).abs()
                        < 1e-9 * bare.peak_contact_force_n,
                    "{what}"
                );
                assert_eq!(bare.touches, with.touches, "{what}");
            }
        }
    }
}

/// The touch rule: a touch exactly on a sample is seen by that sample, so the restitution there
/// equals the limit from just before the sample instant (a touch a hair earlier), not from after.
#[test]
fn a_touch_on_a_sample_instant_counts_as_before_it() {
    let p = Parameters::paper();
    let on = DockingSettings {
        facility: Facility::Delay,
        gap_m: 0.002,
        delay_s: 0.0025,
        ..DockingSettings::default()
    };
    let e = |gap: f64| {
        run_facility(
            &p,
            &DockingSettings { gap_m: gap, ..on },
            Facility::Delay,
            None,
        )
        .unwrap()
        .metrics
        .restitution
        .unwrap()
    };
    let (at, before, after) = (e(0.002), e(0.002 - 1e-12), e(0.002 + 1e-12));
    assert!((at - before).abs() < 1e-6, "{at} vs {before}");
    assert!(
        (at - after).abs() > 1e-4,
        "{at} vs {after}: the jump is physical"
    );
}

/// The rightmost root of the continuous delayed contact `m s^2 + (c s + k) e^(-s tau) = 0`,
/// by Newton from the undelayed contact's root (the closed form's branch).
fn continuous_contact_root(s: &DockingSettings, tau: f64) -> C {
    let (m, k, c) = (
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
    );
    let mut z = C::new(-c / (2.0 * m), (k / m - (c / (2.0 * m)).powi(2)).sqrt());
    for _ in 0..100 {
        let e = (-z * tau).exp();
        let f = m * z * z + (c * z + k) * e;
        let df = 2.0 * m * z + c * e - tau * (c * z + k) * e;
        let step = f / df;
        z -= step;
        if step.norm() < 1e-15 * z.norm() {
            break;
        }
    }
    z
}

/// The eigenvalues of the test's open loop (its sample reads nothing: `c = 0`), whose
/// explicit matrix is block triangular: the delay line's zeros, the vehicle's exact free
/// flight `[[1, T], [0, 1]]` (nothing acts on it) and the rest of `phi` (the states after the
/// vehicle's two), by its own Schur form.
fn open_loop_roots(d: &Discrete) -> Vec<C> {
    assert!(
        d.c.iter().all(|&v| v == 0.0),
        "the test's loop has feedback"
    );
    let m = d.phi.nrows();
    if m <= 2 {
        return Vec::new();
    }
    // The vehicle's rows read only the vehicle (no force): block triangular.
    for i in 0..2 {
        for j in 2..m {
            assert_eq!(d.phi[(i, j)], 0.0);
        }
    }
    let rest = d.phi.view((2, 2), (m - 2, m - 2)).clone_owned();
    nalgebra::linalg::Schur::try_new(balanced(rest), 1e-15, 100_000)
        .expect("Schur")
        .complex_eigenvalues()
        .iter()
        .map(|z| C::new(z.re, z.im))
        .collect()
}

/// The explicit matrix's eigenvalue of largest modulus (free flight set apart, as `dominant`).
fn dominant_root(d: &Discrete, period: f64) -> C {
    d.eigenvalues()
        .into_iter()
        .filter(|z| (z - 1.0).norm() > 1e-3 * period)
        .fold(
            C::new(0.0, 0.0),
            |a, b| if b.norm() > a.norm() { b } else { a },
        )
}

/// A root polished by Newton on the test's return difference (the explicit matrix's
/// eigenvalues carry the rounding of a 500-dimensional Schur iteration; this removes it).
fn polished(d: &Discrete, z0: C) -> C {
    let mut z = z0;
    for _ in 0..30 {
        let h = 1e-9 * z.norm();
        let f = d.return_difference(z);
        let df = (d.return_difference(z + h) - d.return_difference(z - h)) / (2.0 * h);
        let step = f / df;
        if !(step.re.is_finite() && step.im.is_finite()) {
            break;
        }
        z -= step;
        if step.norm() < 1e-16 {
            break;
        }
    }
    assert!(
        (z - z0).norm() < 1e-6,
        "Newton left the eigenvalue: {z0} -> {z}"
    );
    z
}

fn growth_of(radius: f64, t: f64) -> f64 {
    radius.ln() / t
}

/// Issue 38, item 1: the verdicts at 100 kHz and at the highest rate the settings allow
/// (1 MHz), with delay lines up to the search limit (4096 periods), on both facilities and
/// every compensator the verdicts analyse, against the test's own loops: the delay
/// facility's free loop has no feedback (radius 0 apart from free flight), its contact loop
/// the continuous delayed contact's root (the hold adds half a period); the compensated
/// platform's free loop reads nothing either (its roots are the structure's under the servo,
/// from the test's own matrix); the uncompensated platform and the compensated platform in
/// contact against the test's explicit shift-register matrix where it is small enough to
/// solve (up to 500 periods).
#[test]
fn verdicts_hold_at_100_khz_and_1_mhz_up_to_the_search_limit() {
    use stewart_model::docking::Compensator;
    let p = Parameters::paper();
    for rate in [1e5, 1e6] {
        let t = 1.0 / rate;
        #[allow(clippy::cast_precision_loss)]
        let longest = (stewart_model::docking::settings::MAX_DELAY_SAMPLES as f64 - 0.5) * t;
        let delays: Vec<f64> = [0.001, 0.005, 0.015, longest]
            .into_iter()
            .filter(|&d| d <= longest)
            .collect();
        for &delay in &delays {
            // The delay facility, free: every compensator the verdicts analyse.
            for comp in Compensator::ALL {
                let s = DockingSettings {
                    facility: Facility::Delay,
                    control_rate_hz: rate,
                    delay_s: delay,
                    compensator: comp,
                    ..DockingSettings::default()
                };
                let st = loop_stability(&p, &s).unwrap();
                let free = st.configuration(Configuration::Free).unwrap();
                assert!(free.stable, "{rate} Hz, {delay} s, {comp}: {free:?}");
                // The phase lead's own pole (its lag state) is a root of the free loop too.
                let lead = if comp == Compensator::PhaseLead {
                    (-t / s.lead_filter().1).exp()
                } else {
                    0.0
                };
                assert!(
                    (free.spectral_radius - lead).abs() <= 1e-12,
                    "{rate} Hz, {delay} s, {comp}: radius {} against {lead}",
                    free.spectral_radius
                );
                assert_eq!(free.free_flight_poles, 2, "{rate} Hz, {delay} s, {comp}");
                assert!(!free.has_feedback, "{rate} Hz, {delay} s, {comp}");
            }
            // The delay facility in contact: the continuous root, the hold's half period added.
            let s = DockingSettings {
                facility: Facility::Delay,
                control_rate_hz: rate,
                delay_s: delay,
                ..DockingSettings::default()
            };
            let root = continuous_contact_root(&s, delay + 0.5 * t);
            let st = loop_stability(&p, &s).unwrap();
            let contact = st.configuration(Configuration::Contact).unwrap();
            let growth = growth_of(contact.spectral_radius, t);
            assert!(
                (growth - root.re).abs() < 1e-4 * root.re.abs() + 1e-6,
                "{rate} Hz, {delay} s: growth {growth} /s against the continuous {}",
                root.re
            );
            assert_eq!(contact.stable, root.re < 0.0, "{rate} Hz, {delay} s");
            assert_eq!(st.stable, root.re < 0.0, "{rate} Hz, {delay} s");
            // The compensated platform's free loop: the structure's roots.
            let s = DockingSettings {
                control_rate_hz: rate,
                delay_s: delay,
                ..DockingSettings::default()
            };
            let reference = open_loop_roots(&discretise(&plant(&p, &s, false), t, delay));
            let worst = reference.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
            let st = loop_stability(&p, &s).unwrap();
            let free = st.configuration(Configuration::Free).unwrap();
            let (g, g_ref) = (growth_of(free.spectral_radius, t), growth_of(worst, t));
            assert!(
                (g - g_ref).abs() < 1e-5 * g_ref.abs(),
                "{rate} Hz, {delay} s: free growth {g} /s against {g_ref} /s"
            );
            assert_eq!(free.stable, worst < 1.0, "{rate} Hz, {delay} s");
            assert!(free.stable, "{rate} Hz, {delay} s: {}", st.verdict);
            // Every compensator on the compensated platform: the free loop is the same.
            for comp in Compensator::ALL {
                let sc = DockingSettings {
                    compensator: comp,
                    ..s
                };
                let st = loop_stability(&p, &sc).unwrap();
                let f = st.configuration(Configuration::Free).unwrap();
                let lead = if comp == Compensator::PhaseLead {
                    (-t / sc.lead_filter().1).exp()
                } else {
                    0.0
                };
                assert!(
                    f.stable && (f.spectral_radius - free.spectral_radius.max(lead)).abs() < 1e-12,
                    "{rate} Hz, {delay} s, {comp}: {f:?}"
                );
            }
        }
        // With feedback, against the explicit matrix (at most 500 periods of delay).
        for (comp, configuration) in [
            (false, Configuration::Free),
            (true, Configuration::Contact),
            (false, Configuration::Contact),
        ] {
            let delay = 500.0 * t;
            let s = DockingSettings {
                control_rate_hz: rate,
                delay_s: delay,
                sensor_compensation: comp,
                ..DockingSettings::default()
            };
            let d = discretise(
                &plant(&p, &s, configuration != Configuration::Free),
                t,
                delay,
            );
            let rho = polished(&d, dominant_root(&d, t)).norm();
            let st = loop_stability(&p, &s).unwrap();
            let c = st.configuration(configuration).unwrap();
            let (g, g_ref) = (growth_of(c.spectral_radius, t), growth_of(rho, t));
            assert!(
                (g - g_ref).abs() < 1e-5 * g_ref.abs(),
                "{rate} Hz, compensation {comp}, {configuration:?}: growth {g} /s against {g_ref} /s"
            );
            assert_eq!(c.stable, rho < 1.0, "{rate} Hz, {comp}, {configuration:?}");
        }
    }
}

/// Issue 38, item 2: one touch rule everywhere a contact is judged. With the gap at 2.0 mm the
/// touch falls on the 40 ms sample (1 kHz), where the compensators' contact models judge it
/// too; a gap 1e-15 m either way (2e-14 s, inside the rule's window, on either side of the
/// instant by rounding) gives the same run with every compensator on both facilities.
#[test]
fn every_compensator_judges_a_touch_on_a_sample_instant_as_the_facility_does() {
    use stewart_model::docking::Compensator;
    let p = Parameters::paper();
    for facility in [Facility::Delay, Facility::Platform] {
        for comp in Compensator::ALL {
            let on = DockingSettings {
                facility,
                compensator: comp,
                gap_m: 0.002,
                ..DockingSettings::default()
            };
            let e = |gap: f64| {
                run_facility(&p, &DockingSettings { gap_m: gap, ..on }, facility, None)
                    .unwrap()
                    .metrics
                    .restitution
                    .unwrap()
            };
            let at = e(0.002);
            for moved in [0.002 - 1e-15, 0.002 + 1e-15] {
                let there = e(moved);
                assert!(
                    (there - at).abs() < 1e-9,
                    "{facility} {comp}: {there} at a gap of {moved} m against {at} at 2 mm"
                );
            }
        }
    }
}
