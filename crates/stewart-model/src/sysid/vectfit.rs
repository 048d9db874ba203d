//! Vector fitting: the poles and residues of a rational model fitted to frequency-domain samples.
//!
//! Vector fitting (Gustavsen & Semlyen 1999, relaxed as in Gustavsen 2006): a rational model
//! `f(s) = sum r_n / (s - a_n) + d + s e` fitted to frequency-domain samples, our own implementation
//! of the published method (vectfit3 itself is licensed for non-commercial use only).
//!
//! Each iteration solves one linear least-squares problem for the residues of `sigma(s) f(s)` and of
//! the relaxed weighting function `sigma(s) = sum c_n / (s - a_n) + d_sigma`; the zeros of sigma are
//! the next poles. Poles are kept in real form (a complex pair as two real unknowns), unstable ones
//! are reflected into the left half plane, and prescribed poles (for example an integrator at s = 0)
//! stay fixed: they enter the numerator's basis but not sigma.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::rational::RationalModel;
use crate::error::ModelError;

/// The largest number of free poles accepted.
pub const MAX_POLES: usize = 60;
/// The largest number of frequency samples accepted.
pub const MAX_SAMPLES: usize = 200_000;
/// The largest least-squares matrix built (entries; 128 MB of f64).
pub const MAX_MATRIX_ELEMENTS: usize = 16_000_000;

/// How each frequency sample is weighted in the least-squares problems.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Every sample alike: fits the largest magnitudes best.
    Uniform,
    /// `1 / |f|`: every sample's relative error counts alike (for data over many decades).
    Relative,
    /// `1 / sqrt(|f|)`: between the two.
    RelativeSqrt,
    /// One positive weight per sample, given by the user.
    User(Vec<f64>),
}

/// What to do about a pole at the origin (an integrator such as the motor's position output).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OriginPole {
    /// Every pole is free, including one that converges near s = 0.
    #[default]
    Fitted,
    /// One of the poles is fixed at s = 0 exactly; the others are free.
    Prescribed,
}

/// How the starting poles are spread over the band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StartingPoles {
    /// Complex pairs `-b/100 +/- j b`, b log-spaced over the band (one real pole if the count is odd).
    #[default]
    ComplexLog,
    /// Complex pairs, b linearly spaced.
    ComplexLinear,
    /// Real poles `-b`, b log-spaced over the band.
    RealLog,
}

/// The settings of one fit (persisted by the app: a field missing from a saved state takes its
/// default, so adding a field never resets a user's settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FitSettings {
    /// Number of poles in all, conjugates and a prescribed origin pole included.
    pub poles: usize,
    /// Sample weighting.
    pub weighting: Weighting,
    /// The origin pole.
    pub origin: OriginPole,
    /// Starting poles.
    pub starting: StartingPoles,
    /// Fit the constant term d.
    pub fit_constant: bool,
    /// Fit the proportional term e (s e).
    pub fit_proportional: bool,
    /// Reflect unstable poles into the left half plane.
    pub enforce_stability: bool,
    /// Most pole-relocation iterations.
    pub max_iterations: usize,
    /// Convergence: the largest relative pole move of an iteration.
    pub tolerance: f64,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            poles: 4,
            weighting: Weighting::Relative,
            origin: OriginPole::Fitted,
            starting: StartingPoles::ComplexLog,
            fit_constant: true,
            fit_proportional: false,
            enforce_stability: true,
            max_iterations: 100,
            tolerance: 1e-10,
        }
    }
}

/// The frequency samples to fit: `f(j 2 pi frequency_hz)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FitData {
    /// [Hz], each finite and at least 0.
    pub frequency_hz: Vec<f64>,
    /// The complex response at each frequency.
    pub response: Vec<Complex64>,
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// The model.
    pub model: RationalModel,
    /// Relative RMS error against the data, `sqrt(mean(|fit - data|^2 / |data|^2))`.
    pub rms_error: f64,
    /// Weighted RMS error, the quantity the least squares minimised.
    pub weighted_rms_error: f64,
    /// Pole-relocation iterations done.
    pub iterations: usize,
    /// Whether the poles stopped moving (by the tolerance) before the iteration limit.
    pub converged: bool,
    /// The relative RMS error after each iteration.
    pub error_history: Vec<f64>,
    /// Poles that were reflected from the right half plane in the last iteration.
    pub reflected: usize,
}

