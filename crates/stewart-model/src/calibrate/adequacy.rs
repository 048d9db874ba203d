//! The calibration's model check as a statistical test (residual autocorrelation with its bounds, the Ljung-Box portmanteau, the residuals' cross-correlation with the input, the residual spectrum's named peaks) and a covariance that stays honest when the residuals are correlated (Newey-West sandwich).
//!
//! Under the model, the residuals of a time record are the measurement noise: white, and
//! independent of the input. Per channel:
//!
//! - the autocorrelation `r_k` at lags 1 to [`LJUNG_BOX_LAGS`], each within `+-1.96 / sqrt(n)`
//!   at 5 % when white (Bartlett);
//! - the Ljung-Box statistic `Q = n (n + 2) sum r_k^2 / (n - k)`, chi-square with that many
//!   degrees of freedom when white: its p-value;
//! - the cross-correlation of the residual with the input Fa at lags 0 to
//!   [`CROSS_CORRELATION_LAGS`] (the residual lagging), each of variance `1 / n` when the residual
//!   is white and independent of the input whatever the input's own correlation (Bartlett); the
//!   largest against a Bonferroni bound over the lags, as a p-value.
//!
//! The check rejects when any of these p-values is below [`SIGNIFICANCE`] divided by the number
//! of tests (two per channel, Bonferroni): the false-alarm rate over the whole check is at most
//! [`SIGNIFICANCE`] (the fit's few parameters take a negligible part of n = thousands of
//! residuals' freedom). Where it rejects, the residual spectrum (Welch, Hann) says where: its
//! peaks above [`PEAK_RATIO`] times the median level, named by frequency.
//!
//! The robust covariance is the sandwich `H^-1 S H^-1` of the weighted least squares in
//! `theta = ln p`: `H = J'WJ` (the normal matrix) and `S` the long-run covariance of the scores
//! `g_t = sum_c J_(c,t) r_(c,t) / sigma_c^2` by Newey-West's Bartlett weights with Andrews' (1991)
//! automatic AR(1) bandwidth. With white residuals it is the usual `s^2 H^-1`.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The check's overall significance.
pub const SIGNIFICANCE: f64 = 0.05;
/// The Ljung-Box statistic's lags.
pub const LJUNG_BOX_LAGS: usize = 20;
/// The cross-correlation's lags (0 to this).
pub const CROSS_CORRELATION_LAGS: usize = 20;
/// A residual spectrum peak: this many times the spectrum's median level, or more.
pub const PEAK_RATIO: f64 = 8.0;
/// The Welch segment of the residual spectrum [samples] (fewer when the record is short).
pub const SPECTRUM_SEGMENT: usize = 1024;

/// One peak of a residual spectrum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualPeak {
    /// Its frequency (interpolated between bins) [Hz].
    pub frequency_hz: f64,
    /// Its level over the spectrum's median.
    pub ratio_to_median: f64,
    /// The fitted model's own mode it sits on (within [`MODEL_MODE_TOLERANCE`]), if any [Hz]:
    /// then it is that mode misfit, not a mechanism the model lacks.
    pub model_mode_hz: Option<f64>,
}

/// A residual peak this close to one of the model's own modes (relative) is that mode.
pub const MODEL_MODE_TOLERANCE: f64 = 0.1;

/// One channel's residual check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelCheck {
    /// The channel.
    pub channel: String,
    /// Residuals tested.
    pub samples: usize,
    /// The autocorrelation at lags 1, 2, ...
    pub autocorrelation: Vec<f64>,
    /// Its 95 % bound when white, `1.96 / sqrt(n)`.
    pub autocorrelation_bound: f64,
    /// The Ljung-Box statistic and its p-value.
    pub ljung_box_q: f64,
    /// [-]
    pub ljung_box_p: f64,
    /// The cross-correlation with the input at lags 0, 1, ... (the residual lagging).
    pub input_cross_correlation: Vec<f64>,
    /// The p-value of its largest magnitude (Bonferroni over the lags).
    pub input_cross_correlation_p: f64,
    /// The residual spectrum: frequencies [Hz] and power density [unit^2/Hz].
    pub spectrum_hz: Vec<f64>,
    /// [unit^2 / Hz]
    pub spectrum: Vec<f64>,
    /// Its peaks, strongest first (at most five).
    pub peaks: Vec<ResidualPeak>,
    /// Whether this channel's residuals fail the check.
    pub rejects: bool,
}

/// The whole model check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelCheck {
    /// The overall significance (Bonferroni over the tests).
    pub significance: f64,
    /// Each channel's check.
    pub channels: Vec<ChannelCheck>,
    /// Whether the model is rejected.
    pub rejects: bool,
    /// The verdict in words.
    pub verdict: String,
}

