//! The statistics of a dispersion: mean, spread, percentiles with distribution-free confidence
//! intervals, histograms, a proportion's Wilson interval, rank correlations with Fisher's
//! interval, and first-order and total Sobol indices by pick-freeze with bootstrap intervals.
//!
//! The Sobol estimators (Saltelli et al. 2010, Table 2; Jansen 1999), on outputs `f_A`, `f_B` at
//! two independent point sets and `f_ABi` at A with input i's coordinates from B, `f0` and `V`
//! the mean and variance of `f_A` and `f_B` together:
//! first order `S_i = mean((f_B - f0) (f_ABi - f_A)) / V` (centred: without `- f0` the estimate
//! carries the output's mean squared into its noise, 3 to 5 times the spread for a metric far
//! from zero; SALib centres the same way), total `ST_i = mean((f_A - f_ABi)^2) / (2 V)`. Each
//! index's 95 % interval is the percentile interval of [`BOOTSTRAP_REPLICATES`] bootstrap
//! resamples of the sample rows (the same rows for `f_A`, `f_B` and every `f_ABi`), from a fixed
//! seed, so a report repeats exactly.

use serde::{Deserialize, Serialize};

use super::distribution::normal_quantile;

/// The confidence of every interval here.
pub const CONFIDENCE: f64 = 0.95;

/// Bins of a histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// Bootstrap resamples behind each Sobol index's and the spread's interval.
pub const BOOTSTRAP_REPLICATES: usize = 300;

/// A metric whose variance is below this fraction of its mean square does not vary (a lossless
/// contact's restitution varies by rounding alone): it has no sensitivity to anything.
pub const NO_SPREAD_RELATIVE_VARIANCE: f64 = 1e-20;

/// An estimate with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The estimate.
    pub estimate: f64,
    /// Its 95 % confidence interval `[lo, hi]`.
    pub interval: [f64; 2],
}

