//! Levenberg-Marquardt with box bounds for small nonlinear least-squares problems (Nielsen's damping
//! update, Marquardt's diagonal scaling, steps projected onto the box), on the normal equations the
//! problem accumulates itself so the Jacobian is never stored.
//!
//! Why our own: the `levenberg-marquardt` crate depends on another nalgebra release than this one,
//! which would put a second copy of nalgebra into the wasm. Tested against scipy's `least_squares`
//! (`scripts/calibrate_compare.sh`) and against closed forms in the tests below.

use nalgebra::{DMatrix, DVector};

use crate::error::ModelError;

/// The cost `1/2 sum r^2` at a point and, when asked, `g = J' r` and `H = J' J`.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// `1/2 sum r_i^2`.
    pub cost: f64,
    /// `J' r` (length n).
    pub gradient: DVector<f64>,
    /// `J' J` (n x n).
    pub hessian: DMatrix<f64>,
}

/// Stopping rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmSettings {
    /// Most accepted or rejected steps.
    pub max_iterations: usize,
    /// Stop when the actual and predicted relative cost reductions are both below this.
    pub ftol: f64,
    /// Stop when the step is below `xtol (xtol + |theta|)`.
    pub xtol: f64,
    /// Stop when the scaled projected gradient is below this (the cosine between r and J's columns).
    pub gtol: f64,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            ftol: 1e-15,
            xtol: 1e-12,
            gtol: 1e-12,
        }
    }
}

/// Where the minimisation stopped and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LmOutcome {
    /// The parameters at the end.
    pub theta: Vec<f64>,
    /// The evaluation there (cost, gradient, normal matrix).
    pub at_end: Evaluation,
    /// Steps taken (accepted or not).
    pub iterations: usize,
    /// True if a convergence test passed (not the iteration limit or a damping blow-up).
    pub converged: bool,
    /// Which test stopped it.
    pub reason: &'static str,
    /// True for each parameter that ended on a bound.
    pub at_bound: Vec<bool>,
}

fn clamp(theta: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    theta
        .iter()
        .zip(lo.iter().zip(hi))
        .map(|(t, (l, h))| t.clamp(*l, *h))
        .collect()
}

