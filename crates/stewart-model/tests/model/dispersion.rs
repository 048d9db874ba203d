//! Dispersions against closed forms and independent references built here: a small RK4
//! integrator of the Kelvin-Voigt impact (restitution, peak force, deepest penetration), the
//! delta method, Wilson's coverage over many seeds, the Ishigami function's known Sobol indices,
//! Sobol's sequence from the published Joe-Kuo direction numbers, and a calibration report's
//! covariance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use stewart_model::ParamName;
use stewart_model::Parameters;
use stewart_model::docking::dispersion::sampling::{self, Sampling, sobol_unscrambled};
use stewart_model::docking::dispersion::statistics::sobol_indices;
use stewart_model::docking::dispersion::{
    CalibratedSet, DispersionSettings, Distribution, EnvelopeSpec, Sensitivity, VariedInput,
    run_dispersion,
};
use stewart_model::docking::{DockingSettings, Facility};

/// The impact of a mass `m` at `v0` on a Kelvin-Voigt contact (`k`, `c`) until the force would
/// pull, by RK4 at 1 us: (restitution, peak force [N], deepest penetration [m]).
fn impact(m: f64, k: f64, c: f64, v0: f64) -> (f64, f64, f64) {
    let dt = 1e-6;
    let f = |x: f64, v: f64| k * x + c * v;
    let acc = |x: f64, v: f64| -f(x, v) / m;
    let (mut x, mut v) = (0.0, v0);
    let (mut peak, mut deepest) = (f(x, v), 0.0_f64);
    loop {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (
            v + 0.5 * dt * k1v,
            acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * dt * k2v,
            acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
        );
        let (k4x, k4v) = (v + dt * k3v, acc(x + dt * k3x, v + dt * k3v));
        let (nx, nv) = (
            x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        );
        let (f0, f1) = (f(x, v), f(nx, nv));
        if f1 < 0.0 {
            // The release between the steps, linearly.
            let s = f0 / (f0 - f1);
            let vr = v + s * (nv - v);
            return (-vr / v0, peak, deepest);
        }
        peak = peak.max(f1);
        deepest = deepest.max(nx);
        x = nx;
        v = nv;
    }
}

fn ideal() -> DockingSettings {
    DockingSettings {
        facility: Facility::Ideal,
        ..DockingSettings::default()
    }
}

fn vary(name: &str, d: Distribution) -> VariedInput {
    VariedInput {
        name: name.to_owned(),
        distribution: d,
    }
}

fn quiet(_: usize, _: usize) {}

/// A uniform closing velocity (0.05-0.10 m/s) through the ideal facility, 1024 Sobol points:
/// the restitution does not depend on it (every sample the RK4 value, to 1e-5), and the peak
/// force is linear in it, so its mean (to 1e-4 relative), sd (1e-3) and 5th, 50th and 95th
/// percentiles (to two of the 1024 strata) are the RK4 peak per m/s times the uniform's.
#[test]
fn a_uniform_closing_velocity_through_the_ideal_facility_follows_exactly() {
    let s = ideal();
    let (lo, hi) = (0.05, 0.10);
    let disp = DispersionSettings {
        inputs: vec![vary(
            "closing_velocity_m_s",
            Distribution::Uniform { lo, hi },
        )],
        samples: 1024,
        sampling: Sampling::Sobol,
        seed: 7,
        ..DispersionSettings::default()
    };
    let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
    let (e, peak_per_v, _) = impact(
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        1.0,
    );
    let rest = &r.metrics["restitution"];
    assert_eq!(rest.count, 1024);
    assert!(
        (rest.min - e).abs() < 1e-5 && (rest.max - e).abs() < 1e-5,
        "{rest:?} vs {e}"
    );
    let peak = &r.metrics["peak_contact_force_n"];
    assert!((peak.mean / (peak_per_v * 0.5 * (lo + hi)) - 1.0).abs() < 1e-4);
    // 1024 scrambled Sobol points put one velocity in each 1/1024 of the range, so a sample
    // percentile is within two such strata of the true one.
    let stratum = peak_per_v * (hi - lo) / 1024.0;
    for (got, q) in [(peak.p5, 0.05), (peak.p50, 0.5), (peak.p95, 0.95)] {
        let want = peak_per_v * (lo + q * (hi - lo));
        assert!((got - want).abs() < 2.0 * stratum, "{got} against {want}");
    }
    assert!(peak.p5_ci[0] <= peak.p5 && peak.p5 <= peak.p5_ci[1]);
    assert!(peak.p95_ci[0] <= peak.p95 && peak.p95 <= peak.p95_ci[1]);
    // The sd of a uniform: (hi - lo) / sqrt(12), scaled.
    let sd = peak_per_v * (hi - lo) / 12f64.sqrt();
    assert!(
        (peak.sd / sd - 1.0).abs() < 1e-3,
        "{} against {sd}",
        peak.sd
    );
    assert_eq!(peak.histogram.counts.iter().sum::<usize>(), 1024);
    assert_eq!(r.capture_probability.successes, 0);
}

