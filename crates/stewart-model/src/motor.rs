//! The actuator motor's transfer function (the paper's Table III) and rational transfer functions in
//! general: poles, zeros, frequency response, state space and exact (first-order-hold) simulation.
//!
//! `T(s) = (a3 s^3 + a2 s^2 + a1 s + a0) / ((b3 s^3 + b2 s^2 + b1 s + b0) s)`. The paper prints
//! `b3 s` as the denominator's linear term; `b1 s` is meant (b3 = 1 is the leading coefficient).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::modal::ComplexValue;

/// Table III numerator coefficients a0..a3 (ascending powers of s).
pub const TABLE_III_A: [f64; 4] = [3.789479e5, 8.5989e3, -17.6187, 1.87467e-2];
/// Table III denominator coefficients b0..b3 (ascending powers of s), before the extra factor s.
pub const TABLE_III_B: [f64; 4] = [4.17849e4, 3.34462e4, 788.3805, 1.0];

/// A rational transfer function `num(s) / den(s)`, coefficients in descending powers of s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Numerator, highest power first.
    pub num: Vec<f64>,
    /// Denominator, highest power first.
    pub den: Vec<f64>,
}

/// A state-space model `x' = A x + B u`, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// n x n
    pub a: DMatrix<f64>,
    /// n x 1
    pub b: DVector<f64>,
    /// 1 x n (stored as a vector)
    pub c: DVector<f64>,
    /// feed-through
    pub d: f64,
}

impl TransferFunction {
    /// The motor of Table III (torque [N m] to encoder position).
    pub fn table_iii() -> Self {
        let a = TABLE_III_A;
        let b = TABLE_III_B;
        Self {
            num: vec![a[3], a[2], a[1], a[0]],
            den: vec![b[3], b[2], b[1], b[0], 0.0],
        }
    }

    /// Checks coefficients: finite, non-empty, a non-zero leading denominator term, proper.
    pub fn validate(&self) -> Result<(), ModelError> {
        let trimmed_num = trim_leading(&self.num);
        let trimmed_den = trim_leading(&self.den);
        if self.num.iter().chain(&self.den).any(|c| !c.is_finite()) {
            return Err(ModelError::parse(
                "transfer function",
                "every coefficient must be finite",
            ));
        }
        if trimmed_den.is_empty() {
            return Err(ModelError::parse(
                "transfer function",
                "the denominator is zero",
            ));
        }
        if trimmed_num.len() > trimmed_den.len() {
            return Err(ModelError::parse(
                "transfer function",
                "the numerator's degree exceeds the denominator's (not proper)",
            ));
        }
        Ok(())
    }

    /// `H(s)` at a complex s (Horner evaluation of both polynomials).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        horner(&self.num, s) / horner(&self.den, s)
    }

    /// `H(j 2 pi f)` for each frequency [Hz].
    pub fn frequency_response(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        frequency_hz
            .iter()
            .map(|f| self.eval(Complex64::new(0.0, 2.0 * std::f64::consts::PI * f)))
            .collect()
    }

    /// The roots of the denominator [rad/s].
    pub fn poles(&self) -> Result<Vec<Complex64>, ModelError> {
        roots(&self.den)
    }

    /// The roots of the numerator [rad/s].
    pub fn zeros(&self) -> Result<Vec<Complex64>, ModelError> {
        roots(&self.num)
    }

    /// The controllable canonical state-space realisation.
    pub fn state_space(&self) -> Result<StateSpace, ModelError> {
        self.validate()?;
        let den = trim_leading(&self.den);
        let lead = den[0];
        let n = den.len() - 1;
        let mut num = vec![0.0; n + 1];
        let tn = trim_leading(&self.num);
        num[n + 1 - tn.len()..].copy_from_slice(tn);
        let den: Vec<f64> = den.iter().map(|c| c / lead).collect();
        let num: Vec<f64> = num.iter().map(|c| c / lead).collect();
        let d = num[0];
        // y = d u + sum (num_i - d den_i) s^(n-i) / den
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] = -den[n - j];
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = DVector::from_fn(n, |j, _| num[n - j] - d * den[n - j]);
        Ok(StateSpace { a, b, c, d })
    }
}

