//! The more honest loop checked another way: the sensor filter against a discrete loop written
//! here and against its phase at the crossing, the noise against its stated spread and seed,
//! the actuator limits against the command they bound, and the command delay against the same
//! facility with the delay moved to the force path.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::DVector;
use stewart_model::Parameters;

use crate::loops::period_radius;
use stewart_model::docking::{
    Configuration, DockingSettings, Facility, MapAxis, MapVariable, SampledLoop, docking_map,
    loop_stability, run_facility,
};

/// 1000 kg on 1e5 N/m with 2000 N s/m (w_c = 10.1005 rad/s, T_c = 19.73 ms), 1 kHz, the
/// delay facility.
fn latched_example(delay_s: f64) -> DockingSettings {
    DockingSettings {
        facility: Facility::Delay,
        vehicle_mass_kg: 1000.0,
        contact_stiffness_n_per_m: 1e5,
        contact_damping_n_s_per_m: 2000.0,
        control_rate_hz: 1000.0,
        delay_s,
        ..DockingSettings::default()
    }
}

/// The sensor filter is in the loop the verdicts analyse: against a discrete loop written here
/// (the vehicle in closed form over the period under the held force, the sample k p + c v, one
/// or two smoothing stages s <- b s + (1 - b) u, an explicit register of n filtered samples),
/// the engine's spectral radius in contact matches to 1e-9 and its verdict agrees, at 0 to 30
/// periods of delay, for both orders.
#[test]
fn the_sensor_filter_loop_matches_an_independent_discrete_loop() {
    let p = Parameters::paper();
    let (m, k, c, t) = (1000.0, 1e5, 2000.0, 1e-3);
    let fc = 20.0;
    let b = (-std::f64::consts::TAU * fc * t).exp();
    for order in [1usize, 2] {
        let radius = |n: usize| -> f64 {
            // State: p, v, the stages' last outputs, r_1..r_n (r_i = y_(k-i)).
            let size = 2 + order + n;
            let step = |x: &DVector<f64>| {
                let (pos, vel) = (x[0], x[1]);
                let mut y = k * pos + c * vel;
                let mut stages = vec![0.0; order];
                for (i, s) in stages.iter_mut().enumerate() {
                    *s = b * x[2 + i] + (1.0 - b) * y;
                    y = *s;
                }
                let held = if n == 0 { y } else { x[2 + order + n - 1] };
                let mut next = DVector::zeros(size);
                next[0] = pos + vel * t - held * t * t / (2.0 * m);
                next[1] = vel - held * t / m;
                for (i, s) in stages.iter().enumerate() {
                    next[2 + i] = *s;
                }
                if n > 0 {
                    next[2 + order] = y;
                    for i in 1..n {
                        next[2 + order + i] = x[2 + order + i - 1];
                    }
                }
                next
            };
            let scale: Vec<f64> = (0..size)
                .map(|i| match i {
                    0 => t,
                    1 => 1.0,
                    _ => k * t,
                })
                .collect();
            period_radius(size, &scale, step)
        };
        for n in 0..=30 {
            #[allow(clippy::cast_precision_loss)]
            let s = DockingSettings {
                sensor_filter_hz: Some(fc),
                #[allow(clippy::cast_possible_truncation)]
                sensor_filter_order: order as u8,
                ..latched_example(n as f64 * t)
            };
            let lp = SampledLoop::new(&p, &s, Configuration::Contact).unwrap();
            let (engine, mine) = (lp.spectral_radius(), radius(n));
            assert!(
                (engine - mine).abs() < 1e-9,
                "order {order}, n {n}: engine {engine}, test {mine}"
            );
            assert_eq!(lp.is_stable(), mine < 1.0, "order {order}, n {n}: {mine}");
        }
    }
}