/// Issue 40, item 4: the intervals say what they claim. A uniform closing velocity (0.05 to 0.10
/// m/s) through the ideal facility makes the peak force uniform (linear in it, the RK4 peak
/// per m/s), so its true mean, median, 5th and 95th percentiles are known: over 200 seeds of 100
/// random samples each 95 % interval (mean, median, p5, p95 and the sd's bootstrap one) covers
/// its true value in at least 180 (nominal 190, a binomial 2.3 sd below; measured 188, 188, 193,
/// 194 and 189). With 4000 random
/// samples the 20-bin histogram of that uniform force is flat: its chi-square against equal
/// counts below 43.8 (the 0.999 point of chi-square with 19 degrees of freedom).
#[test]
fn the_summary_intervals_cover_at_their_rate_and_a_uniform_histogram_is_flat() {
    let s = ideal();
    let (lo, hi) = (0.05, 0.10);
    let (_, peak_per_v, _) = impact(
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        1.0,
    );
    let q = |p: f64| peak_per_v * (lo + p * (hi - lo));
    let sd_true = peak_per_v * (hi - lo) / 12f64.sqrt();
    let run = |samples: usize, seed: u64| {
        let disp = DispersionSettings {
            inputs: vec![vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo, hi },
            )],
            samples,
            seed,
            ..DispersionSettings::default()
        };
        run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap()
    };
    let inside = |i: [f64; 2], x: f64| i[0] <= x && x <= i[1];
    let mut covered = [0usize; 5];
    for seed in 0..200 {
        let r = run(100, seed);
        let m = &r.metrics["peak_contact_force_n"];
        for (k, hit) in [
            inside(m.mean_ci, q(0.5)),
            inside(m.p50_ci, q(0.5)),
            inside(m.p5_ci, q(0.05)),
            inside(m.p95_ci, q(0.95)),
            inside(m.sd_ci, sd_true),
        ]
        .into_iter()
        .enumerate()
        {
            covered[k] += usize::from(hit);
        }
    }
    let names = ["mean", "median", "p5", "p95", "sd"];
    for k in 0..5 {
        assert!(
            covered[k] >= 180,
            "{}: covered {} of 200 {covered:?}",
            names[k],
            covered[k]
        );
    }
    let r = run(4000, 11);
    let h = &r.metrics["peak_contact_force_n"].histogram;
    #[allow(clippy::cast_precision_loss)]
    let expected = 4000.0 / h.counts.len() as f64;
    #[allow(clippy::cast_precision_loss)]
    let chi2: f64 = h
        .counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    assert!(chi2 < 43.8, "chi-square {chi2}: {:?}", h.counts);
}