/// One metric's sensitivity to one input (or group): the first-order and total Sobol indices
/// (`--sensitivity sobol`) or the rank correlation (`rank`), each with its interval; where an
/// index does not exist (the metric does not vary, too few samples), `None` and the reason.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct InputSensitivity {
    /// The first-order Sobol index: the share of the metric's variance this input explains alone.
    pub first: Option<Estimate>,
    /// The total Sobol index: its share with every interaction it takes part in (near 0: the
    /// input may be fixed).
    pub total: Option<Estimate>,
    /// Spearman's rank correlation (the rank method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rank_correlation: Option<Estimate>,
    /// Why an index is missing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl InputSensitivity {
    /// The headline number: the first-order index, else the rank correlation.
    pub fn headline(&self) -> Option<f64> {
        self.first.or(self.rank_correlation).map(|e| e.estimate)
    }
}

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
    /// The mean's 95 % confidence interval (normal, `sd / sqrt(n)`).
    #[serde(default)]
    pub mean_ci: [f64; 2],
    /// Standard deviation (n - 1).
    pub sd: f64,
    /// The standard deviation's 95 % confidence interval (bootstrap percentile).
    #[serde(default)]
    pub sd_ci: [f64; 2],
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// The median's 95 % confidence interval (order statistics).
    #[serde(default)]
    pub p50_ci: [f64; 2],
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
    let z = normal_quantile(0.5 + CONFIDENCE / 2.0);
    let half = z * sd / nf.sqrt();
    Some(Summary {
        count: n,
        mean,
        mean_ci: [mean - half, mean + half],
        sd,
        sd_ci: sd_interval(&sorted),
        p5: quantile_sorted(&sorted, 0.05),
        p50: quantile_sorted(&sorted, 0.5),
        p50_ci: quantile_interval(&sorted, 0.5),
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

/// Spearman's rank correlation with its interval (Fisher's z, the standard error
/// `sqrt(1.06 / (n - 3))` of Fieller, Hartley and Pearson 1957).
pub fn spearman_estimate(x: &[f64], y: &[f64]) -> InputSensitivity {
    let n = x.len().min(y.len());
    match spearman(x, y) {
        Some(r) if n > 3 => {
            #[allow(clippy::cast_precision_loss)]
            let se = (1.06 / (n as f64 - 3.0)).sqrt();
            let z = normal_quantile(0.5 + CONFIDENCE / 2.0);
            let centre = r.clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh();
            InputSensitivity {
                // (At |r| = 1 the transform saturates: the interval holds r itself.)
                rank_correlation: Some(Estimate {
                    estimate: r,
                    interval: [
                        (centre - z * se).tanh().min(r),
                        (centre + z * se).tanh().max(r),
                    ],
                }),
                ..InputSensitivity::default()
            }
        }
        _ => InputSensitivity {
            reason: Some(if n <= 3 {
                "fewer than four samples".to_owned()
            } else {
                "the metric or the input does not vary over the samples".to_owned()
            }),
            ..InputSensitivity::default()
        },
    }
}

/// The first-order and total Sobol indices of each group by pick-freeze (see the module
/// documentation): `f_a`, `f_b` at two independent point sets, `f_ab[g]` at A with group g's
/// coordinates from B, all on the same rows. `seed`: the bootstrap's.
pub fn sobol_indices(
    f_a: &[f64],
    f_b: &[f64],
    f_ab: &[Vec<f64>],
    seed: u64,
) -> Vec<InputSensitivity> {
    use rand::{Rng as _, SeedableRng as _};
    let n = f_ab
        .iter()
        .map(Vec::len)
        .fold(f_a.len().min(f_b.len()), usize::min);
    let missing = |why: &str| InputSensitivity {
        reason: Some(why.to_owned()),
        ..InputSensitivity::default()
    };
    if n < 4 {
        return vec![missing("fewer than four samples where the metric is defined"); f_ab.len()];
    }
    let rows: Vec<usize> = (0..n).collect();
    let Some(point) = sobol_at(f_a, f_b, f_ab, &rows) else {
        return vec![
            missing(
                "the metric does not vary over the samples (its variance is below 1e-20 of its \
                 mean square): no input moves it, and no index exists"
            );
            f_ab.len()
        ];
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut boots: Vec<Vec<(f64, f64)>> =
        vec![Vec::with_capacity(BOOTSTRAP_REPLICATES); f_ab.len()];
    let mut resample = vec![0usize; n];
    for _ in 0..BOOTSTRAP_REPLICATES {
        for r in &mut resample {
            *r = rng.random_range(0..n);
        }
        if let Some(b) = sobol_at(f_a, f_b, f_ab, &resample) {
            for (g, v) in b.into_iter().enumerate() {
                boots[g].push(v);
            }
        }
    }
    point
        .into_iter()
        .zip(boots)
        .map(|((first, total), b)| {
            let (mut fs, mut ts): (Vec<f64>, Vec<f64>) = b.into_iter().unzip();
            InputSensitivity {
                first: Some(Estimate {
                    estimate: first,
                    interval: percentile_interval(&mut fs),
                }),
                total: Some(Estimate {
                    estimate: total,
                    interval: percentile_interval(&mut ts),
                }),
                ..InputSensitivity::default()
            }
        })
        .collect()
}

/// Every group's (first, total) on the rows `rows`; `None` when the metric does not vary there.
fn sobol_at(
    f_a: &[f64],
    f_b: &[f64],
    f_ab: &[Vec<f64>],
    rows: &[usize],
) -> Option<Vec<(f64, f64)>> {
    #[allow(clippy::cast_precision_loss)]
    let nf = rows.len() as f64;
    let f0 = rows.iter().map(|&j| f_a[j] + f_b[j]).sum::<f64>() / (2.0 * nf);
    let var = rows
        .iter()
        .map(|&j| (f_a[j] - f0).powi(2) + (f_b[j] - f0).powi(2))
        .sum::<f64>()
        / (2.0 * nf - 1.0);
    let square = rows
        .iter()
        .map(|&j| f_a[j] * f_a[j] + f_b[j] * f_b[j])
        .sum::<f64>()
        / (2.0 * nf);
    if !(var.is_finite() && var > NO_SPREAD_RELATIVE_VARIANCE * square && var > 0.0) {
        return None;
    }
    Some(
        f_ab.iter()
            .map(|ab| {
                let (mut v1, mut vt) = (0.0, 0.0);
                for &j in rows {
                    v1 += (f_b[j] - f0) * (ab[j] - f_a[j]);
                    vt += (f_a[j] - ab[j]).powi(2);
                }
                (v1 / nf / var, vt / (2.0 * nf) / var)
            })
            .collect(),
    )
}

/// The 2.5 and 97.5 percentiles of `values` (sorted here).
fn percentile_interval(values: &mut [f64]) -> [f64; 2] {
    values.sort_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - CONFIDENCE);
    [
        quantile_sorted(values, tail),
        quantile_sorted(values, 1.0 - tail),
    ]
}

/// The standard deviation's bootstrap percentile interval (a fixed seed: a report repeats).
fn sd_interval(values: &[f64]) -> [f64; 2] {
    use rand::{Rng as _, SeedableRng as _};
    let n = values.len();
    if n < 2 {
        return [0.0, 0.0];
    }
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5d_u64 ^ n as u64);
    let mut sds = Vec::with_capacity(BOOTSTRAP_REPLICATES);
    for _ in 0..BOOTSTRAP_REPLICATES {
        let (mut s, mut s2) = (0.0, 0.0);
        let pick: Vec<f64> = (0..n).map(|_| values[rng.random_range(0..n)]).collect();
        for v in &pick {
            s += v;
        }
        let mean = s / nf;
        for v in &pick {
            s2 += (v - mean).powi(2);
        }
        sds.push((s2 / (nf - 1.0)).sqrt());
    }
    percentile_interval(&mut sds)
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
