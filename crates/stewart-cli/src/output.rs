//! Everything the commands print: JSON, CSV and the plain-text tables, in one place.

use std::io::{BufWriter, Write};
use std::path::Path;

use serde::Serialize;
use serde_json::json;
use stewart_model::ParamName;
use stewart_model::calibrate::CalibrationReport;
use stewart_model::derivation::{Agreement, Derivation};
use stewart_model::docking::{CompensationReport, DockingMap, DockingReport, EmulatedSummary};
use stewart_model::frf::{Bode, FrequencyResponse};
use stewart_model::modal::{ComplexValue, ModalAnalysis};
use stewart_model::motor::MotorReport;
use stewart_model::sweep::Sweep;
use stewart_model::sysid::FitReport;
use stewart_model::sysid::welch::FrfEstimate;

use crate::error::CliError;

/// A writer error as the CLI's error.
pub fn io(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        return CliError::BrokenPipe;
    }
    CliError::Io(e.to_string())
}

/// A JSON writer's error as the CLI's error (a closed pipe ends quietly).
pub fn json_io(e: &serde_json::Error) -> CliError {
    if e.io_error_kind() == Some(std::io::ErrorKind::BrokenPipe) {
        return CliError::BrokenPipe;
    }
    CliError::Io(e.to_string())
}

/// Pretty JSON of a serialisable value on standard output (keys in alphabetical order).
pub fn print_json(value: &impl Serialize) -> Result<(), CliError> {
    let value = serde_json::to_value(value).map_err(|e| CliError::Io(e.to_string()))?;
    let text = serde_json::to_string_pretty(&value).map_err(|e| CliError::Io(e.to_string()))?;
    println!("{text}");
    Ok(())
}

/// A buffered writer to the file, or to standard output.
pub fn writer(output: Option<&Path>) -> Result<BufWriter<Box<dyn Write>>, CliError> {
    let sink: Box<dyn Write> = match output {
        Some(path) => Box::new(
            std::fs::File::create(path)
                .map_err(|e| CliError::Io(format!("cannot write {}: {e}", path.display())))?,
        ),
        None => Box::new(std::io::stdout().lock()),
    };
    Ok(BufWriter::new(sink))
}

/// Writes a whole text to the file, or to standard output.
pub fn write_text(text: &str, output: Option<&Path>) -> Result<(), CliError> {
    match output {
        Some(path) => std::fs::write(path, text)
            .map_err(|e| CliError::Io(format!("cannot write {}: {e}", path.display()))),
        None => std::io::stdout()
            .lock()
            .write_all(text.as_bytes())
            .map_err(io),
    }
}

/// `stewart derive`: one line per step, then the discrepancies.
pub fn derivation_table(d: &Derivation) {
    for s in &d.steps {
        let printed = s.printed.clone().unwrap_or_else(|| "-".to_owned());
        let verdict = match s.agreement {
            Agreement::Agrees => "agrees",
            Agreement::Disagrees => "DISAGREES",
            Agreement::LastDigit => "last digit off",
            Agreement::Input => "input",
            Agreement::NotPrinted => "",
        };
        println!(
            "{:<28} {:>14.6e} {:<6} printed {:<12} {verdict}",
            s.symbol, s.value, s.unit, printed
        );
    }
    println!();
    for line in &d.discrepancies {
        println!("! {line}");
    }
}

/// `stewart modal --json`: the analysis with the sensitivity order and the descriptions.
pub fn modal_json(m: &ModalAnalysis) -> Result<serde_json::Value, CliError> {
    let mut v = serde_json::to_value(m).map_err(|e| CliError::Io(e.to_string()))?;
    v["parameters_sensitivity_order"] = json!(ParamName::ALL.map(ParamName::as_str));
    v["descriptions"] = json!((0..3).map(|i| m.describe(i)).collect::<Vec<_>>());
    v["c1_is_assumed"] = json!(true);
    Ok(v)
}