/// Half the width of the band around a residual peak a mode the model lacks occupies [Hz].
pub const PEAK_BAND_HALF_WIDTH_HZ: f64 = 3.0;

impl ModelCheck {
    /// The bands around the residual peaks of the rejecting channels (merged where they
    /// overlap), `PEAK_BAND_HALF_WIDTH_HZ` either side [Hz].
    pub fn peak_bands_hz(&self) -> Vec<(f64, f64)> {
        let mut bands: Vec<(f64, f64)> = self
            .channels
            .iter()
            .filter(|c| c.rejects)
            .flat_map(|c| c.peaks.iter())
            .filter(|p| p.model_mode_hz.is_none())
            .map(|p| {
                (
                    (p.frequency_hz - PEAK_BAND_HALF_WIDTH_HZ).max(0.0),
                    p.frequency_hz + PEAK_BAND_HALF_WIDTH_HZ,
                )
            })
            .collect();
        bands.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64)> = Vec::new();
        for b in bands {
            match merged.last_mut() {
                Some(last) if b.0 <= last.1 => last.1 = last.1.max(b.1),
                _ => merged.push(b),
            }
        }
        merged
    }
}

/// `sum (x_t - mean)(y_(t-k) - mean) / sqrt(sum (x - mean)^2 sum (y - mean)^2)` for k = 0..=max.
fn correlations(x: &[f64], y: &[f64], lags: std::ops::RangeInclusive<usize>) -> Vec<f64> {
    let n = x.len().min(y.len());
    let demeaned = |v: &[f64]| {
        #[allow(clippy::cast_precision_loss)]
        let mean = v[..n].iter().sum::<f64>() / n.max(1) as f64;
        v[..n].iter().map(|a| a - mean).collect::<Vec<f64>>()
    };
    let (dx, dy) = (demeaned(x), demeaned(y));
    let sx: f64 = dx.iter().map(|v| v * v).sum();
    let sy: f64 = dy.iter().map(|v| v * v).sum();
    let norm = (sx * sy).sqrt();
    lags.map(|k| {
        if k >= n || norm <= 0.0 || !norm.is_finite() {
            return 0.0;
        }
        dx[k..]
            .iter()
            .zip(&dy[..n - k])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / norm
    })
    .collect()
}

/// The regularised upper incomplete gamma function `Q(a, x)` (series below `a + 1`, Lentz's
/// continued fraction above).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_front = -x + a * x.ln() - libm::lgamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * ln_front.exp()).clamp(0.0, 1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            #[allow(clippy::cast_precision_loss)]
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (ln_front.exp() * h).clamp(0.0, 1.0)
    }
}

/// The chi-square distribution's upper tail `P(X > x)` with `dof` degrees of freedom.
pub fn chi_square_sf(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x)
}

/// The standard normal distribution's two-sided tail `P(|Z| > z)`.
pub fn normal_two_sided(z: f64) -> f64 {
    libm::erfc(z.abs() / std::f64::consts::SQRT_2)
}

/// The Ljung-Box statistic of `r` over lags 1..=h (at most its length less one) and its p-value.
pub fn ljung_box(r: &[f64], h: usize) -> (f64, f64) {
    // A lag needs two samples apart: fewer samples than lags test the lags there are.
    let h = h.min(r.len().saturating_sub(1));
    if h == 0 {
        return (0.0, 1.0);
    }
    #[allow(clippy::cast_precision_loss)]
    let n = r.len() as f64;
    let rho = correlations(r, r, 1..=h);
    #[allow(clippy::cast_precision_loss)]
    let q = n
        * (n + 2.0)
        * rho
            .iter()
            .enumerate()
            .map(|(i, v)| v * v / (n - (i + 1) as f64))
            .sum::<f64>();
    #[allow(clippy::cast_precision_loss)]
    (q, chi_square_sf(q, h as f64))
}

