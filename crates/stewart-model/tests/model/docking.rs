//! The docking engine checked against values computed another way: the ideal contact's closed
//! forms, first-order delay theory and an independent delay-equation integration, the
//! continuous-time critical delay, the explicit shift-register matrix's eigenvalues, growth
//! rates measured in simulations, and properties over random settings.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use std::f64::consts::PI;
use stewart_model::Parameters;
use stewart_model::docking::{
    Compensator, ContactMetrics, DockingSettings, EventKind, Facility, IdealImpact, MapAxis,
    MapVariable, docking_map, loop_stability, run_facility, simulate_docking,
};
use stewart_model::scenario::Scenario;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn metrics(s: &DockingSettings, f: Facility) -> ContactMetrics {
    run_facility(&Parameters::paper(), s, f, None)
        .unwrap()
        .metrics
}

/// m = 1000 kg on k = 1e5 N/m: w = 10 rad/s.
fn ten_rad_s(c: f64) -> DockingSettings {
    DockingSettings {
        vehicle_mass_kg: 1000.0,
        contact_stiffness_n_per_m: 1e5,
        contact_damping_n_s_per_m: c,
        closing_velocity_m_s: 0.05,
        gap_m: 0.0,
        ..DockingSettings::default()
    }
}

#[test]
fn ideal_undamped_contact_matches_the_half_sine() {
    let s = DockingSettings {
        contact_damping_n_s_per_m: 0.0,
        gap_m: 0.013,
        ..DockingSettings::default()
    };
    let m = metrics(&s, Facility::Ideal);
    let w = (s.contact_stiffness_n_per_m / s.vehicle_mass_kg).sqrt();
    let v0 = s.closing_velocity_m_s;
    assert!(rel(m.contact_duration_s, PI / w) < 1e-9, "{m:?}");
    let peak = v0 * (s.contact_stiffness_n_per_m * s.vehicle_mass_kg).sqrt();
    assert!(rel(m.peak_contact_force_n, peak) < 1e-9, "{m:?}");
    assert!((m.restitution.unwrap() - 1.0).abs() < 1e-9, "{m:?}");
    assert!((m.energy_ratio - 1.0).abs() < 1e-9);
    assert!((m.first_contact_s.unwrap() - s.gap_m / v0).abs() < 1e-12);
    assert_eq!(m.touches, 1);
    assert!(!m.latched);
}

#[test]
fn ideal_damped_contact_matches_the_closed_forms() {
    // zeta from light (peak inside the contact) to over-damped (peak at touch).
    for zeta in [0.05, 0.2, 0.45, 0.55, 0.9, 1.0, 1.7, 4.0] {
        let base = DockingSettings::default();
        let c = zeta * 2.0 * (base.contact_stiffness_n_per_m * base.vehicle_mass_kg).sqrt();
        let s = DockingSettings {
            contact_damping_n_s_per_m: c,
            ..base
        };
        let m = metrics(&s, Facility::Ideal);
        let cf = IdealImpact::closed_form(
            s.vehicle_mass_kg,
            s.contact_stiffness_n_per_m,
            c,
            s.closing_velocity_m_s,
        );
        assert!(
            rel(m.contact_duration_s, cf.contact_duration_s) < 1e-9,
            "zeta {zeta}: {m:?} vs {cf:?}"
        );
        assert!(
            rel(m.peak_contact_force_n, cf.peak_contact_force_n) < 1e-9,
            "zeta {zeta}: {m:?} vs {cf:?}"
        );
        assert!(
            rel(m.restitution.unwrap(), cf.restitution) < 1e-9,
            "zeta {zeta}: {m:?} vs {cf:?}"
        );
    }
    // The closed form's own limits: zeta -> 0 gives the half sine; zeta = 1 from both sides.
    let cf0 = IdealImpact::closed_form(1000.0, 1e5, 0.0, 0.05);
    assert!(rel(cf0.contact_duration_s, PI / 10.0) < 1e-15);
    assert!(rel(cf0.peak_contact_force_n, 0.05 * 1e4) < 1e-15);
    let crit = 2.0 * (1e5f64 * 1000.0).sqrt();
    let below = IdealImpact::closed_form(1000.0, 1e5, crit * (1.0 - 1e-7), 0.05);
    let at = IdealImpact::closed_form(1000.0, 1e5, crit, 0.05);
    let above = IdealImpact::closed_form(1000.0, 1e5, crit * (1.0 + 1e-7), 0.05);
    for (a, b) in [(below, at), (above, at)] {
        assert!(rel(a.contact_duration_s, b.contact_duration_s) < 1e-5);
        assert!(rel(a.restitution, b.restitution) < 1e-5);
    }
}