/// A normal contact damping (2000 +- 100 N s/m) through the ideal facility, 4096 random
/// samples: the restitution's spread is the delta method's |de/dc| 100 (the derivative from the
/// RK4 reference by central differences) to 5 %, and its mean the RK4 value within four standard
/// errors (plus the curvature's second-order shift).
#[test]
fn a_normal_contact_damping_spreads_the_restitution_as_the_delta_method_says() {
    let s = ideal();
    let (c0, sd_c) = (2000.0, 100.0);
    let disp = DispersionSettings {
        inputs: vec![vary(
            "contact_damping_n_s_per_m",
            Distribution::Normal { mean: c0, sd: sd_c },
        )],
        samples: 4096,
        seed: 3,
        ..DispersionSettings::default()
    };
    let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
    let e = |c: f64| impact(s.vehicle_mass_kg, s.contact_stiffness_n_per_m, c, 0.05).0;
    let h = 10.0;
    let de = (e(c0 + h) - e(c0 - h)) / (2.0 * h);
    let d2e = (e(c0 + h) - 2.0 * e(c0) + e(c0 - h)) / (h * h);
    let rest = &r.metrics["restitution"];
    let sd = de.abs() * sd_c;
    assert!(
        (rest.sd / sd - 1.0).abs() < 0.05,
        "{} against {sd}",
        rest.sd
    );
    let mean = e(c0) + 0.5 * d2e * sd_c * sd_c;
    assert!(
        (rest.mean - mean).abs() < 4.0 * sd / 4096f64.sqrt(),
        "{} against {mean}",
        rest.mean
    );
    // The spread drives it: the rank correlation with the damping is -1 (e falls with c).
    let rho = r.sensitivity["restitution"]["contact_damping_n_s_per_m"]
        .rank_correlation
        .unwrap();
    assert!(rho.estimate < -0.999, "{rho:?}");
    assert!(rho.interval[0] <= rho.estimate && rho.estimate <= rho.interval[1]);
}

/// Capture where the deepest penetration reaches the stroke: with the stroke at the RK4
/// penetration of 0.07 m/s and the velocity uniform on 0.05-0.10, p = 0.6 exactly. Over 200
/// seeds of 40 random samples the Wilson 95 % interval covers it in at least 178 (nominal 190).
#[test]
fn the_capture_probability_interval_covers_at_its_rate() {
    let mut s = ideal();
    let (_, _, deepest_per_v) = impact(
        s.vehicle_mass_kg,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        1.0,
    );
    s.capture_stroke_m = 0.07 * deepest_per_v;
    let mut covered = 0;
    let mut total = 0;
    for seed in 0..200 {
        let disp = DispersionSettings {
            inputs: vec![vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.05, hi: 0.10 },
            )],
            samples: 40,
            seed,
            ..DispersionSettings::default()
        };
        let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
        let p = r.capture_probability;
        total += p.successes;
        if p.lo <= 0.6 && 0.6 <= p.hi {
            covered += 1;
        }
    }
    assert!(covered >= 178, "covered in {covered} of 200");
    // And the estimate itself: 8000 draws at p = 0.6 (sd 0.0055).
    #[allow(clippy::cast_precision_loss)]
    let p_all = total as f64 / 8000.0;
    assert!((p_all - 0.6).abs() < 0.02, "{p_all}");
}

