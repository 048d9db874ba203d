//! The statistics of a dispersion: mean, spread, percentiles with distribution-free confidence
//! intervals, histograms, a proportion's Wilson interval, rank correlations and first-order
//! Sobol indices by pick-freeze.

use serde::{Deserialize, Serialize};

use super::distribution::normal_quantile;

/// The confidence of every interval here.
pub const CONFIDENCE: f64 = 0.95;

/// Bins of a histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// A histogram: `counts[i]` values in `[edges[i], edges[i + 1])` (the last bin closed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// The bin edges, one more than the counts.
    pub edges: Vec<f64>,
    /// Values per bin.
    pub counts: Vec<usize>,
}

/// One metric's statistics over the samples where it is defined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Samples where the metric is defined (a restitution is not, when the contact latched).
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (n - 1).
    pub sd: f64,
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// The 5th percentile's 95 % confidence interval (order statistics).
    pub p5_ci: [f64; 2],
    /// The 95th percentile's 95 % confidence interval.
    pub p95_ci: [f64; 2],
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// The histogram.
    pub histogram: Histogram,
}

/// The `p` quantile of sorted values (linear between order statistics, as R's type 7).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    #[allow(clippy::cast_precision_loss)]
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    #[allow(clippy::cast_precision_loss)]
    let frac = h - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// A distribution-free confidence interval of the `p` quantile: the order statistics whose
/// ranks bracket `n p` by the binomial's normal approximation.
pub fn quantile_interval(sorted: &[f64], p: f64) -> [f64; 2] {
    let n = sorted.len();
    if n == 0 {
        return [f64::NAN, f64::NAN];
    }
    let z = normal_quantile(0.5 + CONFIDENCE / 2.0);
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    let half = z * (nf * p * (1.0 - p)).sqrt();
    // 1-based ranks, clamped to the sample.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let lo = (nf * p - half).floor().max(1.0) as usize;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let hi = ((nf * p + half).ceil() as usize).clamp(1, n);
    [sorted[lo.min(n) - 1], sorted[hi - 1]]
}

/// The histogram of `values` over [min, max] in [`HISTOGRAM_BINS`] bins.
pub fn histogram(sorted: &[f64]) -> Histogram {
    let (Some(&lo), Some(&hi)) = (sorted.first(), sorted.last()) else {
        return Histogram {
            edges: Vec::new(),
            counts: Vec::new(),
        };
    };
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 1e-9 * lo.abs() };
        (lo - pad, hi + pad)
    };
    #[allow(clippy::cast_precision_loss)]
    let width = (hi - lo) / HISTOGRAM_BINS as f64;
    #[allow(clippy::cast_precision_loss)]
    let edges: Vec<f64> = (0..=HISTOGRAM_BINS)
        .map(|i| {
            if i == HISTOGRAM_BINS {
                hi
            } else {
                lo + i as f64 * width
            }
        })
        .collect();
    let mut counts = vec![0; HISTOGRAM_BINS];
    for v in sorted {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let b = (((v - lo) / width).floor().max(0.0) as usize).min(HISTOGRAM_BINS - 1);
        counts[b] += 1;
    }
    Histogram { edges, counts }
}

/// The summary of the finite values among `values`; None when there are none.
pub fn summarize(values: &[f64]) -> Option<Summary> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    let mean = sorted.iter().sum::<f64>() / nf;
    let sd = if n > 1 {
        (sorted.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt()
    } else {
        0.0
    };
    Some(Summary {
        count: n,
        mean,
        sd,
        p5: quantile_sorted(&sorted, 0.05),
        p50: quantile_sorted(&sorted, 0.5),
        p95: quantile_sorted(&sorted, 0.95),
        p5_ci: quantile_interval(&sorted, 0.05),
        p95_ci: quantile_interval(&sorted, 0.95),
        min: sorted[0],
        max: sorted[n - 1],
        histogram: histogram(&sorted),
    })
}

/// A proportion with its Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// Successes over trials.
    pub estimate: f64,
    /// The interval's lower end.
    pub lo: f64,
    /// Its upper end.
    pub hi: f64,
    /// Successes.
    pub successes: usize,
    /// Trials.
    pub trials: usize,
}

/// The Wilson score interval of `successes` in `trials` at [`CONFIDENCE`].
pub fn wilson(successes: usize, trials: usize) -> Proportion {
    if trials == 0 {
        return Proportion {
            estimate: f64::NAN,
            lo: 0.0,
            hi: 1.0,
            successes,
            trials,
        };
    }
    let z = normal_quantile(0.5 + CONFIDENCE / 2.0);
    #[allow(clippy::cast_precision_loss)]
    let (k, n) = (successes as f64, trials as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Proportion {
        estimate: p,
        lo: (centre - half).max(0.0),
        hi: (centre + half).min(1.0),
        successes,
        trials,
    }
}

/// The ranks of `x` (1-based, ties given their average rank).
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        #[allow(clippy::cast_precision_loss)]
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for k in &order[i..=j] {
            r[*k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Pearson's correlation; None when either side has no spread.
pub fn correlation(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    let (mx, my) = (x.iter().sum::<f64>() / nf, y.iter().sum::<f64>() / nf);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation of `x` and `y`.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    correlation(&ranks(x), &ranks(y))
}

/// The first-order Sobol index of an input by pick-freeze (Saltelli et al. 2010): `f_a`, `f_b`
/// the outputs at two independent point sets, `f_ab` at A with that input's coordinates taken
/// from B. `V_i = mean(f_B (f_AB - f_A))` over the variance of `f_A` and `f_B` together.
pub fn first_order_index(f_a: &[f64], f_b: &[f64], f_ab: &[f64]) -> Option<f64> {
    let n = f_a.len().min(f_b.len()).min(f_ab.len());
    if n < 2 {
        return None;
    }
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    let all: Vec<f64> = f_a[..n].iter().chain(&f_b[..n]).copied().collect();
    let mean = all.iter().sum::<f64>() / (2.0 * nf);
    let var = all.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (2.0 * nf - 1.0);
    if var <= 0.0 || !var.is_finite() {
        return None;
    }
    let vi = (0..n).map(|j| f_b[j] * (f_ab[j] - f_a[j])).sum::<f64>() / nf;
    Some(vi / var)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    /// Wilson's interval at 95 % for 0 of 10 and 5 of 10, against the printed values (Newcombe
    /// 1998, table I: 0-0.2775 and 0.2366-0.7634).
    #[test]
    fn wilson_matches_newcombe() {
        let a = wilson(0, 10);
        assert!(a.lo.abs() < 1e-12 && (a.hi - 0.2775).abs() < 5e-5, "{a:?}");
        let b = wilson(5, 10);
        assert!(
            (b.lo - 0.2366).abs() < 5e-5 && (b.hi - 0.7634).abs() < 5e-5,
            "{b:?}"
        );
    }
}