/// `stewart modal`: one line per mode and the static deflection.
pub fn modal_table(m: &ModalAnalysis) {
    println!("mode  f_n [Hz]      f_d [Hz]      zeta          shape (x1, x2, x3)");
    for i in 0..3 {
        let s = m.mode_shapes[i];
        println!(
            "{}     {:<13.6} {:<13.6} {:<13.6e} ({:+.4}, {:+.4}, {:+.4})  {}",
            i + 1,
            m.natural_frequencies_hz[i],
            m.damped_frequencies_hz[i],
            m.damping_ratios[i],
            s[0],
            s[1],
            s[2],
            m.describe(i)
        );
    }
    let x = m.static_deflection_m_per_n;
    println!(
        "static deflection per N at m1: x1 {:.6e}, x2 {:.6e}, x3 {:.6e} m/N",
        x[0], x[1], x[2]
    );
}

/// `stewart frf --json`.
pub fn frf_json(r: &FrequencyResponse) -> serde_json::Value {
    let part = |b: Bode, unit_key: &str| {
        let mut o = serde_json::Map::new();
        o.insert(unit_key.to_owned(), json!(b.magnitude));
        o.insert("magnitude_db".to_owned(), json!(b.magnitude_db));
        o.insert("phase_deg".to_owned(), json!(b.phase_deg));
        serde_json::Value::Object(o)
    };
    json!({
        "frequency_hz": r.frequency_hz,
        "x1": part(r.bode(0), "magnitude_m_per_n"),
        "x2": part(r.bode(1), "magnitude_m_per_n"),
        "x3": part(r.bode(2), "magnitude_m_per_n"),
        "transmissibility": part(r.bode_transmissibility(), "magnitude"),
    })
}

/// `stewart frf`: CSV of magnitude and phase of X1..X3 per Fa and of the transmissibility.
pub fn frf_csv(r: &FrequencyResponse) -> Result<(), CliError> {
    let b = [r.bode(0), r.bode(1), r.bode(2), r.bode_transmissibility()];
    let mut out = BufWriter::new(std::io::stdout().lock());
    writeln!(out, "frequency_hz,x1_m_per_n,x1_phase_deg,x2_m_per_n,x2_phase_deg,x3_m_per_n,x3_phase_deg,transmissibility,transmissibility_phase_deg").map_err(io)?;
    for k in 0..r.frequency_hz.len() {
        write!(out, "{}", r.frequency_hz[k]).map_err(io)?;
        for bi in &b {
            write!(out, ",{},{}", bi.magnitude[k], bi.phase_deg[k]).map_err(io)?;
        }
        writeln!(out).map_err(io)?;
    }
    out.flush().map_err(io)
}

/// `stewart sweep`: CSV of the frequencies, damping ratios, static and peak receptance.
pub fn sweep_csv(name: ParamName, s: &Sweep) {
    println!(
        "{},f1_hz,f2_hz,f3_hz,zeta1,zeta2,zeta3,x1_static_m_per_n,x3_peak_m_per_n",
        name.as_str()
    );
    for k in 0..s.values.len() {
        let f = s.natural_frequencies_hz[k];
        let z = s.damping_ratios[k];
        println!(
            "{},{},{},{},{},{},{},{},{}",
            s.values[k],
            f[0],
            f[1],
            f[2],
            z[0],
            z[1],
            z[2],
            s.static_deflection_m_per_n[k][0],
            s.peak_receptance_m_per_n[k][2]
        );
    }
}

