//! The rational model `f(s) = sum r_n / (s - a_n) + d + s e` in pole-residue form and its conversions.
//!
//! Evaluation at s and along the j omega axis, the ratio of real polynomials, the paper's Table III
//! layout and a real state-space realisation.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::modal::ComplexValue;
use crate::motor::TransferFunction;

/// A fitted rational model in pole-residue form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RationalModel {
    /// Poles [rad/s], real ones first, then each complex pair (positive imaginary part first).
    pub poles: Vec<ComplexValue>,
    /// One residue per pole.
    pub residues: Vec<ComplexValue>,
    /// Constant term.
    pub d: f64,
    /// Proportional term (multiplies s).
    pub e: f64,
}

impl RationalModel {
    fn pole_residue_pairs(&self) -> impl Iterator<Item = (Complex64, Complex64)> + '_ {
        self.poles
            .iter()
            .zip(&self.residues)
            .map(|(p, r)| (Complex64::from(*p), Complex64::from(*r)))
    }

    /// The model at a complex s.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut v = Complex64::new(self.d, 0.0) + s * self.e;
        for (p, r) in self.pole_residue_pairs() {
            v += r / (s - p);
        }
        v
    }

    /// The model at `j 2 pi f` for each frequency [Hz].
    pub fn frequency_response(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        let two_pi = 2.0 * std::f64::consts::PI;
        frequency_hz
            .iter()
            .map(|f| self.eval(Complex64::new(0.0, two_pi * f)))
            .collect()
    }

    /// The model as a ratio of real polynomials (descending powers). The proportional term e is
    /// included (the numerator's degree then exceeds the denominator's by one).
    pub fn transfer_function(&self) -> TransferFunction {
        let poles: Vec<Complex64> = self.poles.iter().map(|p| Complex64::from(*p)).collect();
        let den = poly_from_roots(&poles);
        let mut num = vec![Complex64::new(0.0, 0.0); den.len() + 1];
        // (d + e s) den
        for (i, c) in den.iter().enumerate() {
            num[i] += c * self.e;
            num[i + 1] += c * self.d;
        }
        for (n, (_, r)) in self.pole_residue_pairs().enumerate() {
            let others: Vec<Complex64> = poles
                .iter()
                .enumerate()
                .filter(|(m, _)| *m != n)
                .map(|(_, p)| *p)
                .collect();
            let q = poly_from_roots(&others);
            let offset = num.len() - q.len();
            for (i, c) in q.iter().enumerate() {
                num[offset + i] += r * c;
            }
        }
        let mut num: Vec<f64> = num.iter().map(|c| c.re).collect();
        if self.e == 0.0 {
            num.remove(0);
            if self.d == 0.0 && num.len() > 1 {
                num.remove(0);
            }
        }
        TransferFunction {
            num,
            den: den.iter().map(|c| c.re).collect(),
        }
    }

    /// The model in the layout of the paper's Table III: `(a_m s^m + .. + a0) / ((s^k + .. + b0) s)`
    /// when a pole is at the origin (or within 1e-9 of the largest pole's magnitude of it, then
    /// treated as one), else `(..) / (s^k + .. + b0)`. Coefficients ascending, the denominator's
    /// leading one equal to 1.
    pub fn table_layout(&self) -> TableLayout {
        let scale = self
            .poles
            .iter()
            .map(|p| Complex64::from(*p).norm())
            .fold(0.0_f64, f64::max);
        let origin = self
            .poles
            .iter()
            .enumerate()
            .filter(|(_, p)| p.im == 0.0 && p.re.abs() <= 1e-9 * scale)
            .min_by(|a, b| a.1.re.abs().total_cmp(&b.1.re.abs()))
            .map(|(i, _)| i);
        let mut model = self.clone();
        if let Some(i) = origin {
            model.poles[i] = ComplexValue { re: 0.0, im: 0.0 };
        }
        let tf = model.transfer_function();
        let mut den = tf.den.clone();
        if origin.is_some() {
            // Remove the factor s (the trailing coefficient is zero by construction).
            den.pop();
        }
        let lead = den.first().copied().unwrap_or(1.0);
        let a: Vec<f64> = tf.num.iter().rev().map(|c| c / lead).collect();
        let b: Vec<f64> = den.iter().rev().map(|c| c / lead).collect();
        TableLayout {
            a,
            b,
            origin_factor: origin.is_some(),
            origin_pole_rad_s: origin.map(|i| self.poles[i].re),
        }
    }

    /// A real state-space realisation: `A` block diagonal (a complex pair as
    /// `[[re, im], [-im, re]]`), `B` of ones and twos, `C` the real and imaginary residue parts.
    pub fn state_space(&self) -> RealStateSpace {
        let n = self.poles.len();
        let mut a = vec![vec![0.0; n]; n];
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut i = 0;
        while i < n {
            let p = self.poles[i];
            let r = self.residues[i];
            if p.im == 0.0 {
                a[i][i] = p.re;
                b[i] = 1.0;
                c[i] = r.re;
                i += 1;
            } else if i + 1 < n {
                a[i][i] = p.re;
                a[i][i + 1] = p.im;
                a[i + 1][i] = -p.im;
                a[i + 1][i + 1] = p.re;
                b[i] = 2.0;
                c[i] = r.re;
                c[i + 1] = r.im;
                i += 2;
            } else {
                i += 1;
            }
        }
        RealStateSpace {
            a,
            b,
            c,
            d: self.d,
            e: self.e,
        }
    }
}

/// The fitted model as a ratio of polynomials in the paper's Table III layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableLayout {
    /// Numerator coefficients a0, a1, ... (ascending powers of s).
    pub a: Vec<f64>,
    /// Denominator coefficients b0, b1, ... (ascending), the last equal to 1.
    pub b: Vec<f64>,
    /// Whether the denominator carries the extra factor s (a pole at the origin).
    pub origin_factor: bool,
    /// The fitted origin pole's actual value [rad/s], if one was treated as s = 0.
    pub origin_pole_rad_s: Option<f64>,
}

/// `x' = A x + B u`, `y = C x + D u + E u'`, real matrices as row vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealStateSpace {
    /// n x n, rows.
    pub a: Vec<Vec<f64>>,
    /// n.
    pub b: Vec<f64>,
    /// n.
    pub c: Vec<f64>,
    /// Feed-through.
    pub d: f64,
    /// Derivative feed-through.
    pub e: f64,
}

/// The monic polynomial with these roots (descending coefficients).
fn poly_from_roots(roots: &[Complex64]) -> Vec<Complex64> {
    let mut p = vec![Complex64::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex64::new(0.0, 0.0); p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= c * r;
        }
        p = next;
    }
    p
}
