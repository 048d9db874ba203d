//! Stability of the latched loop: the sampled-data closed loop with the delay as a shift register, its characteristic polynomial, spectral radius and critical delay.
//!
//! With the contact latched everything is linear. Over one control period the plant state
//! `x` (vehicle and, for the platform, the structure plus the last vehicle velocity) evolves as
//! `x_(k+1) = Phi x_k + G1 u_(k-n-1) + G2 u_(k-n)`, where `u_j` is the force sample taken at the
//! start of period j and the delay is `n T + frac`: the sample `u_(k-n-1)` is held over
//! `[0, frac)` and `u_(k-n)` over `[frac, T)` (exact for fractional delays). The sample is
//! `u_k = C x_k`. With the register `u_(k-1) .. u_(k-n-1)` the closed loop is a matrix of size
//! `dim x + n + 1`; its characteristic polynomial is
//! `P(z) = z^(n+1) det(zI - Phi) - C adj(zI - Phi) (G1 + z G2)` (Faddeev-LeVerrier on a
//! balanced `Phi`), and the Schur-Cohn recursion decides in O(degree^2) whether every root lies
//! inside a circle of radius r; the spectral radius is the smallest such r (bisection).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::engine::{balance, balancing_scales, unbalance};
use super::run::{
    PlatformGains, ServoModel, compensation_row, platform_layout, platform_matrices, small_matrices,
};
use super::settings::{DockingSettings, Facility, MAX_DELAY_SAMPLES};
use crate::error::ModelError;
use crate::params::Parameters;

/// The largest delay the critical-delay search looks at [s] (also at most
/// `MAX_DELAY_SAMPLES` control periods).
pub const CRITICAL_DELAY_SEARCH_S: f64 = 1.0;

/// Loops up to this size (`dim x + delay periods + 1`) get their eigenvalues directly.
pub const DIRECT_EIGEN_MAX_SIZE: usize = 160;

/// The latched loop's stability figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatchedStability {
    /// The largest modulus of the closed loop's eigenvalues per control period (for the ideal
    /// facility: `exp(max Re(s) T)` of the latched contact itself).
    pub spectral_radius: f64,
    /// `spectral_radius < 1`.
    pub stable: bool,
    /// The smallest delay that makes the loop unstable [s]; `None` when none is found up to
    /// `searched_up_to_s` (and always for the ideal facility, which has no loop).
    pub critical_delay_s: Option<f64>,
    /// The end of the critical-delay search [s].
    pub searched_up_to_s: f64,
}

/// The latched loop over one control period (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct LatchedLoop {
    /// `Phi` (balanced: positions divided by the control period).
    pub phi: DMatrix<f64>,
    /// `G1`: the effect of the sample held over `[0, frac)`.
    pub g1: DVector<f64>,
    /// `G2`: the effect of the sample held over `[frac, T)`.
    pub g2: DVector<f64>,
    /// `C`: the force sample as a function of the state.
    pub c: DVector<f64>,
    /// Whole control periods of delay.
    pub delay_periods: usize,
}

impl LatchedLoop {
    /// The loop of the `delay` or `platform` facility with the contact latched.
    pub fn new(params: &Parameters, settings: &DockingSettings) -> Result<Self, ModelError> {
        params.validate()?;
        settings.validate()?;
        match settings.facility {
            Facility::Platform => platform_loop(params, settings),
            Facility::Delay | Facility::Ideal => Ok(delay_loop(settings)),
        }
    }

    /// The characteristic polynomial's coefficients, lowest power first.
    pub fn characteristic_polynomial(&self) -> Vec<f64> {
        let m = self.phi.nrows();
        let n = self.delay_periods;
        let (d, adj) = leverrier(&self.phi);
        let mut p = vec![0.0; n + 2 + m];
        for (i, di) in d.iter().enumerate() {
            p[i + n + 1] += di;
        }
        // adj(zI - Phi) = sum_k M_k z^(m-k), k = 1..m.
        for (k, mk) in adj.iter().enumerate() {
            let power = m - (k + 1);
            let cm = mk.transpose() * &self.c;
            p[power] -= cm.dot(&self.g1);
            p[power + 1] -= cm.dot(&self.g2);
        }
        p
    }