/// The delay facility's restitution for an undamped contact of w = 10 rad/s: against the
/// first-order theory restitution^2 ~ 1 + pi w T, docking.md's fine-step numbers and an
/// independent velocity-Verlet integration of the delay equation written here (converged in its
/// step: 1.0158315169 at T = 1 ms, 1.0319108413 at 2 ms). The zero-order hold adds half a control
/// period, so the facility runs at 1 MHz with `delay_s = T - T_s / 2`.
#[test]
fn delay_facility_energy_gain_matches_delay_theory() {
    let rate = 1e6;
    let run = |t: f64| {
        let s = DockingSettings {
            facility: Facility::Delay,
            control_rate_hz: rate,
            delay_s: t - 0.5 / rate,
            t_end_s: 0.4,
            ..ten_rad_s(0.0)
        };
        metrics(&s, Facility::Delay).restitution.unwrap()
    };
    let e1 = run(1e-3);
    let e2 = run(2e-3);
    // Independent integration (velocity Verlet of m x'' = -k max(x(t - T), 0), below).
    for (t, e) in [(1e-3, e1), (2e-3, e2)] {
        let want = verlet_delay_restitution(1000.0, 1e5, 0.05, t, 1e-6);
        let finer = verlet_delay_restitution(1000.0, 1e5, 0.05, t, 5e-7);
        assert!(
            (want - finer).abs() < 1e-9,
            "the integration converged: {want} vs {finer}"
        );
        assert!((e - want).abs() < 2e-7, "T {t}: {e} vs {want}");
    }
    // docking.md's numbers: 1.0319 at 2 ms to its digits; 1.01585 at 1 ms within 2e-5 (the
    // independent integration above gives 1.015832, 1.8e-5 below the printed value).
    assert!((e2 - 1.0319).abs() < 5e-5, "{e2}");
    assert!((e1 - 1.01585).abs() < 2e-5, "{e1}");
    // First order: restitution^2 - 1 ~ pi w T, within a few per cent for w T <= 0.02.
    for (t, e) in [(1e-3, e1), (2e-3, e2)] {
        let first = PI * 10.0 * t;
        assert!(
            rel(e * e - 1.0, first) < 0.035,
            "T {t}: {} vs {first}",
            e * e - 1.0
        );
    }
    let small = run(1e-4);
    assert!(
        rel(small * small - 1.0, PI * 10.0 * 1e-4) < 0.005,
        "{small}"
    );
}

/// The restitution of a vehicle of mass `m` closing at `v0` on an undamped contact of
/// stiffness `k` whose force reaches it `t_delay` late: m x'' = -k max(x(t - T), 0) from x = 0,
/// x' = v0, by velocity Verlet in steps of `dt` (T a whole number of them), until the delayed
/// penetration has been negative for good; the exit speed over v0.
fn verlet_delay_restitution(m: f64, k: f64, v0: f64, t_delay: f64, dt: f64) -> f64 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let lag = (t_delay / dt).round() as usize;
    let mut xs: Vec<f64> = vec![0.0];
    let (mut x, mut v) = (0.0_f64, v0);
    let accel = |xs: &[f64]| {
        let i = xs.len() - 1;
        let delayed = if i >= lag {
            xs[i - lag]
        } else {
            f64::NEG_INFINITY
        };
        -k * delayed.max(0.0) / m
    };
    let mut a = accel(&xs);
    loop {
        x += v * dt + 0.5 * a * dt * dt;
        xs.push(x);
        let a_next = accel(&xs);
        v += 0.5 * (a + a_next) * dt;
        a = a_next;
        // Out of contact, moving away, and no delayed force left to come.
        let i = xs.len() - 1;
        if x < 0.0 && v < 0.0 && i > lag && xs[i - lag..].iter().all(|p| *p < 0.0) {
            return -v / v0;
        }
    }
}

/// m s^2 + (c s + k) e^(-sT) = 0 crosses the imaginary axis at w_c^2 = (c^2 + sqrt(c^4 +
/// 4 m^2 k^2)) / (2 m^2), T_c = atan(c w_c / k) / w_c; the sampled loop's critical delay plus
/// half a period (the hold) must match it at a high control rate.
#[test]
fn latched_critical_delay_matches_the_continuous_time_result() {
    let (m, k, c) = (1000.0f64, 1e5f64, 2000.0f64);
    let wc = ((c * c + (c.powi(4) + 4.0 * m * m * k * k).sqrt()) / (2.0 * m * m)).sqrt();
    let tc = (c * wc / k).atan() / wc;
    // docking.md: w_c = 10.1005 rad/s, T_c = 19.73 ms.
    assert!((wc - 10.1005).abs() < 5e-5, "{wc}");
    assert!((tc - 0.01973).abs() < 5e-6, "{tc}");
    for rate in [1e3, 1e4] {
        let s = DockingSettings {
            facility: Facility::Delay,
            control_rate_hz: rate,
            delay_s: 0.0,
            ..ten_rad_s(c)
        };
        let st = loop_stability(&Parameters::paper(), &s).unwrap();
        let crit = st.critical_delay_s.unwrap();
        assert!(
            rel(crit + 0.5 / rate, tc) < 2e-6,
            "rate {rate}: {crit} + T/2 vs {tc}"
        );
        assert!(st.stable, "stable at zero delay");
        // Either side of the critical delay, by the loop written in loop_stability.rs.
        let lp = |d: f64| independent_radius(&DockingSettings { delay_s: d, ..s }, true);
        assert!(lp(crit * 0.99) < 1.0 && lp(crit * 1.01) > 1.0);
    }
    // Undamped: any delay destabilises it (the hold alone does).
    let s0 = DockingSettings {
        facility: Facility::Delay,
        delay_s: 0.0,
        ..ten_rad_s(0.0)
    };
    let st0 = loop_stability(&Parameters::paper(), &s0).unwrap();
    assert!(!st0.stable);
    // Unstable at zero delay: no critical delay, and no stable interval starting at 0.
    assert_eq!(st0.critical_delay_s, None);
    assert!(st0.stable_delay_intervals_s.iter().all(|i| i[0] > 0.0));
}

/// The spectral radius of the sampled loop (in contact, or free) by the discrete-time loop
/// `loop_stability.rs` writes from the equations (its own hold discretisation and shift
/// register, not the engine's matrices).
fn independent_radius(s: &DockingSettings, contact: bool) -> f64 {
    use crate::loop_stability::{discretise, dominant, plant};
    let period = s.control_period_s();
    let d = discretise(&plant(&Parameters::paper(), s, contact), period, s.delay_s);
    dominant(&d, period).0
}

