//! Property tests over random valid parameters, and hostile input that must give errors, not panics.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod reference;

use proptest::prelude::*;
use reference::*;
use std::f64::consts::PI;
use stewart_model::frf::{receptance, receptance_lu};
use stewart_model::modal::ModalAnalysis;
use stewart_model::scenario::{Scenario, parse_fragment};
use stewart_model::simulation::{InitialConditions, SimulationSettings, simulate};
use stewart_model::system::mechanical_energy_j;
use stewart_model::{InputSignal, Parameters};

fn params() -> impl Strategy<Value = Parameters> {
    (
        (1.0f64..4.0, 0.5f64..3.0, -0.5f64..2.0),
        (4.0f64..8.0, 6.0f64..9.5, 6.0f64..9.0, 3.0f64..6.0),
        prop_oneof![Just(0.0), 2.0f64..5.0],
    )
        .prop_map(|((m1, m2, m3), (k1, k2, k3, k4), c1)| Parameters {
            m1_kg: 10f64.powf(m1),
            m2_kg: 10f64.powf(m2),
            m3_kg: 10f64.powf(m3),
            k1_n_per_m: 10f64.powf(k1),
            k2_n_per_m: 10f64.powf(k2),
            k3_n_per_m: 10f64.powf(k3),
            k4_n_per_m: 10f64.powf(k4),
            c1_n_s_per_m: if c1 == 0.0 { 0.0 } else { 10f64.powf(c1) },
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn modal_frequencies_match_the_cubic(p in params()) {
        let m = ModalAnalysis::new(&p).unwrap();
        let l = eigenvalues_by_cubic(&p);
        for i in 0..3 {
            let w2 = m.natural_frequencies_rad_s[i].powi(2);
            prop_assert!((w2 - l[i]).abs() <= 1e-6 * l[2], "mode {}: {} vs {}", i, w2, l[i]);
            prop_assert!(m.damping_ratios[i].is_finite() && m.damping_ratios[i] >= 0.0);
        }
        let net = static_deflection_by_network(&p);
        for i in 0..3 {
            prop_assert!((m.static_deflection_m_per_n[i] - net[i]).abs() <= 1e-9 * net[0]);
        }
    }

    #[test]
    fn frf_matches_lu_everywhere(p in params(), f in 0.01f64..5000.0) {
        let w = 2.0 * PI * f;
        let a = receptance(&p, w);
        let b = receptance_lu(&p, w);
        let scale = b.iter().map(|c| c.norm()).fold(0.0, f64::max);
        for i in 0..3 {
            prop_assert!((a[i] - b[i]).norm() <= 1e-7 * scale, "{} vs {}", a[i], b[i]);
        }
    }

    #[test]
    fn energy_balances_for_random_systems(p in params(), amp in -1e4f64..1e4, f in 1.0f64..200.0) {
        let ic = InitialConditions::default();
        let input = InputSignal::Sine { amplitude_n: amp, frequency_hz: f };
        let settings = SimulationSettings { t_end_s: 0.05, dt_s: 1e-4 };
        let ts = simulate(&p, &input, &ic, &settings).unwrap();
        let mut worst = 0.0_f64;
        let mut scale = 1e-300_f64;
        for k in 0..ts.len() {
            let s = ts.sample(k).unwrap();
            let e = mechanical_energy_j(&p, &s.x_m, &s.v_m_per_s);
            scale = scale.max(e).max(s.work_j.abs()).max(s.dissipated_j);
            worst = worst.max((s.work_j - e - s.dissipated_j).abs());
        }
        prop_assert!(worst <= 1e-7 * scale, "balance {:e} of {:e}", worst, scale);
    }

    #[test]
    fn hostile_fragments_never_panic(s in ".{0,200}") {
        let _ = parse_fragment(&s);
        let _ = parse_fragment(&format!("#scenario={s}"));
        let _ = Scenario::from_json(&s);
        let _ = InputSignal::parse_spec(&s);
        let _ = InputSignal::from_csv(&s);
        let _ = stewart_model::chirp::Records::from_csv(&s);
        let _ = stewart_model::welch::frequency_data_from_csv(&s);
    }

    /// Vector fitting on arbitrary finite samples and settings returns a result or an error.
    #[test]
    fn vector_fitting_never_panics_on_random_samples(
        samples in proptest::collection::vec((0.0f64..1e4, -1e6f64..1e6, -1e6f64..1e6), 0..40),
        poles in 0usize..12,
        prescribed in proptest::bool::ANY,
        uniform in proptest::bool::ANY,
    ) {
        use stewart_model::vectfit::{FitData, FitSettings, OriginPole, Weighting, fit};
        let data = FitData {
            frequency_hz: samples.iter().map(|s| s.0).collect(),
            response: samples.iter().map(|s| num_complex::Complex64::new(s.1, s.2)).collect(),
        };
        let settings = FitSettings {
            poles,
            origin: if prescribed { OriginPole::Prescribed } else { OriginPole::Fitted },
            weighting: if uniform { Weighting::Uniform } else { Weighting::Relative },
            max_iterations: 20,
            ..FitSettings::default()
        };
        if let Ok(r) = fit(&data, &settings) {
            prop_assert_eq!(r.model.poles.len(), poles);
            prop_assert!(r.model.poles.iter().all(|p| p.re <= 0.0));
        }
    }
}

#[test]
fn extreme_but_valid_systems_give_errors_or_results_never_hangs() {
    let p = Parameters {
        m1_kg: 1e-6,
        m2_kg: 1e-6,
        m3_kg: 1e-6,
        k1_n_per_m: 1e13,
        k2_n_per_m: 1e13,
        k3_n_per_m: 1e13,
        k4_n_per_m: 1e13,
        c1_n_s_per_m: 1e13,
    };
    let settings = SimulationSettings {
        t_end_s: 10.0,
        dt_s: 1.0,
    };
    let r = simulate(
        &p,
        &InputSignal::Step { amplitude_n: 1.0 },
        &InitialConditions::default(),
        &settings,
    );
    assert!(r.is_err());
    let _ = ModalAnalysis::new(&p);
    let _ = stewart_model::frf::FrequencyResponse::new(&p, vec![0.0, 1.0, 1e9]);
}

#[test]
fn scenario_round_trips_exactly_and_defaults_fill_gaps() {
    let mut s = Scenario::default();
    s.parameters.k4_n_per_m = 0.1 + 0.2; // not representable in short decimal: must survive
    s.parameters.m3_kg = 9.023637933;
    s.input = InputSignal::Chirp {
        amplitude_n: 10.0,
        f0_hz: 0.1,
        f1_hz: 50.0,
        duration_s: 20.0,
        sweep: stewart_model::input::ChirpSweep::Logarithmic,
    };
    s.initial.x_m = [1e-7, -2.5e-6, 3.0000000000000004e-5];
    let back = Scenario::from_json(&s.to_json()).unwrap();
    assert_eq!(back, s);
    let via_link = parse_fragment(&s.to_fragment(Some("frf"))).unwrap();
    assert_eq!(via_link.scenario, Some(s));
    assert_eq!(via_link.view.as_deref(), Some("frf"));
    // Missing fields take defaults.
    let partial = Scenario::from_json(r#"{"version": 1, "parameters": {"k4": 60000}}"#).unwrap();
    assert_eq!(partial.parameters.k4_n_per_m, 60000.0);
    assert_eq!(partial.parameters.m1_kg, Parameters::paper().m1_kg);
    assert_eq!(partial.input, InputSignal::default());
}

#[test]
fn bad_scenarios_are_clear_errors() {
    let cases = [
        (r#"{"version": 2}"#, "version"),
        (r#"{"version": 1, "parameters": {"m1": -5}}"#, "m1"),
        (r#"{"version": 1, "parameters": {"k9": 5}}"#, "k9"),
        (r#"{"version": 1, "simulation": {"dt_s": 0}}"#, "dt"),
        (r#"{"version": 1, "input": {"kind": "warp"}}"#, "warp"),
        (r#"[1, 2]"#, "object"),
        (r#"{"version": 1, "parameters": {"m1": "heavy"}}"#, "m1"),
        ("{", "JSON"),
    ];
    for (text, needle) in cases {
        let err = Scenario::from_json(text)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains(needle), "{text}: {err}");
    }
    for frag in [
        "#scenario=!!!",
        "#view=../../etc",
        "#scenario=bnVsbA",
        "#foo=1",
        &format!("#scenario={}", "A".repeat(300_000)),
    ] {
        assert!(parse_fragment(frag).is_err(), "{frag:.40}");
    }
    assert_eq!(
        parse_fragment("#view=modes").unwrap().view.as_deref(),
        Some("modes")
    );
}

#[test]
fn presets_load_and_differ_as_named() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/presets");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let s = Scenario::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!s.name.is_empty());
        count += 1;
        let name = path.file_stem().unwrap().to_str().unwrap();
        let paper = Parameters::paper();
        match name {
            "paper_default" => assert_eq!(s.parameters, paper),
            "undamped" => assert_eq!(s.parameters.c1_n_s_per_m, 0.0),
            "soft_coil_spring" => assert!(s.parameters.k4_n_per_m < paper.k4_n_per_m),
            "stiff_coil_spring" => assert!(s.parameters.k4_n_per_m > paper.k4_n_per_m),
            "heavier_payload" => {
                assert!(s.parameters.m3_kg > paper.m3_kg || s.parameters.m2_kg > paper.m2_kg)
            }
            _ => {}
        }
    }
    assert!(count >= 5, "only {count} presets");
}