/// The capture envelope over closing velocity and vehicle mass: in each row the boundary lies
/// where the RK4 deepest penetration reaches the stroke (v* = stroke / depth per m/s at that
/// mass) to 5e-5 relative (the bisection places it to 2^-14 of a 0.01 m/s cell). (This test
/// found the engine missing a latch whose penetration passed the stroke and fell back inside
/// one step: the boundary came out up to 1.1e-3 high.)
#[test]
fn the_capture_envelope_follows_the_penetration() {
    let mut s = ideal();
    let (_, _, d) = impact(
        1000.0,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        1.0,
    );
    s.capture_stroke_m = 0.07 * d;
    let disp = DispersionSettings {
        inputs: vec![
            vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.04, hi: 0.12 },
            ),
            vary(
                "vehicle_mass_kg",
                Distribution::Uniform {
                    lo: 700.0,
                    hi: 1300.0,
                },
            ),
        ],
        samples: 16,
        envelope: Some(EnvelopeSpec {
            x: "closing_velocity_m_s".to_owned(),
            y: "vehicle_mass_kg".to_owned(),
            points: 9,
        }),
        ..DispersionSettings::default()
    };
    let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
    let env = r.envelope.unwrap();
    assert_eq!(env.boundary.len(), 9, "{:?}", env.boundary);
    for [v, m] in &env.boundary {
        let (_, _, d) = impact(
            *m,
            s.contact_stiffness_n_per_m,
            s.contact_damping_n_s_per_m,
            1.0,
        );
        let want = s.capture_stroke_m / d;
        assert!((v / want - 1.0).abs() < 5e-5, "m {m}: {v} against {want}");
    }
}

/// The pick-freeze estimators on the Ishigami function (a = 7, b = 0.1) with 2^14 scrambled
/// Sobol points: first-order indices 0.3139, 0.4424 and 0, total 0.5576, 0.4424 and 0.2437
/// (Saltelli et al. 2008) to 0.02, each inside its bootstrap interval widened by 0.01.
#[test]
fn sobol_indices_of_the_ishigami_function() {
    use std::f64::consts::PI;
    let f = |x: [f64; 3]| x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin();
    let n = 1 << 14;
    let point = |i: usize, off: usize| -> [f64; 3] {
        std::array::from_fn(|d| -PI + 2.0 * PI * sampling::unit(Sampling::Sobol, 5, i, off + d))
    };
    let fa: Vec<f64> = (0..n).map(|i| f(point(i, 0))).collect();
    let fb: Vec<f64> = (0..n).map(|i| f(point(i, 3))).collect();
    let fab: Vec<Vec<f64>> = (0..3)
        .map(|j| {
            (0..n)
                .map(|i| {
                    let mut x = point(i, 0);
                    x[j] = point(i, 3)[j];
                    f(x)
                })
                .collect()
        })
        .collect();
    let indices = sobol_indices(&fa, &fb, &fab, 1);
    let firsts = [0.3139, 0.4424, 0.0];
    let totals = [0.5576, 0.4424, 0.2437];
    for j in 0..3 {
        let (s, t) = (indices[j].first.unwrap(), indices[j].total.unwrap());
        for (e, want, what) in [(s, firsts[j], "S"), (t, totals[j], "ST")] {
            assert!(
                (e.estimate - want).abs() < 0.02,
                "{what}{} = {e:?}, want {want}",
                j + 1
            );
            assert!(
                e.interval[0] - 0.01 <= want && want <= e.interval[1] + 0.01,
                "{what}{} = {e:?}, want {want}",
                j + 1
            );
        }
    }
}