    /// The closed loop as an explicit matrix on `(x_k, u_(k-1), .., u_(k-n-1))`, for checking
    /// the polynomial route (size `dim x + n + 1`; at most 2000).
    pub fn augmented_matrix(&self) -> Result<DMatrix<f64>, ModelError> {
        let m = self.phi.nrows();
        let n = self.delay_periods;
        let size = m + n + 1;
        if size > 2000 {
            return Err(ModelError::TooLarge {
                what: "latched loop matrix size".to_owned(),
                requested: format!("{size}"),
                limit: "2000".to_owned(),
            });
        }
        let mut a = DMatrix::zeros(size, size);
        a.view_mut((0, 0), (m, m)).copy_from(&self.phi);
        // u_(k-n-1) sits at register slot n; u_(k-n) at slot n-1, or is u_k = C x_k when n = 0.
        for i in 0..m {
            a[(i, m + n)] += self.g1[i];
            if n >= 1 {
                a[(i, m + n - 1)] += self.g2[i];
            } else {
                for j in 0..m {
                    a[(i, j)] += self.g2[i] * self.c[j];
                }
            }
        }
        for j in 0..m {
            a[(m, j)] = self.c[j];
        }
        for r in 1..=n {
            a[(m + r, m + r - 1)] = 1.0;
        }
        Ok(a)
    }

    /// The size of the closed loop's matrix, `dim x + n + 1`.
    pub fn size(&self) -> usize {
        self.phi.nrows() + self.delay_periods + 1
    }

    /// The eigenvalues' largest modulus from the explicit matrix (small loops only).
    fn direct_radius(&self) -> Option<f64> {
        if self.size() > DIRECT_EIGEN_MAX_SIZE {
            return None;
        }
        let a = self.augmented_matrix().ok()?;
        let rho = a
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0f64, f64::max);
        rho.is_finite().then_some(rho)
    }

    /// Whether every closed-loop eigenvalue has modulus below 1: the Schur-Cohn test at radii
    /// `1 -+ 1e-7`; only when they disagree (an eigenvalue within 1e-7 of the unit circle) do the
    /// explicit matrix's eigenvalues decide (when the loop is small enough).
    pub fn is_stable(&self) -> bool {
        let p = self.characteristic_polynomial();
        let mut work = Vec::new();
        let inside_smaller = roots_inside(&p, 1.0 - 1e-7, &mut work);
        let inside_larger = roots_inside(&p, 1.0 + 1e-7, &mut work);
        if inside_smaller == inside_larger {
            return inside_smaller;
        }
        match self.direct_radius() {
            Some(rho) => rho < 1.0,
            None => roots_inside(&p, 1.0, &mut work),
        }
    }

    /// The spectral radius of the closed loop: from the explicit matrix's eigenvalues up to
    /// size `DIRECT_EIGEN_MAX_SIZE`, else by bisection on the Schur-Cohn test of the
    /// characteristic polynomial (whose coefficients lose accuracy when the loop changes the
    /// state by less than about 1e-8 per period, i.e. slow contacts at control rates above
    /// about 10 kHz).
    pub fn spectral_radius(&self) -> f64 {
        self.direct_radius()
            .unwrap_or_else(|| spectral_radius_of(&self.characteristic_polynomial()))
    }

    /// The spectral radius by the polynomial route alone (for checking it).
    pub fn spectral_radius_by_polynomial(&self) -> f64 {
        spectral_radius_of(&self.characteristic_polynomial())
    }
}

