//! The H1 frequency response estimate and coherence from input/output records by Welch averaging.
//!
//! Frequency response estimation from input/output records: the H1 estimator `S_uy / S_uu` with
//! Welch averaging (overlapping, detrended, windowed segments, rustfft) and the coherence
//! `|S_uy|^2 / (S_uu S_yy)`; frequency response data read from CSV; selecting samples for a fit.

use num_complex::Complex64;
use std::sync::Arc;

use rustfft::algorithm::{BluesteinsAlgorithm, Radix4};
use rustfft::{Fft, FftDirection};
use serde::{Deserialize, Serialize};

use super::chirp::{Records, read_numeric_rows};
use super::vectfit::FitData;
use crate::error::ModelError;

/// The longest Welch segment [samples] (FFT buffers stay below about 200 MB).
pub const MAX_SEGMENT_LEN: usize = 1 << 22;

/// The window applied to each segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// Hann (raised cosine), the default.
    #[default]
    Hann,
    /// No taper.
    Rectangular,
}

/// What is removed from each segment before windowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Detrend {
    /// Nothing.
    None,
    /// The mean.
    Mean,
    /// The least-squares straight line (removes an integrator's drift), the default.
    #[default]
    Linear,
}

/// Welch averaging settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WelchSettings {
    /// Samples per segment; 0 picks the largest power of two at most half the record.
    pub segment_len: usize,
    /// Overlap of consecutive segments, a fraction in [0, 0.95].
    pub overlap: f64,
    /// Window.
    pub window: Window,
    /// Detrending.
    pub detrend: Detrend,
}

impl Default for WelchSettings {
    fn default() -> Self {
        Self {
            segment_len: 0,
            overlap: 0.75,
            window: Window::Hann,
            detrend: Detrend::Linear,
        }
    }
}

/// An estimated frequency response with its coherence and spectra.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FrfEstimate {
    /// [Hz], from 0 to the Nyquist frequency.
    pub frequency_hz: Vec<f64>,
    /// H1 = S_uy / S_uu (NaN where the input has no power).
    pub h1: Vec<Complex64>,
    /// Magnitude-squared coherence in [0, 1] (NaN where undefined).
    pub coherence: Vec<f64>,
    /// One-sided input power spectral density [input^2 / Hz].
    pub input_psd: Vec<f64>,
    /// One-sided output power spectral density [output^2 / Hz].
    pub output_psd: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
    /// Samples per segment.
    pub segment_len: usize,
}

fn detrend(x: &mut [f64], how: Detrend) {
    let n = x.len();
    if n == 0 {
        return;
    }
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    match how {
        Detrend::None => {}
        Detrend::Mean => {
            let mean = x.iter().sum::<f64>() / nf;
            x.iter_mut().for_each(|v| *v -= mean);
        }
        Detrend::Linear => {
            // Fit a + b (i - c) with c the centre: the two unknowns decouple.
            let c = (nf - 1.0) / 2.0;
            let mean = x.iter().sum::<f64>() / nf;
            let mut sxy = 0.0;
            let mut sxx = 0.0;
            for (i, v) in x.iter().enumerate() {
                #[allow(clippy::cast_precision_loss)]
                let t = i as f64 - c;
                sxy += t * v;
                sxx += t * t;
            }
            let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
            for (i, v) in x.iter_mut().enumerate() {
                #[allow(clippy::cast_precision_loss)]
                let t = i as f64 - c;
                *v -= mean + slope * t;
            }
        }
    }
}

/// A forward FFT of any length: radix-4 for powers of two, else Bluestein's algorithm on a
/// radix-4 inner transform. (Built directly rather than by rustfft's planner, which links every
/// algorithm and would add about 100 kB to the browser build.)
fn plan_fft(len: usize) -> Arc<dyn Fft<f64>> {
    if len.is_power_of_two() {
        Arc::new(Radix4::new(len, FftDirection::Forward))
    } else {
        let inner = (2 * len - 1).next_power_of_two();
        Arc::new(BluesteinsAlgorithm::new(
            len,
            Arc::new(Radix4::new(inner, FftDirection::Forward)),
        ))
    }
}