/// Issue 38, item 4: Sobol indices through the whole dispersion run on an output whose indices
/// lie strictly between 0 and 1 in closed form: the undamped ideal peak force `v0 sqrt(k m)`
/// with lognormal closing velocity, stiffness and mass (`ln F = ln v0 + ln k / 2 + ln m / 2`, a
/// sum of normals of variances `a_i^2 s_i^2`, `s^2` their sum): `S_i = (e^(a_i^2 s_i^2) - 1) /
/// (e^(s^2) - 1)`, `ST_i = 1 - (e^(s^2 - a_i^2 s_i^2) - 1) / (e^(s^2) - 1)`. Over 30 seeds of 256
/// random samples, each index's 95 % interval covers the closed form in at least 25 (83 %;
/// nominal 28.5), and the mean of the estimates is within 0.03 of it.
#[test]
fn sobol_indices_and_their_intervals_through_the_dispersion() {
    let s = DockingSettings {
        contact_damping_n_s_per_m: 0.0,
        ..ideal()
    };
    let inputs = [
        ("closing_velocity_m_s", 0.07, 1.25_f64, 1.0),
        ("contact_stiffness_n_per_m", 1e5, 1.6, 0.5),
        ("vehicle_mass_kg", 1000.0, 1.3, 0.5),
    ];
    let var: Vec<f64> = inputs
        .iter()
        .map(|(_, _, gsd, a)| (a * gsd.ln()).powi(2))
        .collect();
    let s2: f64 = var.iter().sum();
    let first: Vec<f64> = var.iter().map(|v| v.exp_m1() / s2.exp_m1()).collect();
    let total: Vec<f64> = var
        .iter()
        .map(|v| 1.0 - (s2 - v).exp_m1() / s2.exp_m1())
        .collect();
    for j in 0..3 {
        assert!(first[j] > 0.05 && total[j] < 0.95 && total[j] > first[j]);
    }
    let seeds = 30;
    let mut covered = [[0usize; 2]; 3];
    let mut mean = [[0.0f64; 2]; 3];
    for seed in 0..seeds {
        let disp = DispersionSettings {
            inputs: inputs
                .iter()
                .map(|(name, median, gsd, _)| {
                    vary(
                        name,
                        Distribution::LogNormal {
                            median: *median,
                            gsd: *gsd,
                        },
                    )
                })
                .collect(),
            samples: 256,
            seed,
            sensitivity: Sensitivity::Sobol,
            ..DispersionSettings::default()
        };
        let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
        let per = &r.sensitivity["peak_contact_force_n"];
        for (j, (name, ..)) in inputs.iter().enumerate() {
            let got = &per[*name];
            for (k, (e, want)) in [
                (got.first.unwrap(), first[j]),
                (got.total.unwrap(), total[j]),
            ]
            .into_iter()
            .enumerate()
            {
                if e.interval[0] <= want && want <= e.interval[1] {
                    covered[j][k] += 1;
                }
                #[allow(clippy::cast_precision_loss)]
                {
                    mean[j][k] += e.estimate / seeds as f64;
                }
            }
        }
    }
    for (j, (name, ..)) in inputs.iter().enumerate() {
        for (k, want) in [first[j], total[j]].into_iter().enumerate() {
            let what = if k == 0 { "first" } else { "total" };
            assert!(
                covered[j][k] >= 25,
                "{name} {what}: covered {} of {seeds} (closed form {want})",
                covered[j][k]
            );
            assert!(
                (mean[j][k] - want).abs() < 0.03,
                "{name} {what}: mean estimate {} against {want}",
                mean[j][k]
            );
        }
    }
}

/// Issue 38, item 4: a metric that does not vary (the restitution of a lossless contact, 1 to
/// rounding) has no index, and says why, instead of indices of 1e13.
#[test]
fn a_constant_metric_has_no_sobol_index() {
    let s = DockingSettings {
        contact_damping_n_s_per_m: 0.0,
        ..ideal()
    };
    let disp = DispersionSettings {
        inputs: vec![
            vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.05, hi: 0.10 },
            ),
            vary(
                "contact_stiffness_n_per_m",
                Distribution::Uniform { lo: 5e4, hi: 2e5 },
            ),
        ],
        samples: 128,
        sensitivity: Sensitivity::Sobol,
        ..DispersionSettings::default()
    };
    let r = run_dispersion(&Parameters::paper(), &s, &disp, &quiet).unwrap();
    for (name, got) in &r.sensitivity["restitution"] {
        assert!(
            got.first.is_none() && got.total.is_none(),
            "{name}: {got:?}"
        );
        assert!(
            got.reason
                .as_deref()
                .is_some_and(|w| w.contains("does not vary")),
            "{name}: {got:?}"
        );
    }
}

