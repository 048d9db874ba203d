//! The calibration's grey-box least squares in three phases: prepare, multi-start fit, report.
//!
//! Log-scale bounds and channel scales ([`prepare`]); multi-start Levenberg-Marquardt with noise
//! reweighting ([`multi_start`]); standard errors, correlations and identifiability in words
//! ([`covariance`], [`report`]).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use rand::{Rng as _, SeedableRng as _};

use super::adequacy::ModelCheck;
use super::data::{Channel, Measurement};
use super::lm;
use super::model::{self, with_theta};
use super::quick::{quick_estimate, quick_methods_for};
use super::report::{CalibrationReport, ParameterEstimate};
use super::settings::{
    CORRELATION_LIMIT, CalibrationSettings, Method, UNDETERMINED_RELATIVE_ERROR,
};
use crate::error::ModelError;
use crate::params::{MAX_MAGNITUDE, MIN_MAGNITUDE, ParamName, Parameters};

/// The weighted residuals' normal equations at `theta` for the given per-channel sigmas, and the
/// raw residual sum of squares per channel.
/// The normal equations, the raw residual sums of squares and counts per channel, and (for a
/// time record) the prediction with its sensitivities they were made from.
type Evaluated = (
    lm::Evaluation,
    Vec<f64>,
    Vec<usize>,
    Option<model::Prediction>,
);

fn evaluate(
    p: &Parameters,
    data: &Measurement,
    free: &[ParamName],
    theta: &[f64],
    sigma: &[f64],
) -> Result<Evaluated, ModelError> {
    let out = evaluate_unchecked(p, data, free, theta, sigma)?;
    let e = &out.0;
    if e.cost.is_finite()
        && e.gradient.iter().all(|v| v.is_finite())
        && e.hessian.iter().all(|v| v.is_finite())
    {
        Ok(out)
    } else {
        Err(ModelError::Numerical(
            "the least-squares normal equations are not finite (a noise level too small for these data?)".to_owned(),
        ))
    }
}

fn evaluate_unchecked(
    p: &Parameters,
    data: &Measurement,
    free: &[ParamName],
    theta: &[f64],
    sigma: &[f64],
) -> Result<Evaluated, ModelError> {
    let q = with_theta(p, free, theta);
    q.validate()?;
    let n = free.len();
    let mut g = DVector::zeros(n);
    let mut h = DMatrix::zeros(n, n);
    let mut cost = 0.0;
    let mut row = vec![0.0; n];
    match data {
        Measurement::Time(r) => {
            let pred = model::predict_time(&q, r, free, true)?;
            let mut ssr = vec![0.0; r.channels.len()];
            for (ci, (_, y)) in r.channels.iter().enumerate() {
                let w = 1.0 / sigma[ci];
                for k in 0..y.len() {
                    let res = pred.outputs[ci][k] - y[k];
                    ssr[ci] += res * res;
                    let rw = res * w;
                    cost += 0.5 * rw * rw;
                    for j in 0..n {
                        row[j] = pred.sensitivities[ci][j][k] * w;
                    }
                    accumulate(&mut g, &mut h, &row, rw);
                }
            }
            let counts = r.channels.iter().map(|(_, y)| y.len()).collect();
            Ok((
                lm::Evaluation {
                    cost,
                    gradient: g,
                    hessian: h,
                },
                ssr,
                counts,
                Some(pred),
            ))
        }
        Measurement::Frequency(r) => {
            let w = 1.0 / sigma[0];
            let mut ssr = 0.0;
            for (f, hm) in r.frequency_hz.iter().zip(&r.response) {
                let (hp, dh) = model::response_with_sensitivities(
                    &q,
                    r.output,
                    std::f64::consts::TAU * f,
                    free,
                )?;
                let ratio = hp / hm;
                let res = [ratio.norm().ln(), ratio.arg()];
                for (part, rv) in res.iter().enumerate() {
                    ssr += rv * rv;
                    let rw = rv * w;
                    cost += 0.5 * rw * rw;
                    for j in 0..n {
                        let d = dh[j] / hp;
                        row[j] = if part == 0 { d.re } else { d.im } * w;
                    }
                    accumulate(&mut g, &mut h, &row, rw);
                }
            }
            if !cost.is_finite() {
                return Err(ModelError::Numerical(
                    "the frequency-response residuals are not finite".to_owned(),
                ));
            }
            Ok((
                lm::Evaluation {
                    cost,
                    gradient: g,
                    hessian: h,
                },
                vec![ssr],
                vec![2 * r.frequency_hz.len()],
                None,
            ))
        }
    }
}