/// One point of the model-order aid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrderPoint {
    /// Number of poles.
    pub poles: usize,
    /// Relative RMS error of the fit with that many poles (NaN if the fit failed).
    pub rms_error: f64,
}

/// The real-form kind of one pole column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    /// The pole with positive imaginary part of a pair: column `1/(s-a) + 1/(s-conj a)`.
    PairFirst,
    /// Its partner: column `j/(s-a) - j/(s-conj a)`.
    PairSecond,
}

impl FitData {
    /// Checks the samples: same lengths, finite, frequencies at least 0 and not repeated, enough
    /// samples for the number of unknowns.
    pub fn validate(&self, settings: &FitSettings) -> Result<(), ModelError> {
        let n = self.frequency_hz.len();
        if n != self.response.len() {
            return Err(ModelError::parse(
                "fit data",
                "there must be one response per frequency",
            ));
        }
        if n > MAX_SAMPLES {
            return Err(ModelError::TooLarge {
                what: "frequency samples".to_owned(),
                requested: n.to_string(),
                limit: MAX_SAMPLES.to_string(),
            });
        }
        for (i, (&f, h)) in self.frequency_hz.iter().zip(&self.response).enumerate() {
            if !(f.is_finite() && f >= 0.0) {
                return Err(ModelError::out_of_range(
                    format!("frequency_hz of sample {}", i + 1),
                    f,
                    "a finite frequency of at least 0 Hz",
                ));
            }
            if !(h.re.is_finite() && h.im.is_finite()) {
                return Err(ModelError::parse(
                    format!("response of sample {}", i + 1),
                    "the real and imaginary parts must be finite",
                ));
            }
        }
        let mut sorted = self.frequency_hz.clone();
        sorted.sort_by(f64::total_cmp);
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(ModelError::parse(
                "fit data",
                "a frequency appears twice; each must be distinct",
            ));
        }
        let unknowns = settings.poles
            + usize::from(settings.fit_constant)
            + usize::from(settings.fit_proportional);
        // The pole-identification matrix has 2 n rows and about 2 unknowns columns.
        let elements = 2 * n * (2 * unknowns + 2);
        if elements > MAX_MATRIX_ELEMENTS {
            return Err(ModelError::TooLarge {
                what: "samples x poles (least-squares matrix entries)".to_owned(),
                requested: elements.to_string(),
                limit: format!("{MAX_MATRIX_ELEMENTS}; thin the samples or lower the order"),
            });
        }
        // Each complex sample gives two real equations (one if it is at 0 Hz).
        if 2 * n < unknowns + 1 {
            return Err(ModelError::OutOfRange {
                field: "number of samples".to_owned(),
                value: n.to_string(),
                allowed: format!(
                    "at least {} samples for {} poles (the fit has {} real unknowns)",
                    (unknowns + 1).div_ceil(2),
                    settings.poles,
                    unknowns
                ),
            });
        }
        Ok(())
    }

    /// Keeps the samples with `f_min_hz <= f <= f_max_hz`; returns which were kept, in order.
    pub fn retain_band(&mut self, f_min_hz: f64, f_max_hz: f64) -> Vec<bool> {
        let keep: Vec<bool> = self
            .frequency_hz
            .iter()
            .map(|f| *f >= f_min_hz && *f <= f_max_hz)
            .collect();
        let mut it = keep.iter();
        self.frequency_hz.retain(|_| *it.next().unwrap_or(&false));
        let mut it = keep.iter();
        self.response.retain(|_| *it.next().unwrap_or(&false));
        keep
    }

    /// The band [Hz] covered: (lowest positive frequency or the lowest, highest).
    fn band_rad_s(&self) -> (f64, f64) {
        let two_pi = 2.0 * std::f64::consts::PI;
        let hi = self.frequency_hz.iter().copied().fold(0.0_f64, f64::max);
        let lo = self
            .frequency_hz
            .iter()
            .copied()
            .filter(|f| *f > 0.0)
            .fold(f64::INFINITY, f64::min);
        let lo = if lo.is_finite() { lo } else { hi / 100.0 };
        (two_pi * lo.max(hi * 1e-12), two_pi * hi.max(1e-12))
    }
}

