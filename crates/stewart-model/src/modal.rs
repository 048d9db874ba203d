//! Modal analysis: undamped modes from `K phi = w^2 M phi`, damped eigenvalues of
//! `(lambda^2 M + lambda C + K) u = 0`, the static deflection `K^-1 F` and frequency sensitivities.

use nalgebra::{Complex, Matrix3, SymmetricEigen, Vector3};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::error::ModelError;
use crate::params::{ParamName, Parameters};
use crate::system::{Mat3, damping_matrix, mass_matrix, state_matrices, stiffness_matrix};

/// A complex number for JSON output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComplexValue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<Complex64> for ComplexValue {
    fn from(c: Complex64) -> Self {
        Self { re: c.re, im: c.im }
    }
}

impl From<ComplexValue> for Complex64 {
    fn from(c: ComplexValue) -> Self {
        Complex64::new(c.re, c.im)
    }
}

/// One damped mode: a root of `det(lambda^2 M + lambda C + K) = 0` with Im >= 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DampedMode {
    /// The eigenvalue lambda [rad/s] (for an overdamped mode, the slower real root).
    pub eigenvalue: ComplexValue,
    /// The second real root of an overdamped mode (None when the mode oscillates).
    pub second_real_root: Option<f64>,
    /// `|lambda| / 2 pi` [Hz]
    pub natural_frequency_hz: f64,
    /// `Im lambda / 2 pi` [Hz] (0 when overdamped)
    pub damped_frequency_hz: f64,
    /// `-Re lambda / |lambda|` (> 1 when overdamped)
    pub damping_ratio: f64,
    /// The complex mode shape in x1, x2, x3 order, scaled so its largest entry is 1 + 0j.
    pub shape: [ComplexValue; 3],
}

/// Everything the modal analysis computes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalAnalysis {
    /// Undamped natural frequencies, ascending [Hz].
    pub natural_frequencies_hz: [f64; 3],
    /// The same in rad/s.
    pub natural_frequencies_rad_s: [f64; 3],
    /// Mode shapes (x1, x2, x3), each scaled so its largest-magnitude entry is +1.
    pub mode_shapes: [[f64; 3]; 3],
    /// Mode shapes normalised so `phi' M phi = 1` [1/sqrt(kg)].
    pub mass_normalized_shapes: [[f64; 3]; 3],
    /// Modal masses of the unit-max shapes `phi' M phi` [kg].
    pub modal_masses_kg: [f64; 3],
    /// Damped modes in the order of the undamped modes.
    pub damped: [DampedMode; 3],
    /// Damping ratios in the order of the modes.
    pub damping_ratios: [f64; 3],
    /// Damped natural frequencies in the order of the modes [Hz].
    pub damped_frequencies_hz: [f64; 3],
    /// The static deflection per unit force at m1, `K^-1 e1` [m/N].
    pub static_deflection_m_per_n: [f64; 3],
    /// `d f_i / d p` for mode i and parameter p in [`ParamName::ALL`] order [Hz per SI unit].
    pub frequency_sensitivity: [[f64; 8]; 3],
    /// `(p / f_i) d f_i / d p`: the relative change of f_i per relative change of p.
    pub normalized_sensitivity: [[f64; 8]; 3],
}