fn accumulate(g: &mut DVector<f64>, h: &mut DMatrix<f64>, row: &[f64], r: f64) {
    let n = row.len();
    for i in 0..n {
        g[i] += row[i] * r;
        for j in 0..=i {
            let v = row[i] * row[j];
            h[(i, j)] += v;
            if i != j {
                h[(j, i)] += v;
            }
        }
    }
}

/// The residuals of `q` against `data`, per channel (time records: model minus measurement;
/// frequency responses: ln(H_model / H) as its real and imaginary parts interleaved).
pub fn residuals(q: &Parameters, data: &Measurement) -> Result<Vec<Vec<f64>>, ModelError> {
    match data {
        Measurement::Time(r) => {
            let pred = model::predict_time(q, r, &[], false)?;
            Ok(r.channels
                .iter()
                .zip(pred.outputs)
                .map(|((_, y), m)| m.iter().zip(y).map(|(a, b)| a - b).collect())
                .collect())
        }
        Measurement::Frequency(r) => {
            let h = model::predict_frequency(q, r)?;
            Ok(vec![
                h.iter()
                    .zip(&r.response)
                    .flat_map(|(a, b)| {
                        let ratio = a / b;
                        [ratio.norm().ln(), ratio.arg()]
                    })
                    .collect(),
            ])
        }
    }
}

/// The noise level given for channel `c`, if any.
fn given_noise(settings: &CalibrationSettings, c: Channel) -> Option<f64> {
    settings
        .noise
        .iter()
        .find(|(n, _)| *n == c)
        .map(|(_, s)| *s)
}

/// The problem as phase 1 sets it up: log-scale starting point and bounds, the first pass's
/// per-channel scales.
struct Prepared {
    theta0: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    sigma: Vec<f64>,
}

/// Phase 1: theta = ln p with bounds three decades either side of the start (within the allowed
/// range), and the channels scaled by their own spread (a frequency response by 1) unless a
/// noise level is given.
fn prepare(
    p: &Parameters,
    data: &Measurement,
    settings: &CalibrationSettings,
) -> Result<Prepared, ModelError> {
    let free = &settings.free;
    let theta0: Vec<f64> = free.iter().map(|f| p.get(*f).ln()).collect();
    let lo: Vec<f64> = theta0
        .iter()
        .map(|t| (t - 3.0 * std::f64::consts::LN_10).max(MIN_MAGNITUDE.ln()))
        .collect();
    let hi: Vec<f64> = theta0
        .iter()
        .map(|t| (t + 3.0 * std::f64::consts::LN_10).min(MAX_MAGNITUDE.ln()))
        .collect();
    let given = |c: Channel| given_noise(settings, c);
    // First pass: the channels scaled by their own spread (a frequency response by 1).
    let sigma: Vec<f64> = match data {
        Measurement::Time(r) => r
            .channels
            .iter()
            .map(|(c, y)| {
                given(*c).map_or_else(
                    || {
                        let mean = y.iter().sum::<f64>() / y.len() as f64;
                        let rms = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                            / y.len() as f64)
                            .sqrt();
                        if rms > 0.0 {
                            Ok(rms)
                        } else {
                            Err(ModelError::parse(
                                format!("channel {c}"),
                                "is constant: it carries no information",
                            ))
                        }
                    },
                    Ok,
                )
            })
            .collect::<Result<_, _>>()?,
        Measurement::Frequency(r) => vec![given(r.output).unwrap_or(1.0)],
    };
    Ok(Prepared {
        theta0,
        lo,
        hi,
        sigma,
    })
}

/// One Levenberg-Marquardt run of the problem within its bounds.
struct Problem<'a> {
    p: &'a Parameters,
    data: &'a Measurement,
    free: &'a [ParamName],
    lo: &'a [f64],
    hi: &'a [f64],
    lm_settings: lm::LmSettings,
}

impl Problem<'_> {
    fn run(&self, start: &[f64], sigma: &[f64]) -> Result<lm::LmOutcome, ModelError> {
        lm::minimize(
            &mut |th| evaluate(self.p, self.data, self.free, th, sigma).map(|e| e.0),
            start,
            self.lo,
            self.hi,
            &self.lm_settings,
        )
    }
}

/// What phase 2 found: the best start's optimum at the final weights.
struct Fitted {
    best: lm::LmOutcome,
    sigma: Vec<f64>,
    estimated: Vec<String>,
    starts_at_best: usize,
    starts_failed: usize,
    total: usize,
}