impl FitSettings {
    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        let fixed = usize::from(self.origin == OriginPole::Prescribed);
        if self.poles < fixed.max(1) || self.poles > MAX_POLES {
            #[allow(clippy::cast_precision_loss)]
            return Err(ModelError::out_of_range(
                "poles",
                self.poles as f64,
                format!(
                    "a whole number from {} to {MAX_POLES}",
                    if fixed == 1 {
                        "1 (the prescribed origin pole)"
                    } else {
                        "1"
                    }
                ),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(ModelError::out_of_range(
                "tolerance",
                self.tolerance,
                "a number between 0 and 1",
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            #[allow(clippy::cast_precision_loss)]
            return Err(ModelError::out_of_range(
                "max_iterations",
                self.max_iterations as f64,
                "a whole number from 1 to 10000",
            ));
        }
        Ok(())
    }
}

fn sample_weights(data: &FitData, weighting: &Weighting) -> Result<Vec<f64>, ModelError> {
    let w: Vec<f64> = match weighting {
        Weighting::Uniform => vec![1.0; data.response.len()],
        Weighting::Relative | Weighting::RelativeSqrt => {
            let mut w = Vec::with_capacity(data.response.len());
            for (i, h) in data.response.iter().enumerate() {
                let m = h.norm();
                if !(m > 0.0 && m.is_finite()) {
                    return Err(ModelError::parse(
                        format!("response of sample {}", i + 1),
                        "relative weighting needs a non-zero response at every frequency",
                    ));
                }
                w.push(if matches!(weighting, Weighting::Relative) {
                    1.0 / m
                } else {
                    1.0 / m.sqrt()
                });
            }
            w
        }
        Weighting::User(w) => {
            if w.len() != data.response.len() {
                return Err(ModelError::parse(
                    "weights",
                    format!(
                        "{} weights given for {} samples; give one per sample",
                        w.len(),
                        data.response.len()
                    ),
                ));
            }
            if let Some((i, v)) = w
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return Err(ModelError::out_of_range(
                    format!("weight of sample {}", i + 1),
                    *v,
                    "a finite number of at least 0",
                ));
            }
            if w.iter().all(|v| *v == 0.0) {
                return Err(ModelError::parse(
                    "weights",
                    "at least one must be positive",
                ));
            }
            w.clone()
        }
    };
    Ok(w)
}

/// The starting poles of a fit with `count` free poles over the data's band.
pub fn starting_poles(count: usize, band_rad_s: (f64, f64), kind: StartingPoles) -> Vec<Complex64> {
    let (lo, hi) = band_rad_s;
    let spread = |m: usize, log: bool| -> Vec<f64> {
        (0..m)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let t = if m == 1 {
                    0.5
                } else {
                    i as f64 / (m - 1) as f64
                };
                if log {
                    (lo.ln() + t * (hi.ln() - lo.ln())).exp()
                } else {
                    lo + t * (hi - lo)
                }
            })
            .collect()
    };
    match kind {
        StartingPoles::RealLog => spread(count, true)
            .into_iter()
            .map(|b| Complex64::new(-b, 0.0))
            .collect(),
        StartingPoles::ComplexLog | StartingPoles::ComplexLinear => {
            let pairs = count / 2;
            let mut poles = Vec::with_capacity(count);
            if count % 2 == 1 {
                poles.push(Complex64::new(-(lo * hi).sqrt(), 0.0));
            }
            for b in spread(pairs, kind == StartingPoles::ComplexLog) {
                poles.push(Complex64::new(-b / 100.0, b));
                poles.push(Complex64::new(-b / 100.0, -b));
            }
            poles
        }
    }
}