/// The same estimator through the docking: with the closing velocity and the contact damping
/// varied, the restitution depends on the damping alone (S = 1 and 0, to 0.05).
#[test]
fn sobol_indices_through_the_docking() {
    let disp = DispersionSettings {
        inputs: vec![
            vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.05, hi: 0.10 },
            ),
            vary(
                "contact_damping_n_s_per_m",
                Distribution::Uniform {
                    lo: 1400.0,
                    hi: 2600.0,
                },
            ),
        ],
        samples: 512,
        sampling: Sampling::Sobol,
        sensitivity: Sensitivity::Sobol,
        ..DispersionSettings::default()
    };
    let r = run_dispersion(&Parameters::paper(), &ideal(), &disp, &quiet).unwrap();
    let s = &r.sensitivity["restitution"];
    let first = |k: &str| s[k].first.unwrap().estimate;
    let total = |k: &str| s[k].total.unwrap().estimate;
    assert!(
        (first("contact_damping_n_s_per_m") - 1.0).abs() < 0.05,
        "{s:?}"
    );
    assert!(
        (total("contact_damping_n_s_per_m") - 1.0).abs() < 0.05,
        "{s:?}"
    );
    assert!(first("closing_velocity_m_s").abs() < 0.05, "{s:?}");
    assert!(total("closing_velocity_m_s").abs() < 0.05, "{s:?}");
    assert_eq!(r.runs, 512 * 4);
}

/// The first 256 points of the unscrambled sequence in 6 dimensions against the textbook
/// construction from the published Joe-Kuo direction numbers (new-joe-kuo-6.21201, d = 2..6;
/// the first dimension is van der Corput's): exactly.
#[test]
fn the_sobol_sequence_matches_the_published_direction_numbers() {
    // (s, a, m_1..m_s) per dimension 2..6.
    let table: [(usize, u32, &[u32]); 5] = [
        (1, 0, &[1]),
        (2, 1, &[1, 3]),
        (3, 1, &[1, 3, 1]),
        (3, 2, &[1, 1, 1]),
        (4, 1, &[1, 1, 3, 3]),
    ];
    let bits = 16;
    let mut directions: Vec<Vec<u64>> = vec![(1..=bits).map(|k| 1u64 << (32 - k)).collect()];
    for (s, a, m0) in table {
        let mut m: Vec<u64> = m0.iter().map(|&v| u64::from(v)).collect();
        for k in s..bits {
            let mut next = m[k - s] ^ (m[k - s] << s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    next ^= m[k - j] << j;
                }
            }
            m.push(next);
        }
        directions.push((0..bits).map(|k| m[k] << (32 - (k + 1))).collect());
    }
    for i in 0u32..256 {
        for (d, v) in directions.iter().enumerate() {
            let mut x = 0u64;
            for (k, vk) in v.iter().enumerate() {
                if (i >> k) & 1 == 1 {
                    x ^= vk;
                }
            }
            #[allow(clippy::cast_precision_loss)]
            let want = x as f64 / 4_294_967_296.0;
            #[allow(clippy::cast_possible_truncation)]
            let got = sobol_unscrambled(i, d as u32);
            assert_eq!(got, want, "point {i}, dimension {d}");
        }
    }
    // And the well-known start of the first two.
    let first: Vec<f64> = (0..8).map(|i| sobol_unscrambled(i, 0)).collect();
    assert_eq!(first, [0.0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875]);
    let second: Vec<f64> = (0..8).map(|i| sobol_unscrambled(i, 1)).collect();
    assert_eq!(second, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875]);
}