/// The one-sided power spectral density of `x` sampled every `dt` (Welch: Hann, half overlap,
/// the mean removed): frequencies [Hz] and density.
pub fn residual_spectrum(x: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    use rustfft::FftPlanner;
    use rustfft::num_complex::Complex64;
    let n = x.len();
    let mut len = SPECTRUM_SEGMENT;
    while len > 16 && len > n / 2 {
        len /= 2;
    }
    if n < 16 || dt <= 0.0 {
        return (Vec::new(), Vec::new());
    }
    #[allow(clippy::cast_precision_loss)]
    let window: Vec<f64> = (0..len)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / len as f64).cos())
        .collect();
    let u: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(len);
    let half = len / 2 + 1;
    let mut psd = vec![0.0; half];
    let mut segments = 0usize;
    let mut start = 0;
    let mut buf = vec![Complex64::new(0.0, 0.0); len];
    while start + len <= n {
        let seg = &x[start..start + len];
        #[allow(clippy::cast_precision_loss)]
        let mean = seg.iter().sum::<f64>() / len as f64;
        for i in 0..len {
            buf[i] = Complex64::new((seg[i] - mean) * window[i], 0.0);
        }
        fft.process(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            let two = if k == 0 || 2 * k == len { 1.0 } else { 2.0 };
            *p += two * buf[k].norm_sqr() * dt / u;
        }
        segments += 1;
        start += len / 2;
    }
    #[allow(clippy::cast_precision_loss)]
    for p in &mut psd {
        *p /= segments.max(1) as f64;
    }
    #[allow(clippy::cast_precision_loss)]
    let df = 1.0 / (len as f64 * dt);
    #[allow(clippy::cast_precision_loss)]
    let f = (0..half).map(|k| k as f64 * df).collect();
    (f, psd)
}

