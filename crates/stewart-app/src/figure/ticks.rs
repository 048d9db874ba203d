//! Axis ticks and their labels, the same on screen and in every saved figure: 1-2-5 steps on a
//! linear axis, decades (with 2 and 5 when few are in view) on a log10 axis.

use super::model::Scale;

/// A tick: where (plot coordinates) and its label (None for a minor tick).
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Position in plot coordinates.
    pub at: f64,
    /// The label, for a major tick.
    pub label: Option<String>,
}

/// Ticks over a range: 1-2-5 steps on a linear axis (4 to 10 of them); on a log10 axis a labelled
/// tick at every decade (every few decades when there are many) with minor ticks at 2..9, and
/// labels at 2 and 5 too when fewer than two decades are in range (and 1-2-5 steps of the values
/// when even those give fewer than two labels).
pub fn ticks(range: [f64; 2], scale: Scale) -> Vec<Tick> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    match scale {
        Scale::Linear => {
            let step = nice_step((hi - lo) / 6.0);
            if !(step.is_finite() && step > 0.0) {
                return Vec::new();
            }
            let first = (lo / step).ceil() as i64;
            let last = (hi / step).floor() as i64;
            (first..=last)
                .map(|k| {
                    let v = k as f64 * step;
                    Tick {
                        at: v,
                        label: Some(linear_label(v, step)),
                    }
                })
                .collect()
        }
        Scale::Log10 => {
            // Beyond f64's decades there is nothing to label (and the loop stays short).
            let (lo, hi) = (lo.max(-307.0), hi.min(308.0));
            if hi <= lo {
                return Vec::new();
            }
            let (d0, d1) = (lo.floor() as i64, hi.ceil() as i64);
            let decades = hi - lo;
            let every = ((decades / 8.0).ceil() as i64).max(1);
            let few = decades < 2.0;
            let mut out = Vec::new();
            for d in d0..=d1 {
                for m in 1..10 {
                    let at = d as f64 + f64::from(m).log10();
                    if at < lo - 1e-12 || at > hi + 1e-12 {
                        continue;
                    }
                    let labelled =
                        (m == 1 && d.rem_euclid(every) == 0) || (few && (m == 2 || m == 5));
                    if m != 1 && decades > 6.0 {
                        continue;
                    }
                    out.push(Tick {
                        at,
                        label: labelled.then(|| decade_label(d, m)),
                    });
                }
            }
            if out.iter().filter(|t| t.label.is_some()).count() >= 2 {
                return out;
            }
            // Under a decade with fewer than two of 1, 2, 5 in view: 1-2-5 steps of the values
            // themselves, placed at their logarithms.
            let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
            ticks([vlo, vhi], Scale::Linear)
                .into_iter()
                .filter(|t| t.at > 0.0)
                .map(|t| Tick {
                    at: t.at.log10(),
                    label: t.label,
                })
                .collect()
        }
    }
}

fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    }
}

fn linear_label(v: f64, step: f64) -> String {
    if v == 0.0 || v.abs() < step * 1e-9 {
        return "0".to_owned();
    }
    let e = step.log10().floor() as i32;
    let big = v.abs().log10().floor() as i32;
    if big >= 6 || e <= -5 {
        // Mantissa digits enough to tell neighbouring ticks apart.
        let digits = (big - e).clamp(0, 16) as usize;
        format!("{v:.digits$e}")
    } else {
        let decimals = (-e).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

/// The label of `m x 10^d` on a log axis, on screen and in files: `0.01` to `5000` written out,
/// `1e4`, `2e-5` beyond.
pub fn decade_label(d: i64, m: u32) -> String {
    if (-3..=3).contains(&d) {
        let v = f64::from(m) * 10f64.powi(d as i32);
        let decimals = (-d).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{m}e{d}")
    }
}