/// Phase 2: Levenberg-Marquardt from the start and from `settings.starts - 1` seeded random
/// starts within a decade of it; then each channel weighted by its residual's noise level
/// (estimated, dof-corrected) and, with several channels, the best start run again.
fn multi_start(
    problem: &Problem<'_>,
    prepared: &Prepared,
    settings: &CalibrationSettings,
) -> Result<Fitted, ModelError> {
    let (p, data, free) = (problem.p, problem.data, problem.free);
    let n = free.len();
    let channels = data.channels();
    let (theta0, lo, hi) = (&prepared.theta0, &prepared.lo, &prepared.hi);
    let mut sigma = prepared.sigma.clone();
    let given = |c: Channel| given_noise(settings, c);
    let mut starts: Vec<Vec<f64>> = vec![theta0.clone()];
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5eed);
    for _ in 1..settings.starts {
        starts.push(
            theta0
                .iter()
                .zip(lo.iter().zip(hi))
                .map(|(t, (l, h))| {
                    (t + rng.random_range(-1.0..1.0) * std::f64::consts::LN_10).clamp(*l, *h)
                })
                .collect(),
        );
    }
    let mut outcomes = Vec::with_capacity(starts.len());
    let mut starts_failed = 0usize;
    for s in &starts {
        match problem.run(s, &sigma) {
            Ok(o) => outcomes.push(o),
            Err(e) if starts.len() == 1 => return Err(e),
            Err(_) => starts_failed += 1,
        }
    }
    let best_of = |outcomes: &[lm::LmOutcome]| -> Option<usize> {
        (0..outcomes.len())
            .min_by(|&a, &b| outcomes[a].at_end.cost.total_cmp(&outcomes[b].at_end.cost))
    };
    let mut best = best_of(&outcomes)
        .map(|i| outcomes[i].clone())
        .ok_or_else(|| {
            ModelError::Numerical("no start of the least squares could be evaluated".to_owned())
        })?;
    let starts_at_best = outcomes
        .iter()
        .filter(|o| {
            (o.at_end.cost - best.at_end.cost).abs()
                <= 1e-6 * best.at_end.cost.max(f64::MIN_POSITIVE)
        })
        .count();
    // Second pass: weight each channel by its residual's noise level (estimated, dof-corrected).
    let (_, ssr, counts, _) = evaluate(p, data, free, &best.theta, &sigma)?;
    let total: usize = counts.iter().sum();
    if total <= n {
        return Err(ModelError::parse(
            "calibration data",
            format!("{total} residuals for {n} free parameters: more data are needed"),
        ));
    }
    let dof = (total - n) as f64 / total as f64;
    let mut estimated = Vec::new();
    let mut new_sigma = sigma.clone();
    for (ci, c) in channels.iter().enumerate() {
        if given(*c).is_none() {
            // Floored at 1e-9 of the first pass's scale: an exact fit (no noise) must not give
            // weights that overflow.
            new_sigma[ci] = (ssr[ci] / (counts[ci] as f64 * dof))
                .sqrt()
                .max(1e-9 * sigma[ci]);
            estimated.push(c.as_str().to_owned());
        }
    }
    if channels.len() > 1 && !estimated.is_empty() {
        sigma = new_sigma;
        best = problem.run(&best.theta.clone(), &sigma)?;
    } else {
        sigma = new_sigma;
    }
    Ok(Fitted {
        best,
        sigma,
        estimated,
        starts_at_best,
        starts_failed,
        total,
    })
}

/// The covariance of theta = ln p at the optimum and what it says about identifiability.
struct Covariance {
    cov: Option<DMatrix<f64>>,
    correlation: Vec<Vec<Option<f64>>>,
    undetermined: Vec<bool>,
    warnings: Vec<String>,
}