/// The spectral radius of a polynomial's roots (coefficients lowest power first).
pub fn spectral_radius_of(p: &[f64]) -> f64 {
    let mut work = Vec::new();
    let mut hi = 1.0;
    let mut doublings = 0;
    while !roots_inside(p, hi, &mut work) {
        hi *= 2.0;
        doublings += 1;
        if doublings > 60 {
            return f64::INFINITY;
        }
    }
    let mut lo = if hi > 1.0 { 0.5 * hi } else { 0.0 };
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if roots_inside(p, mid, &mut work) {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    hi
}

/// Schur-Cohn: whether every root of `p` (lowest power first) has modulus below `r`.
pub fn roots_inside(p: &[f64], r: f64, work: &mut Vec<f64>) -> bool {
    // Drop exact zero leading coefficients.
    let mut deg = p.len();
    while deg > 0 && p[deg - 1] == 0.0 {
        deg -= 1;
    }
    if deg <= 1 {
        return true;
    }
    // q_i = p_i r^i, scaled through logarithms (huge degrees overflow r^i).
    let lr = r.ln();
    let mut top = f64::NEG_INFINITY;
    for (i, &c) in p.iter().take(deg).enumerate() {
        if c != 0.0 {
            #[allow(clippy::cast_precision_loss)]
            let e = c.abs().ln() + i as f64 * lr;
            top = top.max(e);
        }
    }
    work.clear();
    for (i, &c) in p.iter().take(deg).enumerate() {
        if c == 0.0 {
            work.push(0.0);
        } else {
            #[allow(clippy::cast_precision_loss)]
            let e = c.abs().ln() + i as f64 * lr - top;
            work.push(c.signum() * e.exp());
        }
    }
    let mut next = vec![0.0; deg];
    let mut m = deg - 1;
    while m > 0 {
        let a0 = work[0];
        let am = work[m];
        // NaN compares false: not inside.
        if a0.abs() >= am.abs() || a0.is_nan() || am.is_nan() {
            return false;
        }
        // (am p(z) - a0 p*(z)) / z, p*(z) = z^m p(1/z).
        let mut big = 0.0_f64;
        for i in 0..m {
            let v = am * work[i + 1] - a0 * work[m - 1 - i];
            next[i] = v;
            big = big.max(v.abs());
        }
        if !(big > 0.0 && big.is_finite()) {
            return false;
        }
        for i in 0..m {
            work[i] = next[i] / big;
        }
        m -= 1;
    }
    true
}

/// Faddeev-LeVerrier: the characteristic polynomial `det(zI - A)` (lowest power first) and the
/// matrices `M_1 .. M_m` with `adj(zI - A) = sum_k M_k z^(m-k)`.
fn leverrier(a: &DMatrix<f64>) -> (Vec<f64>, Vec<DMatrix<f64>>) {
    let m = a.nrows();
    let eye = DMatrix::<f64>::identity(m, m);
    let mut coeffs = vec![0.0; m + 1];
    coeffs[m] = 1.0;
    let mut mk = eye.clone();
    let mut terms = Vec::with_capacity(m);
    for k in 1..=m {
        let am = a * &mk;
        #[allow(clippy::cast_precision_loss)]
        let ck = -am.trace() / k as f64;
        coeffs[m - k] = ck;
        terms.push(mk);
        mk = am + &eye * ck;
    }
    (coeffs, terms)
}

/// Splits the period at the delay's fraction: the lengths of `[0, frac)` and `[frac, T)`.
fn pieces(settings: &DockingSettings) -> (usize, f64, f64) {
    let t = settings.control_period_s();
    let (n, frac) = settings.delay_split();
    (n, frac, t - frac)
}

fn delay_loop(settings: &DockingSettings) -> LatchedLoop {
    let t = settings.control_period_s();
    let (n, h1, h2) = pieces(settings);
    let a = small_matrices(settings, false)[2];
    let prop = |h: f64| {
        let e = (a * h).exp();
        // Balanced: position / T.
        let phi =
            DMatrix::from_row_slice(2, 2, &[e[(0, 0)], e[(0, 1)] / t, e[(1, 0)] * t, e[(1, 1)]]);
        let g = DVector::from_vec(vec![e[(0, 3)] / t, e[(1, 3)]]);
        (phi, g)
    };
    let (phi1, g1) = prop(h1);
    let (phi2, g2) = prop(h2);
    let c = DVector::from_vec(vec![
        settings.contact_stiffness_n_per_m * t,
        settings.contact_damping_n_s_per_m,
    ]);
    LatchedLoop {
        phi: &phi2 * &phi1,
        g1: &phi2 * &g1,
        g2,
        c,
        delay_periods: n,
    }
}

fn platform_loop(
    params: &Parameters,
    settings: &DockingSettings,
) -> Result<LatchedLoop, ModelError> {
    let t = settings.control_period_s();
    let (n, h1, h2) = pieces(settings);
    let matrices = platform_matrices(params, settings);
    let a = matrices[2];
    let layout = platform_layout(params, settings.contact_mass);
    let d = balancing_scales(&matrices, &layout);
    let a_balanced = balance(&a, &d);
    let servo = ServoModel::new(params, settings)?;
    let gains = PlatformGains::new(params, settings, &servo, layout.xc - 2);
    // Scale: positions (p, x1, x2, x3) divided by T.
    let scale = [t, 1.0, t, t, t, 1.0, 1.0, 1.0, 1.0];
    let prop = |h: f64| -> Result<(DMatrix<f64>, DVector<f64>, DVector<f64>), ModelError> {
        let ah = a_balanced * h;
        crate::simulation::check_exponent_norm(ah.norm(), h)?;
        let e = unbalance(&ah.exp(), &d);
        let mut phi = DMatrix::zeros(9, 9);
        let mut gu = DVector::zeros(9);
        let mut ga = DVector::zeros(9);
        for i in 0..8 {
            for j in 0..8 {
                phi[(i, j)] = e[(i, j)] * scale[j] / scale[i];
            }
            gu[i] = e[(i, 9)] / scale[i];
            ga[i] = e[(i, 10)] / scale[i];
        }
        Ok((phi, gu, ga))
    };
    let (phi1, gu1, ga1) = prop(h1)?;
    let (phi2, gu2, ga2) = prop(h2)?;
    // The actuator law on the scaled state (x_0..x_7, v_prev).
    let mut kf = DVector::zeros(9);
    kf[0] = gains.fa_p * t;
    kf[1] = gains.fa_v + gains.fa_a / t;
    kf[2] = gains.fa_x1 * t;
    kf[5] = gains.fa_v1;
    kf[8] = -gains.fa_a / t;
    let gfa = &phi2 * &ga1 + &ga2;
    let mut phi = &phi2 * &phi1;
    // The last velocity: row 8 <- v.
    for i in 0..9 {
        phi[(8, i)] = 0.0;
    }
    phi[(8, 1)] = 1.0;
    for i in 0..8 {
        for j in 0..9 {
            phi[(i, j)] += gfa[i] * kf[j];
        }
    }
    let mut g1 = &phi2 * &gu1;
    g1[8] = 0.0;
    let mut g2 = gu2;
    g2[8] = 0.0;
    // The tared, optionally compensated sensor: k2 (x1 - x2) - (m2 x2'' + m3 x3'' + k4 x3).
    let mut c = DVector::zeros(9);
    c[2] = params.k2_n_per_m * t;
    c[3] = -params.k2_n_per_m * t;
    if settings.sensor_compensation {
        let row = compensation_row(params, &a);
        for j in 0..8 {
            c[j] -= row[j] * scale[j];
        }
    }
    Ok(LatchedLoop {
        phi,
        g1,
        g2,
        c,
        delay_periods: n,
    })
}

/// The ideal facility's latched contact sampled at the control period: `exp(max Re(s) T)`.
fn ideal_radius(settings: &DockingSettings) -> f64 {
    let m = settings.vehicle_mass_kg;
    let (k, c) = (
        settings.contact_stiffness_n_per_m,
        settings.contact_damping_n_s_per_m,
    );
    let b = c / m;
    let disc = b * b - 4.0 * k / m;
    let re = if disc < 0.0 {
        -0.5 * b
    } else {
        0.5 * (-b + disc.sqrt())
    };
    (re * settings.control_period_s()).exp()
}

/// Whether the latched loop of `settings.facility` is stable (one Schur-Cohn test: what a map
/// cell needs).
pub fn latched_loop_stable(
    params: &Parameters,
    settings: &DockingSettings,
) -> Result<bool, ModelError> {
    if settings.facility == Facility::Ideal {
        settings.validate()?;
        return Ok(ideal_radius(settings) < 1.0);
    }
    Ok(LatchedLoop::new(params, settings)?.is_stable())
}

/// The spectral radius, stability and critical delay of the latched loop of `settings.facility`.
///
/// The critical delay: the loop is checked at delay 0 and on a geometric grid (ratio 1.05)
/// from a quarter control period up to `min(1 s, MAX_DELAY_SAMPLES periods)`; the first unstable
/// grid point is bisected against the last stable one to 1e-12 s (or 1e-10 relative). An
/// instability window narrower than the grid's 5 % spacing can be missed.
pub fn latched_stability(
    params: &Parameters,
    settings: &DockingSettings,
) -> Result<LatchedStability, ModelError> {
    params.validate()?;
    settings.validate()?;
    let period = settings.control_period_s();
    #[allow(clippy::cast_precision_loss)]
    let limit = CRITICAL_DELAY_SEARCH_S.min(MAX_DELAY_SAMPLES as f64 * period * (1.0 - 1e-9));
    if settings.facility == Facility::Ideal {
        let rho = ideal_radius(settings);
        return Ok(LatchedStability {
            spectral_radius: rho,
            stable: rho < 1.0,
            critical_delay_s: None,
            searched_up_to_s: 0.0,
        });
    }
    let lp = LatchedLoop::new(params, settings)?;
    let rho = lp.spectral_radius();
    let critical = critical_delay(params, settings, limit)?;
    Ok(LatchedStability {
        spectral_radius: rho,
        stable: rho < 1.0,
        critical_delay_s: critical,
        searched_up_to_s: limit,
    })
}

fn stable_at(
    params: &Parameters,
    settings: &DockingSettings,
    delay: f64,
) -> Result<bool, ModelError> {
    let s = DockingSettings {
        delay_s: delay,
        ..*settings
    };
    Ok(LatchedLoop::new(params, &s)?.is_stable())
}

fn critical_delay(
    params: &Parameters,
    settings: &DockingSettings,
    limit: f64,
) -> Result<Option<f64>, ModelError> {
    if !stable_at(params, settings, 0.0)? {
        return Ok(Some(0.0));
    }
    let mut lo = 0.0;
    let mut d = 0.25 * settings.control_period_s();
    let hi = loop {
        if d > limit {
            if lo < limit && !stable_at(params, settings, limit)? {
                break limit;
            }
            return Ok(None);
        }
        if !stable_at(params, settings, d)? {
            break d;
        }
        lo = d;
        d *= 1.05;
    };
    let mut hi = hi;
    for _ in 0..80 {
        if hi - lo <= 1e-12_f64.max(1e-10 * hi) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if stable_at(params, settings, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(hi))
}