/// The spectrum's local maxima at least [`PEAK_RATIO`] times its median (the lowest bins, where
/// the mean's removal leaves the segments' drift, left out), strongest first, at most five; each
/// frequency interpolated by a parabola through the peak's three bins (in log power), and set
/// against the model's own modes `model_modes_hz`.
pub fn spectrum_peaks(f: &[f64], psd: &[f64], model_modes_hz: &[f64]) -> Vec<ResidualPeak> {
    if psd.len() < 5 {
        return Vec::new();
    }
    let mut sorted: Vec<f64> = psd[2..].to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    if median <= 0.0 || !median.is_finite() {
        return Vec::new();
    }
    let df = f[1] - f[0];
    let mut peaks: Vec<ResidualPeak> = (2..psd.len() - 1)
        .filter(|&k| psd[k] >= PEAK_RATIO * median && psd[k] > psd[k - 1] && psd[k] >= psd[k + 1])
        .map(|k| {
            let (a, b, c) = (psd[k - 1].ln(), psd[k].ln(), psd[k + 1].ln());
            let denom = a - 2.0 * b + c;
            let shift = if denom.abs() > 0.0 {
                (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            let frequency_hz = f[k] + shift * df;
            ResidualPeak {
                frequency_hz,
                ratio_to_median: psd[k] / median,
                model_mode_hz: model_modes_hz
                    .iter()
                    .copied()
                    .find(|m| (frequency_hz - m).abs() <= MODEL_MODE_TOLERANCE * m),
            }
        })
        .collect();
    peaks.sort_by(|x, y| y.ratio_to_median.total_cmp(&x.ratio_to_median));
    peaks.truncate(5);
    peaks
}

/// The check of one time record's residuals (`residuals[c]` per channel, named `names[c]`)
/// against the input `fa` sampled every `dt`; `model_modes_hz`, the fitted model's own modes.
pub fn check_model(
    names: &[String],
    residuals: &[Vec<f64>],
    fa: &[f64],
    dt: f64,
    model_modes_hz: &[f64],
) -> ModelCheck {
    #[allow(clippy::cast_precision_loss)]
    let per_test = SIGNIFICANCE / (2 * residuals.len().max(1)) as f64;
    let channels: Vec<ChannelCheck> = names
        .iter()
        .zip(residuals)
        .map(|(name, r)| {
            let n = r.len();
            #[allow(clippy::cast_precision_loss)]
            let root_n = (n as f64).sqrt();
            let autocorrelation = correlations(r, r, 1..=LJUNG_BOX_LAGS);
            let (q, p) = ljung_box(r, LJUNG_BOX_LAGS);
            let input_cross_correlation = correlations(r, fa, 0..=CROSS_CORRELATION_LAGS);
            let largest = input_cross_correlation
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            #[allow(clippy::cast_precision_loss)]
            let cross_p =
                (normal_two_sided(largest * root_n) * (CROSS_CORRELATION_LAGS + 1) as f64).min(1.0);
            let (spectrum_hz, spectrum) = residual_spectrum(r, dt);
            let rejects = p < per_test || cross_p < per_test;
            let peaks = if rejects {
                spectrum_peaks(&spectrum_hz, &spectrum, model_modes_hz)
            } else {
                Vec::new()
            };
            ChannelCheck {
                channel: name.clone(),
                samples: n,
                autocorrelation,
                autocorrelation_bound: 1.96 / root_n,
                ljung_box_q: q,
                ljung_box_p: p,
                input_cross_correlation,
                input_cross_correlation_p: cross_p,
                spectrum_hz,
                spectrum,
                peaks,
                rejects,
            }
        })
        .collect();
    let rejects = channels.iter().any(|c| c.rejects);
    let verdict = verdict_words(&channels, rejects);
    ModelCheck {
        significance: SIGNIFICANCE,
        channels,
        rejects,
        verdict,
    }
}

fn verdict_words(channels: &[ChannelCheck], rejects: bool) -> String {
    let pct = 100.0 * SIGNIFICANCE;
    if !rejects {
        return format!(
            "The residuals pass the model check at {pct:.0} % (white by Ljung-Box, uncorrelated with the input, in every channel): nothing in these data says the model lacks a mechanism."
        );
    }
    let mut parts = Vec::new();
    for c in channels.iter().filter(|c| c.rejects) {
        let why = if c.ljung_box_p < c.input_cross_correlation_p {
            format!("not white (Ljung-Box p = {:.1e})", c.ljung_box_p)
        } else {
            format!(
                "correlated with the input (p = {:.1e})",
                c.input_cross_correlation_p
            )
        };
        let unmodelled = c.peaks.iter().find(|p| p.model_mode_hz.is_none());
        let peak = match (unmodelled, c.peaks.first()) {
            (Some(p), _) => format!(
                ", with a peak at {:.1} Hz ({:.0} times the residual's median level): a mode or a signal the model does not have",
                p.frequency_hz, p.ratio_to_median
            ),
            (None, Some(p)) => format!(
                ", with a peak at {:.1} Hz, on the model's own {:.1} Hz mode: the fit leaves that mode's resonance in the residual",
                p.frequency_hz,
                p.model_mode_hz.unwrap_or(p.frequency_hz)
            ),
            (None, None) => String::new(),
        };
        parts.push(format!("the {} residual is {why}{peak}", c.channel));
    }
    format!(
        "The model check rejects the model at {pct:.0} %: {}. The estimates may be biased by what the model lacks; the standard errors shown are the robust ones.",
        parts.join("; ")
    )
}

/// The robust covariance of `theta = ln p`: `H^-1 S H^-1` with `H` the normal matrix and `S`
/// the Newey-West long-run covariance of the scores `scores[t]` (Bartlett weights, Andrews'
/// AR(1) bandwidth); returns it with the bandwidth used [lags], or `None` when `H` is singular.
pub fn robust_covariance(h: &DMatrix<f64>, scores: &[DVector<f64>]) -> Option<(DMatrix<f64>, f64)> {
    let p = h.nrows();
    let n = scores.len();
    if n < 4 || p == 0 {
        return None;
    }
    let h_inv = h.clone().try_inverse()?;
    // Andrews (1991): AR(1) fitted to each score component.
    let (mut num, mut den) = (0.0, 0.0);
    for a in 0..p {
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for t in 1..n {
            sxy += scores[t][a] * scores[t - 1][a];
            sxx += scores[t - 1][a] * scores[t - 1][a];
        }
        if sxx <= 0.0 {
            continue;
        }
        let rho = (sxy / sxx).clamp(-0.97, 0.97);
        #[allow(clippy::cast_precision_loss)]
        let s2 = (1..n)
            .map(|t| (scores[t][a] - rho * scores[t - 1][a]).powi(2))
            .sum::<f64>()
            / (n - 1) as f64;
        num += 4.0 * rho * rho * s2 * s2 / ((1.0 - rho).powi(6) * (1.0 + rho).powi(2));
        den += s2 * s2 / (1.0 - rho).powi(4);
    }
    #[allow(clippy::cast_precision_loss)]
    let bandwidth = if den > 0.0 {
        (1.1447 * (num / den * n as f64).cbrt()).min(n as f64 / 2.0)
    } else {
        0.0
    };
    // Bandwidth below n / 2: a whole number of lags.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let lags = bandwidth.floor() as usize;
    // Gamma_l = sum_t g_t g_(t-l)', accumulated without allocating per sample.
    let gamma = |l: usize| {
        DMatrix::<f64>::from_fn(p, p, |i, j| {
            (l..n).map(|t| scores[t][i] * scores[t - l][j]).sum()
        })
    };
    let mut s = gamma(0);
    for l in 1..=lags {
        #[allow(clippy::cast_precision_loss)]
        let w = 1.0 - l as f64 / (lags as f64 + 1.0);
        let g = gamma(l);
        s += (&g + g.transpose()) * w;
    }
    let cov = &h_inv * s * &h_inv;
    cov.iter()
        .all(|v| v.is_finite())
        .then_some((cov, bandwidth))
}
