//! The bias a mode the three-mass model lacks puts in a calibration's estimates, roughly: the fit
//! redone with a mass on a spring, tuned to the residual's unexplained peak and hung from each
//! mass in turn (first-order hold, exact exponentials; finite-difference Levenberg-Marquardt).
//!
//! No error bar can know a bias: the robust standard errors widen for correlated residuals, but
//! a mass the model lacks also shifts its low modes, and the free parameters absorb that. When
//! the model check names a peak that is none of the model's modes, the refit asks what the
//! estimates become if that peak is a mode, and the difference is the bias it reports.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, Matrix4, SMatrix, SVector, Vector4};
use serde::Serialize;

use super::data::{ChannelKind, TimeRecord};
use super::lm;
use crate::error::ModelError;
use crate::params::{ParamName, Parameters};
use crate::system::{damping_matrix, stiffness_matrix};

type Mat8 = SMatrix<f64, 8, 8>;
/// The first-order hold's block exponential, padded with a zero row and column to the size the
/// docking engine already exponentiates (one copy of the code in the browser build).
type Mat11 = SMatrix<f64, 11, 11>;
type Vec8 = SVector<f64, 8>;

/// The significance at which the added mode must explain the data to be reported as explaining
/// them (a likelihood-ratio test on the chi-square drop, 2 degrees of freedom).
pub const MISSING_MODE_SIGNIFICANCE: f64 = 0.01;

/// The added mode's mass starts at this fraction of the mass it hangs from.
const START_MASS_FRACTION: f64 = 1e-3;

/// The relative step of the finite differences in the log-parameters.
const LOG_STEP: f64 = 1e-5;

/// The fit redone with a mode the three-mass model lacks.
/// (Serialised only: a report read back leaves it out, which keeps the browser build small.)
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissingModeRefit {
    /// The residual peak the added mode was tuned to at the start [Hz].
    pub peak_hz: f64,
    /// The mass the added mode hangs from (`m1`, `m2` or `m3`): the one that fits best.
    pub attached_to: String,
    /// The added mass, refitted [kg].
    pub mass_kg: f64,
    /// The spring it hangs on, refitted [N/m].
    pub stiffness_n_per_m: f64,
    /// The added mass's own frequency `sqrt(k/m) / 2 pi` [Hz].
    pub frequency_hz: f64,
    /// Each free parameter refitted with the mode [SI].
    pub refitted: BTreeMap<String, f64>,
    /// Each refitted value's standard error (white noise: with the mode in, the residuals are
    /// taken as noise) [SI].
    pub refitted_std_error: BTreeMap<String, f64>,
    /// Each free parameter's three-mass estimate minus its refitted value [SI]: roughly the bias
    /// the missing mode puts in it.
    pub bias: BTreeMap<String, f64>,
    /// The drop in the weighted residual sum of squares, per unit residual variance (a
    /// chi-square with 2 degrees of freedom if the three-mass model were right).
    pub chi_square_drop: f64,
    /// Its p-value.
    pub p_value: f64,
    /// The strongest residual peak still near `peak_hz` after the refit, as a ratio to its
    /// spectrum's median (None: the peak is gone).
    pub peak_left_ratio: Option<f64>,
    /// True when the mode explains the peak: the data fit better at
    /// [`MISSING_MODE_SIGNIFICANCE`] and the refit's residuals have no peak left there.
    pub explains: bool,
}