fn trim_leading(c: &[f64]) -> &[f64] {
    let first = c.iter().position(|v| *v != 0.0).unwrap_or(c.len());
    &c[first..]
}

fn horner(c: &[f64], s: Complex64) -> Complex64 {
    c.iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &x| acc * s + x)
}

fn horner_derivative(c: &[f64], s: Complex64) -> Complex64 {
    let n = c.len();
    let mut acc = Complex64::new(0.0, 0.0);
    for (i, &x) in c.iter().enumerate().take(n.saturating_sub(1)) {
        #[allow(clippy::cast_precision_loss)]
        let power = (n - 1 - i) as f64;
        acc = acc * s + x * power;
    }
    acc
}

/// The roots of a polynomial (descending coefficients): eigenvalues of the companion matrix,
/// polished by Newton's method; exact zeros at the origin from trailing zero coefficients.
pub fn roots(coefficients: &[f64]) -> Result<Vec<Complex64>, ModelError> {
    if coefficients.iter().any(|c| !c.is_finite()) {
        return Err(ModelError::parse(
            "polynomial",
            "every coefficient must be finite",
        ));
    }
    let c = trim_leading(coefficients);
    if c.len() <= 1 {
        return Ok(Vec::new());
    }
    let trailing = c.iter().rev().take_while(|v| **v == 0.0).count();
    let core = &c[..c.len() - trailing];
    let mut out = vec![Complex64::new(0.0, 0.0); trailing];
    let n = core.len() - 1;
    if n == 0 {
        return Ok(out);
    }
    let lead = core[0];
    let mut comp = DMatrix::zeros(n, n);
    for j in 0..n {
        comp[(0, j)] = -core[j + 1] / lead;
    }
    for i in 1..n {
        comp[(i, i - 1)] = 1.0;
    }
    let schur = nalgebra::Schur::try_new(comp, 1e-15, 100_000).ok_or_else(|| {
        ModelError::Numerical("polynomial root iteration did not converge".to_owned())
    })?;
    for l in schur.complex_eigenvalues().iter() {
        let mut z = Complex64::new(l.re, l.im);
        for _ in 0..20 {
            let d = horner_derivative(core, z);
            if d.norm() == 0.0 {
                break;
            }
            let step = horner(core, z) / d;
            if !(step.re.is_finite() && step.im.is_finite()) {
                break;
            }
            z -= step;
            if step.norm() <= 1e-15 * z.norm().max(1e-300) {
                break;
            }
        }
        out.push(z);
    }
    out.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
    Ok(out)
}

