//! The classroom's quick damping estimates: the logarithmic decrement of a free decay (peaks and
//! troughs), the half-power bandwidth of a frequency response, and the circle fit of its mobility,
//! each turned into c1 by solving for the c1 whose first damped mode has that damping ratio.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::data::{Channel, ChannelKind, Measurement};
use super::settings::Method;
use crate::error::ModelError;
use crate::modal::ModalAnalysis;
use crate::params::{MAX_MAGNITUDE, MIN_MAGNITUDE, Parameters};

/// A damping ratio estimated from data, and what it was read from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DampingEstimate {
    /// The estimated damping ratio of the mode.
    pub damping_ratio: f64,
    /// The mode's frequency as the method sees it [Hz] (damped for the decay, the peak's for the
    /// half-power points, undamped for the circle).
    pub frequency_hz: f64,
    /// How many extrema, points or samples the estimate used.
    pub points_used: usize,
    /// The times or frequencies the method read (extrema times [s], or the half-power frequencies
    /// and the peak [Hz], or the circle's points [Hz]).
    pub marks: Vec<f64>,
}

/// Logarithmic decrement over successive extrema, troughs included: the swings between neighbouring
/// extrema `S_k = |y_k - y_(k+1)|` are free of the offset and shrink by `q = exp(-pi zeta /
/// sqrt(1 - zeta^2))` per half period; `ln S_k` is fitted by a straight line in k (weighted by S_k^2). Uses the
/// record from the last change of Fa on (the free decay), extrema refined by a parabola through
/// three samples, and stops at swings below 20 times the noise of the first differences.
pub fn log_decrement(t_s: &[f64], y: &[f64], fa_n: &[f64]) -> Result<DampingEstimate, ModelError> {
    let n = t_s.len().min(y.len()).min(fa_n.len());
    if n < 8 {
        return Err(ModelError::parse("log decrement", "too few samples"));
    }
    // The free decay starts after the last sample where Fa is more than 2 % of its largest
    // departure away from its final value (a measured Fa carries noise at every sample).
    let f_end = fa_n[n - 1];
    let departure = fa_n[..n]
        .iter()
        .fold(0.0_f64, |m, f| m.max((f - f_end).abs()));
    let start = (0..n)
        .rev()
        .find(|&k| (fa_n[k] - f_end).abs() > 0.02 * departure)
        .map_or(0, |k| k + 1);
    let (t, y) = (&t_s[start..n], &y[start..n]);
    if t.len() < 8 {
        return Err(ModelError::parse(
            "log decrement",
            "the record has no free decay: Fa must stay constant over its end",
        ));
    }
    // The noise of the differences (median absolute deviation), for the hysteresis and the floor.
    let mut d: Vec<f64> = y
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    d.sort_by(f64::total_cmp);
    let noise = d[d.len() / 2] / 0.6745 / 6.0_f64.sqrt();
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let band = 3.0 * noise;
    // Half cycles: the stretches between crossings of the mean (with hysteresis); one extremum each.
    let mut extrema: Vec<(f64, f64)> = Vec::new();
    let mut sign = 0i8;
    let mut best: Option<usize> = None;
    let flush = |best: Option<usize>, extrema: &mut Vec<(f64, f64)>| {
        if let Some(k) = best {
            extrema.push(refine(t, y, k));
        }
    };
    for k in 0..y.len() {
        let s = if y[k] > mean + band {
            1
        } else if y[k] < mean - band {
            -1
        } else {
            0
        };
        if s != 0 && s != sign {
            if sign != 0 {
                flush(best, &mut extrema);
            }
            sign = s;
            best = Some(k);
        } else if s != 0
            && let Some(b) = best
            && (y[k] - mean).abs() > (y[b] - mean).abs()
        {
            best = Some(k);
        }
    }
    // The last half cycle may be cut by the record's end: keep it only if it turned.
    if let Some(b) = best
        && b + 1 < y.len()
        && b > 0
    {
        flush(Some(b), &mut extrema);
    }
    // The first extremum may be the release itself, not a turning point: drop it if it is at the start.
    if extrema.first().is_some_and(|e| e.0 <= t[1]) {
        extrema.remove(0);
    }
    let swings: Vec<f64> = extrema
        .windows(2)
        .map(|w| (w[0].1 - w[1].1).abs())
        .collect();
    let floor = 20.0 * noise;
    let used = swings
        .iter()
        .position(|s| *s < floor)
        .unwrap_or(swings.len());
    if used < 3 {
        return Err(ModelError::parse(
            "log decrement",
            format!(
                "found {} usable swings in the free decay (at least 3 are needed): is there an oscillating decay above the noise?",
                used
            ),
        ));
    }
    // Least-squares line through ln S_k against k, weighted by S_k^2: noise of a fixed size
    // moves ln S_k by about noise / S_k, so the small late swings count for less.
    let xs: Vec<f64> = (0..used).map(|k| k as f64).collect();
    let ls: Vec<f64> = swings[..used].iter().map(|s| s.ln()).collect();
    let ws: Vec<f64> = swings[..used].iter().map(|s| s * s).collect();
    let slope = weighted_line_slope(&xs, &ls, &ws);
    let delta_half = -slope;
    if !(delta_half > 0.0 && delta_half.is_finite()) {
        return Err(ModelError::parse(
            "log decrement",
            "the swings do not decay (the mode is not damped, or the record is not a free decay)",
        ));
    }
    let zeta = delta_half / (PI * PI + delta_half * delta_half).sqrt();
    let span = extrema[used].0 - extrema[0].0;
    let fd = used as f64 / (2.0 * span);
    Ok(DampingEstimate {
        damping_ratio: zeta,
        frequency_hz: fd,
        points_used: used + 1,
        marks: extrema[..=used].iter().map(|e| e.0).collect(),
    })
}