/// Puts poles in the canonical order (real ones by magnitude, then pairs by magnitude, the one with
/// positive imaginary part first) and makes every pair exactly conjugate.
fn canonical(poles: &[Complex64]) -> Result<(Vec<Complex64>, Vec<Kind>), ModelError> {
    let mut real: Vec<f64> = Vec::new();
    let mut upper: Vec<Complex64> = Vec::new();
    let mut lower: Vec<Complex64> = Vec::new();
    for p in poles {
        if !(p.re.is_finite() && p.im.is_finite()) {
            return Err(ModelError::Numerical(
                "a pole is not finite (the data may not be fitted by this order)".to_owned(),
            ));
        }
        if p.im == 0.0 {
            real.push(p.re);
        } else if p.im > 0.0 {
            upper.push(*p);
        } else {
            lower.push(*p);
        }
    }
    if upper.len() != lower.len() {
        return Err(ModelError::Numerical(
            "complex poles do not come in conjugate pairs".to_owned(),
        ));
    }
    real.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    upper.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let mut out = Vec::with_capacity(poles.len());
    let mut kinds = Vec::with_capacity(poles.len());
    for r in real {
        out.push(Complex64::new(r, 0.0));
        kinds.push(Kind::Real);
    }
    for p in upper {
        out.push(p);
        out.push(p.conj());
        kinds.push(Kind::PairFirst);
        kinds.push(Kind::PairSecond);
    }
    Ok((out, kinds))
}

/// The real-form basis function of pole column `n` at s.
fn basis(poles: &[Complex64], kinds: &[Kind], n: usize, s: Complex64) -> Complex64 {
    let j = Complex64::new(0.0, 1.0);
    match kinds[n] {
        Kind::Real => 1.0 / (s - poles[n]),
        Kind::PairFirst => 1.0 / (s - poles[n]) + 1.0 / (s - poles[n].conj()),
        Kind::PairSecond => j / (s - poles[n - 1]) - j / (s - poles[n - 1].conj()),
    }
}

/// Solves `min |A x - b|` by column scaling, Householder QR and an SVD of R (rank-revealing).
fn least_squares(mut a: DMatrix<f64>, mut b: DVector<f64>) -> Result<DVector<f64>, ModelError> {
    let cols = a.ncols();
    let mut scale = vec![1.0; cols];
    for (j, s) in scale.iter_mut().enumerate() {
        let norm = a.column(j).norm();
        if norm > 0.0 && norm.is_finite() {
            *s = 1.0 / norm;
            a.column_mut(j).scale_mut(*s);
        }
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(ModelError::Numerical(
            "the least-squares problem is not finite".to_owned(),
        ));
    }
    let (r, qtb) = if a.nrows() > cols {
        let qr = a.qr();
        qr.q_tr_mul(&mut b);
        (qr.r(), b.rows(0, cols).into_owned())
    } else {
        (a, b)
    };
    let svd = nalgebra::SVD::try_new(r, true, true, f64::EPSILON, 10_000).ok_or_else(|| {
        ModelError::Numerical("the least-squares SVD did not converge".to_owned())
    })?;
    let max_sv = svd.singular_values.iter().copied().fold(0.0_f64, f64::max);
    let mut x = svd
        .solve(&qtb, max_sv * 1e-15)
        .map_err(|e| ModelError::Numerical(format!("least squares failed: {e}")))?;
    for (xi, s) in x.iter_mut().zip(&scale) {
        *xi *= s;
    }
    Ok(x)
}

struct Problem<'a> {
    s: Vec<Complex64>,
    f: &'a [Complex64],
    w: Vec<f64>,
    settings: &'a FitSettings,
    fixed: Vec<Complex64>,
}