/// The H1 estimate of the records' frequency response.
pub fn estimate_h1(records: &Records, settings: &WelchSettings) -> Result<FrfEstimate, ModelError> {
    let dt = records.validate()?;
    let n = records.time_s.len();
    if !(settings.overlap.is_finite() && (0.0..=0.95).contains(&settings.overlap)) {
        return Err(ModelError::out_of_range(
            "overlap",
            settings.overlap,
            "a fraction from 0 to 0.95",
        ));
    }
    let len = if settings.segment_len == 0 {
        let mut l = 16usize;
        while l * 2 <= n / 2 {
            l *= 2;
        }
        l
    } else {
        settings.segment_len
    };
    if len < 16 || len > n || len > MAX_SEGMENT_LEN {
        #[allow(clippy::cast_precision_loss)]
        return Err(ModelError::out_of_range(
            "segment_len",
            len as f64,
            format!(
                "a whole number of samples from 16 to the record's {} (at most {MAX_SEGMENT_LEN})",
                n.min(MAX_SEGMENT_LEN)
            ),
        ));
    }
    #[allow(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss
    )]
    let step = ((len as f64) * (1.0 - settings.overlap)).round().max(1.0) as usize;
    // Enough segments to reach the record's end (a chirp's last frequencies live there), their
    // starts spread evenly, so the overlap is at least the requested one.
    let segments = (n - len).div_ceil(step) + 1;
    let start_of = |s: usize| {
        if segments == 1 {
            0
        } else {
            // In u64: on wasm32 the product can exceed usize.
            let (s, span, m) = (s as u64, (n - len) as u64, (segments - 1) as u64);
            usize::try_from((s * span + m / 2) / m).unwrap_or(0)
        }
    };
    #[allow(clippy::cast_precision_loss)]
    let window: Vec<f64> = match settings.window {
        Window::Rectangular => vec![1.0; len],
        // The periodic Hann window (as scipy.signal.get_window('hann')).
        Window::Hann => (0..len)
            .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / len as f64).cos())
            .collect(),
    };
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = plan_fft(len);
    let bins = len / 2 + 1;
    let mut suu = vec![0.0; bins];
    let mut syy = vec![0.0; bins];
    let mut suy = vec![Complex64::new(0.0, 0.0); bins];
    let mut u_seg = vec![0.0; len];
    let mut y_seg = vec![0.0; len];
    let mut u_buf = vec![Complex64::new(0.0, 0.0); len];
    let mut y_buf = vec![Complex64::new(0.0, 0.0); len];
    for s in 0..segments {
        let start = start_of(s);
        u_seg.copy_from_slice(&records.input[start..start + len]);
        y_seg.copy_from_slice(&records.output[start..start + len]);
        detrend(&mut u_seg, settings.detrend);
        detrend(&mut y_seg, settings.detrend);
        for i in 0..len {
            u_buf[i] = Complex64::new(u_seg[i] * window[i], 0.0);
            y_buf[i] = Complex64::new(y_seg[i] * window[i], 0.0);
        }
        fft.process(&mut u_buf);
        fft.process(&mut y_buf);
        for k in 0..bins {
            suu[k] += u_buf[k].norm_sqr();
            syy[k] += y_buf[k].norm_sqr();
            suy[k] += u_buf[k].conj() * y_buf[k];
        }
    }
    let fs = 1.0 / dt;
    #[allow(clippy::cast_precision_loss)]
    let norm = 1.0 / (fs * window_power * segments as f64);
    let mut estimate = FrfEstimate {
        segments,
        segment_len: len,
        ..FrfEstimate::default()
    };
    let tiny = f64::EPSILON * suu.iter().copied().fold(0.0_f64, f64::max);
    for k in 0..bins {
        // One-sided: double every bin but 0 Hz and (for even lengths) the Nyquist bin.
        let one_sided = if k == 0 || (len % 2 == 0 && k == len / 2) {
            1.0
        } else {
            2.0
        };
        #[allow(clippy::cast_precision_loss)]
        estimate.frequency_hz.push(k as f64 * fs / len as f64);
        let (pu, py, puy) = (suu[k], syy[k], suy[k]);
        if pu > tiny && pu > 0.0 {
            estimate.h1.push(puy / pu);
            estimate.coherence.push(if py > 0.0 {
                (puy.norm_sqr() / (pu * py)).clamp(0.0, 1.0)
            } else {
                f64::NAN
            });
        } else {
            estimate.h1.push(Complex64::new(f64::NAN, f64::NAN));
            estimate.coherence.push(f64::NAN);
        }
        estimate.input_psd.push(pu * norm * one_sided);
        estimate.output_psd.push(py * norm * one_sided);
    }
    Ok(estimate)
}

