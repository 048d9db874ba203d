//! The `stewart` CLI contract, checked by running the binary as a script would.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn stewart(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = stewart(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn modal_json_contract() {
    let v = json(&["modal", "--json"]);
    let f = floats(&v["natural_frequencies_hz"]);
    assert_eq!(f.len(), 3);
    assert!(f[0] < f[1] && f[1] < f[2]);
    // Independent: the lowest mode is close to the whole stack on k1 + the k2-k3-k4 chain.
    let (m, k): (f64, f64) = (
        2167.079 + 221.42487 + 9.023637933,
        1.667e6 + 1.0 / (1.0 / 3.6e8 + 1.0 / 7.5037e7 + 1.0 / 50787.0),
    );
    let f1 = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((f[0] - f1).abs() / f1 < 1e-3, "{} vs {f1}", f[0]);
    for shape in v["mode_shapes"].as_array().unwrap() {
        let s = floats(shape);
        let max = s.iter().copied().fold(f64::MIN, f64::max);
        let max_abs = s.iter().map(|x| x.abs()).fold(0.0, f64::max);
        assert_eq!(max, 1.0);
        assert_eq!(max_abs, 1.0);
    }
    let x = floats(&v["static_deflection_m_per_n"]);
    let x1 = 1.0 / k;
    assert!((x[0] - x1).abs() / x1 < 1e-12);
    assert_eq!(floats(&v["damping_ratios"]).len(), 3);
    // --set overrides.
    let soft = json(&["modal", "--set", "k4=10k", "--json"]);
    assert!(floats(&soft["natural_frequencies_hz"])[0] < f[0]);
}

