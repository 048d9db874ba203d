//! Property tests over random valid parameters, and hostile input that must give errors, not panics.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::reference;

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
    #![proptest_config(crate::proptest_config(64))]

    #[test]
    fn modal_frequencies_match_the_cubic(p in params()) {
        let m = ModalAnalysis::new(&p).unwrap();
        // Each mode against its own size: the eigenvalues of one system span up to ~3e9, so an
        // allowance scaled by the largest (1e-6 of it before) left the lowest mode unchecked. The
        // cubic's closed form loses the lowest root's digits at that spread; bisection on the
        // inertia of K - lambda M keeps every root to full relative precision (checked against
        // exact rational arithmetic). The allowance is 1e-9 of the mode plus four rounding units
        // of the symmetric eigensolver's own bound (eps times the largest eigenvalue), which the
        // engine's lowest mode does reach, about 9e-8 relative, when the roots span ~7e8. With
        // the paper's values this is 1e-9 for every mode.
        let l = eigenvalues_by_bisection(&p);
        let cubic = eigenvalues_by_cubic(&p);
        for i in 0..3 {
            let w2 = m.natural_frequencies_rad_s[i].powi(2);
            let tol = 1e-9 + 4.0 * f64::EPSILON * l[2] / l[i];
            prop_assert!((w2 - l[i]).abs() <= tol * l[i], "mode {}: {} vs {} ({:e} relative, allowed {:e})",
                i, w2, l[i], (w2 - l[i]) / l[i], tol);
            // The two references agree, to the closed form's rounding (relative to the largest root).
            prop_assert!((cubic[i] - l[i]).abs() <= 1e-9 * cubic[2], "cubic {} vs {}", cubic[i], l[i]);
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
        // Per component, relative to that component: above the resonances x3 / x1 falls to 1e-5
        // and below, so a scale taken from the largest would leave x2 and x3 unchecked. The floor
        // is for components that are truly near zero (x1 and x2 at their anti-resonances): it is
        // the size of the terms that cancel in that component's Cramer numerator, which for the
        // tridiagonal system are D2 D3 + k3^2 (x1), k2 D3 (x2), k2 k3 (x3), with D2, D3 the
        // diagonal terms summed without cancellation, all over |det| = k2 k3 / |x3|.
        let w2 = w * w;
        let (k2, k3, k4) = (p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
        let d2 = k2 + k3 + w2 * p.m2_kg;
        let d3 = k3 + k4 + w2 * p.m3_kg;
        let inv_det = b[2].norm() / (k2 * k3);
        let floors = [(d2 * d3 + k3 * k3) * inv_det, k2 * d3 * inv_det, k2 * k3 * inv_det];
        for i in 0..3 {
            let tol = 1e-9 * b[i].norm() + 1e-13 * floors[i];
            prop_assert!((a[i] - b[i]).norm() <= tol, "x{}: {} vs {} ({:e} relative)",
                i + 1, a[i], b[i], (a[i] - b[i]).norm() / b[i].norm());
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
        let _ = stewart_model::sysid::chirp::Records::from_csv(&s);
        let _ = stewart_model::sysid::welch::frequency_data_from_csv(&s);
    }

    /// Vector fitting on arbitrary finite samples and settings returns a result or an error.
    #[test]
    fn vector_fitting_never_panics_on_random_samples(
        samples in proptest::collection::vec((0.0f64..1e4, -1e6f64..1e6, -1e6f64..1e6), 0..40),
        poles in 0usize..12,
        prescribed in proptest::bool::ANY,
        uniform in proptest::bool::ANY,
    ) {
        use stewart_model::sysid::vectfit::{FitData, FitSettings, OriginPole, Weighting, fit};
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

/// Valid scenario documents, one per input kind, as JSON values.
fn valid_documents() -> Vec<serde_json::Value> {
    use stewart_model::input::ChirpSweep;
    let inputs = [
        InputSignal::None {},
        InputSignal::Step { amplitude_n: 1e3 },
        InputSignal::Impulse { impulse_n_s: 2.0 },
        InputSignal::Ramp { rate_n_per_s: 5e3 },
        InputSignal::Sine {
            amplitude_n: 300.0,
            frequency_hz: 37.0,
        },
        InputSignal::Chirp {
            amplitude_n: 10.0,
            f0_hz: 1.0,
            f1_hz: 50.0,
            duration_s: 1.0,
            sweep: ChirpSweep::Logarithmic,
        },
        InputSignal::Pulse {
            peak_n: 2e4,
            duration_s: 0.02,
        },
        InputSignal::Table {
            t_s: vec![0.0, 0.1, 0.2],
            fa_n: vec![0.0, 1e3, -5e2],
        },
    ];
    inputs
        .into_iter()
        .map(|input| {
            let s = Scenario {
                input,
                ..Scenario::default()
            };
            serde_json::from_str(&s.to_json()).unwrap()
        })
        .collect()
}

/// One step of a path into a JSON document.
#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every path to a leaf (number, string, bool, null, empty array) and to every object.
fn paths(
    v: &serde_json::Value,
    prefix: &mut Vec<Seg>,
    leaves: &mut Vec<Vec<Seg>>,
    objects: &mut Vec<Vec<Seg>>,
) {
    match v {
        serde_json::Value::Object(map) => {
            objects.push(prefix.clone());
            for (k, child) in map {
                prefix.push(Seg::Key(k.clone()));
                paths(child, prefix, leaves, objects);
                prefix.pop();
            }
        }
        serde_json::Value::Array(items) if !items.is_empty() => {
            leaves.push(prefix.clone()); // the whole array, too
            for (i, child) in items.iter().enumerate() {
                prefix.push(Seg::Index(i));
                paths(child, prefix, leaves, objects);
                prefix.pop();
            }
        }
        _ => leaves.push(prefix.clone()),
    }
}

/// The value at `path`, if the path still resolves (an earlier replacement may have removed it).
fn at<'a>(v: &'a mut serde_json::Value, path: &[Seg]) -> Option<&'a mut serde_json::Value> {
    path.iter().try_fold(v, |v, seg| match seg {
        Seg::Key(k) => v.get_mut(k.as_str()),
        Seg::Index(i) => v.get_mut(*i),
    })
}

/// The key an error about this path must name: the leaf's own key (for an array element, the
/// array's), also without its unit suffix (`dt_s` is reported as `dt`), or the words an error
/// uses for it; compared without regard to case. Not the keys above it: an error naming the
/// wrong leaf of the right object must fail.
fn keys_on(path: &[Seg]) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(Seg::Key(k)) = path.iter().rev().find(|s| matches!(s, Seg::Key(_))) {
        {
            out.push(k.clone());
            if let Some((stem, _)) = k.rsplit_once('_').filter(|(stem, _)| stem.len() >= 2) {
                out.push(stem.to_owned());
            }
            if k == "t_s" || k == "fa_n" {
                out.push("force table".to_owned()); // "force table t (row 3)"
            }
            if ["k1", "k2", "k3", "k4"].contains(&k.as_str()) {
                out.push("k1..k4".to_owned()); // a mass tied to nothing: "check k1..k4"
            }
            // An initial condition's element is named by its mass: `initial.v1`, `initial.x3`.
            if let (Some(Seg::Index(i)), "x_m" | "v_m_per_s") = (path.last(), k.as_str()) {
                out.push(format!("{}{}", &k[..1], i + 1));
            }
        }
    }
    out
}

/// Hostile JSON values: negatives, zeros, the extremes of f64 and of the integers, subnormals,
/// wrong types. Text placeholders stand for what JSON values cannot hold (NaN, infinities,
/// overflowing literals): they are substituted into the document's text.
fn hostile_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::json;
    prop_oneof![
        Just(json!(-1.0)),
        Just(json!(0.0)),
        Just(json!(-0.0)),
        Just(json!(0)),
        Just(json!(f64::MAX)),
        Just(json!(-f64::MAX)),
        Just(json!(f64::MIN_POSITIVE)),
        Just(json!(5e-324)),
        Just(json!(1e300)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(4_294_967_297_u64)),
        Just(json!(null)),
        Just(json!(true)),
        Just(json!("NaN")),
        Just(json!("1e3")),
        Just(json!([])),
        Just(json!({})),
        Just(json!([1.0, 2.0, 3.0, 4.0])),
        Just(json!({"kind": "step"})),
        Just(json!("@NaN")),
        Just(json!("@Infinity")),
        Just(json!("@-Infinity")),
        Just(json!("@1e999")),
        Just(json!("@-1e999")),
        Just(json!("@1e-999")),
        Just(json!("@123456789012345678901234567890")),
        (-1e15f64..1e15).prop_map(|x| json!(x)),
        (-40i32..40).prop_map(|e| json!(10f64.powi(e))),
    ]
}