impl MissingModeRefit {
    /// The report's sentence: what the mode is and how far it moves each estimate.
    pub fn sentence(&self, three_mass: &BTreeMap<String, (f64, Option<f64>)>) -> String {
        if !self.explains {
            return format!(
                "A mode at {:.1} Hz hung from any of the masses does not explain the residual peak{}: it is not a missing mass on a spring, and how far it biases the estimates is not known.",
                self.peak_hz,
                if self.peak_left_ratio.is_some() {
                    " (the refit leaves it in the residuals)"
                } else {
                    " (the refit fits no better)"
                }
            );
        }
        let moves: Vec<String> = self
            .bias
            .iter()
            .filter_map(|(name, b)| {
                let (est, se) = three_mass.get(name)?;
                let unit = ParamName::ALL
                    .iter()
                    .find(|n| n.as_str() == name)
                    .map_or("", |n| n.unit());
                let in_se = se
                    .filter(|s| *s > 0.0)
                    .map(|s| format!(", {:.1} standard errors", b.abs() / s))
                    .unwrap_or_default();
                Some(format!(
                    "{name} {:.4e} {unit} instead of {est:.4e} (the three-mass estimate off by {:+.1} %{in_se})",
                    est - b,
                    100.0 * b / (est - b)
                ))
            })
            .collect();
        format!(
            "Refitted with a {:.1} Hz mode hung from {} ({:.3} kg on {:.3e} N/m), which explains the residual peak (p = {:.1e}): {}. Take that as the rough bias of the missing mode.",
            self.frequency_hz,
            self.attached_to,
            self.mass_kg,
            self.stiffness_n_per_m,
            self.p_value,
            moves.join("; ")
        )
    }
}

/// The four-mass model's step matrices: `s[k+1] = phi s[k] + g0 Fa[k] + g1 slope[k]`, the
/// continuous `A`, `b`, and the static start under `f0`.
struct Stepper {
    a: Mat8,
    b: Vec8,
    phi: Mat8,
    g0: Vec8,
    g1: Vec8,
    s0: Vec8,
}

#[inline(never)]
fn stepper(q: &Parameters, at: usize, m_e: f64, k_e: f64, h: f64, f0: f64) -> Option<Stepper> {
    let k3 = stiffness_matrix(q);
    let c3 = damping_matrix(q);
    let mut k = Matrix4::zeros();
    let mut c = Matrix4::zeros();
    k.fixed_view_mut::<3, 3>(0, 0).copy_from(&k3);
    c.fixed_view_mut::<3, 3>(0, 0).copy_from(&c3);
    k[(at, at)] += k_e;
    k[(at, 3)] -= k_e;
    k[(3, at)] -= k_e;
    k[(3, 3)] += k_e;
    let m = Vector4::new(q.m1_kg, q.m2_kg, q.m3_kg, m_e);
    let mut a = Mat8::zeros();
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
        for j in 0..4 {
            a[(4 + i, j)] = -k[(i, j)] / m[i];
            a[(4 + i, 4 + j)] = -c[(i, j)] / m[i];
        }
    }
    let mut b = Vec8::zeros();
    b[4] = 1.0 / m[0];
    crate::simulation::check_exponent_norm(a.norm() * h, h).ok()?;
    let mut aug = Mat11::zeros();
    aug.fixed_view_mut::<8, 8>(0, 0).copy_from(&a);
    aug.fixed_view_mut::<8, 1>(0, 8).copy_from(&b);
    aug[(8, 9)] = 1.0;
    let e = (aug * h).exp();
    // The static start: the three masses as without the mode (it carries no force at rest),
    // the added mass where its host is.
    let x3 = k3.try_inverse()? * nalgebra::Vector3::new(f0, 0.0, 0.0);
    let x0 = Vector4::new(x3[0], x3[1], x3[2], x3[at]);
    let mut s0 = Vec8::zeros();
    s0.fixed_rows_mut::<4>(0).copy_from(&x0);
    let st = Stepper {
        a,
        b,
        phi: e.fixed_view::<8, 8>(0, 0).into_owned(),
        g0: e.fixed_view::<8, 1>(0, 8).into_owned(),
        g1: e.fixed_view::<8, 1>(0, 9).into_owned(),
        s0,
    };
    st.phi.iter().all(|v| v.is_finite()).then_some(st)
}

