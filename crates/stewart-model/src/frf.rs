//! Frequency response `X_i / Fa` by a direct complex solve of `(K - w^2 M + j w C) X = e1 Fa` at each
//! frequency (never through transfer-function polynomials), the base-reaction transmissibility
//! `(k1 X1 + j w c1 X1 + k4 X3) / Fa`, and frequency grids that refine around the resonances.

use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::error::ModelError;
use crate::modal::ModalAnalysis;
use crate::params::Parameters;

/// Most frequencies one response may hold.
pub const MAX_FREQUENCIES: usize = 10_000_000;

/// The dynamic-stiffness solve at one frequency: receptances X1, X2, X3 per newton at m1 [m/N].
///
/// The matrix is tridiagonal, `D = [[d1, -k2, 0], [-k2, d2, -k3], [0, -k3, d3]]`, so Cramer's rule
/// on its entries is the direct solve: `X1 = (d2 d3 - k3^2) / det`, `X2 = k2 d3 / det`,
/// `X3 = k2 k3 / det`, `det = d1 (d2 d3 - k3^2) - k2^2 d3`. Falls back to a pivoted LU if needed.
pub fn receptance(p: &Parameters, omega_rad_s: f64) -> [Complex64; 3] {
    let w2 = omega_rad_s * omega_rad_s;
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let d1 = Complex64::new(k1 + k2 - w2 * p.m1_kg, omega_rad_s * p.c1_n_s_per_m);
    let d2 = k2 + k3 - w2 * p.m2_kg;
    let d3 = k3 + k4 - w2 * p.m3_kg;
    let minor = d2 * d3 - k3 * k3;
    let det = d1 * minor - k2 * k2 * d3;
    let x = [
        minor / det,
        k2 * d3 / det,
        Complex64::new(k2 * k3, 0.0) / det,
    ];
    if x.iter().all(|c| c.re.is_finite() && c.im.is_finite()) {
        x
    } else {
        receptance_lu(p, omega_rad_s)
    }
}

/// The same solve by nalgebra's pivoted LU of the full complex matrix (reference and fallback).
pub fn receptance_lu(p: &Parameters, omega_rad_s: f64) -> [Complex64; 3] {
    let w = omega_rad_s;
    let k = crate::system::stiffness_matrix(p);
    let m = crate::system::mass_matrix(p);
    let c = crate::system::damping_matrix(p);
    let d = Matrix3::from_fn(|i, j| Complex64::new(k[(i, j)] - w * w * m[(i, j)], w * c[(i, j)]));
    let rhs = Vector3::new(
        Complex64::new(1.0, 0.0),
        Complex64::new(0.0, 0.0),
        Complex64::new(0.0, 0.0),
    );
    match d.lu().solve(&rhs) {
        Some(x) => [x[0], x[1], x[2]],
        None => [Complex64::new(f64::INFINITY, 0.0); 3],
    }
}

/// Base-reaction transmissibility `R / Fa` with `R = k1 x1 + c1 x1' + k4 x3` (1 at w = 0).
pub fn transmissibility(p: &Parameters, omega_rad_s: f64, x: &[Complex64; 3]) -> Complex64 {
    x[0] * Complex64::new(p.k1_n_per_m, omega_rad_s * p.c1_n_s_per_m) + x[2] * p.k4_n_per_m
}

/// How to choose the frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FrequencyGrid {
    /// `points` logarithmically spaced from f_min to f_max inclusive.
    Log {
        /// [Hz]
        f_min_hz: f64,
        /// [Hz]
        f_max_hz: f64,
        /// Number of frequencies.
        points: usize,
    },
    /// A log grid plus `per_mode` points packed around each resonance in the band, within a few
    /// half-power bandwidths (so a mode with damping ratio 1e-7 is resolved), sorted.
    Refined {
        /// [Hz]
        f_min_hz: f64,
        /// [Hz]
        f_max_hz: f64,
        /// Number of log-spaced frequencies.
        points: usize,
        /// Extra points per resonance.
        per_mode: usize,
    },
}