/// Phase 3a: `s^2 (J'J)^-1` through the unit-diagonal (correlation-scaled) normal matrix; the
/// parameters the data do not depend on, the near-dependent groups and the pairs that cannot be
/// told apart are marked undetermined, each with its warning.
fn covariance(
    eval: &lm::Evaluation,
    s2: f64,
    free: &[ParamName],
) -> Result<Covariance, ModelError> {
    let n = free.len();
    // Covariance of theta = ln p: s^2 (J'J)^-1, through the unit-diagonal (correlation-scaled) form.
    let hdiag: Vec<f64> = (0..n).map(|j| eval.hessian[(j, j)]).collect();
    let hmax = hdiag.iter().copied().fold(0.0, f64::max);
    let mut warnings = Vec::new();
    let mut undetermined = vec![false; n];
    for j in 0..n {
        if hdiag[j].is_nan() || hdiag[j] <= 1e-24 * hmax || hdiag[j] == 0.0 {
            undetermined[j] = true;
            warnings.push(format!("{}: the data do not depend on it (no measurable effect on these channels), so it is not estimated.", free[j]));
        }
    }
    let scale: Vec<f64> = hdiag
        .iter()
        .map(|d| if *d > 0.0 { 1.0 / d.sqrt() } else { 0.0 })
        .collect();
    let unit = DMatrix::from_fn(n, n, |i, j| eval.hessian[(i, j)] * scale[i] * scale[j]);
    // Never decompose a non-finite matrix (nalgebra's SVD would not stop).
    if !unit.iter().all(|v| v.is_finite()) || !s2.is_finite() {
        return Err(ModelError::Numerical(
            "the normal matrix at the optimum is not finite".to_owned(),
        ));
    }
    let eig = unit.clone().symmetric_eigen();
    let eig_max = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let inv_unit = unit
        .clone()
        .pseudo_inverse(1e-13 * eig_max.max(f64::MIN_POSITIVE))
        .ok();
    let cov = inv_unit.map(|iu| {
        DMatrix::from_fn(n, n, |i, j| {
            s2 * 0.5 * (iu[(i, j)] + iu[(j, i)]) * scale[i] * scale[j]
        })
    });
    let mut correlation = vec![vec![None; n]; n];
    if let Some(cov) = &cov {
        for i in 0..n {
            for j in 0..=i {
                let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
                if d > 0.0 && !undetermined[i] && !undetermined[j] {
                    let r = Some(if i == j {
                        1.0
                    } else {
                        (cov[(i, j)] / d).clamp(-1.0, 1.0)
                    });
                    correlation[i][j] = r;
                    correlation[j][i] = r;
                }
            }
        }
    }
    // Near-dependent groups: an eigenvalue of the unit-diagonal normal matrix near 0.
    for (k, lam) in eig.eigenvalues.iter().enumerate() {
        if *lam < 1e-8 * eig_max && n > 1 {
            let v = eig.eigenvectors.column(k);
            let group: Vec<usize> = (0..n)
                .filter(|&j| v[j].abs() > 0.2 && !undetermined[j])
                .collect();
            if group.len() >= 2 {
                let names: Vec<&str> = group.iter().map(|&j| free[j].as_str()).collect();
                warnings.push(format!("{}: the data determine only a combination of these (the Jacobian is rank-deficient), so they are not estimated; fix all but one of them.", names.join(", ")));
                for j in group {
                    undetermined[j] = true;
                }
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            if let Some(r) = correlation[i][j]
                && r.abs() > CORRELATION_LIMIT
                && !(undetermined[i] && undetermined[j])
            {
                warnings.push(format!(
                        "{} and {} cannot be told apart from these data (correlation {r:+.4}): only a combination of them is determined, so neither is reported; fix one of them, or measure a channel or frequency range where they act differently.",
                        free[i], free[j]
                    ));
                undetermined[i] = true;
                undetermined[j] = true;
            }
        }
    }
    Ok(Covariance {
        cov,
        correlation,
        undetermined,
        warnings,
    })
}

/// The least squares over `settings.free`, in three phases: [`prepare`], [`multi_start`], then
/// the covariance and the report ([`covariance`], [`report`]).
pub(super) fn least_squares(
    p: &Parameters,
    data: &Measurement,
    settings: &CalibrationSettings,
) -> Result<CalibrationReport, ModelError> {
    let prepared = prepare(p, data, settings)?;
    let problem = Problem {
        p,
        data,
        free: &settings.free,
        lo: &prepared.lo,
        hi: &prepared.hi,
        lm_settings: lm::LmSettings {
            max_iterations: settings.max_iterations,
            ..lm::LmSettings::default()
        },
    };
    let fitted = multi_start(&problem, &prepared, settings)?;
    report(p, data, settings, fitted)
}

/// Phase 3: the covariance at the optimum, each parameter's estimate or why it is not reported,
/// the fit's warnings (noise levels, convergence, starts, residual whiteness), the quick c1
/// estimates beside it.
fn report(
    p: &Parameters,
    data: &Measurement,
    settings: &CalibrationSettings,
    fitted: Fitted,
) -> Result<CalibrationReport, ModelError> {
    let free = &settings.free;
    let n = free.len();
    let channels = data.channels();
    let given = |c: Channel| given_noise(settings, c);
    let Fitted {
        best,
        sigma,
        estimated,
        starts_at_best,
        starts_failed,
        total,
    } = fitted;
    let (eval, ssr, counts, prediction) = evaluate(p, data, free, &best.theta, &sigma)?;
    let s2 = 2.0 * eval.cost / (total - n) as f64;
    // The standard errors are scaled by the residual variance s^2 (chi^2 per degree of freedom).
    // With every noise level given, s^2 also checks them: near 1 when they are right.
    let all_given = channels.iter().all(|c| given(*c).is_some());
    let Covariance {
        cov,
        correlation,
        mut undetermined,
        mut warnings,
    } = covariance(&eval, s2, free)?;
    // The model check and the robust covariance of a time record's residuals.
    let adequacy = match data {
        Measurement::Time(r) => match prediction {
            Some(pred) => model_check(p, r, free, &best.theta, &sigma, &eval.hessian, &pred),
            None => None,
        },
        Measurement::Frequency(_) => None,
    };
    let robust = adequacy
        .as_ref()
        .and_then(|(_, rc)| rc.as_ref().map(|(c, _)| c.clone()));
    let show_robust = adequacy
        .as_ref()
        .is_some_and(|(c, rc)| c.rejects && rc.is_some());
    let mut parameters = BTreeMap::new();
    let mut calibrated = *p;
    for (j, name) in free.iter().enumerate() {
        let value = best.theta[j].exp();
        let se_theta = cov.as_ref().map(|c| c[(j, j)].max(0.0).sqrt());
        let white_error = se_theta.map(|s| s * value).filter(|s| s.is_finite());
        let robust_error = robust
            .as_ref()
            .map(|c| c[(j, j)].max(0.0).sqrt() * value)
            .filter(|s| s.is_finite());
        let std_error = if show_robust {
            robust_error
        } else {
            white_error
        };
        if !undetermined[j]
            && let Some(rel) = se_theta
        {
            if rel > UNDETERMINED_RELATIVE_ERROR {
                warnings.push(format!("{name}: the data do not determine it (one standard error is {:.0} % of the value), so it is not reported.", 100.0 * rel));
                undetermined[j] = true;
            } else if rel > 0.25 {
                warnings.push(format!(
                    "{name} is poorly determined: one standard error is {:.0} % of the value.",
                    100.0 * rel
                ));
            }
        }
        if best.at_bound[j] {
            warnings.push(format!("{name} stopped at its bound (1000 times from its start, or the end of its allowed range): the start is far off, or the data do not hold it."));
        }
        let report = !undetermined[j];
        if report {
            *calibrated.get_mut(*name) = value;
        }
        parameters.insert(
            name.as_str().to_owned(),
            ParameterEstimate {
                estimate: report.then_some(value),
                std_error: if report { std_error } else { None },
                std_error_white: if report { white_error } else { None },
                std_error_robust: if report { robust_error } else { None },
                initial: p.get(*name),
                best_fit: value,
                at_bound: best.at_bound[j],
            },
        );
    }
    if all_given && !(0.25..=4.0).contains(&s2) {
        warnings.push(format!(
            "The given noise levels do not match the residuals (chi-square per degree of freedom {s2:.3}, near 1 when they are right); the standard errors are scaled by it."
        ));
    }
    if !best.converged {
        warnings.push(format!(
            "The least squares did not converge ({}): the estimates are where it stopped.",
            best.reason
        ));
    }
    if starts_failed > 0 {
        warnings.push(format!(
            "{starts_failed} of {} starts could not be computed (the model failed there) and were left out.",
            settings.starts
        ));
    }
    if settings.starts > 1 && starts_at_best + starts_failed < settings.starts {
        warnings.push(format!(
            "{} of {} starts reached the best fit; {} stopped in other minima.",
            starts_at_best,
            settings.starts,
            settings.starts - starts_at_best - starts_failed
        ));
    }
    // Residuals that are not noise: the model check's verdict and which errors are shown.
    if let Some((check, _)) = &adequacy
        && check.rejects
    {
        warnings.push(check.verdict.clone());
        warnings.push(if show_robust {
            "The standard errors shown are the robust ones (a Newey-West sandwich, honest when the residuals are correlated); the white-noise ones beside them would be too small.".to_owned()
        } else {
            "The robust standard errors could not be computed: the white-noise ones shown are too small.".to_owned()
        });
    }
    // A peak none of the model's modes explains: the fit redone with a mode there, its bias.
    let missing_mode = match (data, &adequacy) {
        (Measurement::Time(r), Some((check, _))) if check.rejects => check
            .channels
            .iter()
            .flat_map(|c| &c.peaks)
            .filter(|pk| pk.model_mode_hz.is_none())
            .max_by(|a, b| a.ratio_to_median.total_cmp(&b.ratio_to_median))
            .and_then(|pk| {
                super::missing_mode::refit(
                    p,
                    r,
                    free,
                    &best.theta,
                    &sigma,
                    eval.cost,
                    s2,
                    pk.frequency_hz,
                )
            }),
        _ => None,
    };
    if let Some(mm) = &missing_mode {
        let three_mass: BTreeMap<String, (f64, Option<f64>)> = parameters
            .iter()
            .filter_map(|(k, e)| e.estimate.map(|v| (k.clone(), (v, e.std_error))))
            .collect();
        warnings.push(mm.sentence(&three_mass));
    }
    let mut rms_residual = BTreeMap::new();
    let mut noise = BTreeMap::new();
    for (ci, c) in channels.iter().enumerate() {
        rms_residual.insert(c.as_str().to_owned(), (ssr[ci] / counts[ci] as f64).sqrt());
        noise.insert(c.as_str().to_owned(), sigma[ci]);
    }
    let quick = if free.contains(&ParamName::C1) {
        quick_methods_for(data)
            .iter()
            .map(|m| quick_estimate(&calibrated, data, *m, settings.output))
            .collect()
    } else {
        Vec::new()
    };
    Ok(CalibrationReport {
        method: Method::LeastSquares,
        free: free.clone(),
        parameters,
        correlation,
        rms_residual,
        noise,
        noise_estimated: estimated,
        iterations: best.iterations,
        converged: best.converged,
        stop_reason: best.reason.to_owned(),
        starts: settings.starts,
        starts_at_best,
        residual_count: total,
        warnings,
        damping: None,
        quick,
        calibrated,
        standard_errors_shown: if show_robust { "robust" } else { "white" }.to_owned(),
        robust_bandwidth_lags: adequacy
            .as_ref()
            .and_then(|(_, rc)| rc.as_ref().map(|(_, b)| *b)),
        model_check: adequacy.map(|(c, _)| c),
        missing_mode,
    })
}

/// The model check of a time record's residuals at `theta` and the robust covariance of
/// `theta` from the same residuals and sensitivities (one model run with sensitivities).
/// What the model check gives the report: the check and the robust covariance with its
/// bandwidth.
type Adequacy = (ModelCheck, Option<(DMatrix<f64>, f64)>);

fn model_check(
    p: &Parameters,
    r: &super::data::TimeRecord,
    free: &[ParamName],
    theta: &[f64],
    sigma: &[f64],
    hessian: &DMatrix<f64>,
    pred: &model::Prediction,
) -> Option<Adequacy> {
    let q = with_theta(p, free, theta);
    let names: Vec<String> = r
        .channels
        .iter()
        .map(|(c, _)| c.as_str().to_owned())
        .collect();
    let residuals: Vec<Vec<f64>> = r
        .channels
        .iter()
        .zip(&pred.outputs)
        .map(|((_, y), m)| m.iter().zip(y).map(|(a, b)| a - b).collect())
        .collect();
    let modes_hz: Vec<f64> = crate::modal::undamped_modes(&q)
        .map(|(w, _)| w.iter().map(|w| w / std::f64::consts::TAU).collect())
        .unwrap_or_default();
    let check = super::adequacy::check_model(&names, &residuals, &r.fa_n, r.dt_s(), &modes_hz);
    let n = r.t_s.len();
    let k = free.len();
    let scores: Vec<DVector<f64>> = (0..n)
        .map(|t| {
            DVector::from_fn(k, |j, _| {
                residuals
                    .iter()
                    .enumerate()
                    .map(|(c, res)| {
                        let w2 = 1.0 / (sigma[c] * sigma[c]);
                        pred.sensitivities
                            .get(c)
                            .and_then(|s| s.get(j))
                            .map_or(0.0, |s| s[t] * res[t] * w2)
                    })
                    .sum()
            })
        })
        .collect();
    let robust = super::adequacy::robust_covariance(hessian, &scores);
    Some((check, robust))
}