/// The filter's lag lowers the critical delay by what its phase costs at the crossing. The
/// boundary of `m s^2 + (c s + k) H e^(-s T) = 0` at `s = j w`, `H` the filter's frequency
/// response `(1 - b) / (1 - b e^(-j w T_s))`: `|k + j c w| |H(w)| = m w^2` (solved here by
/// bisection), `T = (atan(c w / k) + arg H(w)) / w`; the hold adds half a period. The engine's
/// shift (its critical delay with the filter less without) matches the formula's to 1 % of the
/// shift, and each critical delay to 2e-5 s.
#[test]
fn the_sensor_filter_lowers_the_critical_delay_by_its_phase_at_the_crossing() {
    use num_complex::Complex64 as C;
    let p = Parameters::paper();
    let (m, k, c, ts) = (1000.0, 1e5, 2000.0, 1e-3);
    let critical = |s: &DockingSettings| {
        loop_stability(&p, s)
            .unwrap()
            .configuration(Configuration::Contact)
            .and_then(|v| v.critical_delay_s)
            .unwrap()
    };
    let formula = |fc: Option<f64>| -> f64 {
        let h = |w: f64| match fc {
            None => C::new(1.0, 0.0),
            Some(f) => {
                let b = (-std::f64::consts::TAU * f * ts).exp();
                C::new(1.0 - b, 0.0) / (C::new(1.0, 0.0) - C::from_polar(b, -w * ts))
            }
        };
        let g = |w: f64| C::new(k, c * w).norm() * h(w).norm() - m * w * w;
        let (mut lo, mut hi) = (1.0, 100.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let w = 0.5 * (lo + hi);
        ((c * w / k).atan() + h(w).arg()) / w - 0.5 * ts
    };
    let plain = critical(&latched_example(0.005));
    let plain_formula = formula(None);
    assert!(
        (plain - plain_formula).abs() < 2e-5,
        "{plain} vs {plain_formula}"
    );
    for fc in [10.0, 20.0, 50.0] {
        let filtered = critical(&DockingSettings {
            sensor_filter_hz: Some(fc),
            ..latched_example(0.005)
        });
        let expected = formula(Some(fc));
        assert!(
            (filtered - expected).abs() < 2e-5,
            "{fc} Hz: {filtered} vs {expected}"
        );
        let (shift, expected_shift) = (filtered - plain, expected - plain_formula);
        assert!(expected_shift < -1e-3, "{fc} Hz: {expected_shift}");
        assert!(
            (shift - expected_shift).abs() < 0.01 * expected_shift.abs(),
            "{fc} Hz: the filter moves the critical delay by {shift}, its phase by {expected_shift}"
        );
    }
}

/// Out of contact the vehicle feels the noise alone (filtered): with 10 N on the delay
/// facility and a 0.5 m gap, the 4995 samples that reach the vehicle in 5 s have a standard
/// deviation within 5 % of 10 N and a mean within 4 standard errors of 0; through one
/// smoothing stage, the spread of white noise through it, `10 sqrt((1 - b) / (1 + b))`, within
/// 12 % (fewer independent samples), and a lag-1 autocorrelation within 0.05 of `b`.
#[test]
fn the_noise_has_its_stated_spread_and_the_filter_its_stated_smoothing() {
    let p = Parameters::paper();
    let base = DockingSettings {
        facility: Facility::Delay,
        gap_m: 0.5,
        t_end_s: 5.0,
        sensor_noise_n: 10.0,
        noise_seed: 42,
        ..DockingSettings::default()
    };
    let t = base.control_period_s();
    let samples = |s: &DockingSettings| -> Vec<f64> {
        let run = run_facility(&p, s, Facility::Delay, Some(0.5 * t)).unwrap();
        assert_eq!(run.metrics.touches, 0);
        let f = run.series.unwrap().vehicle_force_n;
        // Mid-period values (odd outputs), after the first samples have arrived.
        f.iter().skip(11).step_by(2).copied().collect()
    };
    let stats = |x: &[f64]| {
        #[allow(clippy::cast_precision_loss)]
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let lag1 = x
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / ((n - 1.0) * var);
        (n, mean, var.sqrt(), lag1)
    };
    let (n, mean, sd, lag1) = stats(&samples(&base));
    assert!(n > 4900.0, "{n}");
    assert!((sd - 10.0).abs() < 0.5, "sd {sd}");
    assert!(mean.abs() < 4.0 * 10.0 / n.sqrt(), "mean {mean}");
    assert!(lag1.abs() < 0.05, "white noise, lag-1 {lag1}");
    let fc = 20.0;
    let b = (-std::f64::consts::TAU * fc * t).exp();
    let filtered = DockingSettings {
        sensor_filter_hz: Some(fc),
        ..base
    };
    let (_, _, sd_f, lag1_f) = stats(&samples(&filtered));
    let expected = 10.0 * ((1.0 - b) / (1.0 + b)).sqrt();
    assert!(
        (sd_f - expected).abs() < 0.12 * expected,
        "{sd_f} vs {expected}"
    );
    assert!((lag1_f - b).abs() < 0.05, "{lag1_f} vs {b}");
}

/// The same seed gives the same run on every path: a run with outputs and without (which
/// stops early), a single run and a map's cell; another seed gives another run.
#[test]
fn the_same_seed_gives_the_same_run_on_every_path() {
    let p = Parameters::paper();
    for facility in [Facility::Delay, Facility::Platform] {
        let s = DockingSettings {
            facility,
            sensor_noise_n: 50.0,
            noise_seed: 7,
            sensor_filter_hz: Some(100.0),
            t_end_s: 0.6,
            ..DockingSettings::default()
        };
        let with = run_facility(&p, &s, facility, Some(1e-3)).unwrap().metrics;
        let without = run_facility(&p, &s, facility, None).unwrap().metrics;
        let e = with.restitution.expect("released");
        assert_eq!(Some(e), without.restitution, "{facility}");
        assert_eq!(with.peak_contact_force_n, without.peak_contact_force_n);
        let axis = |v: MapVariable, x: f64| MapAxis {
            variable: v,
            lo: x,
            hi: x,
            points: 1,
            log: false,
        };
        let map = docking_map(
            &p,
            &s,
            &axis(MapVariable::Delay, s.delay_s),
            &axis(MapVariable::VehicleMass, s.vehicle_mass_kg),
        )
        .unwrap();
        assert_eq!(map.restitution[0][0], Some(e), "{facility}");
        let other = DockingSettings { noise_seed: 8, ..s };
        let e8 = run_facility(&p, &other, facility, None)
            .unwrap()
            .metrics
            .restitution
            .unwrap();
        assert!(
            (e8 - e).abs() > 1e-6,
            "{facility}: seeds 7 and 8 give {e}, {e8}"
        );
        let quiet = DockingSettings {
            sensor_noise_n: 0.0,
            ..s
        };
        let e0 = run_facility(&p, &quiet, facility, None)
            .unwrap()
            .metrics
            .restitution
            .unwrap();
        assert!(
            (e0 - e).abs() > 1e-6,
            "{facility}: the noise changes nothing"
        );
    }
}

/// The limits act on the held command: with a force limit at 60 % of the unlimited run's peak
/// actuator force in contact (the first 0.3 s; the run ends at 0.45 s, after the release and
/// before the retreating reference asks for more), no held command exceeds it (exactly) and
/// the restitution changes; with a rate limit
/// at half the unlimited run's largest step, no step between held commands exceeds
/// `rate T` (to 1e-9 of it).
#[test]
fn the_actuator_limits_bound_the_held_command() {
    let p = Parameters::paper();
    let base = DockingSettings {
        t_end_s: 0.45,
        ..DockingSettings::default()
    };
    let t = base.control_period_s();
    // Outputs mid-period: one per held command.
    let held = |s: &DockingSettings| -> (Vec<f64>, Option<f64>) {
        let run = run_facility(&p, s, Facility::Platform, Some(0.5 * t)).unwrap();
        let fa = run.series.unwrap().actuator_force_n;
        (
            fa.iter().skip(1).step_by(2).copied().collect(),
            run.metrics.restitution,
        )
    };
    let (free, e_free) = held(&base);
    let peak = free[..300].iter().fold(0.0_f64, |a, f| a.max(f.abs()));
    let largest_step = free
        .windows(2)
        .fold(0.0_f64, |a, w| a.max((w[1] - w[0]).abs()));
    assert!(peak > 0.0 && largest_step > 0.0);
    let limit = 0.6 * peak;
    let (limited, e_limited) = held(&DockingSettings {
        actuator_force_limit_n: Some(limit),
        ..base
    });
    assert!(limited.iter().all(|f| f.abs() <= limit), "{limit}");
    assert!(
        limited.iter().any(|f| f.abs() == limit),
        "the limit never acts"
    );
    assert_ne!(e_free, e_limited);
    let rate = 0.5 * largest_step / t;
    let (rated, _) = held(&DockingSettings {
        actuator_rate_limit_n_per_s: Some(rate),
        ..base
    });
    let worst = rated
        .windows(2)
        .fold(0.0_f64, |a, w| a.max((w[1] - w[0]).abs()));
    assert!(worst <= rate * t * (1.0 + 1e-9), "{worst} vs {}", rate * t);
    assert!(worst >= 0.999 * rate * t, "the rate limit never acts");
}

/// A command delay is a later arrival of the vehicle's forces: the vehicle read `Tc` late is a
/// vehicle shifted by `Tc` (it is linear and time-invariant), so the platform with a force
/// delay `Tm` and a command delay `Tc` is the platform with a force delay `Tm + Tc` and none,
/// its approach `v0 Tc` longer (the structure tracks the reference `v0 Tc` behind). The one
/// reads the vehicle's past from its exact history, the other from the delay line: the contact
/// force matches at every output to 1e-9 of its peak and the restitution to 1e-9, with the
/// delays on and off the sample grid.
#[test]
fn a_command_delay_is_the_force_delay_with_the_approach_shifted() {
    let p = Parameters::paper();
    for (tm, tc) in [(0.003, 0.002), (0.0031, 0.00237), (0.0, 0.0042)] {
        let base = DockingSettings {
            t_end_s: 0.6,
            ..DockingSettings::default()
        };
        let commanded = DockingSettings {
            delay_s: tm,
            command_delay_s: tc,
            ..base
        };
        let moved = DockingSettings {
            delay_s: tm + tc,
            gap_m: base.gap_m + base.closing_velocity_m_s * tc,
            ..base
        };
        let a = run_facility(&p, &commanded, Facility::Platform, Some(1e-4)).unwrap();
        let b = run_facility(&p, &moved, Facility::Platform, Some(1e-4)).unwrap();
        let (fa, fb) = (
            a.series.unwrap().contact_force_n,
            b.series.unwrap().contact_force_n,
        );
        let peak = fb.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
        assert!(peak > 100.0);
        let worst = fa
            .iter()
            .zip(&fb)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(worst < 1e-9 * peak, "Tm {tm}, Tc {tc}: {worst} of {peak}");
        let (ea, eb) = (
            a.metrics.restitution.unwrap(),
            b.metrics.restitution.unwrap(),
        );
        assert!((ea - eb).abs() < 1e-9, "Tm {tm}, Tc {tc}: {ea} vs {eb}");
        let force_delay_only = DockingSettings {
            delay_s: tm,
            ..base
        };
        assert!(
            (ea - base_restitution(&p, &force_delay_only)).abs() > 1e-4,
            "the command delay changes nothing"
        );
    }
}

fn base_restitution(p: &Parameters, s: &DockingSettings) -> f64 {
    run_facility(p, s, Facility::Platform, None)
        .unwrap()
        .metrics
        .restitution
        .unwrap()
}

/// The command delay is in the verdicts: the delay facility's latched critical delay (force
/// path) with a command delay of 5 ms is the exact crossing of the whole loop delay less the
/// command delay (docking.md: `T_c = atan(c w_c / k) / w_c`, less the hold's half period),
/// to 2e-5 s.
#[test]
fn the_command_delay_lowers_the_critical_force_delay_by_itself() {
    let p = Parameters::paper();
    let (m, k, c) = (1000.0_f64, 1e5_f64, 2000.0_f64);
    let wc = ((c * c + (c.powi(4) + 4.0 * m * m * k * k).sqrt()) / (2.0 * m * m)).sqrt();
    let tcrit = (c * wc / k).atan() / wc - 0.5e-3;
    let s = DockingSettings {
        command_delay_s: 0.005,
        ..latched_example(0.002)
    };
    let crit = loop_stability(&p, &s)
        .unwrap()
        .configuration(Configuration::Contact)
        .and_then(|v| v.critical_delay_s)
        .unwrap();
    assert!(
        (crit - (tcrit - 0.005)).abs() < 2e-5,
        "{crit} vs {}",
        tcrit - 0.005
    );
}

/// A map over an estimate's error against the truth it is relative to: each cell is the run of
/// the settings it names (`k_hat = (1 + e) k` with that cell's k, whichever axis is x), its
/// verdict the loop's at those settings; a variable no compensator of the settings reads is
/// refused by name.
#[test]
fn a_map_over_an_estimate_error_is_the_runs_it_names() {
    use stewart_model::docking::{Compensator, loop_stable};
    let p = Parameters::paper();
    let s = DockingSettings {
        facility: Facility::Delay,
        compensator: Compensator::VirtualDamping,
        t_end_s: 0.6,
        ..DockingSettings::default()
    };
    let err = MapAxis::parse("k_hat_error=-0.3:0.3:3").unwrap();
    let stiff = MapAxis::parse("contact_stiffness_n_per_m=5e4:2e5:3").unwrap();
    for (x, y) in [(err, stiff), (stiff, err)] {
        let map = docking_map(&p, &s, &x, &y).unwrap();
        for (r, yv) in map.y.iter().enumerate() {
            for (c, xv) in map.x.iter().enumerate() {
                let (e, k) = if x.variable == MapVariable::KHatError {
                    (*xv, *yv)
                } else {
                    (*yv, *xv)
                };
                let cell = DockingSettings {
                    contact_stiffness_n_per_m: k,
                    k_hat_n_per_m: Some((1.0 + e) * k),
                    ..s
                };
                let run = run_facility(&p, &cell, Facility::Delay, None).unwrap();
                assert_eq!(
                    map.restitution[r][c], run.metrics.restitution,
                    "e {e}, k {k}"
                );
                assert_eq!(map.stable[r][c], loop_stable(&p, &cell).unwrap());
            }
        }
        // The error changes the run: the cells of one row differ.
        let row = if x.variable == MapVariable::KHatError {
            map.restitution[0].clone()
        } else {
            map.restitution.iter().map(|r| r[0]).collect()
        };
        assert!(row[0] != row[2], "{row:?}");
    }
    let plain = DockingSettings {
        compensator: Compensator::None,
        ..s
    };
    let refused = docking_map(&p, &plain, &err, &stiff)
        .unwrap_err()
        .to_string();
    assert!(refused.contains("k_hat_error"), "{refused}");
}

/// The energy balance of the platform run closes with the limits acting: the actuator's work
/// equals the change of the structure's and the contact spring's energy plus what c1 and the
/// contact damping dissipated, to 1e-9 of the largest term, with no limit, a force limit below
/// the peak (never exceeded), a rate limit, a latch and the virtual compliance. The terms come
/// three different ways (the work from the held force and m1's travel per period, the energies
/// from the state, the dissipation from Van Loan's integral of each step), so a wrong one opens
/// the balance: with the contact damping 0.1 % low in the integral it is 6e-5 of the scale, and
/// without the spring energy a release loses, 4e-3.
#[test]
fn the_platform_energy_balance_closes_with_the_limits_acting() {
    use stewart_model::docking::{Compensator, platform_energy_balance};
    let p = Parameters::paper();
    let base = DockingSettings {
        t_end_s: 0.45,
        ..DockingSettings::default()
    };
    let (_, free) = platform_energy_balance(&p, &base).unwrap();
    let limit = 0.6 * free.peak_actuator_force_n;
    for (what, s) in [
        ("no limit", base),
        (
            "force limit",
            DockingSettings {
                actuator_force_limit_n: Some(limit),
                ..base
            },
        ),
        (
            "rate limit",
            DockingSettings {
                actuator_rate_limit_n_per_s: Some(2e5),
                ..base
            },
        ),
        (
            "latched",
            DockingSettings {
                capture_stroke_m: 0.001,
                ..base
            },
        ),
        (
            "compliance",
            DockingSettings {
                compensator: Compensator::VirtualCompliance,
                ..base
            },
        ),
    ] {
        let (m, b) = platform_energy_balance(&p, &s).unwrap();
        assert!(m.touches > 0, "{what}");
        assert!(
            b.residual_j().abs() < 1e-9 * b.scale_j(),
            "{what}: residual {} of {} ({b:?})",
            b.residual_j(),
            b.scale_j()
        );
        assert!(b.dissipated_j > 0.0, "{what}");
        if what == "force limit" {
            assert!(b.peak_actuator_force_n <= limit, "{what}");
            assert!(b.peak_actuator_force_n == limit, "the limit never acts");
        }
    }
}