/// `stewart motor`: poles, zeros, right-half-plane zeros and the note on the typo.
pub fn motor_text(report: &MotorReport) {
    let show = |v: &[ComplexValue]| {
        v.iter()
            .map(|c| format!("{:.6} {:+.6}j", c.re, c.im))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("poles [rad/s]: {}", show(&report.poles));
    println!("zeros [rad/s]: {}", show(&report.zeros));
    println!(
        "right-half-plane zeros: {}",
        show(&report.right_half_plane_zeros)
    );
    println!("{}", report.note);
}

/// `stewart estimate`: `frequency_hz,re,im,coherence`, leaving out bins without input power.
pub fn estimate_csv(est: &FrfEstimate) -> String {
    let mut text = String::from("frequency_hz,re,im,coherence\n");
    for k in 0..est.frequency_hz.len() {
        let h = est.h1[k];
        // Bins without input power have no estimate: left out, so `fit` can read the file.
        if !(h.re.is_finite() && h.im.is_finite() && est.coherence[k].is_finite()) {
            continue;
        }
        text.push_str(&format!(
            "{},{},{},{}\n",
            est.frequency_hz[k], h.re, h.im, est.coherence[k]
        ));
    }
    text
}

/// `stewart fit`: the poles, residues, error, Table III layout and the order scan, as text.
pub fn fit_text(r: &FitReport) {
    println!(
        "{} poles fitted to {} samples ({}, {} weighting) in {} iterations{}",
        r.poles.len(),
        r.samples,
        r.input,
        r.weight,
        r.iterations,
        if r.converged { "" } else { " (not converged)" }
    );
    println!("relative RMS error: {:.3e}", r.rms_error);
    println!("pole [rad/s]                          residue");
    for (p, res) in r.poles.iter().zip(&r.residues) {
        println!(
            "{:>16.9e} {:+.9e}j   {:>16.9e} {:+.9e}j",
            p.re, p.im, res.re, res.im
        );
    }
    println!("d = {:.9e}, e = {:.9e}", r.d, r.e);
    let layout = &r.table_iii_layout;
    let den = if layout.origin_factor { ") s" } else { ")" };
    println!(
        "Table III layout: num a0.. = {:?}; den (b0.. = {:?}{den}",
        layout.a, layout.b
    );
    if let Some(scan) = &r.order_scan {
        println!("poles  relative RMS error");
        for p in scan {
            println!("{:>5}  {:.3e}", p.poles, p.rms_error);
        }
    }
}

/// The impulse the vehicle simulation applied after the contact's last sample reached it.
fn or_sci(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.3e}"))
}