/// Quasi-Monte Carlo converges faster: the integral of prod (pi/2) sin(pi u_i) over the unit
/// 4-cube (exactly 1) with 4096 points, RMS error over 16 seeds: the scrambled Sobol error at
/// least ten times below the random one.
#[test]
fn sobol_points_integrate_a_smooth_function_faster() {
    let f = |u: [f64; 4]| {
        u.iter()
            .map(|x| std::f64::consts::FRAC_PI_2 * (std::f64::consts::PI * x).sin())
            .product::<f64>()
    };
    let rms = |how: Sampling| {
        let mut sq = 0.0;
        for seed in 0..16 {
            let n = 4096;
            let mean = (0..n)
                .map(|i| f(std::array::from_fn(|d| sampling::unit(how, seed, i, d))))
                .sum::<f64>()
                / 4096.0;
            sq += (mean - 1.0).powi(2);
        }
        (sq / 16.0).sqrt()
    };
    let (random, sobol) = (rms(Sampling::Random), rms(Sampling::Sobol));
    assert!(sobol * 10.0 < random, "sobol {sobol:e}, random {random:e}");
    // The random error is what Monte Carlo says: sd(f) / sqrt(n), sd(f) = sqrt((pi^2/8)^4 - 1).
    let expected = ((std::f64::consts::PI.powi(2) / 8.0).powi(4) - 1.0).sqrt() / 64.0;
    assert!(
        (random / expected - 1.0).abs() < 0.5,
        "{random} against {expected}"
    );
}

/// A calibration report's covariance reaches the docking: c1 and k4 calibrated from a noisy
/// release test; 20,000 draws of the set have the report's standard errors (to 3 %) and
/// correlation (to 0.03); and the platform's restitution spreads as the delta method through the
/// calibrated parameters says (to 10 %, 1024 Sobol samples).
#[test]
fn the_calibrated_covariance_reaches_the_docking() {
    use stewart_model::calibrate::synth::{Experiment, synthesize_time};
    use stewart_model::calibrate::{CalibrationSettings, Measurement, calibrate};
    let truth = Parameters::paper();
    let exp = Experiment {
        noise_fraction: 0.2,
        seed: 2,
        ..Experiment::default()
    };
    let (rec, _) = synthesize_time(&truth, &exp).unwrap();
    let report = calibrate(
        &truth,
        &Measurement::Time(rec),
        &CalibrationSettings {
            free: vec![ParamName::C1, ParamName::K4],
            ..Default::default()
        },
    )
    .unwrap();
    let set = CalibratedSet::from_report(&report).unwrap();
    let se: Vec<f64> = ["c1", "k4"]
        .iter()
        .map(|n| report.parameters[*n].std_error.unwrap())
        .collect();
    let rho = report.correlation[0][1].unwrap();
    let mut disp = DispersionSettings {
        calibrated: Some(set.clone()),
        samples: 20_000,
        seed: 9,
        ..DispersionSettings::default()
    };
    let draws: Vec<[f64; 2]> = (0..20_000)
        .map(|i| {
            let v = disp.sample(i);
            [v[0].1, v[1].1]
        })
        .collect();
    let mean = |j: usize| draws.iter().map(|d| d[j]).sum::<f64>() / 20_000.0;
    let (m0, m1) = (mean(0), mean(1));
    let cov = |a: usize, b: usize, ma: f64, mb: f64| {
        draws.iter().map(|d| (d[a] - ma) * (d[b] - mb)).sum::<f64>() / 19_999.0
    };
    let (s0, s1) = (cov(0, 0, m0, m0).sqrt(), cov(1, 1, m1, m1).sqrt());
    assert!((s0 / se[0] - 1.0).abs() < 0.03, "{s0} against {}", se[0]);
    assert!((s1 / se[1] - 1.0).abs() < 0.03, "{s1} against {}", se[1]);
    let r = cov(0, 1, m0, m1) / (s0 * s1);
    assert!((r - rho).abs() < 0.03, "{r} against {rho}");

    // Through the platform facility.
    let settings = DockingSettings::default();
    let restitution = |c1: f64, k4: f64| {
        let mut p = truth;
        p.c1_n_s_per_m = c1;
        p.k4_n_per_m = k4;
        stewart_model::docking::run_facility(&p, &settings, Facility::Platform, None)
            .unwrap()
            .metrics
            .restitution
            .unwrap()
    };
    let (c, k) = (set.mean[0], set.mean[1]);
    let g = [
        (restitution(c + se[0], k) - restitution(c - se[0], k)) / (2.0 * se[0]),
        (restitution(c, k + se[1]) - restitution(c, k - se[1])) / (2.0 * se[1]),
    ];
    let var = g[0] * g[0] * se[0] * se[0]
        + g[1] * g[1] * se[1] * se[1]
        + 2.0 * g[0] * g[1] * rho * se[0] * se[1];
    disp.samples = 1024;
    disp.sampling = Sampling::Sobol;
    let out = run_dispersion(&truth, &settings, &disp, &quiet).unwrap();
    let sd = out.metrics["restitution"].sd;
    assert!(
        (sd / var.sqrt() - 1.0).abs() < 0.1,
        "{sd} against the delta method's {}",
        var.sqrt()
    );
}