/// The document's text with the `"@..."` placeholders written as raw literals.
fn render(doc: &serde_json::Value) -> (String, bool) {
    let mut text = serde_json::to_string(doc).unwrap();
    let mut raw = false;
    for lit in [
        "NaN",
        "Infinity",
        "-Infinity",
        "1e999",
        "-1e999",
        "1e-999",
        "123456789012345678901234567890",
    ] {
        let quoted = format!("\"@{lit}\"");
        if text.contains(&quoted) {
            raw = true;
            text = text.replace(&quoted, lit);
        }
    }
    (text, raw)
}

/// What every accepted document must satisfy: valid, an exact round trip, and the same through a link.
fn accepted_is_sound(s: &Scenario) -> Result<(), TestCaseError> {
    prop_assert!(
        s.validate().is_ok(),
        "accepted but invalid: {:?}",
        s.validate()
    );
    let p = &s.parameters;
    for name in stewart_model::ParamName::ALL {
        prop_assert!(p.get(name).is_finite(), "{name} = {}", p.get(name));
    }
    prop_assert!(s.simulation.dt_s > 0.0 && s.simulation.t_end_s.is_finite());
    match Scenario::from_json(&s.to_json()) {
        Ok(back) => prop_assert_eq!(&back, s),
        Err(e) => prop_assert!(false, "round trip refused: {}", e),
    }
    match parse_fragment(&s.to_fragment(Some("time"))) {
        Ok(f) => prop_assert_eq!(f.scenario.as_ref(), Some(s)),
        Err(e) => prop_assert!(false, "link refused: {}", e),
    }
    Ok(())
}