/// Minimises `1/2 |r(theta)|^2` over `lo <= theta <= hi` from `theta0`. `eval(theta, true)` must
/// return the cost with `J' r` and `J' J`. (A `dyn` closure: one copy of the code serves every
/// caller, which keeps the browser build small.)
pub fn minimize(
    eval: &mut dyn FnMut(&[f64]) -> Result<Evaluation, ModelError>,
    theta0: &[f64],
    lo: &[f64],
    hi: &[f64],
    settings: &LmSettings,
) -> Result<LmOutcome, ModelError> {
    let n = theta0.len();
    if n == 0
        || lo.len() != n
        || hi.len() != n
        || lo
            .iter()
            .zip(hi)
            .any(|(l, h)| l.partial_cmp(h).is_none_or(|o| o.is_gt()))
    {
        return Err(ModelError::Numerical(
            "least squares: the bounds do not match the parameters".to_owned(),
        ));
    }
    let mut theta = clamp(theta0, lo, hi);
    let mut cur = eval(&theta)?;
    if !cur.cost.is_finite() {
        return Err(ModelError::Numerical(
            "least squares: the cost at the start is not finite".to_owned(),
        ));
    }
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let mut iterations = 0;
    let mut converged = false;
    let mut reason = "iteration limit";
    while iterations < settings.max_iterations {
        // Projected gradient: components that push out of the box at a bound do not count.
        let g_proj: Vec<f64> = (0..n)
            .map(|j| {
                let g = cur.gradient[j];
                let at_lo = theta[j] <= lo[j] && g > 0.0;
                let at_hi = theta[j] >= hi[j] && g < 0.0;
                if at_lo || at_hi { 0.0 } else { g }
            })
            .collect();
        let r_norm = (2.0 * cur.cost).sqrt();
        let g_scaled = (0..n)
            .map(|j| {
                let d = cur.hessian[(j, j)].sqrt();
                if d > 0.0 && r_norm > 0.0 {
                    g_proj[j].abs() / (d * r_norm)
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        if g_scaled <= settings.gtol || cur.cost == 0.0 {
            converged = true;
            reason = "gradient";
            break;
        }
        iterations += 1;
        let dmax = (0..n).map(|j| cur.hessian[(j, j)]).fold(0.0, f64::max);
        let diag: Vec<f64> = (0..n)
            .map(|j| cur.hessian[(j, j)].max(1e-12 * dmax).max(f64::MIN_POSITIVE))
            .collect();
        let mut a = cur.hessian.clone();
        for j in 0..n {
            a[(j, j)] += lambda * diag[j];
        }
        let Some(chol) = a.cholesky() else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e30 {
                reason = "the normal equations cannot be solved";
                break;
            }
            continue;
        };
        let step = chol.solve(&(-&cur.gradient));
        let trial: Vec<f64> = clamp(
            &(0..n).map(|j| theta[j] + step[j]).collect::<Vec<_>>(),
            lo,
            hi,
        );
        let delta = DVector::from_iterator(n, (0..n).map(|j| trial[j] - theta[j]));
        let theta_norm = theta.iter().map(|t| t * t).sum::<f64>().sqrt();
        if delta.norm() <= settings.xtol * (settings.xtol + theta_norm) {
            converged = true;
            reason = "step";
            break;
        }
        let predicted = -(cur.gradient.dot(&delta) + 0.5 * delta.dot(&(&cur.hessian * &delta)));
        let next = match eval(&trial) {
            Ok(e) if e.cost.is_finite() => Some(e),
            _ => None,
        };
        match next {
            Some(e) if e.cost < cur.cost && predicted > 0.0 => {
                let actual = cur.cost - e.cost;
                let rho = actual / predicted;
                let small =
                    actual <= settings.ftol * cur.cost && predicted <= settings.ftol * cur.cost;
                theta = trial;
                cur = e;
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                if small {
                    converged = true;
                    reason = "cost";
                    break;
                }
            }
            _ => {
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e30 {
                    // No step decreases the cost: a minimum to rounding.
                    converged = true;
                    reason = "no decrease";
                    break;
                }
            }
        }
    }
    let at_bound = (0..n)
        .map(|j| theta[j] <= lo[j] || theta[j] >= hi[j])
        .collect();
    Ok(LmOutcome {
        theta,
        at_end: cur,
        iterations,
        converged,
        reason,
        at_bound,
    })
}

/// The normal equations of explicit residuals and Jacobian rows (for small problems and tests).
pub fn normal_equations(residuals: &[f64], jacobian_rows: &[Vec<f64>]) -> Evaluation {
    let n = jacobian_rows.first().map_or(0, Vec::len);
    let mut g = DVector::zeros(n);
    let mut h = DMatrix::zeros(n, n);
    for (r, row) in residuals.iter().zip(jacobian_rows) {
        for i in 0..n {
            g[i] += row[i] * r;
            for j in 0..n {
                h[(i, j)] += row[i] * row[j];
            }
        }
    }
    Evaluation {
        cost: 0.5 * residuals.iter().map(|r| r * r).sum::<f64>(),
        gradient: g,
        hessian: h,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Exponential decay y = a exp(-b t) fitted to exact data: the true (a, b) to rounding.
    #[test]
    fn recovers_an_exponential_exactly() {
        let t: Vec<f64> = (0..40).map(|k| f64::from(k) * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.5 * (-1.3 * t).exp()).collect();
        let mut eval = |th: &[f64]| {
            let (a, b) = (th[0], th[1]);
            let r: Vec<f64> = t
                .iter()
                .zip(&y)
                .map(|(t, y)| a * (-b * t).exp() - y)
                .collect();
            let j: Vec<Vec<f64>> = t
                .iter()
                .map(|t| vec![(-b * t).exp(), -a * t * (-b * t).exp()])
                .collect();
            Ok(normal_equations(&r, &j))
        };
        let out = minimize(
            &mut eval,
            &[1.0, 0.2],
            &[-10.0, -10.0],
            &[10.0, 10.0],
            &LmSettings::default(),
        )
        .unwrap();
        assert!(out.converged, "{}", out.reason);
        assert!((out.theta[0] - 2.5).abs() < 1e-10, "{:?}", out.theta);
        assert!((out.theta[1] - 1.3).abs() < 1e-10, "{:?}", out.theta);
    }

    /// A linear problem whose unconstrained minimum lies outside the box: the answer is the box's
    /// projection for a separable problem (x1 at its bound, x2 free).
    #[test]
    fn stops_on_a_bound() {
        let mut eval = |th: &[f64]| {
            let r = vec![th[0] - 5.0, 2.0 * (th[1] + 1.0)];
            let j = vec![vec![1.0, 0.0], vec![0.0, 2.0]];
            Ok(normal_equations(&r, &j))
        };
        let out = minimize(
            &mut eval,
            &[0.0, 0.0],
            &[-1.0, -3.0],
            &[2.0, 3.0],
            &LmSettings::default(),
        )
        .unwrap();
        assert!(out.converged);
        assert!((out.theta[0] - 2.0).abs() < 1e-12, "{:?}", out.theta);
        assert!((out.theta[1] + 1.0).abs() < 1e-9, "{:?}", out.theta);
        assert_eq!(out.at_bound, vec![true, false]);
    }

    /// Rosenbrock as least squares (r = (10 (y - x^2), 1 - x)): the minimum (1, 1) from (-1.2, 1).
    #[test]
    fn solves_rosenbrock() {
        let mut eval = |th: &[f64]| {
            let (x, y) = (th[0], th[1]);
            let r = vec![10.0 * (y - x * x), 1.0 - x];
            let j = vec![vec![-20.0 * x, 10.0], vec![-1.0, 0.0]];
            Ok(normal_equations(&r, &j))
        };
        let out = minimize(
            &mut eval,
            &[-1.2, 1.0],
            &[-5.0, -5.0],
            &[5.0, 5.0],
            &LmSettings::default(),
        )
        .unwrap();
        assert!(out.converged, "{}", out.reason);
        assert!(
            (out.theta[0] - 1.0).abs() < 1e-8 && (out.theta[1] - 1.0).abs() < 1e-8,
            "{:?}",
            out.theta
        );
    }
}