/// A latched, delayed contact oscillates with the dominant closed-loop eigenvalue: the envelope
/// of the simulated contact force grows (or decays) by the spectral radius per control period
/// (the radius from the loop written in the tests, not the engine's).
#[test]
fn latched_growth_rate_equals_the_spectral_radius() {
    for delay in [0.010, 0.025] {
        let s = DockingSettings {
            facility: Facility::Delay,
            delay_s: delay,
            capture_stroke_m: 1e-4,
            t_end_s: 30.0,
            ..ten_rad_s(2000.0)
        };
        let p = Parameters::paper();
        let run = run_facility(&p, &s, Facility::Delay, Some(1e-3)).unwrap();
        assert!(run.metrics.latched);
        let series = run.series.unwrap();
        // Least-squares slope of ln |F| at the local maxima of |F| over 8-28 s.
        let f = &series.contact_force_n;
        let (mut n, mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 1..f.len() - 1 {
            let t = series.t_s[i];
            if (8.0..=28.0).contains(&t)
                && f[i].abs() > f[i - 1].abs()
                && f[i].abs() >= f[i + 1].abs()
            {
                let y = f[i].abs().ln();
                n += 1.0;
                st += t;
                sy += y;
                stt += t * t;
                sty += t * y;
            }
        }
        assert!(n > 40.0, "{n} peaks");
        let measured = (n * sty - st * sy) / (n * stt - st * st);
        let rho = independent_radius(&s, true);
        let predicted = rho.ln() * s.control_rate_hz;
        assert!(
            (measured - predicted).abs() < 1e-3 * predicted.abs() + 1e-4,
            "delay {delay}: measured {measured} /s, predicted {predicted} /s"
        );
        assert_eq!(predicted > 0.0, delay > 0.0193, "{predicted}");
    }
}

/// With sensor compensation, no delay, a fast loop and a stiff servo the platform reproduces the
/// ideal docking. The paper's structure keeps a floor of about 5e-4 in restitution (the
/// crossbeam and sensor compliance between the servoed x1 and the contact, m3's own inertia);
/// with k2 and k3 a hundred times stiffer the error keeps shrinking along the ladder.
#[test]
fn platform_with_compensation_converges_to_the_ideal() {
    let base = DockingSettings {
        facility: Facility::Platform,
        sensor_compensation: true,
        delay_s: 0.0,
        ..DockingSettings::default()
    };
    let ideal = metrics(&base, Facility::Ideal);
    let errors = |p: &Parameters, ladder: &[(f64, f64)]| -> Vec<[f64; 3]> {
        ladder
            .iter()
            .map(|&(rate, bandwidth)| {
                let s = DockingSettings {
                    control_rate_hz: rate,
                    servo_bandwidth_hz: bandwidth,
                    ..base
                };
                let m = run_facility(p, &s, Facility::Platform, None)
                    .unwrap()
                    .metrics;
                [
                    (m.restitution.unwrap() - ideal.restitution.unwrap()).abs(),
                    rel(m.peak_contact_force_n, ideal.peak_contact_force_n),
                    rel(m.contact_duration_s, ideal.contact_duration_s),
                ]
            })
            .collect()
    };
    let stiff = Parameters {
        k2_n_per_m: 3.6e10,
        k3_n_per_m: 7.5e9,
        ..Parameters::paper()
    };
    let e = errors(
        &stiff,
        &[(1e3, 7.0), (1e4, 20.0), (3e4, 60.0), (1e5, 150.0)],
    );
    for w in e.windows(2) {
        for q in 0..3 {
            assert!(w[1][q] < w[0][q], "{e:?}");
        }
    }
    let last = e[e.len() - 1];
    assert!(last[0] < 1e-4 && last[1] < 1e-4 && last[2] < 1e-4, "{e:?}");
    assert!(
        e[0][0] > 1e-3,
        "the default-like facility is visibly off: {e:?}"
    );
    let paper = errors(&Parameters::paper(), &[(1e3, 7.0), (1e5, 60.0)]);
    assert!(
        paper[1][0] < 1e-3 && paper[1][0] < 0.2 * paper[0][0],
        "{paper:?}"
    );
}

/// Events and metrics do not depend on the output step (the output is read off the exact
/// solution without touching it); samples land on the requested times.
#[test]
fn events_do_not_depend_on_the_output_step() {
    let p = Parameters::paper();
    for facility in Facility::ALL {
        // The touch lands between control samples: at a sample instant (2 mm at 0.05 m/s is
        // exactly 40 periods) the sampled Kelvin-Voigt force is 0 or c v depending on the last
        // bit of the touch time, and two correct runs may differ in it.
        let s = DockingSettings {
            facility,
            delay_s: 0.0037,
            gap_m: 0.00213,
            sensor_compensation: true,
            t_end_s: 1.0,
            ..DockingSettings::default()
        };
        let a = run_facility(&p, &s, facility, Some(1e-3)).unwrap();
        let b = run_facility(&p, &s, facility, Some(7.3e-4)).unwrap();
        let c = run_facility(&p, &s, facility, Some(1e-2)).unwrap();
        assert!(!a.metrics.events.is_empty(), "{facility}");
        for other in [&b, &c] {
            assert_eq!(a.metrics.events, other.metrics.events, "{facility}");
            assert_eq!(a.metrics.restitution, other.metrics.restitution);
            assert_eq!(
                a.metrics.peak_contact_force_n,
                other.metrics.peak_contact_force_n
            );
        }
        let series = b.series.unwrap();
        assert_eq!(series.len(), 1 + (1.0f64 / 7.3e-4).floor() as usize + 1);
        assert!((series.t_s[100] - 100.0 * 7.3e-4).abs() < 1e-15);
        assert_eq!(*series.t_s.last().unwrap(), 1.0);
        // The metrics-only run gives the same events, to rounding: it takes an open period of
        // two pieces in one product (Phi_1 Phi_0), so its last bits differ.
        let d = run_facility(&p, &s, facility, None).unwrap();
        assert_eq!(a.metrics.events.len(), d.metrics.events.len(), "{facility}");
        for (x, y) in a.metrics.events.iter().zip(&d.metrics.events) {
            assert_eq!(x.kind, y.kind, "{facility}");
            assert!((x.t_s - y.t_s).abs() < 1e-11, "{facility}: {x:?} vs {y:?}");
        }
        let (ea, ed) = (
            a.metrics.restitution.unwrap(),
            d.metrics.restitution.unwrap(),
        );
        assert!((ea - ed).abs() < 1e-10, "{facility}: {ea} vs {ed}");
        let (fa, fd) = (
            a.metrics.peak_contact_force_n,
            d.metrics.peak_contact_force_n,
        );
        assert!((fa - fd).abs() < 1e-10 * fa, "{facility}: {fa} vs {fd}");
    }
}

/// The metrics-only run takes a period of two pieces where nothing happens in one product (open,
/// closed or latched; with and without the latch); with the uncompensated sensor the vehicle
/// force changes between the pieces even while the contact is open (the coil spring's reading),
/// so the product's held-force correction matters. With a compensator the second arrival of the
/// period is taken on the vehicle's state at mid-period (red when the period's start was used), and
/// kept only when the period goes whole. Its events, restitution and peak equal the recorded
/// run's (which steps piece by piece) to rounding, for every compensator, the virtual
/// compliance included.
#[test]
fn whole_periods_equal_piece_by_piece_stepping() {
    let p = Parameters::paper();
    let cases = [
        (Facility::Platform, 0.0037, 0.0),
        (Facility::Platform, 0.0121, 0.0),
        (Facility::Delay, 0.0064, 0.0),
        (Facility::Platform, 0.0037, 0.003),
        (Facility::Delay, 0.0064, 0.003),
    ];
    // Every compensator (issue 40, item 9: the virtual compliance too; on the platform its
    // metrics-only path is then compared with the piece-by-piece run with outputs).
    let compensators = Compensator::ALL;
    for ((facility, delay, stroke), compensator) in
        cases.into_iter().flat_map(|c| compensators.map(|k| (c, k)))
    {
        let s = DockingSettings {
            facility,
            delay_s: delay,
            gap_m: 0.00213,
            capture_stroke_m: stroke,
            compensator,
            ..DockingSettings::default()
        };
        let a = run_facility(&p, &s, facility, Some(1e-3)).unwrap().metrics;
        let d = run_facility(&p, &s, facility, None).unwrap().metrics;
        assert!(a.touches >= 1, "{facility} {delay} {compensator}");
        assert_eq!(
            a.events.len(),
            d.events.len(),
            "{facility} {delay} {compensator}: {a:?} vs {d:?}"
        );
        for (x, y) in a.events.iter().zip(&d.events) {
            assert_eq!(x.kind, y.kind);
            assert!(
                (x.t_s - y.t_s).abs() < 1e-10,
                "{facility} {delay} {compensator}: {x:?} vs {y:?}"
            );
        }
        match (a.restitution, d.restitution) {
            (Some(x), Some(y)) => assert!(
                (x - y).abs() < 1e-9,
                "{facility} {delay} {compensator}: {x} vs {y}"
            ),
            (x, y) => assert_eq!(x, y),
        }
        let (fa, fd) = (a.peak_contact_force_n, d.peak_contact_force_n);
        assert!(
            (fa - fd).abs() < 1e-9 * fa,
            "{facility} {delay} {compensator}: {fa} vs {fd}"
        );
    }
}

/// Every touch is located where the contact closes: the first instant after the last release
/// at which the penetration `d = x3 - gap` and the Kelvin-Voigt force `F = k d + c d'` are both
/// positive, found here in the recorded motion (`d'` by central differences, 10 us apart) to
/// within two samples. The virtual compliance on the platform chatters: the contact opens and
/// closes again and again, often with the penetration still positive while the force turns from
/// pulling to pushing. Those touches the event search used to leave where its iteration limit
/// stopped it, up to 0.4 ms late (it compared metres to newtons and crept along the wrong branch).
#[test]
fn touches_are_located_where_penetration_and_force_turn_positive() {
    let p = Parameters::paper();
    let s = DockingSettings {
        compensator: Compensator::VirtualCompliance,
        delay_s: 0.002,
        contact_stiffness_n_per_m: 1e4,
        t_end_s: 1.0,
        ..DockingSettings::default()
    };
    let dt = 1e-5;
    let run = run_facility(&p, &s, Facility::Platform, Some(dt)).unwrap();
    let series = run.series.unwrap();
    let (x3, gap) = (&series.x_m[2], s.gap_m);
    let n = series.len();
    let closed_at = |i: usize| closed_in_motion(&s, &series, i);
    let mut after = 0.0;
    let (mut touches, mut pressed) = (0, 0);
    for e in &run.metrics.events {
        if e.kind == EventKind::Touch {
            let first = (1..n - 1)
                .find(|&i| series.t_s[i] > after + 2.0 * dt && closed_at(i))
                .unwrap();
            let t = series.t_s[first];
            assert!(
                (t - e.t_s).abs() <= 2.0 * dt,
                "touch {touches} at {} s: the motion closes the contact at {t} s",
                e.t_s
            );
            // The penetration at the touch (linear between the samples around it).
            let i = series.t_s.partition_point(|&ts| ts < e.t_s).max(1);
            let w = (e.t_s - series.t_s[i - 1]) / (series.t_s[i] - series.t_s[i - 1]);
            if x3[i - 1] + w * (x3[i] - x3[i - 1]) - gap > 1e-6 {
                pressed += 1;
            }
            touches += 1;
        }
        after = e.t_s;
    }
    assert!(
        touches >= 10 && pressed >= 5,
        "{touches} touches, {pressed} of them with the penetration positive"
    );
}

/// Whether the recorded motion says the contact (on m3) is closed at sample `i`: the
/// penetration `d = x3 - gap` and the Kelvin-Voigt force `k d + c d'` both positive, `d'` by
/// central differences.
fn closed_in_motion(
    s: &DockingSettings,
    series: &stewart_model::docking::DockingSeries,
    i: usize,
) -> bool {
    let x3 = &series.x_m[2];
    let d = x3[i] - s.gap_m;
    let rate = (x3[i + 1] - x3[i - 1]) / (series.t_s[i + 1] - series.t_s[i - 1]);
    d > 0.0 && s.contact_stiffness_n_per_m * d + s.contact_damping_n_s_per_m * rate > 0.0
}

/// Issue 38, item 6: grazing touches. Over the virtual-compliance map's range (the platform,
/// delay 0 to 30 ms, contact stiffness 1e4 to 1e6 N/m, 1 s runs; 9 x 7 cells here), every time
/// the recorded motion (d and F by central differences, 10 us samples) closes the contact after
/// an event, the engine's next touch is within two samples of it: none is missed because the
/// contact closed and opened again inside one step (the step's ends read open both times).
#[test]
fn no_touch_is_missed_inside_a_step_over_the_virtual_compliance_map() {
    let p = Parameters::paper();
    let dt = 1e-5;
    let (mut touches, mut missed) = (0usize, Vec::new());
    for i in 0..9 {
        for j in 0..7 {
            let s = DockingSettings {
                compensator: Compensator::VirtualCompliance,
                delay_s: 0.03 * f64::from(i) / 8.0,
                contact_stiffness_n_per_m: 1e4 * 100f64.powf(f64::from(j) / 6.0),
                t_end_s: 1.0,
                ..DockingSettings::default()
            };
            let run = run_facility(&p, &s, Facility::Platform, Some(dt)).unwrap();
            if run.metrics.diverged {
                continue;
            }
            let series = run.series.unwrap();
            let k = s.contact_stiffness_n_per_m;
            let n = series.len();
            let closed_at = |i: usize| closed_in_motion(&s, &series, i);
            // Each stretch the motion says is closed must begin at an engine touch.
            let touch_times: Vec<f64> = run
                .metrics
                .events
                .iter()
                .filter(|e| e.kind == EventKind::Touch)
                .map(|e| e.t_s)
                .collect();
            touches += touch_times.len();
            let mut was = false;
            for i in 1..n - 1 {
                let now = closed_at(i);
                if now && !was {
                    let t = series.t_s[i];
                    if !touch_times.iter().any(|&te| (te - t).abs() <= 2.0 * dt) {
                        missed.push(format!(
                            "delay {} s, k {:.0} N/m: the motion closes at {t} s",
                            s.delay_s, k
                        ));
                    }
                }
                was = now;
            }
        }
    }
    assert!(touches > 100, "{touches} touches");
    assert!(
        missed.is_empty(),
        "{} of {touches} touches missed or late: {:?}",
        missed.len(),
        &missed[..missed.len().min(5)]
    );
}

/// A sample taken between two steps equals the state the engine carries across them: the
/// series is continuous where nothing happens, and the contact force is zero before the touch.
#[test]
fn series_agree_with_events() {
    let p = Parameters::paper();
    let s = DockingSettings {
        facility: Facility::Delay,
        ..DockingSettings::default()
    };
    let run = simulate_docking(&p, &s, Some(1e-4)).unwrap();
    let series = run.series.unwrap();
    let touch = run.emulated.first_contact_s.unwrap();
    assert!((touch - s.gap_m / s.closing_velocity_m_s).abs() < 1e-12);
    for (i, &t) in series.t_s.iter().enumerate() {
        if t < touch {
            assert_eq!(series.contact_force_n[i], 0.0);
            assert!((series.vehicle_position_m[i] - s.closing_velocity_m_s * t).abs() < 1e-15);
        }
    }
    assert_eq!(series.ideal_contact_force_n.len(), series.len());
    let release = run
        .emulated
        .events
        .iter()
        .find(|e| e.kind == EventKind::Release)
        .unwrap()
        .t_s;
    assert!((release - touch - run.emulated.contact_duration_s).abs() < 1e-12);
}

#[test]
fn capture_latch_makes_the_contact_bilateral() {
    let s = DockingSettings {
        facility: Facility::Ideal,
        capture_stroke_m: 0.002,
        ..DockingSettings::default()
    };
    let m = metrics(&s, Facility::Ideal);
    assert!(m.latched);
    assert_eq!(m.restitution, None);
    assert_eq!(m.events.len(), 2);
    assert_eq!(m.events[1].kind, EventKind::Latch);
    // The latch closes when the penetration passes the stroke: d = v0/wd e^(-sigma t) sin(wd t).
    let (mk, kk, c, v0) = (1000.0f64, 1e5f64, 2000.0f64, 0.05f64);
    let w = (kk / mk).sqrt();
    let zeta = c / (2.0 * (kk * mk).sqrt());
    let (sigma, wd) = (zeta * w, w * (1.0 - zeta * zeta).sqrt());
    let t = m.events[1].t_s - m.events[0].t_s;
    let d = v0 / wd * (-sigma * t).exp() * (wd * t).sin();
    assert!((d - 0.002).abs() < 1e-13, "{d}");
    // A latched ideal contact only dissipates.
    assert!(m.energy_ratio < 1.0);
}

#[test]
fn uncompensated_sensor_is_worse_than_compensated() {
    // No loop delay, so what differs is the sensor alone (the delay's own energy gain would
    // otherwise mix in). Restitution, peak force and duration each land closer to the ideal.
    let s = DockingSettings {
        delay_s: 0.0,
        sensor_compensation: false,
        ..DockingSettings::default()
    };
    let ideal = metrics(&s, Facility::Ideal);
    let raw = metrics(&s, Facility::Platform);
    let comp = metrics(
        &DockingSettings {
            sensor_compensation: true,
            ..s
        },
        Facility::Platform,
    );
    let err = |m: &ContactMetrics| {
        m.restitution
            .map_or(f64::INFINITY, |e| (e - ideal.restitution.unwrap()).abs())
    };
    assert!(err(&comp) < err(&raw), "{comp:?} vs {raw:?}");
    let force =
        |m: &ContactMetrics| (m.peak_contact_force_n / ideal.peak_contact_force_n - 1.0).abs();
    let duration =
        |m: &ContactMetrics| (m.contact_duration_s / ideal.contact_duration_s - 1.0).abs();
    assert!(force(&comp) < force(&raw), "{comp:?} vs {raw:?}");
    assert!(duration(&comp) < duration(&raw), "{comp:?} vs {raw:?}");
    // The compensated sensor with no delay is within a few per cent of the ideal.
    assert!(
        err(&comp) < 0.02 && force(&comp) < 0.03 && duration(&comp) < 0.03,
        "{comp:?}"
    );
}

/// The delay facility's run written here, for whole periods of delay: the vehicle moves under
/// the held force in closed form over each period (`p += v T - u T^2 / 2m`, `v -= u T / m`), the
/// contact force `k d + c v` while pressed (`d = p - gap > 0`; none when it would pull) is sampled
/// at each instant and applied `n` periods later, held. Returns the exit speed over the closing
/// speed and the contact force's peak over the run, between samples too (its maximum on each
/// period's parabola).
fn delay_loop_by_hand(s: &DockingSettings) -> (f64, f64) {
    let (m, k, c, gap, v0) = (
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        s.gap_m,
        s.closing_velocity_m_s,
    );
    let t = s.control_period_s();
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = (s.delay_s / t).round() as usize;
    assert!(
        (s.delay_s - n as f64 * t).abs() < 1e-12,
        "whole periods only"
    );
    let force = |p: f64, v: f64| {
        let d = p - gap;
        if d > 0.0 {
            (k * d + c * v).max(0.0)
        } else {
            0.0
        }
    };
    let (mut p, mut v) = (0.0_f64, v0);
    let mut measured: Vec<f64> = Vec::new();
    let mut peak = 0.0_f64;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (s.t_end_s / t).round() as usize;
    for step in 0..steps {
        measured.push(force(p, v));
        let u = if step >= n { measured[step - n] } else { 0.0 };
        // Over the period p(tau) = p + v tau - a tau^2 / 2 with a = u / m: the pressed force
        // k d + c v is a parabola in tau, largest at an end or at its vertex,
        // d/dtau (k d + c v) = k (v - a tau) - c a = 0.
        let a = u / m;
        let mut candidates = vec![0.0, t];
        if a > 0.0 {
            let tau = (k * v - c * a) / (k * a);
            if tau > 0.0 && tau < t {
                candidates.push(tau);
            }
        }
        for tau in candidates {
            peak = peak.max(force(p + v * tau - 0.5 * a * tau * tau, v - a * tau));
        }
        p += v * t - 0.5 * a * t * t;
        v -= a * t;
    }
    (-v / v0, peak)
}

/// A map's cells against runs written in the test (not one engine run through the same path):
/// over whole-period delays and three contact stiffnesses on the delay facility, each cell's
/// restitution and peak force ratio (against the ideal's closed-form peak, the undamped
/// `v0 sqrt(k m)`) equal the loop written here to 1e-9, and its stability verdict is the
/// radius of the sampled loop of `loop_stability.rs` in contact below 1.
#[test]
fn maps_have_rows_over_y_and_agree_with_single_runs() {
    let p = Parameters::paper();
    for c in [0.0, 2000.0] {
        let s = DockingSettings {
            facility: Facility::Delay,
            contact_damping_n_s_per_m: c,
            ..DockingSettings::default()
        };
        let x = MapAxis::parse("delay_s=0:0.03:4").unwrap();
        let y = MapAxis::parse("contact_stiffness_n_per_m=1e4:1e6:3:log").unwrap();
        let map = docking_map(&p, &s, &x, &y).unwrap();
        assert_eq!(map.x.len(), 4);
        assert_eq!(map.y.len(), 3);
        assert_eq!(map.restitution.len(), 3);
        assert_eq!(map.restitution[0].len(), 4);
        assert!((map.y[1] - 1e5).abs() < 1e-6);
        assert_eq!(map.x_axis.variable, MapVariable::Delay);
        for (row, &k) in map.y.iter().enumerate() {
            for (col, &delay) in map.x.iter().enumerate() {
                let cell = DockingSettings {
                    delay_s: delay,
                    contact_stiffness_n_per_m: k,
                    ..s
                };
                let (restitution, peak) = delay_loop_by_hand(&cell);
                let got = map.restitution[row][col].unwrap();
                assert!(
                    (got - restitution).abs() < 1e-9,
                    "c {c}, k {k}, delay {delay}: map {got}, by hand {restitution}"
                );
                let ratio = map.peak_force_ratio[row][col].unwrap();
                if c == 0.0 {
                    let ideal_peak = cell.closing_velocity_m_s * (k * cell.vehicle_mass_kg).sqrt();
                    assert!(
                        (ratio - peak / ideal_peak).abs() < 1e-9 * ratio,
                        "c 0, k {k}, delay {delay}: ratio {ratio} vs {}",
                        peak / ideal_peak
                    );
                }
                // Free, the delay facility's vehicle feels no force: only the contact's loop
                // can be unstable.
                let stable = independent_radius(&cell, true) < 1.0;
                assert_eq!(map.stable[row][col], stable, "c {c}, k {k}, delay {delay}");
            }
            // More delay, more energy.
            let e: Vec<f64> = map.restitution[row].iter().map(|e| e.unwrap()).collect();
            assert!(e.windows(2).all(|w| w[1] > w[0]), "{e:?}");
        }
    }
}

#[test]
fn bad_settings_name_the_field_and_its_range() {
    let cases: [(&str, f64); 9] = [
        ("vehicle_mass_kg", -1.0),
        ("closing_velocity_m_s", 0.0),
        ("gap_m", f64::NAN),
        ("contact_stiffness_n_per_m", f64::INFINITY),
        ("contact_mass", 4.0),
        ("control_rate_hz", 1e9),
        ("delay_s", -0.001),
        ("sensor_compensation", 0.5),
        ("t_end_s", 1e6),
    ];
    for (name, value) in cases {
        let mut s = DockingSettings::default();
        let err = s.set(name, value).unwrap_err().to_string();
        assert!(err.starts_with(name), "{err}");
        assert!(err.contains("out of range: "), "{err}");
        assert_eq!(s, DockingSettings::default(), "unchanged on error");
    }
    let mut s = DockingSettings::default();
    assert_eq!(s.set("k4", 1.0), Ok(false), "not a docking name");
    assert_eq!(s.set("contact_mass", 2.0), Ok(true));
    assert_eq!(s.contact_mass, 2);
    // Too much work: one error naming both fields.
    let heavy = DockingSettings {
        control_rate_hz: 1e6,
        t_end_s: 100.0,
        ..DockingSettings::default()
    };
    let err = heavy.validate().unwrap_err().to_string();
    assert!(err.contains("t_end_s x control_rate_hz"), "{err}");
    let long_delay = DockingSettings {
        control_rate_hz: 1e5,
        delay_s: 0.5,
        ..DockingSettings::default()
    };
    let err = long_delay.validate().unwrap_err().to_string();
    assert!(err.contains("delay_s x control_rate_hz"), "{err}");
    for spec in [
        "delay_s=0:1",
        "warp=0:1:3",
        "delay_s=0:1:0",
        "delay_s=0:2:3",
        "delay_s=0:0.01:3:log",
        "gap_m=0:1:3",
        "delay_s=a:1:3",
        "delay_s=0:1:100000",
    ] {
        assert!(MapAxis::parse(spec).is_err(), "{spec}");
    }
}

#[test]
fn scenario_docking_section_defaults_round_trips_and_rejects_unknown_keys() {
    let old = Scenario::from_json(r#"{"version": 1, "parameters": {"k4": 60000}}"#).unwrap();
    assert_eq!(old.docking, DockingSettings::default());
    let mut s = Scenario::default();
    s.docking.delay_s = 0.1 + 0.2;
    s.docking.facility = Facility::Delay;
    s.docking.contact_mass = 2;
    s.docking.sensor_compensation = true;
    let back = Scenario::from_json(&s.to_json()).unwrap();
    assert_eq!(back, s);
    let partial =
        Scenario::from_json(r#"{"version": 1, "docking": {"gap_m": 0.02, "facility": "ideal"}}"#)
            .unwrap();
    assert_eq!(partial.docking.gap_m, 0.02);
    assert_eq!(partial.docking.facility, Facility::Ideal);
    assert_eq!(
        partial.docking.vehicle_mass_kg,
        DockingSettings::default().vehicle_mass_kg
    );
    for (text, needle) in [
        (r#"{"version": 1, "docking": {"gap": 0.02}}"#, "gap"),
        (r#"{"version": 1, "docking": {"facility": "moon"}}"#, "moon"),
        (r#"{"version": 1, "docking": {"delay_s": -1}}"#, "delay_s"),
        (
            r#"{"version": 1, "docking": {"contact_mass": 7}}"#,
            "contact_mass",
        ),
    ] {
        let err = Scenario::from_json(text).unwrap_err().to_string();
        assert!(err.contains(needle), "{text}: {err}");
    }
    // The presets still load.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/presets");
    for entry in std::fs::read_dir(dir).unwrap() {
        let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
        Scenario::from_json(&text).unwrap();
    }
}

fn finite_metrics(m: &ContactMetrics) -> bool {
    m.peak_contact_force_n.is_finite()
        && m.contact_duration_s.is_finite()
        && m.energy_ratio.is_finite()
        && m.restitution.is_none_or(f64::is_finite)
        && m.events.iter().all(|e| e.t_s.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig {
        max_shrink_iters: 32,
        ..crate::proptest_config(48)
    })]

    /// Random valid settings: no panic, finite results, the ideal docking never creates energy.
    #[test]
    fn random_valid_settings_give_finite_results(
        mass in 10.0f64..1e5,
        v0 in 0.01f64..0.5,
        gap in 0.0f64..0.02,
        k in 1e3f64..1e7,
        zeta in 0.0f64..2.0,
        stroke in prop_oneof![Just(0.0), 1e-4f64..0.01],
        contact_mass in 1u8..=3,
        rate in 200.0f64..4000.0,
        delay in 0.0f64..0.02,
        bandwidth in 1.0f64..30.0,
        servo_damping in 0.3f64..1.5,
        compensation in proptest::bool::ANY,
        t_end in 0.05f64..0.6,
        facility in prop_oneof![Just(Facility::Ideal), Just(Facility::Delay), Just(Facility::Platform)],
        compensator in prop_oneof![Just(Compensator::None), Just(Compensator::VirtualDamping), Just(Compensator::Prediction), Just(Compensator::PhaseLead), Just(Compensator::Passivity), Just(Compensator::VirtualCompliance)],
        k_hat_factor in 0.5f64..2.0,
        delay_hat_factor in 0.5f64..2.0,
        honest in (
            prop_oneof![Just(0.0), 0.0f64..0.01],
            prop_oneof![Just(0.0), 0.0f64..50.0],
            prop_oneof![Just(None), (1.0f64..99.0).prop_map(Some)],
            1u8..=2,
            prop_oneof![Just(None), (10.0f64..1e5).prop_map(Some)],
            prop_oneof![Just(None), (1e3f64..1e8).prop_map(Some)],
        ),
    ) {
        let (command_delay, noise, filter, order, force_limit, rate_limit) = honest;
        let s = DockingSettings {
            facility,
            vehicle_mass_kg: mass,
            closing_velocity_m_s: v0,
            gap_m: gap,
            contact_stiffness_n_per_m: k,
            contact_damping_n_s_per_m: zeta * 2.0 * (k * mass).sqrt(),
            capture_stroke_m: stroke,
            contact_mass,
            control_rate_hz: rate,
            delay_s: delay,
            servo_bandwidth_hz: bandwidth,
            servo_damping,
            sensor_compensation: compensation,
            t_end_s: t_end,
            compensator,
            damping_gain: 1.0,
            k_hat_n_per_m: Some(k * k_hat_factor),
            c_hat_n_s_per_m: None,
            delay_hat_s: Some(delay * delay_hat_factor),
            lead_ratio: None,
            lead_time_constant_s: None,
            command_delay_s: command_delay,
            sensor_noise_n: noise,
            noise_seed: 7,
            sensor_filter_hz: filter,
            sensor_filter_order: order,
            actuator_force_limit_n: force_limit,
            actuator_rate_limit_n_per_s: rate_limit,
            virtual_stiffness_n_per_m: None,
        };
        let p = Parameters::paper();
        // The stability analysis too, delay scan included. Its cost is bounded by the settings'
        // own limits (at most MAX_DELAY_SAMPLES periods of delay, a scan to 1 s): the 48 cases
        // took 3.3 s with it in one run (a measurement, not a gate). Whatever it
        // finds must be finite and one answer: its verdict at the settings' delay is the
        // single-delay count's (`loop_stable`, what a map cell uses), the settings' delay lies in
        // a stable interval exactly when it is stable, and the intervals are ordered within the
        // scan.
        let st = loop_stability(&p, &s);
        prop_assert!(st.is_ok(), "{:?}", st.err());
        let st = st.unwrap();
        prop_assert!(st.spectral_radius.is_finite() && st.spectral_radius >= 0.0, "{}", st.spectral_radius);
        let single = stewart_model::docking::loop_stable(&p, &s);
        prop_assert_eq!(single.clone().ok(), Some(st.stable), "{:?}", single.err());
        let inside = st.stable_delay_intervals_s.iter().any(|i| i[0] <= s.delay_s && s.delay_s < i[1]);
        prop_assert!(facility == Facility::Ideal || inside == st.stable || s.delay_s >= st.searched_up_to_s,
            "delay {} stable {} intervals {:?}", s.delay_s, st.stable, st.stable_delay_intervals_s);
        prop_assert!(st.stable_delay_intervals_s.windows(2).all(|w| w[0][1] <= w[1][0]));
        prop_assert!(st.stable_delay_intervals_s.iter().all(|i| 0.0 <= i[0] && i[0] < i[1]));
        prop_assert!(st.critical_delay_s.is_none_or(|c| c.is_finite() && c <= st.searched_up_to_s + 1e-12));
        let ideal = run_facility(&p, &s, Facility::Ideal, Some(1e-3));
        prop_assert!(ideal.is_ok(), "{:?}", ideal.err());
        let emulated = run_facility(&p, &s, facility, Some(1e-3));
        prop_assert!(emulated.is_ok(), "{:?}", emulated.err());
        let (ideal, emulated) = (ideal.unwrap(), emulated.unwrap());
        prop_assert!(finite_metrics(&ideal.metrics) && finite_metrics(&emulated.metrics));
        prop_assert!(ideal.metrics.energy_ratio <= 1.0 + 1e-9, "{:?}", ideal.metrics);
        prop_assert!(ideal.metrics.restitution.is_none_or(|e| e <= 1.0 + 1e-9));
        let series = emulated.series.unwrap();
        prop_assert!(series.contact_force_n.iter().all(|f| f.is_finite()));
        prop_assert!(series.vehicle_position_m.iter().all(|f| f.is_finite()));
    }

    /// Arbitrary numbers through `set`: a change or one clear error, never a panic.
    #[test]
    fn set_never_panics(index in 0usize..stewart_model::docking::DOCKING_NAMES.len(), value in proptest::num::f64::ANY) {
        let name = stewart_model::docking::DOCKING_NAMES[index];
        let mut s = DockingSettings::default();
        match s.set(name, value) {
            Ok(true) => {}
            Ok(false) => prop_assert!(false, "{} not recognised", name),
            Err(e) => prop_assert!(e.to_string().starts_with(name), "{}", e),
        }
    }
}