impl Problem<'_> {
    fn extra_columns(&self) -> usize {
        self.fixed.len()
            + usize::from(self.settings.fit_constant)
            + usize::from(self.settings.fit_proportional)
    }

    /// Fills one complex row of the numerator part: pole columns, fixed poles, d, e.
    fn numerator_row(&self, poles: &[Complex64], kinds: &[Kind], s: Complex64) -> Vec<Complex64> {
        let mut row = Vec::with_capacity(poles.len() + self.extra_columns());
        for n in 0..poles.len() {
            row.push(basis(poles, kinds, n, s));
        }
        for p in &self.fixed {
            row.push(1.0 / (s - p));
        }
        if self.settings.fit_constant {
            row.push(Complex64::new(1.0, 0.0));
        }
        if self.settings.fit_proportional {
            row.push(s);
        }
        row
    }

    /// One relaxed pole-identification step: the zeros of sigma.
    fn relocate(&self, poles: &[Complex64], kinds: &[Kind]) -> Result<Vec<Complex64>, ModelError> {
        let n = poles.len();
        let extra = self.extra_columns();
        let cols = n + extra + n + 1;
        let k = self.s.len();
        let scale = (self
            .w
            .iter()
            .zip(self.f)
            .map(|(w, f)| (w * f.norm()).powi(2))
            .sum::<f64>())
        .sqrt()
            / (k as f64);
        let mut a = DMatrix::zeros(2 * k + 1, cols);
        let mut sum_sigma = vec![0.0; n + 1];
        for (i, &s) in self.s.iter().enumerate() {
            let row = self.numerator_row(poles, kinds, s);
            let w = self.w[i];
            let f = self.f[i];
            for (j, v) in row.iter().enumerate() {
                a[(2 * i, j)] = w * v.re;
                a[(2 * i + 1, j)] = w * v.im;
            }
            for m in 0..n {
                let v = -f * row[m] * w;
                a[(2 * i, n + extra + m)] = v.re;
                a[(2 * i + 1, n + extra + m)] = v.im;
                sum_sigma[m] += row[m].re;
            }
            let v = -f * w;
            a[(2 * i, cols - 1)] = v.re;
            a[(2 * i + 1, cols - 1)] = v.im;
            sum_sigma[n] += 1.0;
        }
        for m in 0..=n {
            a[(2 * k, n + extra + m)] = scale * sum_sigma[m];
        }
        let mut b = DVector::zeros(2 * k + 1);
        b[2 * k] = scale * k as f64;
        let x = least_squares(a.clone(), b)?;
        let mut c_sigma: Vec<f64> = x.rows(n + extra, n).iter().copied().collect();
        let mut d_sigma = x[cols - 1];
        const TOL_LOW: f64 = 1e-18;
        const TOL_HIGH: f64 = 1e18;
        if !(d_sigma.abs() > TOL_LOW && d_sigma.abs() < TOL_HIGH) {
            // The relaxation failed: fix d_sigma and solve again without the constraint row.
            let fixed_d = if d_sigma == 0.0 || !d_sigma.is_finite() {
                1.0
            } else if d_sigma.abs() <= TOL_LOW {
                TOL_LOW * d_sigma.signum()
            } else {
                TOL_HIGH * d_sigma.signum()
            };
            let reduced = a.view((0, 0), (2 * k, cols - 1)).into_owned();
            let rhs = -a.view((0, cols - 1), (2 * k, 1)).column(0).into_owned() * fixed_d;
            let x = least_squares(reduced, rhs)?;
            c_sigma = x.rows(n + extra, n).iter().copied().collect();
            d_sigma = fixed_d;
        }
        // Zeros of sigma: eigenvalues of Lambda - b c^T / d in real form.
        let mut h = DMatrix::zeros(n, n);
        let mut bvec = DVector::zeros(n);
        for m in 0..n {
            match kinds[m] {
                Kind::Real => {
                    h[(m, m)] = poles[m].re;
                    bvec[m] = 1.0;
                }
                Kind::PairFirst => {
                    let p = poles[m];
                    h[(m, m)] = p.re;
                    h[(m, m + 1)] = p.im;
                    h[(m + 1, m)] = -p.im;
                    h[(m + 1, m + 1)] = p.re;
                    bvec[m] = 2.0;
                }
                Kind::PairSecond => {}
            }
        }
        for r in 0..n {
            for c in 0..n {
                h[(r, c)] -= bvec[r] * c_sigma[c] / d_sigma;
            }
        }
        if h.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::Numerical(
                "the pole relocation is not finite".to_owned(),
            ));
        }
        let schur = nalgebra::Schur::try_new(h, 1e-15, 100_000).ok_or_else(|| {
            ModelError::Numerical("the pole relocation's eigenvalues did not converge".to_owned())
        })?;
        Ok(schur
            .complex_eigenvalues()
            .iter()
            .map(|l| Complex64::new(l.re, l.im))
            .collect())
    }

    /// Residue identification with the poles fixed: residues (free then fixed poles), d, e.
    fn residues(
        &self,
        poles: &[Complex64],
        kinds: &[Kind],
    ) -> Result<(Vec<Complex64>, f64, f64), ModelError> {
        let n = poles.len();
        let cols = n + self.extra_columns();
        let k = self.s.len();
        let mut a = DMatrix::zeros(2 * k, cols);
        let mut b = DVector::zeros(2 * k);
        for (i, &s) in self.s.iter().enumerate() {
            let row = self.numerator_row(poles, kinds, s);
            let w = self.w[i];
            for (j, v) in row.iter().enumerate() {
                a[(2 * i, j)] = w * v.re;
                a[(2 * i + 1, j)] = w * v.im;
            }
            b[2 * i] = w * self.f[i].re;
            b[2 * i + 1] = w * self.f[i].im;
        }
        let x = least_squares(a, b)?;
        let mut residues = Vec::with_capacity(n + self.fixed.len());
        for m in 0..n {
            match kinds[m] {
                Kind::Real => residues.push(Complex64::new(x[m], 0.0)),
                Kind::PairFirst => residues.push(Complex64::new(x[m], x[m + 1])),
                Kind::PairSecond => residues.push(Complex64::new(x[m - 1], -x[m])),
            }
        }
        let mut at = n;
        for _ in &self.fixed {
            residues.push(Complex64::new(x[at], 0.0));
            at += 1;
        }
        let d = if self.settings.fit_constant {
            at += 1;
            x[at - 1]
        } else {
            0.0
        };
        let e = if self.settings.fit_proportional {
            x[at]
        } else {
            0.0
        };
        Ok((residues, d, e))
    }
}