impl FrequencyGrid {
    /// The frequencies [Hz].
    pub fn frequencies_hz(&self, p: &Parameters) -> Result<Vec<f64>, ModelError> {
        match *self {
            Self::Log {
                f_min_hz,
                f_max_hz,
                points,
            } => log_space(f_min_hz, f_max_hz, points),
            Self::Refined {
                f_min_hz,
                f_max_hz,
                points,
                per_mode,
            } => {
                let mut f = log_space(f_min_hz, f_max_hz, points)?;
                check_count(per_mode.saturating_mul(3).saturating_add(points))?;
                let modal = ModalAnalysis::new(p)?;
                for mode in &modal.damped {
                    let f_r = resonance_estimate_hz(mode);
                    if !(f_min_hz..=f_max_hz).contains(&f_r) || per_mode == 0 {
                        continue;
                    }
                    // Half-power half-bandwidth ~ zeta f_n; pack points within +-200 of them,
                    // denser near the peak (u^3 spacing), never closer than 1e-12 relative.
                    let half_bw =
                        (mode.damping_ratio.abs() * mode.natural_frequency_hz).max(1e-12 * f_r);
                    #[allow(clippy::cast_precision_loss)]
                    for i in 0..per_mode {
                        let u = if per_mode == 1 {
                            0.0
                        } else {
                            -1.0 + 2.0 * i as f64 / (per_mode - 1) as f64
                        };
                        let fi = f_r + 200.0 * half_bw * u * u * u;
                        if fi >= f_min_hz && fi <= f_max_hz {
                            f.push(fi);
                        }
                    }
                }
                f.sort_by(f64::total_cmp);
                f.dedup();
                Ok(f)
            }
        }
    }
}

/// The frequency where a damped mode's response peaks, roughly: `f_n sqrt(1 - 2 zeta^2)` for light damping.
fn resonance_estimate_hz(mode: &crate::modal::DampedMode) -> f64 {
    let z = mode.damping_ratio;
    if z < 0.5 {
        mode.natural_frequency_hz * (1.0 - 2.0 * z * z).max(0.0).sqrt()
    } else {
        mode.natural_frequency_hz
    }
}

fn check_count(points: usize) -> Result<(), ModelError> {
    if points > MAX_FREQUENCIES {
        return Err(ModelError::TooLarge {
            what: "frequency points".to_owned(),
            requested: points.to_string(),
            limit: MAX_FREQUENCIES.to_string(),
        });
    }
    Ok(())
}

/// `points` frequencies logarithmically spaced from f_min to f_max inclusive [Hz].
pub fn log_space(f_min_hz: f64, f_max_hz: f64, points: usize) -> Result<Vec<f64>, ModelError> {
    if !(f_min_hz.is_finite() && f_min_hz > 0.0 && f_min_hz <= 1e9) {
        return Err(ModelError::out_of_range(
            "f_min",
            f_min_hz,
            "a frequency greater than 0 and at most 1e9 Hz",
        ));
    }
    if !(f_max_hz.is_finite() && f_max_hz >= f_min_hz && f_max_hz <= 1e9) {
        return Err(ModelError::out_of_range(
            "f_max",
            f_max_hz,
            format!("a frequency from f_min = {f_min_hz} Hz to 1e9 Hz"),
        ));
    }
    if points == 0 {
        return Err(ModelError::out_of_range(
            "points",
            0.0,
            "at least 1 frequency",
        ));
    }
    check_count(points)?;
    if points == 1 {
        return Ok(vec![f_min_hz]);
    }
    let (a, b) = (f_min_hz.ln(), f_max_hz.ln());
    #[allow(clippy::cast_precision_loss)]
    let step = (b - a) / (points - 1) as f64;
    let mut f: Vec<f64> = (0..points)
        .map(|i| {
            #[allow(clippy::cast_precision_loss)]
            let x = a + step * i as f64;
            x.exp()
        })
        .collect();
    f[0] = f_min_hz;
    f[points - 1] = f_max_hz;
    Ok(f)
}

/// The response of X1, X2, X3 and the base reaction on a frequency grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrequencyResponse {
    /// [Hz]
    pub frequency_hz: Vec<f64>,
    /// `X_i / Fa` [m/N] for i = 1, 2, 3.
    pub x: [Vec<Complex64>; 3],
    /// `R / Fa` [-].
    pub transmissibility: Vec<Complex64>,
}