/// Runs the four-mass model over `r`'s force from the static start, handing each output to
/// `sink(channel, sample, value)`; None if it cannot be simulated.
#[inline(never)]
fn simulate_into(
    q: &Parameters,
    at: usize,
    m_e: f64,
    k_e: f64,
    r: &TimeRecord,
    sink: &mut dyn FnMut(usize, usize, f64),
) -> Option<()> {
    let n = r.t_s.len();
    let h = r.dt_s();
    let st = stepper(q, at, m_e, k_e, h, r.fa_n.first().copied().unwrap_or(0.0))?;
    let mut s = st.s0;
    for k in 0..n {
        let fa = r.fa_n[k];
        for (ci, (ch, _)) in r.channels.iter().enumerate() {
            let v = match ch.kind() {
                ChannelKind::Displacement(i) => s[i],
                ChannelKind::Velocity(i) => s[4 + i],
                ChannelKind::Acceleration(i) => (st.a.row(4 + i) * s)[0] + st.b[4 + i] * fa,
                ChannelKind::SensorForce => q.k2_n_per_m * (s[0] - s[1]),
            };
            sink(ci, k, v);
        }
        if k + 1 < n {
            let slope = (r.fa_n[k + 1] - fa) / h;
            s = st.phi * s + st.g0 * fa + st.g1 * slope;
        }
    }
    Some(())
}