/// Fits a rational model to the samples.
pub fn fit(data: &FitData, settings: &FitSettings) -> Result<FitResult, ModelError> {
    settings.validate()?;
    data.validate(settings)?;
    let w = sample_weights(data, &settings.weighting)?;
    let two_pi = 2.0 * std::f64::consts::PI;
    let fixed = if settings.origin == OriginPole::Prescribed {
        vec![Complex64::new(0.0, 0.0)]
    } else {
        Vec::new()
    };
    if !fixed.is_empty() && data.frequency_hz.contains(&0.0) {
        return Err(ModelError::parse(
            "fit data",
            "a sample at 0 Hz cannot be fitted with a pole prescribed at s = 0; drop it",
        ));
    }
    let problem = Problem {
        s: data
            .frequency_hz
            .iter()
            .map(|f| Complex64::new(0.0, two_pi * f))
            .collect(),
        f: &data.response,
        w,
        settings,
        fixed,
    };
    let free = settings.poles - problem.fixed.len();
    let band = data.band_rad_s();
    let (mut poles, mut kinds) = canonical(&starting_poles(free, band, settings.starting))?;
    let mut history = Vec::new();
    let mut converged = free == 0;
    let mut iterations = 0;
    let mut reflected = 0;
    let mut last = None;
    while !converged && iterations < settings.max_iterations {
        iterations += 1;
        let mut next = problem.relocate(&poles, &kinds)?;
        reflected = 0;
        if settings.enforce_stability {
            for p in &mut next {
                if p.re > 0.0 {
                    p.re = -p.re;
                    reflected += 1;
                }
            }
        }
        let (next, next_kinds) = canonical(&next)?;
        let moved = pole_move(&poles, &next, band.0);
        poles = next;
        kinds = next_kinds;
        let identified = problem.residues(&poles, &kinds)?;
        let errs = errors(&problem, &poles, &identified.0, identified.1, identified.2);
        history.push(errs.0);
        last = Some((identified, errs));
        converged = moved <= settings.tolerance;
    }
    // The last iteration identified the residues of the final poles already.
    let ((residues, d, e), (rms_error, weighted_rms_error)) = match last {
        Some(done) => done,
        None => {
            let identified = problem.residues(&poles, &kinds)?;
            let errs = errors(&problem, &poles, &identified.0, identified.1, identified.2);
            (identified, errs)
        }
    };
    let mut all_poles = poles;
    all_poles.extend(problem.fixed.iter().copied());
    // Report in canonical order with the residues alongside.
    let mut pairs: Vec<(Complex64, Complex64)> = all_poles.into_iter().zip(residues).collect();
    pairs.sort_by(|a, b| {
        order_key(a.0)
            .partial_cmp(&order_key(b.0))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(FitResult {
        model: RationalModel {
            poles: pairs.iter().map(|p| p.0.into()).collect(),
            residues: pairs.iter().map(|p| p.1.into()).collect(),
            d,
            e,
        },
        rms_error,
        weighted_rms_error,
        iterations,
        converged,
        error_history: history,
        reflected,
    })
}

fn order_key(p: Complex64) -> (u8, f64, f64, f64) {
    let complex = u8::from(p.im != 0.0);
    let mag = if complex == 0 { p.re.abs() } else { p.norm() };
    (complex, mag, p.re, -p.im)
}

/// The largest relative move between two canonical pole sets (infinite if their structure differs).
/// A pole smaller than the lowest data frequency `floor_rad_s` moves relative to that frequency:
/// below it the data cannot tell it from s = 0.
fn pole_move(old: &[Complex64], new: &[Complex64], floor_rad_s: f64) -> f64 {
    if old.len() != new.len() {
        return f64::INFINITY;
    }
    let scale = floor_rad_s.max(1e-300);
    let mut used = vec![false; new.len()];
    let mut worst = 0.0_f64;
    for p in old {
        let mut best = (f64::INFINITY, usize::MAX);
        for (j, q) in new.iter().enumerate() {
            if !used[j] {
                let dist = (p - q).norm();
                if dist < best.0 {
                    best = (dist, j);
                }
            }
        }
        if best.1 == usize::MAX {
            return f64::INFINITY;
        }
        used[best.1] = true;
        let denom = p.norm().max(scale);
        worst = worst.max(best.0 / denom);
    }
    worst
}

fn errors(
    problem: &Problem<'_>,
    poles: &[Complex64],
    residues: &[Complex64],
    d: f64,
    e: f64,
) -> (f64, f64) {
    let mut rel = 0.0;
    let mut rel_count = 0usize;
    let mut weighted = 0.0;
    for (i, &s) in problem.s.iter().enumerate() {
        let mut v = Complex64::new(d, 0.0) + s * e;
        for (p, r) in poles.iter().chain(&problem.fixed).zip(residues) {
            v += r / (s - p);
        }
        let err = (v - problem.f[i]).norm_sqr();
        let m = problem.f[i].norm_sqr();
        if m > 0.0 {
            rel += err / m;
            rel_count += 1;
        }
        weighted += err * problem.w[i] * problem.w[i];
    }
    #[allow(clippy::cast_precision_loss)]
    let out = (
        if rel_count > 0 {
            (rel / rel_count as f64).sqrt()
        } else {
            f64::NAN
        },
        (weighted / problem.s.len() as f64).sqrt(),
    );
    out
}

/// The model-order aid: the relative RMS error of fits with 1..=max_poles poles (all else as in
/// `settings`). A fit that fails gives NaN at its order.
pub fn order_scan(data: &FitData, settings: &FitSettings, max_poles: usize) -> Vec<OrderPoint> {
    let first = usize::from(settings.origin == OriginPole::Prescribed).max(1);
    (first..=max_poles.min(MAX_POLES))
        .map(|poles| {
            let s = FitSettings {
                poles,
                ..settings.clone()
            };
            OrderPoint {
                poles,
                rms_error: fit(data, &s).map_or(f64::NAN, |r| r.rms_error),
            }
        })
        .collect()
}