proptest! {
    #![proptest_config(crate::proptest_config(512))]

    /// Structurally valid documents with one to three values replaced by hostile ones, at any
    /// leaf of any level: never a panic; an accepted document is valid and round-trips; a refused
    /// one is refused with a message naming a field on one of the mutated paths.
    #[test]
    fn scenarios_with_hostile_values_are_refused_by_name_or_sound(
        doc in 0usize..8,
        picks in proptest::collection::vec((any::<proptest::sample::Index>(), hostile_value()), 1..4),
    ) {
        let mut v = valid_documents().swap_remove(doc);
        let (mut leaves, mut objects) = (Vec::new(), Vec::new());
        paths(&v, &mut Vec::new(), &mut leaves, &mut objects);
        let mut named: Vec<String> = Vec::new();
        for (ix, value) in &picks {
            let path = ix.get(&leaves).clone();
            // A replacement may have turned an array into a scalar: skip paths gone since.
            if let Some(slot) = at(&mut v, &path) {
                *slot = value.clone();
                named.extend(keys_on(&path));
            }
        }
        let (text, raw) = render(&v);
        let parsed = Scenario::from_json(&text);
        let encoded = base64::Engine::encode(&base64::engine::general_purpose::URL_SAFE_NO_PAD, text.as_bytes());
        let via_link = parse_fragment(&format!("#scenario={encoded}"));
        prop_assert_eq!(parsed.is_ok(), via_link.is_ok(), "{} vs the link: {:?}", text, via_link.err());
        match parsed {
            Ok(s) => accepted_is_sound(&s)?,
            Err(e) => {
                let msg = e.to_string().to_lowercase();
                // Raw literals JSON cannot hold are syntax errors, reported as such.
                let names = named.iter().any(|k| msg.contains(&k.to_lowercase()));
                prop_assert!(names || (raw && msg.contains("json")),
                    "the error names none of {:?}: {} (document {})", named, msg, text);
            }
        }
    }

    /// An unknown key at any level of a valid document is refused, by name.
    #[test]
    fn unknown_keys_at_every_level_are_refused_by_name(
        doc in 0usize..8,
        level in any::<proptest::sample::Index>(),
        key in "[a-z][a-z_0-9]{0,11}",
        value in hostile_value(),
    ) {
        let mut v = valid_documents().swap_remove(doc);
        let (mut leaves, mut objects) = (Vec::new(), Vec::new());
        paths(&v, &mut Vec::new(), &mut leaves, &mut objects);
        let path = level.get(&objects).clone();
        let target = at(&mut v, &path).unwrap();
        prop_assume!(target.get(key.as_str()).is_none());
        let value = if value.as_str().is_some_and(|s| s.starts_with('@')) { serde_json::json!(1.0) } else { value };
        target.as_object_mut().unwrap().insert(key.clone(), value);
        let err = Scenario::from_json(&serde_json::to_string(&v).unwrap())
            .err()
            .map(|e| e.to_string());
        prop_assert!(err.as_deref().is_some_and(|m| m.contains(key.as_str())),
            "unknown key {} at {:?}: {:?}", key, keys_on(&path), err);
    }

    /// Removing any field of a valid document: a default fills it in, or the document is refused
    /// by name (the fields of an input kind are required); never a panic.
    #[test]
    fn scenarios_with_a_field_removed_take_defaults_or_are_refused_by_name(
        doc in 0usize..8,
        pick in any::<proptest::sample::Index>(),
    ) {
        let mut v = valid_documents().swap_remove(doc);
        let (mut leaves, mut objects) = (Vec::new(), Vec::new());
        paths(&v, &mut Vec::new(), &mut leaves, &mut objects);
        let keyed: Vec<Vec<Seg>> = leaves.into_iter().chain(objects)
            .filter(|p| matches!(p.last(), Some(Seg::Key(_))))
            .collect();
        let path = pick.get(&keyed).clone();
        let Some(Seg::Key(k)) = path.last() else { unreachable!() };
        at(&mut v, &path[..path.len() - 1]).unwrap().as_object_mut().unwrap().remove(k);
        match Scenario::from_json(&serde_json::to_string(&v).unwrap()) {
            Ok(s) => accepted_is_sound(&s)?,
            Err(e) => {
                let msg = e.to_string().to_lowercase();
                prop_assert!(keys_on(&path).iter().any(|k| msg.contains(&k.to_lowercase())),
                    "removing {:?}: {}", keys_on(&path), msg);
            }
        }
    }
}