/// The weighted residuals `(model - y) / sigma` of the four-mass model, channel after channel.
#[inline(never)]
fn weighted_residuals(
    q: &Parameters,
    at: usize,
    m_e: f64,
    k_e: f64,
    r: &TimeRecord,
    sigma: &[f64],
) -> Option<Vec<f64>> {
    let n = r.t_s.len();
    let mut out = vec![0.0; n * r.channels.len()];
    simulate_into(q, at, m_e, k_e, r, &mut |ci, k, v| {
        out[ci * n + k] = (v - r.channels[ci].1[k]) / sigma[ci];
    })?;
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The outputs of `record`'s channels (its force, from the static start) of the model with a
/// mass `mass_kg` on a spring `stiffness_n_per_m` hung from mass `at` (0 for m1): data from a
/// richer structure than the model, for showing the refit.
pub fn simulate_with_mode(
    q: &Parameters,
    at: usize,
    mass_kg: f64,
    stiffness_n_per_m: f64,
    record: &TimeRecord,
) -> Result<Vec<Vec<f64>>, ModelError> {
    q.validate()?;
    if at > 2 || !(mass_kg > 0.0 && stiffness_n_per_m > 0.0) {
        return Err(ModelError::parse(
            "added mode",
            "it hangs from m1, m2 or m3 (0, 1, 2) with a positive mass and stiffness",
        ));
    }
    let n = record.t_s.len();
    let mut out = vec![vec![0.0; n]; record.channels.len()];
    simulate_into(
        q,
        at,
        mass_kg,
        stiffness_n_per_m,
        record,
        &mut |ci, k, v| {
            out[ci][k] = v;
        },
    )
    .ok_or_else(|| {
        ModelError::Numerical("the model with the added mode cannot be simulated".to_owned())
    })?;
    Ok(out)
}

/// One candidate: the parameters (the free ones' logs, then ln m_e, ln k_e) and the cost.
struct Candidate {
    at: usize,
    theta: Vec<f64>,
    cost: f64,
    /// `J'J` of the weighted residuals at the end.
    hessian: DMatrix<f64>,
}

/// The refit's stopping rules: a bias estimate needs no more than 1e-10 of the cost.
const REFIT_STOP: lm::LmSettings = lm::LmSettings {
    max_iterations: 100,
    ftol: 1e-10,
    xtol: 1e-8,
    gtol: 1e-8,
};

/// Iterations each host gets before only the best goes on.
const SCREEN_ITERATIONS: usize = 3;

/// The start of a refit hung from `at`: the three-mass fit and a small mass tuned to the peak.
fn start_at(p: &Parameters, theta3: &[f64], peak_hz: f64, at: usize) -> Vec<f64> {
    let m_start = START_MASS_FRACTION * [p.m1_kg, p.m2_kg, p.m3_kg][at];
    let k_start = m_start * (std::f64::consts::TAU * peak_hz).powi(2);
    let mut theta0 = theta3.to_vec();
    theta0.push(m_start.ln());
    theta0.push(k_start.ln());
    theta0
}

/// The four-mass fit hung from `at`, from `theta0`, for at most `max_iterations`.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn fit_at(
    p: &Parameters,
    r: &TimeRecord,
    free: &[ParamName],
    theta3: &[f64],
    sigma: &[f64],
    peak_hz: f64,
    at: usize,
    theta0: &[f64],
    max_iterations: usize,
) -> Option<Candidate> {
    let m_host = [p.m1_kg, p.m2_kg, p.m3_kg][at];
    let nf = free.len();
    // The free parameters within a factor 100 of the three-mass fit; the mass from a millionth
    // of its host to its host; the mode's frequency within a factor 2 of the peak.
    let ln100 = 100f64.ln();
    let mut lo: Vec<f64> = theta3.iter().map(|t| t - ln100).collect();
    let mut hi: Vec<f64> = theta3.iter().map(|t| t + ln100).collect();
    lo.push((1e-6 * m_host).ln());
    hi.push(m_host.ln());
    lo.push(f64::NEG_INFINITY);
    hi.push(f64::INFINITY);
    let residual_at = |th: &[f64]| -> Option<Vec<f64>> {
        let (m_e, k_e) = (th[nf].exp(), th[nf + 1].exp());
        let f = (k_e / m_e).sqrt() / std::f64::consts::TAU;
        if !(0.5 * peak_hz..=2.0 * peak_hz).contains(&f) {
            return None;
        }
        let q = super::model::with_theta(p, free, &th[..nf]);
        q.validate().ok()?;
        weighted_residuals(&q, at, m_e, k_e, r, sigma)
    };
    // The least cost of a full evaluation so far: a trial no better is rejected by the
    // minimiser whatever its Jacobian, so it is returned as infinite without one.
    let best_cost = std::cell::Cell::new(f64::INFINITY);
    let eval = |th: &[f64]| -> Result<lm::Evaluation, ModelError> {
        let fail = || ModelError::Numerical("the four-mass refit failed".to_owned());
        let base = residual_at(th).ok_or_else(fail)?;
        let cost = 0.5 * dot(&base, &base);
        if cost >= best_cost.get() {
            return Ok(lm::Evaluation {
                cost: f64::INFINITY,
                gradient: DVector::zeros(th.len()),
                hessian: DMatrix::zeros(th.len(), th.len()),
            });
        }
        best_cost.set(cost);
        // Forward differences: the Jacobian's columns.
        let mut columns = Vec::with_capacity(th.len());
        for j in 0..th.len() {
            let mut up = th.to_vec();
            up[j] += LOG_STEP;
            let ru = residual_at(&up).ok_or_else(fail)?;
            columns.push(
                ru.iter()
                    .zip(&base)
                    .map(|(u, b)| (u - b) / LOG_STEP)
                    .collect::<Vec<f64>>(),
            );
        }
        let n = th.len();
        let gradient = DVector::from_fn(n, |i, _| dot(&columns[i], &base));
        let hessian = DMatrix::from_fn(n, n, |i, j| dot(&columns[i], &columns[j]));
        Ok(lm::Evaluation {
            cost,
            gradient,
            hessian,
        })
    };
    let settings = lm::LmSettings {
        max_iterations,
        ..REFIT_STOP
    };
    let mut eval = eval;
    let out = lm::minimize(&mut eval, theta0, &lo, &hi, &settings).ok()?;
    Some(Candidate {
        at,
        cost: out.at_end.cost,
        theta: out.theta,
        hessian: out.at_end.hessian,
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The refit with a mode at `peak_hz` hung from the mass that fits best, against the three-mass
/// fit at `theta3` (its weighted cost `cost3`, residual variance `s2`).
#[allow(clippy::too_many_arguments)]
pub(super) fn refit(
    p: &Parameters,
    r: &TimeRecord,
    free: &[ParamName],
    theta3: &[f64],
    sigma: &[f64],
    cost3: f64,
    s2: f64,
    peak_hz: f64,
) -> Option<MissingModeRefit> {
    // Each host a few iterations; the best one to convergence.
    let screened = (0..3)
        .filter_map(|at| {
            let start = start_at(p, theta3, peak_hz, at);
            fit_at(
                p,
                r,
                free,
                theta3,
                sigma,
                peak_hz,
                at,
                &start,
                SCREEN_ITERATIONS,
            )
        })
        .min_by(|a, b| a.cost.total_cmp(&b.cost))?;
    let best = fit_at(
        p,
        r,
        free,
        theta3,
        sigma,
        peak_hz,
        screened.at,
        &screened.theta,
        REFIT_STOP.max_iterations,
    )?;
    let nf = free.len();
    let (m_e, k_e) = (best.theta[nf].exp(), best.theta[nf + 1].exp());
    let chi_square_drop = (2.0 * (cost3 - best.cost) / s2.max(f64::MIN_POSITIVE)).max(0.0);
    let p_value = super::adequacy::chi_square_sf(chi_square_drop, 2.0);
    let residual_count = r.t_s.len() * r.channels.len();
    #[allow(clippy::cast_precision_loss)]
    let s2_refit = 2.0 * best.cost / residual_count.saturating_sub(nf + 2).max(1) as f64;
    let cov = best.hessian.clone().try_inverse();
    // Is the peak gone from the refit's residuals?
    let q = super::model::with_theta(p, free, &best.theta[..nf]);
    let weighted = weighted_residuals(&q, best.at, m_e, k_e, r, sigma)?;
    let n = r.t_s.len();
    let peak_left_ratio = (0..r.channels.len())
        .filter_map(|c| {
            let res: Vec<f64> = weighted[c * n..(c + 1) * n]
                .iter()
                .map(|v| v * sigma[c])
                .collect();
            let (f, psd) = super::adequacy::residual_spectrum(&res, r.dt_s());
            let df = f.get(1).copied().unwrap_or(0.0);
            let near = (2.0 * df).max(0.05 * peak_hz);
            super::adequacy::spectrum_peaks(&f, &psd, &[])
                .into_iter()
                .filter(|pk| (pk.frequency_hz - peak_hz).abs() <= near)
                .map(|pk| pk.ratio_to_median)
                .reduce(f64::max)
        })
        .reduce(f64::max);
    let mut refitted = BTreeMap::new();
    let mut refitted_std_error = BTreeMap::new();
    let mut bias = BTreeMap::new();
    for (j, name) in free.iter().enumerate() {
        let v = best.theta[j].exp();
        refitted.insert(name.as_str().to_owned(), v);
        if let Some(se) = cov
            .as_ref()
            .map(|c| (s2_refit * c[(j, j)]).max(0.0).sqrt() * v)
            .filter(|s| s.is_finite())
        {
            refitted_std_error.insert(name.as_str().to_owned(), se);
        }
        bias.insert(name.as_str().to_owned(), theta3[j].exp() - v);
    }
    Some(MissingModeRefit {
        peak_hz,
        attached_to: ["m1", "m2", "m3"][best.at].to_owned(),
        mass_kg: m_e,
        stiffness_n_per_m: k_e,
        frequency_hz: (k_e / m_e).sqrt() / std::f64::consts::TAU,
        refitted,
        refitted_std_error,
        bias,
        chi_square_drop,
        p_value,
        peak_left_ratio,
        explains: p_value < MISSING_MODE_SIGNIFICANCE && peak_left_ratio.is_none(),
    })
}