/// Which samples of an estimate go into a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Selection {
    /// Lowest frequency kept [Hz].
    pub f_min_hz: f64,
    /// Highest frequency kept [Hz].
    pub f_max_hz: f64,
    /// Samples with lower coherence are dropped.
    pub min_coherence: f64,
    /// At most this many samples, thinned to even spacing in log frequency (0: keep all).
    pub max_points: usize,
}

impl Default for Selection {
    fn default() -> Self {
        Self {
            f_min_hz: 0.0,
            f_max_hz: f64::INFINITY,
            min_coherence: 0.9,
            max_points: 800,
        }
    }
}

impl FrfEstimate {
    /// The lowest frequency worth fitting by default [Hz]: four bins up (below, the Hann window's
    /// main lobe reaches 0 Hz).
    pub fn lowest_resolved_hz(&self) -> f64 {
        self.frequency_hz.get(4).copied().unwrap_or(0.0)
    }

    /// The samples for a fit: inside the band, above 0 Hz, finite, coherent enough, log-thinned.
    pub fn select(&self, selection: &Selection) -> Result<FitData, ModelError> {
        let mut kept: Vec<(f64, Complex64)> = self
            .frequency_hz
            .iter()
            .zip(&self.h1)
            .zip(&self.coherence)
            .filter(|((f, h), c)| {
                **f > 0.0
                    && **f >= selection.f_min_hz
                    && **f <= selection.f_max_hz
                    && h.re.is_finite()
                    && h.im.is_finite()
                    && h.norm() > 0.0
                    && c.is_finite()
                    && **c >= selection.min_coherence
            })
            .map(|((f, h), _)| (*f, *h))
            .collect();
        if kept.is_empty() {
            return Err(ModelError::parse(
                "frequency response estimate",
                format!(
                    "no sample between {} and {} Hz has coherence of at least {}",
                    selection.f_min_hz, selection.f_max_hz, selection.min_coherence
                ),
            ));
        }
        if selection.max_points > 0 && kept.len() > selection.max_points {
            kept = thin_log(&kept, selection.max_points);
        }
        Ok(FitData {
            frequency_hz: kept.iter().map(|k| k.0).collect(),
            response: kept.iter().map(|k| k.1).collect(),
        })
    }
}

/// Fit weights from an estimate's coherence: `gamma / (sqrt(1 - gamma^2) |H|)`, the inverse of
/// H1's standard deviation up to a constant (Bendat & Piersol), so noisy samples count less.
pub fn coherence_weights(data: &FitData, estimate: &FrfEstimate) -> Vec<f64> {
    data.frequency_hz
        .iter()
        .zip(&data.response)
        .map(|(f, h)| {
            let k = estimate
                .frequency_hz
                .partition_point(|g| g < f)
                .min(estimate.frequency_hz.len().saturating_sub(1));
            let g2 = estimate
                .coherence
                .get(k)
                .copied()
                .unwrap_or(1.0)
                .clamp(0.0, 1.0 - 1e-9);
            g2.sqrt() / ((1.0 - g2).sqrt() * h.norm().max(f64::MIN_POSITIVE))
        })
        .collect()
}