/// The extremum near sample k: the vertex of the parabola through k-1, k, k+1 (uniform steps).
fn refine(t: &[f64], y: &[f64], k: usize) -> (f64, f64) {
    if k == 0 || k + 1 >= y.len() {
        return (t[k], y[k]);
    }
    let (a, b, c) = (y[k - 1], y[k], y[k + 1]);
    let den = a - 2.0 * b + c;
    if den == 0.0 {
        return (t[k], b);
    }
    let u = 0.5 * (a - c) / den;
    let h = t[k + 1] - t[k];
    (t[k] + u * h, b - 0.25 * (a - c) * u)
}

/// Where the parabola through three points (x_i, y_i) equals `level`, nearest x[0]; local
/// coordinates keep it well conditioned.
fn quadratic_crossing(x: [f64; 3], y: [f64; 3], level: f64) -> Option<f64> {
    let (x1, x2) = (x[1] - x[0], x[2] - x[0]);
    let (s1, s2) = ((y[1] - y[0]) / x1, (y[2] - y[0]) / x2);
    let a = (s1 - s2) / (x1 - x2);
    let b = s1 - a * x1;
    let c = y[0] - level;
    if a == 0.0 {
        return (b != 0.0).then(|| x[0] - c / b);
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The root of smaller magnitude, without cancellation.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let r = if q != 0.0 { c / q } else { 0.0 };
    Some(x[0] + r)
}

fn weighted_line_slope(x: &[f64], y: &[f64], w: &[f64]) -> f64 {
    let sw: f64 = w.iter().sum();
    let mx = x.iter().zip(w).map(|(a, w)| a * w).sum::<f64>() / sw;
    let my = y.iter().zip(w).map(|(a, w)| a * w).sum::<f64>() / sw;
    let sxy: f64 = x
        .iter()
        .zip(y)
        .zip(w)
        .map(|((a, b), w)| w * (a - mx) * (b - my))
        .sum();
    let sxx: f64 = x.iter().zip(w).map(|(a, w)| w * (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn line_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The local maximum of |H| nearest `near_hz` (or the largest, if None): its index.
fn peak_index(f: &[f64], mag: &[f64], near_hz: Option<f64>) -> Option<usize> {
    let peaks =
        (1..mag.len().saturating_sub(1)).filter(|&k| mag[k] >= mag[k - 1] && mag[k] > mag[k + 1]);
    match near_hz {
        Some(f0) => {
            peaks.min_by(|&a, &b| (f[a] / f0).ln().abs().total_cmp(&(f[b] / f0).ln().abs()))
        }
        None => peaks.max_by(|&a, &b| mag[a].total_cmp(&mag[b])),
    }
}

/// Half-power bandwidth: `zeta = (f2 - f1) / (2 f_peak)`, where |H| falls to `|H|max / sqrt 2` on
/// either side of the resonance peak nearest `near_hz` (linear interpolation between points; the
/// peak refined by a parabola in frequency).
pub fn half_power(
    f_hz: &[f64],
    h: &[Complex64],
    near_hz: Option<f64>,
) -> Result<DampingEstimate, ModelError> {
    let mag: Vec<f64> = h.iter().map(|v| v.norm()).collect();
    let k = peak_index(f_hz, &mag, near_hz).ok_or_else(|| {
        ModelError::parse(
            "half-power",
            "the response has no resonance peak inside its frequency range",
        )
    })?;
    // Near a resonance 1 / |H|^2 is nearly quadratic in f^2 (exactly, for one mode): the peak is
    // the vertex of the parabola in f^2 through three points, and the half-power crossings are
    // interpolated linearly in (f^2, 1 / |H|^2).
    let u: Vec<f64> = f_hz.iter().map(|f| f * f).collect();
    let v: Vec<f64> = mag.iter().map(|m| 1.0 / (m * m)).collect();
    let (fp, hp) = {
        // In local coordinates X = u - u[k] (well conditioned): y = y1 + B X + A X^2.
        let (x0, x2) = (u[k - 1] - u[k], u[k + 1] - u[k]);
        let (y0, y1, y2) = (v[k - 1], v[k], v[k + 1]);
        let (s0, s2) = ((y0 - y1) / x0, (y2 - y1) / x2);
        let a = (s0 - s2) / (x0 - x2);
        let bb = s0 - a * x0;
        let xv = -bb / (2.0 * a);
        let yv = y1 - bb * bb / (4.0 * a);
        if a > 0.0 && yv > 0.0 && xv > x0 && xv < x2 {
            ((u[k] + xv).sqrt(), 1.0 / yv.sqrt())
        } else {
            (f_hz[k], mag[k])
        }
    };
    let level = 2.0 / (hp * hp);
    let cross = |range: &mut dyn Iterator<Item = usize>| -> Option<f64> {
        for j in range {
            let (a, b) = (j, j + 1);
            if (v[a] - level) * (v[b] - level) <= 0.0 && v[a] != v[b] {
                let linear = u[a] + (level - v[a]) / (v[b] - v[a]) * (u[b] - u[a]);
                // The parabola through a third neighbour (exact for one mode), if it crosses inside.
                let c = if b + 1 < u.len() {
                    b + 1
                } else {
                    a.saturating_sub(1)
                };
                let root = quadratic_crossing([u[a], u[b], u[c]], [v[a], v[b], v[c]], level)
                    .filter(|r| (*r - u[a]) * (*r - u[b]) <= 0.0);
                return Some(root.unwrap_or(linear).sqrt());
            }
        }
        None
    };
    let f1 = cross(&mut (0..k).rev()).ok_or_else(|| {
        ModelError::parse(
            "half-power",
            "the response does not fall to the half-power level below the peak: widen the range",
        )
    })?;
    let f2 = cross(&mut (k..mag.len() - 1)).ok_or_else(|| {
        ModelError::parse(
            "half-power",
            "the response does not fall to the half-power level above the peak: widen the range",
        )
    })?;
    let used = f_hz.iter().filter(|f| **f >= f1 && **f <= f2).count();
    Ok(DampingEstimate {
        damping_ratio: (f2 - f1) / (2.0 * fp),
        frequency_hz: fp,
        points_used: used,
        marks: vec![f1, fp, f2],
    })
}

/// The mobility (velocity per force) of a motion response: the circle of a viscously damped mode.
pub fn mobility(
    output: Channel,
    f_hz: &[f64],
    h: &[Complex64],
) -> Result<Vec<Complex64>, ModelError> {
    let kind = output.kind();
    if kind == ChannelKind::SensorForce {
        return Err(ModelError::parse(
            "circle fit",
            "needs a motion output (x, v or a): the sensor force is not a mobility",
        ));
    }
    Ok(f_hz
        .iter()
        .zip(h)
        .map(|(f, h)| {
            let iw = Complex64::new(0.0, TAU * f);
            match kind {
                ChannelKind::Displacement(_) => h * iw,
                ChannelKind::Acceleration(_) => h / iw,
                ChannelKind::Velocity(_) | ChannelKind::SensorForce => *h,
            }
        })
        .collect())
}

/// Circle fit of the mobility around the peak nearest `near_hz`: the points inside the half-power
/// band get an algebraic (Kasa) circle; each point's angle psi from the resonance diameter (the line
/// from the origin through the centre) obeys `omega tan(psi / 2) = (omega^2 - omega_n^2) / (2 zeta
/// omega_n)` for one viscously damped mode, a straight line in omega^2 whose slope and intercept give
/// omega_n and zeta. Exact for one mode; the other modes' residual shifts the circle.
pub fn circle_fit(
    output: Channel,
    f_hz: &[f64],
    h: &[Complex64],
    near_hz: Option<f64>,
) -> Result<DampingEstimate, ModelError> {
    let y = mobility(output, f_hz, h)?;
    let mag: Vec<f64> = y.iter().map(|v| v.norm()).collect();
    let k = peak_index(f_hz, &mag, near_hz).ok_or_else(|| {
        ModelError::parse(
            "circle fit",
            "the response has no resonance peak inside its frequency range",
        )
    })?;
    let level = mag[k] / 2.0_f64.sqrt();
    let mut lo = k;
    while lo > 0 && mag[lo - 1] >= level {
        lo -= 1;
    }
    let mut hi = k;
    while hi + 1 < mag.len() && mag[hi + 1] >= level {
        hi += 1;
    }
    // At least 5 points: widen by one on each side if the band is thin.
    while hi - lo + 1 < 5 && (lo > 0 || hi + 1 < mag.len()) {
        lo = lo.saturating_sub(1);
        hi = (hi + 1).min(mag.len() - 1);
    }
    let pts = &y[lo..=hi];
    if pts.len() < 5 {
        return Err(ModelError::parse(
            "circle fit",
            "fewer than 5 points around the resonance",
        ));
    }
    // Kasa: minimise sum (x^2 + y^2 + D x + E y + F)^2.
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut v = nalgebra::Vector3::<f64>::zeros();
    for p in pts {
        let row = nalgebra::Vector3::new(p.re, p.im, 1.0);
        let rhs = -(p.re * p.re + p.im * p.im);
        m += row * row.transpose();
        v += row * rhs;
    }
    let sol = m
        .lu()
        .solve(&v)
        .ok_or_else(|| ModelError::parse("circle fit", "the points do not determine a circle"))?;
    let centre = Complex64::new(-sol[0] / 2.0, -sol[1] / 2.0);
    if centre.norm() == 0.0 {
        return Err(ModelError::parse(
            "circle fit",
            "the circle is centred on the origin",
        ));
    }
    let reference = centre.arg();
    // psi grows as the angle falls (the point runs clockwise with frequency).
    let mut xs = Vec::with_capacity(pts.len());
    let mut ys = Vec::with_capacity(pts.len());
    for (p, f) in pts.iter().zip(&f_hz[lo..=hi]) {
        let psi = wrap(reference - (p - centre).arg());
        let w = TAU * f;
        xs.push(w * w);
        ys.push(w * (psi / 2.0).tan());
    }
    let a = line_slope(&xs, &ys);
    let mx = xs.iter().sum::<f64>() / xs.len() as f64;
    let my = ys.iter().sum::<f64>() / ys.len() as f64;
    let b = my - a * mx;
    let wn2 = -b / a;
    if !(a > 0.0 && wn2 > 0.0) {
        return Err(ModelError::parse(
            "circle fit",
            "the points do not follow one damped mode",
        ));
    }
    let wn = wn2.sqrt();
    Ok(DampingEstimate {
        damping_ratio: 1.0 / (2.0 * a * wn),
        frequency_hz: wn / TAU,
        points_used: pts.len(),
        marks: f_hz[lo..=hi].to_vec(),
    })
}

fn wrap(a: f64) -> f64 {
    let mut a = a % TAU;
    if a > PI {
        a -= TAU;
    } else if a < -PI {
        a += TAU;
    }
    a
}

/// The c1 whose first damped mode has damping ratio `zeta`, all other parameters as in `p`
/// (bisection on ln c1; the first mode's damping grows with c1 up to where it stops oscillating).
pub fn c1_for_damping_ratio(p: &Parameters, zeta: f64) -> Result<f64, ModelError> {
    if !(zeta.is_finite() && zeta > 0.0 && zeta < 1.0) {
        return Err(ModelError::out_of_range(
            "damping ratio",
            zeta,
            "a ratio between 0 and 1",
        ));
    }
    let unreachable = || {
        ModelError::parse(
            "c1 from damping",
            "no c1 in the allowed range gives mode 1 that much damping",
        )
    };
    let zeta_of = |log_c1: f64| -> Result<f64, ModelError> {
        let mut q = *p;
        q.c1_n_s_per_m = 10f64.powf(log_c1).clamp(MIN_MAGNITUDE, MAX_MAGNITUDE);
        ModalAnalysis::new(&q)
            .map(|m| m.damped[0].damping_ratio)
            .map_err(|_| unreachable())
    };
    // Bracket in log10 c1 around sqrt(k m), inside the allowed range [1e-6, 1e13].
    let scale = (p.k1_n_per_m.max(p.k4_n_per_m).max(1.0) * (p.m1_kg + p.m2_kg + p.m3_kg))
        .sqrt()
        .log10();
    let (min, max) = (MIN_MAGNITUDE.log10(), MAX_MAGNITUDE.log10());
    let mut lo = (scale - 6.0).max(min);
    let mut hi = (scale + 6.0).min(max);
    if zeta_of(lo)? > zeta {
        return Err(ModelError::parse(
            "c1 from damping",
            "the other parameters alone give mode 1 more damping than that",
        ));
    }
    while zeta_of(hi)? < zeta {
        if hi >= max {
            return Err(unreachable());
        }
        hi = (hi + 1.0).min(max);
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if zeta_of(mid)? < zeta {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-14 {
            break;
        }
    }
    Ok(10f64
        .powf(0.5 * (lo + hi))
        .clamp(MIN_MAGNITUDE, MAX_MAGNITUDE))
}

/// A quick method's c1, or why it does not apply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuickResult {
    /// The method.
    pub method: Method,
    /// Its damping estimate.
    pub damping: Option<DampingEstimate>,
    /// The c1 that gives mode 1 that damping ratio [N s/m].
    pub c1_n_s_per_m: Option<f64>,
    /// Why it gave nothing.
    pub error: Option<String>,
}

/// The channel a quick method reads: the one asked for, else the first displacement, velocity,
/// acceleration.
fn quick_channel(data: &Measurement, asked: Option<Channel>) -> Result<Channel, ModelError> {
    let channels = data.channels();
    match asked {
        Some(c) if channels.contains(&c) => Ok(c),
        Some(c) => Err(ModelError::parse(
            format!("output {c}"),
            format!(
                "the data have no channel {c} (they have {})",
                channels
                    .iter()
                    .map(|c| c.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
        None => Channel::ALL
            .into_iter()
            .filter(|c| *c != Channel::FSensor)
            .find(|c| channels.contains(c))
            .ok_or_else(|| {
                ModelError::parse("log decrement", "needs a motion channel (x, v or a)")
            }),
    }
}

/// One quick method on `data`: its damping estimate and the c1 that gives it.
pub fn quick_estimate(
    p: &Parameters,
    data: &Measurement,
    method: Method,
    output: Option<Channel>,
) -> QuickResult {
    let near = crate::modal::ModalAnalysis::new(p)
        .ok()
        .map(|m| m.damped[0].natural_frequency_hz);
    let damping = match (method, data) {
        (Method::LogDecrement, Measurement::Time(r)) => {
            quick_channel(data, output).and_then(|c| match r.channel(c) {
                Some(y) => log_decrement(&r.t_s, y, &r.fa_n),
                None => Err(ModelError::parse("log decrement", "needs a motion channel")),
            })
        }
        (Method::HalfPower, Measurement::Frequency(r)) => {
            half_power(&r.frequency_hz, &r.response, near)
        }
        (Method::Circle, Measurement::Frequency(r)) => {
            circle_fit(r.output, &r.frequency_hz, &r.response, near)
        }
        (Method::LogDecrement, Measurement::Frequency(_)) => Err(ModelError::parse(
            "log decrement",
            "needs a time record of a free decay (t,Fa,<outputs>), not a frequency response",
        )),
        (_, Measurement::Time(_)) => Err(ModelError::parse(
            method.as_str(),
            "needs a frequency response (frequency_hz,re,im), not a time record",
        )),
        (Method::LeastSquares, _) => Err(ModelError::parse(
            "quick estimate",
            "least squares is not a quick method",
        )),
    };
    match damping.and_then(|d| c1_for_damping_ratio(p, d.damping_ratio).map(|c| (d, c))) {
        Ok((d, c1)) => QuickResult {
            method,
            damping: Some(d),
            c1_n_s_per_m: Some(c1),
            error: None,
        },
        Err(e) => QuickResult {
            method,
            damping: None,
            c1_n_s_per_m: None,
            error: Some(e.to_string()),
        },
    }
}

/// The quick methods that apply to this kind of data.
pub fn quick_methods_for(data: &Measurement) -> &'static [Method] {
    match data {
        Measurement::Time(_) => &[Method::LogDecrement],
        Measurement::Frequency(_) => &[Method::HalfPower, Method::Circle],
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// One mode: y = exp(-zeta wn t) cos(wd t) + offset, after a release at t = 0.
    #[test]
    fn log_decrement_recovers_a_single_mode() {
        for zeta in [0.005_f64, 0.02, 0.08] {
            let wn = TAU * 4.0;
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            let t: Vec<f64> = (0..4000).map(|k| f64::from(k) * 1e-3).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|t| 3e-4 * (-zeta * wn * t).exp() * (wd * t).cos() - 1e-4)
                .collect();
            let fa: Vec<f64> = t
                .iter()
                .map(|t| if *t == 0.0 { 100.0 } else { 0.0 })
                .collect();
            let e = log_decrement(&t, &y, &fa).unwrap();
            assert!(
                (e.damping_ratio / zeta - 1.0).abs() < 1e-4,
                "zeta {zeta}: {}",
                e.damping_ratio
            );
            assert!(
                (e.frequency_hz / (wd / TAU) - 1.0).abs() < 1e-4,
                "{}",
                e.frequency_hz
            );
        }
    }

    fn one_dof(f: f64, m: f64, k: f64, c: f64) -> Complex64 {
        let w = TAU * f;
        Complex64::new(1.0, 0.0) / Complex64::new(k - m * w * w, c * w)
    }

    /// Half-power points of one mode's receptance in closed form: r^2 = 1 - 2 zeta^2 -+ 2 zeta
    /// sqrt(1 - zeta^2), the peak at r^2 = 1 - 2 zeta^2.
    #[test]
    fn half_power_matches_the_closed_form_points() {
        let (m, k) = (2400.0_f64, 1.7e6_f64);
        let fnat = (k / m).sqrt() / TAU;
        for zeta in [0.01_f64, 0.05] {
            let c = 2.0 * zeta * (k * m).sqrt();
            let f: Vec<f64> = (0..20001)
                .map(|i| fnat * (0.5 + f64::from(i) * 1e-4))
                .collect();
            let h: Vec<Complex64> = f.iter().map(|f| one_dof(*f, m, k, c)).collect();
            let e = half_power(&f, &h, None).unwrap();
            let s = 2.0 * zeta * (1.0 - zeta * zeta).sqrt();
            let (r1, r2, rp) = (
                (1.0 - 2.0 * zeta * zeta - s).sqrt(),
                (1.0 - 2.0 * zeta * zeta + s).sqrt(),
                (1.0 - 2.0 * zeta * zeta).sqrt(),
            );
            let expected = (r2 - r1) / (2.0 * rp);
            assert!(
                (e.damping_ratio / expected - 1.0).abs() < 1e-9,
                "zeta {zeta}: {} vs {expected}; marks {:?} expected {:?}",
                e.damping_ratio,
                e.marks.iter().map(|m| m / fnat).collect::<Vec<_>>(),
                (r1, rp, r2)
            );
            assert!((e.frequency_hz / (fnat * rp) - 1.0).abs() < 1e-8);
        }
    }

    /// What docs/calibration.md says of the half-power formula: its own error on one exact
    /// mode grows as zeta^2, 6 % at zeta = 0.17 (6.3 % in closed form), a quarter of that at half
    /// the damping.
    #[test]
    fn half_power_reads_six_percent_high_at_zeta_0_17() {
        let (m, k) = (2400.0_f64, 1.7e6_f64);
        let fnat = (k / m).sqrt() / TAU;
        let error = |zeta: f64| {
            let c = 2.0 * zeta * (k * m).sqrt();
            let f: Vec<f64> = (0..30001)
                .map(|i| fnat * (0.3 + f64::from(i) * 1e-4))
                .collect();
            let h: Vec<Complex64> = f.iter().map(|f| one_dof(*f, m, k, c)).collect();
            half_power(&f, &h, None).unwrap().damping_ratio / zeta - 1.0
        };
        let (high, low) = (error(0.17), error(0.085));
        assert!((0.055..0.07).contains(&high), "{high}");
        assert!((3.5..4.6).contains(&(high / low)), "{high} / {low}");
    }

    /// The mobility circle of one viscous mode gives its zeta and omega_n exactly.
    #[test]
    fn circle_fit_is_exact_for_one_mode() {
        let (m, k) = (2400.0_f64, 1.7e6_f64);
        let fnat = (k / m).sqrt() / TAU;
        for zeta in [0.01_f64, 0.05, 0.2] {
            let c = 2.0 * zeta * (k * m).sqrt();
            let f: Vec<f64> = (0..400)
                .map(|i| fnat * (0.2 + f64::from(i) * 5e-3))
                .collect();
            let h: Vec<Complex64> = f.iter().map(|f| one_dof(*f, m, k, c)).collect();
            let e = circle_fit(Channel::X1, &f, &h, None).unwrap();
            assert!(
                (e.damping_ratio / zeta - 1.0).abs() < 1e-9,
                "zeta {zeta}: {}",
                e.damping_ratio
            );
            assert!(
                (e.frequency_hz / fnat - 1.0).abs() < 1e-9,
                "{}",
                e.frequency_hz
            );
        }
    }

    /// c1 from a damping ratio: the modal analysis at that c1 gives the ratio back, and for a
    /// nearly rigid upper stack (k2, k3 huge, k4 = 0) c1 = 2 zeta sqrt(k1 (m1 + m2 + m3)).
    #[test]
    fn c1_for_a_damping_ratio() {
        let p = Parameters::paper();
        let c1 = c1_for_damping_ratio(&p, 0.03).unwrap();
        let mut q = p;
        q.c1_n_s_per_m = c1;
        let z = ModalAnalysis::new(&q).unwrap().damped[0].damping_ratio;
        assert!((z / 0.03 - 1.0).abs() < 1e-10, "{z}");
        let mut rigid = p;
        rigid.k2_n_per_m = 1e12;
        rigid.k3_n_per_m = 1e12;
        rigid.k4_n_per_m = 0.0;
        let c = c1_for_damping_ratio(&rigid, 0.03).unwrap();
        let closed = 2.0 * 0.03 * (rigid.k1_n_per_m * (p.m1_kg + p.m2_kg + p.m3_kg)).sqrt();
        assert!((c / closed - 1.0).abs() < 1e-5, "{c} vs {closed}");
    }
}