/// Magnitude, dB and unwrapped phase of one response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bode {
    /// `|H|`
    pub magnitude: Vec<f64>,
    /// `20 log10 |H|`
    pub magnitude_db: Vec<f64>,
    /// Phase, unwrapped along the grid [deg].
    pub phase_deg: Vec<f64>,
}

impl FrequencyResponse {
    /// Computes the response at the given frequencies.
    pub fn new(p: &Parameters, frequency_hz: Vec<f64>) -> Result<Self, ModelError> {
        p.validate()?;
        check_count(frequency_hz.len())?;
        let n = frequency_hz.len();
        let mut x = [
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        ];
        let mut transmissibility = Vec::with_capacity(n);
        for &f in &frequency_hz {
            if !(f.is_finite() && f >= 0.0) {
                return Err(ModelError::out_of_range(
                    "frequency",
                    f,
                    "a finite frequency of at least 0 Hz",
                ));
            }
            let w = 2.0 * PI * f;
            let r = receptance(p, w);
            for i in 0..3 {
                x[i].push(r[i]);
            }
            transmissibility.push(self::transmissibility(p, w, &r));
        }
        Ok(Self {
            frequency_hz,
            x,
            transmissibility,
        })
    }

    /// Computes the response on a grid.
    pub fn on_grid(p: &Parameters, grid: &FrequencyGrid) -> Result<Self, ModelError> {
        Self::new(p, grid.frequencies_hz(p)?)
    }

    /// Bode data of `X_i / Fa` (i = 0, 1, 2).
    pub fn bode(&self, i: usize) -> Bode {
        bode_of(self.x.get(i).map_or(&[][..], Vec::as_slice))
    }

    /// Bode data of the transmissibility.
    pub fn bode_transmissibility(&self) -> Bode {
        bode_of(&self.transmissibility)
    }
}

/// Magnitude, dB and phase unwrapped so consecutive samples differ by less than 180 deg.
pub fn bode_of(h: &[Complex64]) -> Bode {
    let magnitude: Vec<f64> = h.iter().map(|c| c.norm()).collect();
    let magnitude_db = magnitude.iter().map(|m| 20.0 * m.log10()).collect();
    let mut phase_deg = Vec::with_capacity(h.len());
    let mut offset = 0.0;
    let mut previous: Option<f64> = None;
    for c in h {
        let raw = c.arg().to_degrees();
        if let Some(prev) = previous {
            let mut candidate = raw + offset;
            while candidate - prev > 180.0 {
                offset -= 360.0;
                candidate -= 360.0;
            }
            while candidate - prev < -180.0 {
                offset += 360.0;
                candidate += 360.0;
            }
        }
        let value = raw + offset;
        phase_deg.push(value);
        previous = Some(value);
    }
    Bode {
        magnitude,
        magnitude_db,
        phase_deg,
    }
}

/// The largest `|X_i / Fa|` near each resonance, found by golden-section search around the damped
/// frequency: `peaks[mode][i]` with frequency `(f_hz, |X_i|)`.
pub fn resonance_peaks(p: &Parameters, modal: &ModalAnalysis) -> [[(f64, f64); 3]; 3] {
    let mut out = [[(0.0, 0.0); 3]; 3];
    for (m, mode) in modal.damped.iter().enumerate() {
        let f_c = resonance_estimate_hz(mode);
        let width =
            (mode.damping_ratio.abs().min(0.5) * mode.natural_frequency_hz * 4.0).max(1e-9 * f_c);
        for (i, slot) in out[m].iter_mut().enumerate() {
            let mag = |f: f64| receptance(p, 2.0 * PI * f)[i].norm();
            *slot = golden_max(mag, (f_c - width).max(0.0), f_c + width);
        }
    }
    out
}

/// Golden-section search for the maximum of a unimodal function on [a, b]: `(x, f(x))`.
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    // The window is a few half-power bandwidths wide: 1e-5 of it puts the peak's magnitude within
    // about 1e-9 relative (|X| is flat to second order there).
    let stop = 1e-5 * (b - a);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
        if (b - a).abs() <= stop {
            break;
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}