impl StateSpace {
    /// The order n.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// Exact response to an input sampled every `dt` and held linearly between samples
    /// (first-order hold), from a zero state. One output per input sample.
    pub fn simulate_foh(&self, u: &[f64], dt_s: f64) -> Result<Vec<f64>, ModelError> {
        if let Some(k) = u.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::out_of_range(
                format!("input sample {}", k + 1),
                u[k],
                "a finite number",
            ));
        }
        self.simulate_oversampled(|k| u[k], u.len(), dt_s, 1)
    }

    /// Exact response to the input `u(t)` sampled `substeps` times per output interval `dt` and
    /// held linearly between those sub-samples, from a zero state: the output at each of the
    /// `samples` instants `k dt`. With many substeps this approaches the response to the
    /// continuous input (the hold's error falls as `(pi f dt / substeps)^2 / 3`). The input is
    /// asked for sub-steps 0, 1, 2, ... in order, once each.
    pub fn simulate_oversampled(
        &self,
        mut input_at_substep: impl FnMut(usize) -> f64,
        samples: usize,
        dt_s: f64,
        substeps: usize,
    ) -> Result<Vec<f64>, ModelError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ModelError::out_of_range(
                "dt",
                dt_s,
                "a time greater than 0 s",
            ));
        }
        let m = substeps.max(1);
        #[allow(clippy::cast_precision_loss)]
        let h = dt_s / m as f64;
        let n = self.order();
        // exp([[A, B, 0], [0, 0, 1/h], [0, 0, 0]] h) = [[Phi, G0, G1], ...]:
        // x+ = Phi x + G0 u_k + G1 (u_k+1 - u_k).
        let mut big = DMatrix::zeros(n + 2, n + 2);
        big.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        big.view_mut((0, n), (n, 1)).copy_from(&(&self.b * h));
        big[(n, n + 1)] = 1.0;
        crate::simulation::check_exponent_norm(big.norm(), h)?;
        let e = big.exp();
        let phi = e.view((0, 0), (n, n)).into_owned();
        let g0 = e.view((0, n), (n, 1)).column(0).into_owned();
        let g1 = e.view((0, n + 1), (n, 1)).column(0).into_owned();
        if phi
            .iter()
            .chain(g0.iter())
            .chain(g1.iter())
            .any(|v| !v.is_finite())
        {
            return Err(ModelError::Numerical(
                "the discretised motor model is not finite".to_owned(),
            ));
        }
        // Flat row-major copies: the step loop runs millions of times for a chirp test, and
        // plain slices are several times faster than dynamic-matrix calls at this size.
        let phi_rows: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| phi[(r, c)])
            .collect();
        let g0: Vec<f64> = g0.iter().copied().collect();
        let g1: Vec<f64> = g1.iter().copied().collect();
        let c_out: Vec<f64> = self.c.iter().copied().collect();
        let mut x = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut y = Vec::with_capacity(samples);
        let mut u_now = if samples > 0 {
            input_at_substep(0)
        } else {
            0.0
        };
        for k in 0..samples {
            if !u_now.is_finite() {
                return Err(ModelError::out_of_range(
                    format!("input at sample {}", k + 1),
                    u_now,
                    "a finite number",
                ));
            }
            y.push(c_out.iter().zip(&x).map(|(c, v)| c * v).sum::<f64>() + self.d * u_now);
            if k + 1 < samples {
                for j in 0..m {
                    let u_next = input_at_substep(k * m + j + 1);
                    let du = u_next - u_now;
                    for (r, out) in next.iter_mut().enumerate() {
                        let row = &phi_rows[r * n..(r + 1) * n];
                        *out = row.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>()
                            + g0[r] * u_now
                            + g1[r] * du;
                    }
                    std::mem::swap(&mut x, &mut next);
                    u_now = u_next;
                }
            }
        }
        Ok(y)
    }
}

/// Everything the CLI and the app show about the motor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotorReport {
    /// Numerator, descending powers.
    pub num: Vec<f64>,
    /// Denominator, descending powers.
    pub den: Vec<f64>,
    /// Poles [rad/s].
    pub poles: Vec<ComplexValue>,
    /// Zeros [rad/s].
    pub zeros: Vec<ComplexValue>,
    /// Zeros in the right half plane (non-minimum phase) [rad/s].
    pub right_half_plane_zeros: Vec<ComplexValue>,
    /// The note on the printed typo.
    pub note: String,
}

impl MotorReport {
    /// Builds the report for a transfer function.
    pub fn new(tf: &TransferFunction) -> Result<Self, ModelError> {
        tf.validate()?;
        let poles = tf.poles()?;
        let zeros = tf.zeros()?;
        Ok(Self {
            num: tf.num.clone(),
            den: tf.den.clone(),
            poles: poles.iter().copied().map(ComplexValue::from).collect(),
            right_half_plane_zeros: zeros
                .iter()
                .filter(|z| z.re > 0.0)
                .copied()
                .map(ComplexValue::from)
                .collect(),
            zeros: zeros.iter().copied().map(ComplexValue::from).collect(),
            note:
                "Table III: the paper prints the denominator's linear term as b3 s; b1 s is meant."
                    .to_owned(),
        })
    }
}