/// Keeps at most `count` samples (sorted by frequency, all above 0 Hz), consecutive kept ones at
/// least a gap apart in log frequency: every sample where they are sparse (low frequencies of a
/// linear FFT grid), fewer where dense. The gap is the smallest that keeps the count (bisection),
/// so the kept samples run to the top of the band.
fn thin_log(samples: &[(f64, Complex64)], count: usize) -> Vec<(f64, Complex64)> {
    let pick = |gap: f64| -> Vec<(f64, Complex64)> {
        let mut out = Vec::new();
        let mut last = f64::NEG_INFINITY;
        for s in samples {
            let l = s.0.ln();
            if l - last >= gap {
                out.push(*s);
                last = l;
            }
        }
        // Always end on the band's last sample.
        if let (Some(end), Some(kept)) = (samples.last(), out.last().copied())
            && kept.0 < end.0
        {
            if out.len() > 1 && end.0.ln() - kept.0.ln() < 0.5 * gap {
                out.pop();
            }
            out.push(*end);
        }
        out
    };
    let span = samples[samples.len() - 1].0.ln() - samples[0].0.ln();
    let (mut lo, mut hi) = (0.0, span.max(0.0) + 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if pick(mid).len() > count {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    pick(hi)
}

/// The layout of a frequency response CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrdLayout {
    /// `frequency_hz,re,im`
    RealImaginary,
    /// `frequency_hz,magnitude,phase_deg`
    MagnitudePhase,
}

/// Reads frequency response data: `frequency_hz,re,im` or `frequency_hz,magnitude,phase_deg`
/// (told apart by the header line; without one, `re,im` is assumed).
pub fn frequency_data_from_csv(text: &str) -> Result<(FitData, FrdLayout), ModelError> {
    let rows = read_numeric_rows(
        text,
        3,
        "frequency_hz,re,im or frequency_hz,magnitude,phase_deg",
    )?;
    let layout = match &rows.header {
        Some(h) if h.len() >= 3 => {
            let second = h[1].as_str();
            let third = h[2].as_str();
            if second.starts_with("mag") || third.starts_with("phase") {
                FrdLayout::MagnitudePhase
            } else if second.starts_with("re") || second == "real" {
                FrdLayout::RealImaginary
            } else {
                return Err(ModelError::parse(
                    "CSV header",
                    format!(
                        "'{}' is neither frequency_hz,re,im nor frequency_hz,magnitude,phase_deg",
                        h.join(",")
                    ),
                ));
            }
        }
        Some(h) => {
            return Err(ModelError::parse(
                "CSV header",
                format!(
                    "'{}' has fewer than 3 columns; expected frequency_hz,re,im or frequency_hz,magnitude,phase_deg",
                    h.join(",")
                ),
            ));
        }
        None => FrdLayout::RealImaginary,
    };
    let mut data = FitData::default();
    for (i, r) in rows.rows.iter().enumerate() {
        let (f, a, b) = (r[0], r[1], r[2]);
        if !(f.is_finite() && f >= 0.0) {
            return Err(ModelError::out_of_range(
                format!("frequency_hz in data row {}", i + 1),
                f,
                "a finite frequency of at least 0 Hz",
            ));
        }
        let h = match layout {
            FrdLayout::RealImaginary => Complex64::new(a, b),
            FrdLayout::MagnitudePhase => {
                if !(a.is_finite() && a >= 0.0) {
                    return Err(ModelError::out_of_range(
                        format!("magnitude in data row {}", i + 1),
                        a,
                        "a finite magnitude of at least 0",
                    ));
                }
                Complex64::from_polar(a, b.to_radians())
            }
        };
        if !(h.re.is_finite() && h.im.is_finite()) {
            return Err(ModelError::parse(
                format!("data row {}", i + 1),
                "the response must be finite",
            ));
        }
        data.frequency_hz.push(f);
        data.response.push(h);
    }
    Ok((data, layout))
}

/// One column (0-based) of a numeric CSV with at least `column + 1` columns, one value per data row
/// (a header line and `#` comments allowed).
pub fn column_of_csv(text: &str, column: usize, layout: &str) -> Result<Vec<f64>, ModelError> {
    let rows = read_numeric_rows(text, column + 1, layout)?;
    Ok(rows.rows.iter().map(|r| r[column]).collect())
}

/// Writes `frequency_hz,re,im` with a header.
pub fn frequency_data_to_csv(data: &FitData) -> String {
    let mut out = String::from("frequency_hz,re,im\n");
    for (f, h) in data.frequency_hz.iter().zip(&data.response) {
        out.push_str(&format!("{f},{},{}\n", h.re, h.im));
    }
    out
}