impl ModalAnalysis {
    /// Runs the whole analysis on validated parameters.
    pub fn new(p: &Parameters) -> Result<Self, ModelError> {
        p.validate()?;
        let (omega, phi_mass) = undamped_modes(p)?;
        let m = mass_matrix(p);
        let mut mode_shapes = [[0.0; 3]; 3];
        let mut mass_normalized_shapes = [[0.0; 3]; 3];
        let mut modal_masses_kg = [0.0; 3];
        for i in 0..3 {
            let v = phi_mass[i];
            let pivot = v
                .iter()
                .copied()
                .fold(0.0_f64, |acc, x| if x.abs() > acc.abs() { x } else { acc });
            // Fix the sign of the mass-normalised shape too, so both agree.
            let sign = pivot.signum();
            mass_normalized_shapes[i] = [v[0] * sign, v[1] * sign, v[2] * sign];
            mode_shapes[i] = [v[0] / pivot, v[1] / pivot, v[2] / pivot];
            let s = Vector3::from(mode_shapes[i]);
            modal_masses_kg[i] = (s.transpose() * m * s)[0];
        }
        let damped = damped_modes(p, &omega)?;
        let static_deflection_m_per_n = static_deflection(p)?;
        let mut frequency_sensitivity = [[0.0; 8]; 3];
        let mut normalized_sensitivity = [[0.0; 8]; 3];
        for i in 0..3 {
            let v = Vector3::from(mass_normalized_shapes[i]);
            for (j, name) in ParamName::ALL.into_iter().enumerate() {
                // d(w^2)/dp = phi' (dK/dp - w^2 dM/dp) phi, mass-normalised phi.
                let d_w2 = v.dot(&((d_stiffness(name) - d_mass(name) * omega[i] * omega[i]) * v));
                let d_f = d_w2 / (2.0 * omega[i]) / (2.0 * PI);
                frequency_sensitivity[i][j] = d_f;
                normalized_sensitivity[i][j] = d_f * p.get(name) / (omega[i] / (2.0 * PI));
            }
        }
        Ok(Self {
            natural_frequencies_hz: omega.map(|w| w / (2.0 * PI)),
            natural_frequencies_rad_s: omega,
            mode_shapes,
            mass_normalized_shapes,
            modal_masses_kg,
            damping_ratios: damped.map(|d| d.damping_ratio),
            damped_frequencies_hz: damped.map(|d| d.damped_frequency_hz),
            damped,
            static_deflection_m_per_n,
            frequency_sensitivity,
            normalized_sensitivity,
        })
    }

    /// A plain-words description of mode i (0-based) from its shape.
    pub fn describe(&self, i: usize) -> String {
        let Some(s) = self.mode_shapes.get(i) else {
            return String::new();
        };
        let same = |a: f64, b: f64| a * b > 0.0;
        if same(s[0], s[1]) && same(s[1], s[2]) {
            "the whole stack moves together, bouncing on k1 (and k4)".to_owned()
        } else if !same(s[0], s[1]) && s[0].abs() >= 0.05 * s[1].abs().max(s[2].abs()) {
            if same(s[1], s[2]) {
                "m2 (with m3) moves against m1 across the sensors k2".to_owned()
            } else {
                "m1, m2 and m3 alternate: m2 against both neighbours across k2 and k3".to_owned()
            }
        } else {
            "m3 moves against m2 across the crossbeam k3".to_owned()
        }
    }
}

fn d_stiffness(name: ParamName) -> Mat3 {
    let e = |i: usize| Vector3::ith(i, 1.0);
    let outer = |v: Vector3<f64>| v * v.transpose();
    match name {
        ParamName::K1 => outer(e(0)),
        ParamName::K2 => outer(e(0) - e(1)),
        ParamName::K3 => outer(e(1) - e(2)),
        ParamName::K4 => outer(e(2)),
        _ => Mat3::zeros(),
    }
}

fn d_mass(name: ParamName) -> Mat3 {
    let mut m = Mat3::zeros();
    match name {
        ParamName::M1 => m[(0, 0)] = 1.0,
        ParamName::M2 => m[(1, 1)] = 1.0,
        ParamName::M3 => m[(2, 2)] = 1.0,
        _ => {}
    }
    m
}

/// Undamped natural frequencies [rad/s] ascending and mass-normalised shapes, via the symmetric
/// problem `M^-1/2 K M^-1/2 psi = w^2 psi`, `phi = M^-1/2 psi`.
pub fn undamped_modes(p: &Parameters) -> Result<([f64; 3], [[f64; 3]; 3]), ModelError> {
    let m_inv_sqrt = Vector3::new(p.m1_kg, p.m2_kg, p.m3_kg).map(|m| 1.0 / m.sqrt());
    let k = stiffness_matrix(p);
    let a = Mat3::from_fn(|i, j| k[(i, j)] * m_inv_sqrt[i] * m_inv_sqrt[j]);
    let eig = SymmetricEigen::try_new(a, 1e-15, 10_000).ok_or_else(|| {
        ModelError::Numerical("symmetric eigenproblem did not converge".to_owned())
    })?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let mut omega = [0.0; 3];
    let mut shapes = [[0.0; 3]; 3];
    for (slot, &i) in order.iter().enumerate() {
        let w2 = eig.eigenvalues[i];
        if !(w2.is_finite() && w2 > 0.0) {
            return Err(ModelError::Unsolvable(format!(
                "the stiffness matrix is not positive definite (eigenvalue {w2:e})"
            )));
        }
        omega[slot] = w2.sqrt();
        let psi = eig.eigenvectors.column(i);
        shapes[slot] = [0, 1, 2].map(|r| psi[r] * m_inv_sqrt[r]);
    }
    Ok((omega, shapes))
}