/// Serde drops unknown keys beside the tag of a unit variant of an internally tagged enum,
/// `deny_unknown_fields` notwithstanding; `InputSignal::None {}` is a struct variant so that
/// `{"kind": "none", "x": 1}` is refused like every other level and kind (the property above).
#[test]
fn an_unknown_key_beside_kind_none_is_refused() {
    let text = r#"{"version": 1, "input": {"kind": "none", "amplitude_n": 5}}"#;
    let err = Scenario::from_json(text).err().map(|e| e.to_string());
    assert!(
        err.as_deref().is_some_and(|m| m.contains("amplitude_n")),
        "{err:?}"
    );
}

/// serde reads the input (an internally tagged enum) as a whole, so its type errors named only
/// `input`: the field that does not read is named now, whichever kind and field.
#[test]
fn a_wrong_shape_inside_the_input_is_named_by_its_field() {
    for (input, field) in [
        (
            r#"{"kind": "ramp", "rate_n_per_s": null}"#,
            "input.rate_n_per_s",
        ),
        (
            r#"{"kind": "sine", "amplitude_n": 1, "frequency_hz": "3"}"#,
            "input.frequency_hz",
        ),
        (
            r#"{"kind": "table", "t_s": [0, "x"], "fa_n": [0, 1]}"#,
            "input.t_s",
        ),
        (
            r#"{"kind": "chirp", "amplitude_n": 1, "f0_hz": 1, "f1_hz": 2, "duration_s": [1], "sweep": "linear"}"#,
            "input.duration_s",
        ),
        // A name outside the sweep's enumeration (found by the hostile-values property).
        (
            r#"{"kind": "chirp", "amplitude_n": 1, "f0_hz": 1, "f1_hz": 2, "duration_s": 1, "sweep": "NaN"}"#,
            "input.sweep",
        ),
    ] {
        let text = format!(r#"{{"version": 1, "input": {input}}}"#);
        let err = Scenario::from_json(&text).err().map(|e| e.to_string());
        assert!(
            err.as_deref().is_some_and(|m| m.contains(field)),
            "{input}: {err:?}"
        );
    }
}

/// The committed regressions are where the property tests' configuration reads them (this
/// file's `.proptest-regressions`, resolved as the runner resolves `file!()`): red when the file
/// is moved or the configuration looks elsewhere, so the saved cases (k2 = k3 = 1e6 with c1 = 0) run
/// in every CI run.
#[test]
fn the_committed_proptest_regressions_are_read() {
    let config = crate::proptest_config(1);
    let persistence = config.failure_persistence.as_ref().unwrap();
    let seeds = persistence.load_persisted_failures2(Some(file!()));
    assert!(!seeds.is_empty(), "no regression read for {}", file!());
}