/// Bad input: an unknown distribution, sd <= 0, lo >= hi, a covariance that is not positive
/// definite, a report for another model, an unknown name: each an error naming its field.
#[test]
fn bad_dispersions_are_refused_by_name() {
    for (text, field) in [
        ("closing_velocity_m_s=gamma:1:2", "closing_velocity_m_s"),
        ("closing_velocity_m_s=normal:0.07:0", "closing_velocity_m_s"),
        (
            "closing_velocity_m_s=uniform:0.1:0.05",
            "closing_velocity_m_s",
        ),
        ("warp_factor=uniform:1:2", "warp_factor"),
        ("closing_velocity_m_s", "--vary"),
    ] {
        let e = VariedInput::parse(text).unwrap_err().to_string();
        assert!(e.contains(field), "{text}: {e}");
    }
    let bad = CalibratedSet {
        names: vec!["c1".to_owned(), "k4".to_owned()],
        mean: vec![1e4, 5e4],
        covariance: vec![vec![1.0, 2.0], vec![2.0, 1.0]],
        standard_errors: "white".to_owned(),
        model: Parameters::paper(),
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(
        e.contains("--calibration") && e.contains("positive definite"),
        "{e}"
    );
    let mut other = Parameters::paper();
    other.m1_kg *= 1.01;
    let good = CalibratedSet {
        covariance: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        ..bad
    };
    let e = good.check_model(&other).unwrap_err().to_string();
    assert!(e.contains("another model") && e.contains("m1"), "{e}");
    let disp = DispersionSettings {
        calibrated: Some(good),
        samples: 4,
        ..DispersionSettings::default()
    };
    assert!(run_dispersion(&other, &ideal(), &disp, &quiet).is_err());
}

/// The job the app advances a few runs per frame gives the report the all-cores run gives,
/// exactly (every sample from (seed, index); the envelope row by row).
#[test]
fn the_job_a_frame_at_a_time_gives_the_same_report() {
    use stewart_model::docking::Pieces as _;
    use stewart_model::docking::dispersion::DispersionJob;
    let mut s = ideal();
    s.capture_stroke_m = 0.0035;
    let disp = DispersionSettings {
        inputs: vec![
            vary(
                "closing_velocity_m_s",
                Distribution::Uniform { lo: 0.05, hi: 0.10 },
            ),
            vary(
                "vehicle_mass_kg",
                Distribution::LogNormal {
                    median: 1000.0,
                    gsd: 1.2,
                },
            ),
        ],
        samples: 50,
        sensitivity: Sensitivity::Sobol,
        envelope: Some(EnvelopeSpec {
            x: "closing_velocity_m_s".to_owned(),
            y: "vehicle_mass_kg".to_owned(),
            points: 4,
        }),
        ..DispersionSettings::default()
    };
    let p = Parameters::paper();
    let all = run_dispersion(&p, &s, &disp, &quiet).unwrap();
    let mut job = DispersionJob::new(&p, &s, &disp).unwrap();
    assert!(job.report().is_none());
    let mut steps = 0;
    while !job.advance(7).unwrap() {
        steps += 1;
    }
    assert_eq!(job.progress(), (50 * 4 + 4, 50 * 4 + 4));
    assert!(steps > 10);
    assert_eq!(job.report().unwrap(), all);
}