/// `K^-1 e1`: the static deflection of each mass per newton at m1 [m/N].
pub fn static_deflection(p: &Parameters) -> Result<[f64; 3], ModelError> {
    let k = stiffness_matrix(p);
    let x = k
        .lu()
        .solve(&Vector3::new(1.0, 0.0, 0.0))
        .ok_or_else(|| ModelError::Unsolvable("the stiffness matrix is singular".to_owned()))?;
    if x.iter().all(|v| v.is_finite()) {
        Ok([x[0], x[1], x[2]])
    } else {
        Err(ModelError::Unsolvable(
            "the static deflection is not finite".to_owned(),
        ))
    }
}

type CMat3 = Matrix3<Complex64>;

/// `Q(lambda) = lambda^2 M + lambda C + K`.
fn pencil(m: &Mat3, c: &Mat3, k: &Mat3, lambda: Complex64) -> CMat3 {
    CMat3::from_fn(|i, j| lambda * lambda * m[(i, j)] + lambda * c[(i, j)] + k[(i, j)])
}

/// Polishes an eigenvalue of the quadratic pencil by Newton's method on det Q:
/// `lambda <- lambda - 1 / tr(Q^-1 Q')`, `Q' = 2 lambda M + C`.
fn polish(m: &Mat3, c: &Mat3, k: &Mat3, mut lambda: Complex64) -> Complex64 {
    for _ in 0..30 {
        let q = pencil(m, c, k, lambda);
        let dq = CMat3::from_fn(|i, j| lambda * 2.0 * m[(i, j)] + c[(i, j)]);
        let Some(q_inv) = q.try_inverse() else {
            return lambda; // exactly singular: lambda is an eigenvalue
        };
        let tr = (q_inv * dq).trace();
        if !(tr.re.is_finite() && tr.im.is_finite()) || tr.norm() == 0.0 {
            return lambda;
        }
        let step = Complex64::new(1.0, 0.0) / tr;
        let next = lambda - step;
        if !(next.re.is_finite() && next.im.is_finite()) {
            return lambda;
        }
        lambda = next;
        if step.norm() <= 1e-15 * lambda.norm() {
            break;
        }
    }
    lambda
}