fn or_dash(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

/// `stewart dock`: ideal against emulated, then the latched loop.
pub fn docking_text(r: &DockingReport) {
    let (i, e, s) = (&r.ideal, &r.emulated, &r.stability);
    println!("facility: {}", r.facility);
    println!("{:<24} {:>14} {:>14}", "", "ideal", "emulated");
    println!(
        "{:<24} {:>14} {:>14}",
        "restitution",
        or_dash(i.restitution, 6),
        or_dash(e.restitution, 6)
    );
    println!(
        "{:<24} {:>14.3} {:>14.3}",
        "peak contact force [N]", i.peak_contact_force_n, e.peak_contact_force_n
    );
    println!(
        "{:<24} {:>14.6} {:>14.6}",
        "contact duration [s]", i.contact_duration_s, e.contact_duration_s
    );
    println!(
        "{:<24} {:>14} {:>14.6}",
        "energy after/before", "", e.energy_ratio
    );
    println!(
        "{:<24} {:>14} {:>14}",
        "impulse after [N s]",
        "",
        or_sci(e.impulse_after_release_n_s)
    );
    if e.acted_on_at_end {
        println!(
            "a force still acts on the vehicle at the end of the run: the restitution is its velocity then, not a settled departure"
        );
    }
    println!(
        "{:<24} {:>14} {:>14}",
        "first contact [s]",
        "",
        or_dash(e.first_contact_s, 6)
    );
    println!("{:<24} {:>14} {:>14}", "latched", "", e.latched);
    println!("{:<24} {:>14} {:>14}", "touches", "", e.touches);
    if let Some(c) = &r.compensation {
        compensation_text(c, e);
    }
    if e.diverged {
        println!("the emulation diverged (an unstable loop): figures up to that moment");
    } else if let Some(g) = e.growth_rate_per_s {
        println!(
            "the emulation grows without bound ({g:.4e} /s, doubling every {:.4} s): its figures are \
             not a docking result once the growth shows",
            std::f64::consts::LN_2 / g
        );
    }
    println!("{}", s.verdict);
    println!(
        "{:<10} {:>8} {:>16} {:>12} {:>14} {:>14}  limiting mode",
        "loop", "allowed", "spectral radius", "verdict", "growth [1/s]", "critical [s]"
    );
    for c in &s.configurations {
        let none = if c.has_feedback {
            "-"
        } else {
            "none: no feedback (the force sample does not depend on the loop's state)"
        };
        let (growth, mode) = c.limiting.as_ref().map_or_else(
            || ("-".to_owned(), none.to_owned()),
            |m| {
                (
                    format!("{:+.4e}", m.growth_rate_per_s),
                    m.description.clone(),
                )
            },
        );
        println!(
            "{:<10} {:>8} {:>16.12} {:>12} {:>14} {:>14}  {mode}",
            c.configuration.as_str(),
            if c.allowed { "yes" } else { "no" },
            c.spectral_radius,
            if c.stable { "stable" } else { "unstable" },
            growth,
            c.critical_delay_s
                .map_or_else(|| "-".to_owned(), |d| format!("{d:.6e}"))
        );
    }
    let intervals: Vec<String> = s
        .stable_delay_intervals_s
        .iter()
        .map(|i| format!("[{:.6e}, {:.6e})", i[0], i[1]))
        .collect();
    println!(
        "stable delays [s] (every allowed loop, searched up to {} s): {}; critical delay {}",
        s.searched_up_to_s,
        if intervals.is_empty() {
            "none".to_owned()
        } else {
            intervals.join(" ")
        },
        s.critical_delay_s
            .map_or_else(|| "-".to_owned(), |d| format!("{d:.6e} s"))
    );
}

/// A compensated run: the compensator, its estimates, and the facility without it beside.
fn compensation_text(c: &CompensationReport, e: &EmulatedSummary) {
    let vd = c
        .virtual_damping_n_s_per_m
        .map_or_else(String::new, |d| format!(", virtual damping {d:.6e} N s/m"));
    let lead = match (c.lead_ratio, c.lead_time_constant_s) {
        (Some(a), Some(tau)) => format!(", lead ratio {a:.6}, time constant {tau:.6e} s"),
        _ => String::new(),
    };
    let kv = match (c.virtual_stiffness_n_per_m, c.series_stiffness_n_per_m) {
        (Some(kv), Some(series)) => format!(
            ", virtual spring {kv:.6e} N/m: the docking emulated is the contact in series with it, {series:.6e} N/m"
        ),
        _ => String::new(),
    };
    println!(
        "compensator: {} (k_hat {:.6e} N/m, c_hat {:.6e} N s/m, delay_hat {:.6e} s{vd}{lead}{kv})",
        c.compensator, c.k_hat_n_per_m, c.c_hat_n_s_per_m, c.delay_hat_s
    );
    let u = &c.uncompensated;
    println!("{:<24} {:>14} {:>14}", "", "compensated", "without");
    println!(
        "{:<24} {:>14} {:>14}",
        "restitution",
        or_dash(e.restitution, 6),
        or_dash(u.restitution, 6)
    );
    println!(
        "{:<24} {:>14.3} {:>14.3}",
        "peak contact force [N]", e.peak_contact_force_n, u.peak_contact_force_n
    );
    println!(
        "{:<24} {:>14.6} {:>14.6}",
        "energy after/before", e.energy_ratio, u.energy_ratio
    );
    println!(
        "{:<24} {:>14} {:>14}",
        "impulse after [N s]",
        or_sci(e.impulse_after_release_n_s),
        or_sci(u.impulse_after_release_n_s)
    );
    if c.loop_analysed {
        println!("the loop verdicts below are the compensated loop's");
    } else {
        println!(
            "the loop verdicts below are the uncompensated loop's (the compensated loop is not analysed)"
        );
    }
}

/// `stewart dock --vary ...` without `--json`: the inputs, each metric's statistics, the
/// probabilities, the worst case and the sensitivities.
pub fn dispersion_text(r: &stewart_model::docking::dispersion::DispersionReport) {
    println!(
        "dispersion: {} samples ({}, seed {}), {} runs of the {} facility",
        r.samples,
        r.sampling.as_str(),
        r.seed,
        r.runs,
        r.facility
    );
    for (name, i) in &r.inputs {
        println!(
            "input {name}: {} (samples: mean {:.6e}, sd {:.3e})",
            i.distribution, i.sample_mean, i.sample_sd
        );
    }
    for (name, m) in &r.metrics {
        println!(
            "{name}: mean {:.6e}, sd {:.3e}, p5 {:.6e} [{:.6e}, {:.6e}], p50 {:.6e}, p95 {:.6e} [{:.6e}, {:.6e}] ({} defined)",
            m.mean,
            m.sd,
            m.p5,
            m.p5_ci[0],
            m.p5_ci[1],
            m.p50,
            m.p95,
            m.p95_ci[0],
            m.p95_ci[1],
            m.count
        );
    }
    let p = &r.capture_probability;
    println!(
        "capture probability: {:.4} [{:.4}, {:.4}] ({} of {})",
        p.estimate, p.lo, p.hi, p.successes, p.trials
    );
    if let Some(p) = &r.stable_probability {
        println!(
            "stable probability: {:.4} [{:.4}, {:.4}] ({} of {})",
            p.estimate, p.lo, p.hi, p.successes, p.trials
        );
    }
    if let Some(w) = &r.worst {
        println!(
            "worst {}: {:.6e} at sample {}: --set {}",
            w.metric,
            w.value,
            w.index,
            w.set.join(" --set ")
        );
    }
    println!("sensitivity ({}):", r.sensitivity_method);
    for (metric, per) in &r.sensitivity {
        let with = |e: &stewart_model::docking::dispersion::statistics::Estimate| {
            format!(
                "{:+.3} [{:+.3}, {:+.3}]",
                e.estimate, e.interval[0], e.interval[1]
            )
        };
        let parts: Vec<String> = per
            .iter()
            .map(|(k, v)| match (v.first, v.total, v.rank_correlation) {
                (Some(f), Some(t), _) => format!("{k} first {} total {}", with(&f), with(&t)),
                (_, _, Some(rho)) => format!("{k} {}", with(&rho)),
                _ => format!("{k} - ({})", v.reason.as_deref().unwrap_or("no index")),
            })
            .collect();
        println!("  {metric}: {}", parts.join("; "));
    }
    if let Some(e) = &r.envelope {
        println!(
            "capture envelope over {} (x) and {} (y): {} boundary points",
            e.x_name,
            e.y_name,
            e.boundary.len()
        );
        for [x, y] in &e.boundary {
            println!(
                "  {} = {y:.6e}: capture changes at {} = {x:.6e}",
                e.y_name, e.x_name
            );
        }
    }
}

/// `stewart dock --map` without `--json`: restitution per cell, rows over y ("u" marks an
/// unstable loop, "-" no restitution), under a legend.
pub fn docking_map_text(m: &DockingMap) {
    println!(
        "restitution of the {} facility per cell; rows: {}, columns: {}",
        m.facility,
        m.y_axis.variable.as_str(),
        m.x_axis.variable.as_str()
    );
    println!(
        "u: the loop is unstable in that cell (free or in contact); -: no restitution (latched, \
         still in contact at the end, or never released)"
    );
    print!(
        "{:>14}",
        format!(
            "{} \\ {}",
            m.y_axis.variable.as_str(),
            m.x_axis.variable.as_str()
        )
    );
    for x in &m.x {
        print!(" {x:>11.4e}");
    }
    println!();
    for (r, y) in m.y.iter().enumerate() {
        print!("{y:>14.4e}");
        for c in 0..m.x.len() {
            let cell = or_dash(m.restitution[r][c], 4);
            let mark = if m.stable[r][c] { ' ' } else { 'u' };
            print!(" {cell:>10}{mark}");
        }
        println!();
    }
}

/// `stewart calibrate` without `--json`: the estimates with their standard errors, the
/// correlations, the residuals, the quick estimates, and the warnings.
pub fn calibration_text(r: &CalibrationReport) {
    println!("method: {}", r.method.as_str());
    println!(
        "{:<6} {:>14} {:>12} {:>9} {:>14}  (std error: the {} ones{})",
        "param",
        "estimate",
        "std error",
        "rel [%]",
        "start",
        r.standard_errors_shown,
        if r.model_check.is_some() {
            "; white and robust below"
        } else {
            ""
        }
    );
    for name in &r.free {
        let Some(e) = r.parameters.get(name.as_str()) else {
            continue;
        };
        let (est, se, rel) = match (e.estimate, e.std_error) {
            (Some(v), Some(s)) => (
                format!("{v:.6e}"),
                format!("{s:.3e}"),
                format!("{:.3}", 100.0 * s / v),
            ),
            (Some(v), None) => (format!("{v:.6e}"), "-".to_owned(), "-".to_owned()),
            _ => ("not determined".to_owned(), "-".to_owned(), "-".to_owned()),
        };
        println!(
            "{:<6} {est:>14} {se:>12} {rel:>9} {:>14.6e}  {}",
            name.as_str(),
            e.initial,
            name.unit()
        );
    }
    if r.free.len() > 1 {
        println!("correlation:");
        for (i, row) in r.correlation.iter().enumerate() {
            print!("  {:<4}", r.free[i].as_str());
            for v in row {
                print!(
                    " {:>8}",
                    v.map_or_else(|| "-".to_owned(), |v| format!("{v:+.4}"))
                );
            }
            println!();
        }
    }
    if r.model_check.is_some() {
        for name in &r.free {
            if let Some(e) = r.parameters.get(name.as_str())
                && let (Some(w), Some(rb)) = (e.std_error_white, e.std_error_robust)
            {
                println!(
                    "{:<6} std error white {w:.3e}, robust {rb:.3e} {}",
                    name.as_str(),
                    name.unit()
                );
            }
        }
    }
    if let Some(check) = &r.model_check {
        println!("model check: {}", check.verdict);
        for c in &check.channels {
            println!(
                "  {}: Ljung-Box Q {:.1} (p {:.2e}), input cross-correlation p {:.2e}{}",
                c.channel,
                c.ljung_box_q,
                c.ljung_box_p,
                c.input_cross_correlation_p,
                c.peaks.first().map_or_else(String::new, |p| format!(
                    ", strongest residual peak {:.1} Hz",
                    p.frequency_hz
                ))
            );
        }
    }
    if let Some(mm) = &r.missing_mode {
        println!(
            "refit with a mode at the {:.1} Hz peak: hung from {}, {:.4} kg on {:.4e} N/m ({:.2} Hz); {}",
            mm.peak_hz,
            mm.attached_to,
            mm.mass_kg,
            mm.stiffness_n_per_m,
            mm.frequency_hz,
            if mm.explains {
                "it explains the peak"
            } else {
                "it does not explain the peak"
            }
        );
        for (name, v) in &mm.refitted {
            let se = mm.refitted_std_error.get(name).copied().unwrap_or(f64::NAN);
            let bias = mm.bias.get(name).copied().unwrap_or(f64::NAN);
            println!("  {name:<6} refitted {v:.6e} ± {se:.2e}, three-mass bias {bias:+.3e}");
        }
    }
    for (c, rms) in &r.rms_residual {
        let noise = r.noise.get(c).copied().unwrap_or(f64::NAN);
        let how = if r.noise_estimated.contains(c) {
            "estimated"
        } else {
            "given"
        };
        println!("residual {c}: RMS {rms:.4e}, noise {noise:.4e} ({how})");
    }
    if let Some(d) = &r.damping {
        println!(
            "damping ratio {:.6} at {:.4} Hz from {} points",
            d.damping_ratio, d.frequency_hz, d.points_used
        );
    }
    for q in &r.quick {
        match (&q.damping, q.c1_n_s_per_m, &q.error) {
            (Some(d), Some(c1), _) => println!(
                "quick {}: zeta {:.6} at {:.4} Hz -> c1 {c1:.6e} N s/m",
                q.method.as_str(),
                d.damping_ratio,
                d.frequency_hz
            ),
            (_, _, Some(e)) => println!("quick {}: {e}", q.method.as_str()),
            _ => {}
        }
    }
    println!(
        "{} iterations, {} ({}), {} residuals, {} of {} starts at the best fit",
        r.iterations,
        if r.converged {
            "converged"
        } else {
            "NOT converged"
        },
        r.stop_reason,
        r.residual_count,
        r.starts_at_best,
        r.starts
    );
    for w in &r.warnings {
        println!("warning: {w}");
    }
}