#[test]
fn simulate_csv_contract() {
    let (code, out, err) = stewart(&[
        "simulate",
        "--input",
        "step:1000",
        "--t-end",
        "0.01",
        "--dt",
        "0.001",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("t_s,x1_m,x2_m,x3_m,v1_m_per_s,v2_m_per_s,v3_m_per_s,fa_n"));
    assert_eq!(lines.len(), 1 + 11, "t = 0 to t_end inclusive");
    let last: Vec<f64> = lines[11].split(',').map(|c| c.parse().unwrap()).collect();
    assert!((last[0] - 0.01).abs() < 1e-15);
    let first: Vec<f64> = lines[1].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(&first[..7], &[0.0; 7], "from rest");
    // Impulse: post-impulse state at t = 0, v1 = J / m1.
    let (_, out, _) = stewart(&[
        "simulate",
        "--input",
        "impulse:10",
        "--t-end",
        "0.001",
        "--dt",
        "0.001",
    ]);
    let row: Vec<f64> = out
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    assert!((row[4] - 10.0 / 2167.079).abs() < 1e-15);
}

#[test]
fn simulate_summary_and_csv_file_input() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("force.csv");
    std::fs::write(&csv, "t,Fa\n0,0\n0.05,1000\n1,1000\n").unwrap();
    let spec = format!("file:{}", csv.display());
    let v = json(&[
        "simulate", "--input", &spec, "--t-end", "2", "--dt", "1e-4", "--format", "summary",
        "--set", "c1=2e5",
    ]);
    // Close to the static deflection of the 1 kN final force (mode 3 rings at ppm level).
    let x1 = v["final"]["x1"].as_f64().unwrap();
    let k = 1.667e6 + 1.0 / (1.0 / 3.6e8 + 1.0 / 7.5037e7 + 1.0 / 50787.0);
    assert!((x1 - 1000.0 / k).abs() / (1000.0 / k) < 1e-3, "{x1}");
    assert!(
        v["energy_balance_error_j"].as_f64().unwrap() < 1e-9 * v["work_j"].as_f64().unwrap().abs()
    );
    let out = dir.join("out.csv");
    let (code, _, err) = stewart(&[
        "simulate",
        "--input",
        "sine:10,50",
        "--t-end",
        "0.1",
        "--dt",
        "1e-3",
        "--output",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 102);
    std::fs::write(&csv, "t,Fa\n0,0\nzero,1\n").unwrap();
    let (code, _, err) = stewart(&["simulate", "--input", &spec, "--t-end", "1", "--dt", "1e-3"]);
    assert_eq!(code, 2);
    assert!(err.contains("line 3"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frf_json_contract() {
    let v = json(&[
        "frf", "--f-min", "1", "--f-max", "1000", "--points", "31", "--json",
    ]);
    let f = floats(&v["frequency_hz"]);
    assert_eq!(f.len(), 31);
    assert_eq!(f[0], 1.0);
    assert_eq!(f[30], 1000.0);
    for w in f.windows(3) {
        assert!(((w[1] / w[0]) - (w[2] / w[1])).abs() < 1e-12, "log spacing");
    }
    for key in ["x1", "x2", "x3"] {
        assert_eq!(floats(&v[key]["magnitude_m_per_n"]).len(), 31);
        assert_eq!(floats(&v[key]["phase_deg"]).len(), 31);
    }
    // At 1 Hz, well below the first mode (4.26 Hz), |X1| is close to the static compliance.
    let m = floats(&v["x1"]["magnitude_m_per_n"])[0];
    let k = 1.667e6 + 1.0 / (1.0 / 3.6e8 + 1.0 / 7.5037e7 + 1.0 / 50787.0);
    let r = (1.0 / k) / m;
    assert!(r > 0.9 && r < 1.0, "{r}");
}

#[test]
fn sweep_motor_link_derive() {
    let v = json(&[
        "sweep", "k4", "--from", "1e3", "--to", "1e6", "--points", "4", "--log", "--json",
    ]);
    let values = floats(&v["values"]);
    assert_eq!(values.len(), 4);
    assert!((values[1] - 1e4).abs() < 1e-6);
    assert_eq!(v["natural_frequencies_hz"].as_array().unwrap().len(), 4);
    let m = json(&["motor", "--json"]);
    // The poles and zeros against Durand-Kerner roots of Table III's printed coefficients, each
    // root matched one to one, and the coefficients as printed (b1 s, not the typo b3 s).
    let pairs = |v: &serde_json::Value| -> Vec<(f64, f64)> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap()))
            .collect()
    };
    let same_roots = |what: &str, got: &[(f64, f64)], truth: &[(f64, f64)]| {
        assert_eq!(got.len(), truth.len(), "{what}: {got:?}");
        let mut unused: Vec<(f64, f64)> = got.to_vec();
        for t in truth {
            let scale = t.0.hypot(t.1).max(1.0);
            let (i, d) = unused
                .iter()
                .map(|g| (g.0 - t.0).hypot(g.1 - t.1))
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, d)| if d < b.1 { (i, d) } else { b },
                );
            assert!(d <= 1e-9 * scale, "{what}: {t:?} not in {got:?} ({d:e})");
            unused.remove(i);
        }
    };
    let mut pole_truth = cubic_roots(B[2], B[1], B[0]);
    pole_truth.push((0.0, 0.0));
    same_roots("poles", &pairs(&m["poles"]), &pole_truth);
    let zero_truth = cubic_roots(A[2] / A[3], A[1] / A[3], A[0] / A[3]);
    same_roots("zeros", &pairs(&m["zeros"]), &zero_truth);
    let rhp: Vec<(f64, f64)> = zero_truth.iter().copied().filter(|z| z.0 > 0.0).collect();
    assert_eq!(rhp.len(), 2);
    same_roots(
        "right-half-plane zeros",
        &pairs(&m["right_half_plane_zeros"]),
        &rhp,
    );
    assert_eq!(floats(&m["num"]), vec![A[3], A[2], A[1], A[0]]);
    assert_eq!(floats(&m["den"]), vec![1.0, B[2], B[1], B[0], 0.0]);
    assert!(m["note"].as_str().unwrap().contains("b1 s is meant"));
    let (code, link, _) = stewart(&["link", "--set", "k4=60000", "--view", "frf"]);
    assert_eq!(code, 0);
    let parsed = stewart_model::scenario::parse_fragment(link.trim()).unwrap();
    assert_eq!(parsed.scenario.unwrap().parameters.k4_n_per_m, 60000.0);
    assert_eq!(parsed.view.as_deref(), Some("frf"));
    let d = json(&["derive", "--json"]);
    assert!(d["discrepancies"].as_array().unwrap().len() >= 2);
    assert!((d["parameters"]["k3"].as_f64().unwrap() - 7.5037e7).abs() / 7.5037e7 < 1e-4);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    // Each with the word its one line must contain: the field, the name or the value at fault.
    let cases: &[(&[&str], &str)] = &[
        (&["modal", "--set", "k4=-1", "--json"], "k4 = -1"),
        (&["modal", "--set", "m1=nan", "--json"], "m1 = NaN"),
        (&["modal", "--set", "q7=1"], "unknown parameter 'q7'"),
        (&["modal", "--set", "k4"], "NAME=VALUE"),
        (
            &["modal", "--scenario", "/nonexistent/s.json"],
            "/nonexistent/s.json",
        ),
        (
            &["simulate", "--input", "step:1", "--t-end", "1", "--dt", "0"],
            "dt = 0",
        ),
        // A negative value after a space is a value, not an option: the range check names dt.
        (
            &[
                "simulate", "--input", "step:1", "--t-end", "1", "--dt", "-1",
            ],
            "dt = -1",
        ),
        (
            &["simulate", "--input", "step:1", "--t-end", "1", "--dt=-1"],
            "dt = -1",
        ),
        (
            &[
                "simulate", "--input", "step:1", "--t-end", "1e7", "--dt", "1e-9",
            ],
            "t_end / dt",
        ),
        (&["simulate", "--input", "warp:9"], "'warp'"),
        (&["simulate", "--input", "sine:1"], "'sine' takes 2"),
        (
            &["simulate", "--input", "file:/nonexistent.csv"],
            "/nonexistent.csv",
        ),
        (
            &["frf", "--f-min", "10", "--f-max", "1", "--points", "5"],
            "f_max = 1",
        ),
        (
            &[
                "frf",
                "--f-min",
                "1",
                "--f-max",
                "10",
                "--points",
                "99999999999",
            ],
            "points = 99999999999",
        ),
        (
            &[
                "sweep", "k4", "--from", "0", "--to", "1", "--points", "3", "--log",
            ],
            "from = 0",
        ),
        (
            &["sweep", "zz", "--from", "1", "--to", "2", "--points", "3"],
            "unknown parameter 'zz'",
        ),
        (
            &[
                "sweep",
                "k4",
                "--from",
                "1",
                "--to",
                "2",
                "--points",
                "99999999999",
            ],
            "points = 99999999999",
        ),
        (&["nonsense"], "'nonsense'"),
        (
            &["frf", "--f-min", "abc", "--f-max", "1", "--points", "1"],
            "--f-min",
        ),
    ];
    for (args, needle) in cases {
        let (code, out, err) = stewart(args);
        assert_eq!(code, 2, "{args:?}: stdout {out:.200}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: '{}' lacks '{needle}'",
            err.trim()
        );
    }
    let dir = std::env::temp_dir().join(format!("stewart-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (text, needle)) in [
        ("{", "scenario JSON"),
        ("[]", "expected an object"),
        (r#"{"version": 9}"#, "unknown version 9"),
        (r#"{"version":1,"parameters":{"m2":-1}}"#, "m2 = -1"),
    ]
    .iter()
    .enumerate()
    {
        let path = dir.join(format!("s{i}.json"));
        std::fs::write(&path, text).unwrap();
        let (code, _, err) = stewart(&["modal", "--scenario", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{text}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        // The line names the file and the problem.
        assert!(err.contains(path.to_str().unwrap()), "{err}");
        assert!(
            err.contains(needle),
            "{text}: '{}' lacks '{needle}'",
            err.trim()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Roots of a monic cubic by Durand-Kerner (independent of the model crate's root finder).
fn cubic_roots(b2: f64, b1: f64, b0: f64) -> Vec<(f64, f64)> {
    use num::Complex;
    let p = |z: Complex<f64>| ((z + b2) * z + b1) * z + b0;
    let mut r = [
        Complex::new(0.4, 0.9),
        Complex::new(0.4, 0.9).powu(2) * 3.0,
        Complex::new(0.4, 0.9).powu(3) * 9.0,
    ];
    for _ in 0..500 {
        for i in 0..3 {
            let mut den = Complex::new(1.0, 0.0);
            for j in 0..3 {
                if i != j {
                    den *= r[i] - r[j];
                }
            }
            r[i] -= p(r[i]) / den;
        }
    }
    r.iter().map(|z| (z.re, z.im)).collect()
}

mod num {
    pub use num_complex::Complex;
}

const A: [f64; 4] = [3.789479e5, 8.5989e3, -17.6187, 1.87467e-2];
const B: [f64; 3] = [4.17849e4, 3.34462e4, 788.3805];

/// Table III sampled at log-spaced frequencies, by direct evaluation, as `frequency_hz,re,im`.
fn table_iii_csv(points: usize, polar: bool) -> String {
    use num::Complex;
    let mut out = if polar {
        String::from("frequency_hz,magnitude,phase_deg\n")
    } else {
        String::from("frequency_hz,re,im\n")
    };
    for i in 0..points {
        let f = 10f64.powf(-2.0 + 5.0 * i as f64 / (points - 1) as f64);
        let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
        let num = ((s * A[3] + A[2]) * s + A[1]) * s + A[0];
        let den = (((s + B[2]) * s + B[1]) * s + B[0]) * s;
        let h = num / den;
        if polar {
            out.push_str(&format!("{f},{},{}\n", h.norm(), h.arg().to_degrees()));
        } else {
            out.push_str(&format!("{f},{},{}\n", h.re, h.im));
        }
    }
    out
}

fn temp_file(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("stewart-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

fn poles_of(v: &serde_json::Value) -> Vec<(f64, f64)> {
    v["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap()))
        .collect()
}

fn worst_error(truth: &[(f64, f64)], fitted: &[(f64, f64)]) -> f64 {
    truth
        .iter()
        .map(|t| {
            let d = fitted
                .iter()
                .map(|p| ((p.0 - t.0).powi(2) + (p.1 - t.1).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            d / (t.0 * t.0 + t.1 * t.1).sqrt().max(1.0)
        })
        .fold(0.0, f64::max)
}

#[test]
fn fit_json_contract_recovers_table_iii_with_its_defaults() {
    let mut truth = cubic_roots(B[2], B[1], B[0]);
    truth.push((0.0, 0.0));
    for polar in [false, true] {
        let path = temp_file(
            if polar { "t3-polar.csv" } else { "t3.csv" },
            &table_iii_csv(300, polar),
        );
        let v = json(&["fit", "--input", &path, "--poles", "4", "--json"]);
        let poles = poles_of(&v);
        assert_eq!(poles.len(), 4);
        assert_eq!(v["residues"].as_array().unwrap().len(), 4);
        assert!(v["d"].as_f64().unwrap().abs() < 1e-9);
        let err = worst_error(&truth, &poles);
        assert!(err < 1e-8, "polar {polar}: pole error {err:e}");
        let rms = v["rms_error"].as_f64().unwrap();
        assert!(rms < 1e-9, "rms {rms:e}");
        // The table layout reproduces the printed coefficients.
        let a = floats(&v["table_iii_layout"]["a"]);
        for i in 0..4 {
            assert!((a[i] - A[i]).abs() / A[i].abs() < 1e-6, "a{i} = {}", a[i]);
        }
        // Uniform weighting on 8 decades of magnitude: still an answer, with its own error.
        let u = json(&[
            "fit", "--input", &path, "--poles", "4", "--weight", "uniform", "--json",
        ]);
        // Exact data: uniform weighting also recovers the poles (docs/identification.md's comparison
        // measured 7.7e-13); its weighted error is absolute, so it differs from the relative one.
        let err = worst_error(&truth, &poles_of(&u));
        assert!(err < 1e-8, "uniform, polar {polar}: pole error {err:e}");
        let rms_u = u["rms_error"].as_f64().unwrap();
        assert!(rms_u < 1e-7, "uniform rms {rms_u:e}");
        let weighted_u = u["weighted_rms_error"].as_f64().unwrap();
        let weighted_r = v["weighted_rms_error"].as_f64().unwrap();
        assert!(weighted_u != weighted_r, "the weighting was not applied");
    }
}

#[test]
fn chirp_then_fit_of_the_records_lands_near_the_table_iii_poles() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-chirp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("rec.csv");
    let rec = rec.to_string_lossy();
    let (code, _, err) = stewart(&["chirp", "--duration-s", "120", "--output", &rec]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&*rec).unwrap();
    assert!(text.starts_with("t,input,output\n"));
    let v = json(&[
        "fit",
        "--input",
        &rec,
        "--poles",
        "4",
        "--origin-pole",
        "prescribed",
        "--json",
    ]);
    let mut truth = cubic_roots(B[2], B[1], B[0]);
    truth.push((0.0, 0.0));
    let err = worst_error(&truth, &poles_of(&v));
    assert!(err < 0.02, "chain pole error {err}");
    assert_eq!(v["input"], "records");
}

#[test]
fn fit_refuses_bad_input_with_one_line_and_status_2() {
    let good = temp_file("good.csv", &table_iii_csv(50, false));
    let few = temp_file("few.csv", "frequency_hz,re,im\n1,1,0\n2,0.5,0\n");
    let broken = temp_file("broken.csv", "frequency_hz,re,im\n1,1,0\n2,zz,0\n");
    let nan = temp_file("nan.csv", "frequency_hz,re,im\n1,1,0\n2,NaN,0\n3,1,1\n");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["fit", "--input", &few, "--poles", "4"], "samples"),
        (vec!["fit", "--input", &broken, "--poles", "2"], "line 3"),
        (vec!["fit", "--input", &nan, "--poles", "2"], "line 3"),
        (vec!["fit", "--input", &good, "--poles", "0"], "poles"),
        (vec!["fit", "--input", &good, "--poles", "61"], "poles"),
        (
            vec!["fit", "--input", &good, "--poles", "x"],
            "invalid value",
        ),
        (
            vec!["fit", "--input", "/nonexistent.csv", "--poles", "2"],
            "cannot read",
        ),
        (
            vec![
                "fit",
                "--input",
                &good,
                "--poles",
                "4",
                "--weight",
                "coherence",
            ],
            "records",
        ),
        (vec!["chirp", "--f1-hz", "5000"], "half the sample rate"),
        (vec!["chirp", "--noise-std", "-1"], "noise_std"),
    ];
    for (args, needle) in cases {
        let (code, out, err) = stewart(&args);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: '{err}' lacks '{needle}'");
    }
}

#[test]
fn estimate_output_feeds_fit_and_user_weights_and_headerless_records_work() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-est-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("rec.csv").to_string_lossy().into_owned();
    let est = dir.join("est.csv").to_string_lossy().into_owned();
    let (code, _, err) = stewart(&["chirp", "--output", &rec]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = stewart(&["estimate", "--input", &rec, "--output", &est]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&est).unwrap();
    assert!(text.starts_with("frequency_hz,re,im,coherence\n"));
    assert!(!text.contains("NaN"));
    // The estimate, fitted in the chirp's band: close to Table III.
    let v = json(&[
        "fit",
        "--input",
        &est,
        "--poles",
        "4",
        "--origin-pole",
        "prescribed",
        "--f-min",
        "0.25",
        "--f-max",
        "180",
        "--json",
    ]);
    let mut truth = cubic_roots(B[2], B[1], B[0]);
    truth.push((0.0, 0.0));
    let err = worst_error(&truth, &poles_of(&v));
    assert!(err < 0.05, "estimate -> fit pole error {err}");
    // Headerless records are response data unless told otherwise.
    let full = std::fs::read_to_string(&rec).unwrap();
    let body = &full[full.find('\n').unwrap() + 1..];
    let bare = temp_file("bare.csv", body);
    let v = json(&[
        "fit",
        "--input",
        &bare,
        "--input-kind",
        "records",
        "--poles",
        "4",
        "--origin-pole",
        "prescribed",
        "--json",
    ]);
    assert_eq!(v["input"], "records");
    // The same records with their header: the same estimate, so the same fit.
    let headed = json(&[
        "fit",
        "--input",
        &rec,
        "--poles",
        "4",
        "--origin-pole",
        "prescribed",
        "--json",
    ]);
    assert_eq!(v["samples"], headed["samples"]);
    assert!(v["samples"].as_u64().unwrap() > 100);
    let (bare_poles, headed_poles) = (poles_of(&v), poles_of(&headed));
    assert_eq!(worst_error(&headed_poles, &bare_poles), 0.0);
    let err = worst_error(&truth, &bare_poles);
    assert!(err < 0.02, "headerless records: pole error {err}");
    // Without --input-kind the same file is response data (t, input, output read as frequency,
    // re, im): its 240,001 rows are refused as too many frequency samples, by that name.
    let (code, _, err) = stewart(&["fit", "--input", &bare, "--poles", "4", "--json"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("frequency samples = 240001"), "{err}");
    // User weights: a fourth column; zero weight hides corrupted rows.
    let mut weighted = String::from("frequency_hz,re,im,weight\n");
    for (i, line) in table_iii_csv(200, false).lines().skip(1).enumerate() {
        let mut f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let w = if i % 17 == 5 {
            f[1] *= -4.0;
            0.0
        } else {
            1.0 / f[1].hypot(f[2])
        };
        weighted.push_str(&format!("{},{},{},{w}\n", f[0], f[1], f[2]));
    }
    let path = temp_file("weighted.csv", &weighted);
    let v = json(&[
        "fit", "--input", &path, "--poles", "4", "--weight", "user", "--json",
    ]);
    let err = worst_error(&truth, &poles_of(&v));
    assert!(err < 1e-8, "user weights: pole error {err:e}");
    let (code, _, err) = stewart(&[
        "fit",
        "--input",
        &temp_file("t3only.csv", &table_iii_csv(20, false)),
        "--poles",
        "2",
        "--weight",
        "user",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("CSV line 2") && err.contains("4 columns"),
        "{err}"
    );
}

/// `stewart dock --json`: the documented shape, and the ideal docking against the undamped
/// half-sine computed here (duration pi / w, peak v0 sqrt(k m), restitution 1), to 1e-9.
#[test]
fn dock_json_contract_and_the_ideal_half_sine() {
    let (m, k, v0) = (800.0_f64, 2.0e5_f64, 0.08_f64);
    let set = |n: &str, v: f64| format!("{n}={v}");
    let sets = [
        set("vehicle_mass_kg", m),
        set("contact_stiffness_n_per_m", k),
        set("contact_damping_n_s_per_m", 0.0),
        set("closing_velocity_m_s", v0),
    ];
    let mut args = vec!["dock", "--facility", "delay", "--json"];
    for s in &sets {
        args.extend(["--set", s.as_str()]);
    }
    let v = json(&args);
    assert_eq!(v["facility"], "delay");
    for key in ["restitution", "peak_contact_force_n", "contact_duration_s"] {
        assert!(v["ideal"][key].is_number(), "ideal.{key}: {v}");
    }
    for key in [
        "restitution",
        "peak_contact_force_n",
        "contact_duration_s",
        "energy_ratio",
        "first_contact_s",
    ] {
        assert!(v["emulated"][key].is_number(), "emulated.{key}: {v}");
    }
    assert!(v["emulated"]["latched"].is_boolean());
    assert!(v["stability"]["spectral_radius"].is_number());
    assert!(v["stability"]["stable"].is_boolean());
    assert!(v["stability"].get("critical_delay_s").is_some());
    let w = (k / m).sqrt();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let ideal = &v["ideal"];
    assert!(
        rel(
            ideal["contact_duration_s"].as_f64().unwrap(),
            std::f64::consts::PI / w
        ) < 1e-9
    );
    assert!(
        rel(
            ideal["peak_contact_force_n"].as_f64().unwrap(),
            v0 * (k * m).sqrt()
        ) < 1e-9
    );
    assert!(rel(ideal["restitution"].as_f64().unwrap(), 1.0) < 1e-9);
    // The delayed loop adds energy to the undamped contact: restitution above 1.
    assert!(v["emulated"]["restitution"].as_f64().unwrap() > 1.0, "{v}");
    // With c = 0 any delay destabilises the latched contact.
    assert_eq!(v["stability"]["stable"], false);
}

/// `stewart dock --help` lists every docking setting `--set` takes, each with its range and the
/// default the engine uses; the JSON carries the verdict of every configuration; the text map
/// has its legend.
#[test]
fn dock_help_lists_every_setting_and_the_verdicts_name_every_configuration() {
    let (code, out, _) = stewart(&["dock", "--help"]);
    assert_eq!(code, 0);
    let defaults = stewart_model::docking::DockingSettings::default();
    for name in stewart_model::docking::DOCKING_NAMES {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("--help does not list {name}:\n{out}"));
        let default = defaults.get(name).unwrap();
        // An estimate defaults to the setting it estimates.
        let estimate = stewart_model::docking::settings::ESTIMATES
            .iter()
            .find(|(e, _)| *e == name);
        match estimate {
            Some((_, truth)) => {
                assert!(
                    line.contains(&format!("(default: the true {truth})")),
                    "{line}"
                );
            }
            None if name == "virtual_stiffness_n_per_m" => {
                assert!(line.contains("(default: 3 k_hat)"), "{line}");
            }
            None if stewart_model::docking::settings::TUNED.contains(&name) => {
                assert!(line.contains("(default: tuned"), "{line}");
            }
            None if stewart_model::docking::settings::OFF_UNLESS_SET.contains(&name) => {
                assert!(line.contains("(default: none)"), "{line}");
            }
            None => assert!(line.contains(&format!("(default {default})")), "{line}"),
        }
        // A unit in brackets, or the allowed values for the switches, the indices and the seed.
        assert!(
            line.contains('[')
                || line.contains("0 or 1")
                || line.contains("1 or 2")
                || line.contains("1, 2 or 3")
                || line.contains("whole number")
                || name == "servo_damping",
            "{line}"
        );
    }
    let v = json(&[
        "dock",
        "--set",
        "sensor_compensation=0",
        "--set",
        "delay_s=0.00375",
        "--json",
    ]);
    let names: Vec<&str> = v["stability"]["configurations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["configuration"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["free", "contact", "latched"]);
    assert_eq!(v["stability"]["stable"], false);
    assert_eq!(v["emulated"]["grows"], true, "{v}");
    assert!(
        v["stability"]["verdict"]
            .as_str()
            .unwrap()
            .contains("208 Hz sensor mode"),
        "{v}"
    );
    let (code, text, _) = stewart(&[
        "dock",
        "--map",
        "delay_s=0:0.03:3",
        "--map",
        "contact_stiffness_n_per_m=1e4:1e6:2:log",
    ]);
    assert_eq!(code, 0);
    assert!(text.contains("u: the loop is unstable"), "{text}");
}

/// `stewart dock --csv`: the header with units, one row per output step, and the ideal column's
/// peak equal to the ideal run's peak force (to the output step's resolution).
#[test]
fn dock_csv_time_series() {
    let dir = std::env::temp_dir().join(format!("stewart-dock-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dock.csv");
    let p = path.to_str().unwrap();
    let v = json(&[
        "dock",
        "--json",
        "--csv",
        p,
        "--dt-s",
        "0.001",
        "--set",
        "t_end_s=1",
    ]);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,vehicle_position_m,vehicle_velocity_m_s,x1_m,x2_m,x3_m,contact_force_n,sensor_force_n,fa_n,vehicle_force_n,ideal_contact_force_n"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1001);
    assert!((rows[1000][0] - 1.0).abs() < 1e-12);
    let peak = rows.iter().map(|r| r[10]).fold(0.0, f64::max);
    let printed = v["ideal"]["peak_contact_force_n"].as_f64().unwrap();
    assert!(
        peak <= printed * (1.0 + 1e-12) && peak > printed * 0.99,
        "{peak} vs {printed}"
    );
}

/// `stewart dock --map`: rows over y, columns over x, and each cell equal to the single run of
/// its settings; bad maps and settings exit 2 with one line naming the field.
#[test]
fn dock_map_rows_over_y_and_bad_input() {
    let v = json(&[
        "dock",
        "--facility",
        "delay",
        "--map",
        "delay_s=0:0.02:3",
        "--map",
        "vehicle_mass_kg=500:2000:2",
        "--json",
    ]);
    assert_eq!(v["x_name"], "delay_s");
    assert_eq!(v["y_name"], "vehicle_mass_kg");
    assert_eq!(floats(&v["x"]), [0.0, 0.01, 0.02]);
    assert_eq!(floats(&v["y"]), [500.0, 2000.0]);
    let rest = v["restitution"].as_array().unwrap();
    assert_eq!(rest.len(), 2);
    assert_eq!(rest[0].as_array().unwrap().len(), 3);
    let single = json(&[
        "dock",
        "--facility",
        "delay",
        "--set",
        "delay_s=0.01",
        "--set",
        "vehicle_mass_kg=2000",
        "--json",
    ]);
    assert_eq!(rest[1][1], single["emulated"]["restitution"]);
    assert_eq!(v["stable"][1][1], single["stability"]["stable"]);
    let cases: &[(&[&str], &str)] = &[
        (&["dock", "--set", "delay_s=2"], "delay_s = 2"),
        (&["dock", "--set", "contact_mass=4"], "contact_mass"),
        (
            &["dock", "--set", "sensor_compensation=0.5"],
            "sensor_compensation",
        ),
        (&["dock", "--set", "warp=1"], "warp"),
        (&["dock", "--map", "delay_s=0:1:3"], "twice"),
        (
            &["dock", "--map", "delay_s=0:1:3", "--map", "gap_m=0:1:2"],
            "gap_m",
        ),
        (
            &[
                "dock",
                "--map",
                "delay_s=0:0.01:x",
                "--map",
                "vehicle_mass_kg=1:2:2",
            ],
            "N is not a whole number",
        ),
    ];
    for (args, word) in cases {
        let (code, out, err) = stewart(args);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(word), "{args:?}: {err}");
    }
}

/// `stewart calibrate --synthesize` then `--json`: the JSON shape, the true c1 and k4 within
/// three reported standard errors, the written scenario carrying the estimates and their source.
#[test]
fn calibrate_json_contract_recovers_the_synthesized_truth() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("test.csv");
    let data = data.to_str().unwrap();
    let (code, _, err) = stewart(&[
        "calibrate",
        "--synthesize",
        data,
        "--true",
        "c1=2.2e4,k4=6.1e4",
        "--experiment",
        "chirp:1000,1,30,1.6",
        "--outputs",
        "x1,a1",
        "--noise-fraction",
        "0.02",
        "--seed",
        "7",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(data).unwrap();
    assert!(
        text.starts_with("t_s,fa_n,x1_m,a1_m_per_s2\n"),
        "{}",
        &text[..60]
    );
    assert_eq!(text.lines().count(), 2002);
    let scenario_out = dir.join("calibrated.json");
    let v = json(&[
        "calibrate",
        "--input",
        data,
        "--free",
        "c1,k4",
        "--json",
        "--scenario-out",
        scenario_out.to_str().unwrap(),
    ]);
    assert_eq!(v["method"], "least-squares");
    assert_eq!(v["free"], serde_json::json!(["c1", "k4"]));
    assert_eq!(v["converged"], true);
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert_eq!(v["warnings"], serde_json::json!([]));
    for (name, truth) in [("c1", 2.2e4), ("k4", 6.1e4)] {
        let p = &v["parameters"][name];
        let (e, se) = (
            p["estimate"].as_f64().unwrap(),
            p["std_error"].as_f64().unwrap(),
        );
        assert!(
            (e - truth).abs() < 3.0 * se,
            "{name}: {e} +- {se} vs {truth}"
        );
        assert!(se < 0.05 * truth, "{name}: {se}");
    }
    assert_eq!(v["parameters"]["c1"]["initial"], 1e4);
    let corr = &v["correlation"];
    assert_eq!(corr[0][0], 1.0);
    assert_eq!(corr[0][1], corr[1][0].clone());
    // The noise added was 2 % of each channel's spread (its RMS about the mean): the residual RMS
    // of the fit is that level, to 10 % (the spread read here from the noisy CSV itself).
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    for (col, name) in [(2, "x1"), (3, "a1")] {
        #[allow(clippy::cast_precision_loss)]
        let n = rows.len() as f64;
        let mean = rows.iter().map(|r| r[col]).sum::<f64>() / n;
        let spread = (rows.iter().map(|r| (r[col] - mean).powi(2)).sum::<f64>() / n).sqrt();
        let rms = v["rms_residual"][name].as_f64().unwrap();
        assert!(
            (rms / (0.02 * spread) - 1.0).abs() < 0.1,
            "{name}: residual RMS {rms} against 2 % of {spread}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scenario_out).unwrap()).unwrap();
    assert_eq!(s["parameters"]["c1"], v["parameters"]["c1"]["estimate"]);
    let source = s["sources"]["c1"].as_str().unwrap();
    assert!(
        source.starts_with("calibrated from test.csv (least squares"),
        "{source}"
    );
    // The scenario is read back by the other commands.
    let (code, _, err) = stewart(&["modal", "--scenario", scenario_out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

/// The quick methods through the CLI: a free decay and a frequency response, c1 within 3 % of a
/// lightly damped truth; and the text report names the method.
#[test]
fn calibrate_quick_methods() {
    let dir = std::env::temp_dir().join(format!("stewart-cli-quick-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let decay = dir.join("decay.csv");
    let frf = dir.join("frf.csv");
    let (d, f) = (decay.to_str().unwrap(), frf.to_str().unwrap());
    assert_eq!(
        stewart(&[
            "calibrate",
            "--synthesize",
            d,
            "--true",
            "c1=5000",
            "--outputs",
            "x1",
            "--noise-fraction",
            "0.001",
            "--t-end-s",
            "3"
        ])
        .0,
        0
    );
    assert_eq!(
        stewart(&[
            "calibrate",
            "--synthesize",
            f,
            "--true",
            "c1=5000",
            "--frf",
            "2:8:300",
            "--noise-fraction",
            "0"
        ])
        .0,
        0
    );
    for (file, method) in [(d, "log-decrement"), (f, "half-power"), (f, "circle")] {
        let v = json(&["calibrate", "--input", file, "--method", method, "--json"]);
        assert_eq!(v["method"], method);
        let c1 = v["parameters"]["c1"]["estimate"].as_f64().unwrap();
        assert!((c1 / 5000.0 - 1.0).abs() < 0.03, "{method}: {c1}");
        assert!(v["damping"]["damping_ratio"].as_f64().unwrap() > 0.0);
    }
    let (code, out, _) = stewart(&["calibrate", "--input", f, "--free", "c1"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("quick half-power") && out.contains("quick circle"),
        "{out}"
    );
}

/// Bad input: exit 2 and one line naming the problem.
#[test]
fn calibrate_refuses_bad_input_with_one_line() {
    let write = temp_file;
    let good = write(
        "good.csv",
        &(0..20)
            .map(|k| format!("{},0,{}\n", f64::from(k) * 1e-3, f64::from(k) * 1e-6))
            .fold("t,Fa,x1\n".to_owned(), |a, b| a + &b),
    );
    let uneven = write(
        "uneven.csv",
        "t,Fa,x1\n0,0,0\n0.001,0,0\n0.003,0,0\n0.004,0,0\n",
    );
    let nan = write("nan.csv", "t,Fa,x1\n0,0,0\n0.001,0,NaN\n");
    let out_file = temp_file("x.csv", "");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["calibrate", "--input", &uneven], "line 4"),
        (vec!["calibrate", "--input", &nan], "line 3"),
        (
            vec!["calibrate", "--input", &good, "--free", "c9"],
            "unknown parameter",
        ),
        (
            vec!["calibrate", "--input", &good, "--method", "guess"],
            "unknown method",
        ),
        (
            vec!["calibrate", "--input", &good, "--noise", "x2=1e-6"],
            "no channel x2",
        ),
        (
            vec!["calibrate", "--input", &good, "--noise", "x1=-1"],
            "noise x1",
        ),
        (
            vec!["calibrate", "--input", &good, "--method", "half-power"],
            "frequency response",
        ),
        (
            vec!["calibrate", "--input", &good, "--starts", "0"],
            "starts",
        ),
        (
            vec![
                "calibrate",
                "--input",
                &good,
                "--free",
                "k4",
                "--set",
                "k4=0",
            ],
            "above 0",
        ),
        (
            vec!["calibrate", "--input", "/nonexistent.csv"],
            "cannot read",
        ),
        (
            vec!["calibrate", "--synthesize", &out_file, "--outputs", "x7"],
            "unknown output",
        ),
        (
            vec![
                "calibrate",
                "--synthesize",
                &out_file,
                "--experiment",
                "impulse:5",
            ],
            "impulse",
        ),
    ];
    for (args, needle) in cases {
        let (code, out, err) = stewart(&args);
        assert_eq!(code, 2, "{args:?}: {out} {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `--compensation NAME` runs the compensated facility and reports the compensator, its
/// estimates and the uncompensated run beside it, which is the same command's run without it;
/// an unknown name is refused with the names allowed, and `--set k_hat=...` sets the estimate.
#[test]
fn dock_compensation_reports_the_run_without_it_beside() {
    let base = [
        "dock",
        "--facility",
        "delay",
        "--set",
        "delay_s=0.012",
        "--json",
    ];
    let plain = json(&base);
    assert!(plain.get("compensation").is_none(), "{plain}");
    let mut args = base.to_vec();
    args.extend(["--compensation", "prediction", "--set", "k_hat=1.2e5"]);
    let v = json(&args);
    let c = &v["compensation"];
    assert_eq!(c["compensator"], "prediction");
    assert_eq!(c["k_hat_n_per_m"], 1.2e5);
    assert_eq!(c["delay_hat_s"], 0.012);
    assert_eq!(
        c["uncompensated"]["restitution"],
        plain["emulated"]["restitution"]
    );
    assert_ne!(
        v["emulated"]["restitution"],
        plain["emulated"]["restitution"]
    );
    // The prediction's loop is analysed while its delay estimate is the truth, not once set.
    assert_eq!(c["loop_analysed"], true);
    let mut apart = args.clone();
    apart.extend(["--set", "delay_hat=0.01"]);
    assert_eq!(json(&apart)["compensation"]["loop_analysed"], false);
    let (code, _, err) = stewart(&["dock", "--compensation", "smith"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("compensator") && err.contains("virtual_damping, prediction"),
        "{err}"
    );
    let (code, _, err) = stewart(&["dock", "--set", "k_hat=-3"]);
    assert_ne!(code, 0);
    assert!(err.contains("k_hat_n_per_m"), "{err}");
}

/// The honest loop from the command line: the virtual compliance reports its spring and the
/// series stiffness (3 k_hat and k k_v / (k + k_v), computed here), the delay estimate's truth
/// is the whole loop delay, a filter at or above Nyquist and a fractional seed are refused by
/// name, and a map over an estimate's error writes its axis by that name.
#[test]
fn dock_takes_the_honest_loop_and_maps_over_an_estimate_error() {
    let v = json(&[
        "dock",
        "--compensation",
        "virtual_compliance",
        "--set",
        "command_delay_s=0.002",
        "--set",
        "sensor_filter_hz=40",
        "--json",
    ]);
    let c = &v["compensation"];
    let (k, kv) = (1e5, 3e5);
    assert_eq!(c["virtual_stiffness_n_per_m"], kv);
    let series = c["series_stiffness_n_per_m"].as_f64().unwrap();
    assert!((series - k * kv / (k + kv)).abs() < 1e-6, "{series}");
    assert!((c["delay_hat_s"].as_f64().unwrap() - 0.007).abs() < 1e-15);
    for (set, name) in [
        ("sensor_filter_hz=500", "sensor_filter_hz"),
        ("noise_seed=1.5", "noise_seed"),
        ("sensor_filter_order=3", "sensor_filter_order"),
        ("actuator_force_limit_n=-1", "actuator_force_limit_n"),
        ("command_delay_s=nan", "command_delay_s"),
    ] {
        let (code, _, err) = stewart(&["dock", "--set", set]);
        assert_ne!(code, 0, "{set}");
        assert!(err.contains(name), "{set}: {err}");
    }
    let map = json(&[
        "dock",
        "--compensation",
        "virtual_damping",
        "--map",
        "k_hat_error=-0.2:0.2:3",
        "--map",
        "delay_s=0.002:0.006:2",
        "--set",
        "t_end_s=0.6",
        "--json",
    ]);
    assert_eq!(map["x_name"], "k_hat_error");
    assert_eq!(map["x"].as_array().unwrap().len(), 3);
    assert_eq!(map["compensator"], "virtual_damping");
}

/// `stewart dock --vary ... --json`: the issue's JSON shape; the same seed gives the same JSON;
/// the worst case, loaded back as one run with its `--set`, gives its value (1e-12); a
/// `stewart calibrate --json` report's parameters are drawn around its estimates; bad input is
/// refused by name; no progress line on a stderr that is not a terminal.
#[test]
fn dock_dispersion_json_contract() {
    let args = [
        "dock",
        "--facility",
        "ideal",
        "--vary",
        "closing_velocity_m_s=uniform:0.05:0.1",
        "--vary",
        "contact_damping_n_s_per_m=truncnormal:2000:300:1500:2500",
        "--samples",
        "64",
        "--sobol",
        "--seed",
        "2",
        "--json",
    ];
    let (code, out, err) = stewart(&args);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("dispersion:"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["samples"], 64);
    assert_eq!(v["sampling"], "sobol");
    assert_eq!(v["seed"], 2);
    assert_eq!(
        v["inputs"]["closing_velocity_m_s"]["distribution"],
        "uniform:0.05:0.1"
    );
    for metric in [
        "restitution",
        "restitution_error",
        "peak_contact_force_n",
        "peak_force_ratio",
        "contact_duration_s",
        "energy_ratio",
    ] {
        let m = &v["metrics"][metric];
        for key in ["mean", "sd", "p5", "p50", "p95"] {
            assert!(m[key].is_number(), "{metric}.{key}: {m}");
        }
        assert_eq!(m["p5_ci"].as_array().unwrap().len(), 2);
        assert_eq!(m["p95_ci"].as_array().unwrap().len(), 2);
        let h = &m["histogram"];
        assert_eq!(
            h["edges"].as_array().unwrap().len(),
            h["counts"].as_array().unwrap().len() + 1
        );
        assert!(v["sensitivity"][metric].is_object(), "{metric}");
    }
    for key in ["estimate", "lo", "hi"] {
        assert!(v["capture_probability"][key].is_number());
    }
    assert!(
        v["sensitivity_method"]
            .as_str()
            .unwrap()
            .contains("spearman")
    );
    assert_eq!(v["worst"]["metric"], "peak_contact_force_n");
    // Repeatable, and the worst case loads as one run.
    let (_, again, _) = stewart(&args);
    assert_eq!(out, again);
    let mut one = vec!["dock", "--facility", "ideal", "--json"];
    let sets: Vec<String> = v["worst"]["set"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect();
    for s in &sets {
        one.push("--set");
        one.push(s);
    }
    let run = json(&one);
    let peak = run["emulated"]["peak_contact_force_n"].as_f64().unwrap();
    let worst = v["worst"]["value"].as_f64().unwrap();
    assert!((peak / worst - 1.0).abs() < 1e-12, "{peak} against {worst}");

    // A calibration report's set.
    let dir = std::env::temp_dir().join(format!("stewart-cli-disp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("test.csv");
    let data = data.to_str().unwrap();
    let (code, _, err) = stewart(&["calibrate", "--synthesize", data, "--seed", "4"]);
    assert_eq!(code, 0, "{err}");
    let (code, report, err) = stewart(&["calibrate", "--input", data, "--free", "c1,k4", "--json"]);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    let path = temp_file("report.json", &report);
    let d = json(&[
        "dock",
        "--facility",
        "ideal",
        "--calibration",
        &path,
        "--samples",
        "400",
        "--json",
    ]);
    for name in ["c1", "k4"] {
        let est = r["parameters"][name]["estimate"].as_f64().unwrap();
        let se = r["parameters"][name]["std_error"].as_f64().unwrap();
        let got = &d["inputs"][name];
        assert_eq!(got["distribution"], "calibrated");
        // 400 draws: the mean within 4 standard errors of the mean, the sd within 4 of its own
        // standard errors (a sample sd's relative one is 1 / sqrt(2 (n - 1)) = 3.5 %: 14 %).
        let mean = got["sample_mean"].as_f64().unwrap();
        assert!(
            (mean - est).abs() < 4.0 * se / 20.0,
            "{name}: {mean} against {est}"
        );
        let sd = got["sample_sd"].as_f64().unwrap();
        let rel_se = 1.0 / (2.0 * 399.0_f64).sqrt();
        assert!(
            (sd / se - 1.0).abs() < 4.0 * rel_se,
            "{name}: {sd} against {se}"
        );
    }

    // Bad input, by name.
    let garbage = temp_file("garbage.json", "{\"free\": 3}");
    for (bad, name) in [
        (
            vec!["--vary", "closing_velocity_m_s=gamma:1:2"],
            "closing_velocity_m_s",
        ),
        (
            vec!["--vary", "closing_velocity_m_s=normal:0.07:-1"],
            "closing_velocity_m_s",
        ),
        (
            vec!["--vary", "closing_velocity_m_s=uniform:0.1:0.05"],
            "closing_velocity_m_s",
        ),
        (vec!["--vary", "warp=uniform:1:2"], "warp"),
        (vec!["--calibration", garbage.as_str()], "--calibration"),
        (
            vec![
                "--vary",
                "closing_velocity_m_s=uniform:0.05:0.1",
                "--sensitivity",
                "magic",
            ],
            "--sensitivity",
        ),
        (
            vec![
                "--vary",
                "closing_velocity_m_s=uniform:0.05:0.1",
                "--envelope",
                "closing_velocity_m_s,gap_m",
            ],
            "gap_m",
        ),
    ] {
        let mut a = vec!["dock"];
        a.extend(bad.iter().copied());
        let (code, _, err) = stewart(&a);
        assert_ne!(code, 0, "{a:?}");
        assert!(err.contains(name), "{a:?}: {err}");
    }
}

/// `stewart calibrate` against scipy, in every run without Python: the estimates scipy's
/// least_squares around lsim found on the same synthesized data sets (written by
/// `scripts/calibrate_compare.py --write-reference`, scipy and numpy versions in the file), to
/// 1e-6 relative, the limit that script holds. The noise levels the fit weighs by must be the
/// ones scipy was given, else the two minimised different functions.
#[test]
fn calibrate_agrees_with_scipys_least_squares_on_the_committed_reference() {
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("reference/scipy_calibration.json")).unwrap();
    let sets = reference["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 3);
    for (n, set) in sets.iter().enumerate() {
        let path = temp_file(&format!("scipy-set{n}.csv"), "");
        let mut synth = vec!["calibrate", "--synthesize", path.as_str()];
        let args: Vec<&str> = set["synthesize"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        synth.extend(&args);
        let (code, _, err) = stewart(&synth);
        assert_eq!(code, 0, "{err}");
        let free: Vec<&str> = set["free"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap())
            .collect();
        let free = free.join(",");
        let ours = json(&["calibrate", "--input", &path, "--free", &free, "--json"]);
        for (channel, sigma) in set["noise"].as_object().unwrap() {
            let mine = ours["noise"][channel].as_f64().unwrap();
            let theirs = sigma.as_f64().unwrap();
            assert!(
                (mine / theirs - 1.0).abs() < 1e-12,
                "{}: noise {channel} {mine} vs {theirs}",
                set["name"]
            );
        }
        for (name, theirs) in set["estimates"].as_object().unwrap() {
            let mine = ours["parameters"][name]["best_fit"].as_f64().unwrap();
            let theirs = theirs.as_f64().unwrap();
            assert!(
                (mine / theirs - 1.0).abs() < 1e-6,
                "{}: {name} stewart {mine} vs scipy {theirs}",
                set["name"]
            );
        }
    }
}

/// `stewart fit` against scikit-rf, in every run without Python: scikit-rf's `VectorFitting`
/// (uniform weighting, its only one) on the four data sets `scripts/vf_compare.py
/// --write-reference` generated in numpy and committed with its fits (the paper's motor, a lightly
/// damped system, each also with 1 % relative noise; versions in the file). Ours is run with the
/// same weighting and order. Each pole must match one of theirs, one to one, within 1e-6 of its
/// size (a pole nearer the origin than the lowest measured angular frequency is held to 1e-6 of
/// that frequency: the data cannot place it closer), and the two models' responses at every data
/// frequency within 1e-6 of theirs. The worst seen were 4.5e-8 (poles) and 4.4e-7 (response), on
/// the noisy motor data, whose low-frequency fit is poor in both tools alike.
#[test]
fn fit_agrees_with_scikit_rf_vector_fitting_on_the_committed_reference() {
    use num_complex::Complex64;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/vf");
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("reference/vf/skrf_vector_fit.json")).unwrap();
    let complex_list = |v: &serde_json::Value| -> Vec<Complex64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|z| Complex64::new(z["re"].as_f64().unwrap(), z["im"].as_f64().unwrap()))
            .collect()
    };
    let sets = reference["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 4);
    for set in sets {
        let name = set["name"].as_str().unwrap();
        let path = format!("{dir}/{}", set["csv"].as_str().unwrap());
        let text = std::fs::read_to_string(&path).unwrap();
        let freq_hz: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(freq_hz.len() >= 400, "{name}: {} rows", freq_hz.len());
        let their_poles = complex_list(&set["poles"]);
        let their_residues = complex_list(&set["residues"]);
        let their_d = set["d"].as_f64().unwrap();
        let origin = if set["has_origin"].as_bool().unwrap() {
            "fitted"
        } else {
            "none"
        };
        let order = their_poles.len().to_string();
        let ours = json(&[
            "fit",
            "--input",
            &path,
            "--poles",
            &order,
            "--weight",
            "uniform",
            "--origin-pole",
            origin,
            "--json",
        ]);
        let our_poles = complex_list(&ours["poles"]);
        let our_residues = complex_list(&ours["residues"]);
        let our_d = ours["d"].as_f64().unwrap();
        assert_eq!(our_poles.len(), their_poles.len(), "{name}: model order");
        // One to one: each of their poles takes the nearest of ours not yet taken.
        let w_min = 2.0 * std::f64::consts::PI * freq_hz[0];
        let mut taken = vec![false; our_poles.len()];
        for p in &their_poles {
            let (k, dist) = our_poles
                .iter()
                .enumerate()
                .filter(|(k, _)| !taken[*k])
                .map(|(k, q)| (k, (q - p).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            taken[k] = true;
            let scale = p.norm().max(w_min);
            assert!(
                dist <= 1e-6 * scale,
                "{name}: pole {p} is {dist:e} from ours (scale {scale})"
            );
        }
        let model = |poles: &[Complex64], residues: &[Complex64], d: f64, f: f64| {
            let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
            poles
                .iter()
                .zip(residues)
                .map(|(p, r)| r / (s - p))
                .sum::<Complex64>()
                + d
        };
        for &f in &freq_hz {
            let theirs = model(&their_poles, &their_residues, their_d, f);
            let mine = model(&our_poles, &our_residues, our_d, f);
            assert!(
                (mine - theirs).norm() <= 1e-6 * theirs.norm(),
                "{name}: at {f} Hz ours {mine} vs scikit-rf {theirs}"
            );
        }
    }
}

/// Issue 38, item 5: output into a closed pipe ends quietly (no panic, no "error:" line), as
/// Unix tools do: `stewart dock --help | head -c 10`, `stewart simulate | head`.
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::Read as _;
    for args in [
        vec!["dock", "--help"],
        vec!["simulate"],
        vec!["dock", "--json"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_stewart"))
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = [0u8; 10];
        let mut stdout = child.stdout.take().unwrap();
        stdout.read_exact(&mut first).unwrap();
        // The reader goes away, as head does after its bytes.
        drop(stdout);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.trim().is_empty(), "{args:?}: {err}");
        let code = out.status.code();
        assert!(matches!(code, Some(0 | 141)), "{args:?}: status {code:?}");
    }
}

/// Issue 38, item 5: a sample drawn outside a setting's range names the input, the value drawn
/// and the range, not a "numerical failure".
#[test]
fn a_drawn_sample_out_of_range_names_the_input_and_its_range() {
    let (code, _, err) = stewart(&[
        "dock",
        "--facility",
        "ideal",
        "--vary",
        "contact_damping_n_s_per_m=normal:100:1000",
        "--samples",
        "50",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("numerical failure"), "{err}");
    assert!(
        err.contains("contact_damping_n_s_per_m = -")
            && err.contains("from 0 to")
            && err.contains("truncnormal"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// Issue 38, item 5: `--compensation`'s help names every compensator of the engine's list; a
/// repeated `--vary NAME=...` is refused by name; the dispersion's progress is not written to
/// a stderr that is not a terminal.
#[test]
fn dock_help_lists_and_vary_and_progress() {
    let (code, out, _) = stewart(&["dock", "--help"]);
    assert_eq!(code, 0);
    for name in [
        "none",
        "virtual_damping",
        "prediction",
        "phase_lead",
        "passivity",
        "virtual_compliance",
    ] {
        assert!(out.contains(name), "--help lacks {name}");
    }
    let (code, _, err) = stewart(&[
        "dock",
        "--vary",
        "closing_velocity_m_s=uniform:0.05:0.1",
        "--vary",
        "closing_velocity_m_s=uniform:0.06:0.07",
        "--samples",
        "8",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("closing_velocity_m_s") && err.contains("more than once"),
        "{err}"
    );
    let (code, _, err) = stewart(&[
        "dock",
        "--vary",
        "closing_velocity_m_s=uniform:0.05:0.1",
        "--samples",
        "8",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("dispersion:"), "progress on a pipe: {err}");
}

/// Issue 38, item 4: the Sobol indices' JSON shape, `sensitivity.METRIC.INPUT` as `{"first":
/// {"estimate", "interval"}, "total": {...}}`, null with a reason where an index does not
/// exist (a lossless contact's restitution does not vary); the mean, sd and median carry
/// intervals that hold their estimates.
#[test]
fn dock_sobol_json_has_indices_with_intervals() {
    let v = json(&[
        "dock",
        "--facility",
        "ideal",
        "--set",
        "contact_damping_n_s_per_m=0",
        "--vary",
        "closing_velocity_m_s=uniform:0.05:0.1",
        "--vary",
        "contact_stiffness_n_per_m=uniform:5e4:2e5",
        "--sensitivity",
        "sobol",
        "--samples",
        "64",
        "--json",
    ]);
    for input in ["closing_velocity_m_s", "contact_stiffness_n_per_m"] {
        let s = &v["sensitivity"]["peak_contact_force_n"][input];
        for kind in ["first", "total"] {
            let e = s[kind]["estimate"].as_f64().unwrap();
            let i = floats(&s[kind]["interval"]);
            assert!(i.len() == 2 && i[0] <= i[1], "{input} {kind}: {s}");
            assert!(e.is_finite(), "{input} {kind}: {s}");
        }
        let r = &v["sensitivity"]["restitution"][input];
        assert!(r["first"].is_null() && r["total"].is_null(), "{r}");
        assert!(
            r["reason"].as_str().unwrap().contains("does not vary"),
            "{r}"
        );
    }
    let m = &v["metrics"]["peak_contact_force_n"];
    for (key, at) in [("mean_ci", "mean"), ("sd_ci", "sd"), ("p50_ci", "p50")] {
        let i = floats(&m[key]);
        let x = m[at].as_f64().unwrap();
        assert!(i[0] <= x && x <= i[1], "{key}: {i:?} around {x}");
    }
}