/// A null vector of the rank-2 3x3 matrix Q: the (bilinear) cross product of its two most independent rows.
fn null_vector(q: &CMat3) -> [Complex64; 3] {
    let row = |i: usize| [q[(i, 0)], q[(i, 1)], q[(i, 2)]];
    let cross = |a: [Complex64; 3], b: [Complex64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |v: &[Complex64; 3]| v.iter().map(|c| c.norm_sqr()).sum::<f64>();
    let candidates = [
        cross(row(0), row(1)),
        cross(row(0), row(2)),
        cross(row(1), row(2)),
    ];
    let mut best = candidates[0];
    for c in candidates {
        if norm(&c) > norm(&best) {
            best = c;
        }
    }
    best
}

fn damped_modes(p: &Parameters, omega: &[f64; 3]) -> Result<[DampedMode; 3], ModelError> {
    let (m, c, k) = (mass_matrix(p), damping_matrix(p), stiffness_matrix(p));
    let (mut a, _) = state_matrices(p);
    // Balance the first-order matrix: state (x, v / w_ref) keeps both blocks of similar size.
    let w_ref = omega[2].max(1e-12);
    for i in 0..3 {
        a[(i, i + 3)] *= w_ref;
        for j in 0..3 {
            a[(i + 3, j)] /= w_ref;
        }
    }
    let eigen: Vec<Complex64> = if p.c1_n_s_per_m == 0.0 {
        // Undamped: the eigenvalues are exactly +-j w.
        omega
            .iter()
            .flat_map(|&w| [Complex64::new(0.0, w), Complex64::new(0.0, -w)])
            .collect()
    } else {
        let schur = nalgebra::Schur::try_new(a, 1e-15, 100_000).ok_or_else(|| {
            ModelError::Numerical("the damped eigenvalue iteration did not converge".to_owned())
        })?;
        schur
            .complex_eigenvalues()
            .iter()
            .map(|l: &Complex<f64>| polish(&m, &c, &k, Complex64::new(l.re, l.im)))
            .collect()
    };
    if eigen
        .iter()
        .any(|l| !(l.re.is_finite() && l.im.is_finite()))
    {
        return Err(ModelError::Numerical(
            "a damped eigenvalue is not finite".to_owned(),
        ));
    }
    // Oscillating modes: one of each conjugate pair. Overdamped modes: pairs of real roots.
    let scale = omega[2];
    let mut modes: Vec<(Complex64, Option<f64>)> = eigen
        .iter()
        .filter(|l| l.im > 1e-12 * scale)
        .map(|&l| (l, None))
        .collect();
    let mut reals: Vec<f64> = eigen
        .iter()
        .filter(|l| l.im.abs() <= 1e-12 * scale)
        .map(|l| l.re)
        .collect();
    reals.sort_by(|a, b| b.total_cmp(a)); // slowest (closest to 0) first
    for pair in reals.chunks(2) {
        if let [a, b] = pair {
            modes.push((Complex64::new(*a, 0.0), Some(*b)));
        }
    }
    if modes.len() != 3 {
        return Err(ModelError::Numerical(format!(
            "expected 3 damped modes, found {} (eigenvalues {eigen:?})",
            modes.len()
        )));
    }
    let wn = |(l, second): &(Complex64, Option<f64>)| match second {
        None => l.norm(),
        Some(b) => (l.re * b).abs().sqrt(),
    };
    modes.sort_by(|x, y| wn(x).total_cmp(&wn(y)));
    let mut out = [DampedMode {
        eigenvalue: ComplexValue { re: 0.0, im: 0.0 },
        second_real_root: None,
        natural_frequency_hz: 0.0,
        damped_frequency_hz: 0.0,
        damping_ratio: 0.0,
        shape: [ComplexValue { re: 0.0, im: 0.0 }; 3],
    }; 3];
    for (slot, mode) in modes.iter().enumerate() {
        let (lambda, second) = *mode;
        let w_n = wn(mode);
        let zeta = match second {
            None => -lambda.re / w_n,
            Some(b) => -(lambda.re + b) / (2.0 * w_n),
        };
        let v = null_vector(&pencil(&m, &c, &k, lambda));
        let pivot = v.iter().copied().fold(Complex64::new(0.0, 0.0), |acc, x| {
            if x.norm() > acc.norm() { x } else { acc }
        });
        let shape = if pivot.norm() > 0.0 {
            v.map(|x| ComplexValue::from(x / pivot))
        } else {
            [ComplexValue { re: 0.0, im: 0.0 }; 3]
        };
        out[slot] = DampedMode {
            eigenvalue: lambda.into(),
            second_real_root: second,
            natural_frequency_hz: w_n / (2.0 * PI),
            damped_frequency_hz: lambda.im.max(0.0) / (2.0 * PI),
            damping_ratio: zeta,
            shape,
        };
    }
    Ok(out)
}

/// All six eigenvalues of the first-order system (both members of each conjugate pair) [rad/s].
pub fn poles(p: &Parameters) -> Result<Vec<Complex64>, ModelError> {
    let modal = ModalAnalysis::new(p)?;
    let mut out = Vec::with_capacity(6);
    for d in modal.damped {
        let l: Complex64 = d.eigenvalue.into();
        match d.second_real_root {
            None => {
                out.push(l);
                out.push(l.conj());
            }
            Some(b) => {
                out.push(l);
                out.push(Complex64::new(b, 0.0));
            }
        }
    }
    Ok(out)
}
