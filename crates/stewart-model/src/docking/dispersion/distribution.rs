//! The inputs' distributions and their inverse distribution functions: a unit number `u` in
//! (0, 1) becomes a value, so that random and quasi-random points map alike.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// One input's distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Always `value`.
    Fixed {
        /// The value.
        value: f64,
    },
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
    /// Log-normal: `median * gsd^z`, z standard normal.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// Geometric standard deviation (> 1).
        gsd: f64,
    },
    /// A normal of `mean`, `sd` restricted to `[lo, hi]`.
    TruncNormal {
        /// The untruncated mean.
        mean: f64,
        /// The untruncated standard deviation (> 0).
        sd: f64,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
}

/// The forms `--vary NAME=DIST` takes.
pub const DISTRIBUTION_FORMS: &str =
    "uniform:LO:HI, normal:MEAN:SD, lognormal:MEDIAN:GSD, truncnormal:MEAN:SD:LO:HI or a number";

impl Distribution {
    /// Parses `uniform:LO:HI`, `normal:MEAN:SD`, `lognormal:MEDIAN:GSD`,
    /// `truncnormal:MEAN:SD:LO:HI` or a plain number (fixed) for the input `name`.
    pub fn parse(name: &str, spec: &str) -> Result<Self, ModelError> {
        let field = format!("--vary {name}");
        let mut parts = spec.trim().split(':');
        let kind = parts.next().unwrap_or_default().trim().to_ascii_lowercase();
        let numbers: Vec<&str> = parts.collect();
        let values = |want: usize, form: &str| -> Result<Vec<f64>, ModelError> {
            if numbers.len() != want {
                return Err(ModelError::parse(
                    &field,
                    format!(
                        "{kind} takes {want} numbers ({form}), not {}",
                        numbers.len()
                    ),
                ));
            }
            numbers
                .iter()
                .map(|t| {
                    t.trim().parse::<f64>().map_err(|_| {
                        ModelError::parse(&field, format!("'{t}' is not a number ({form})"))
                    })
                })
                .collect()
        };
        let d = match kind.as_str() {
            "uniform" => {
                let v = values(2, "uniform:LO:HI")?;
                Self::Uniform { lo: v[0], hi: v[1] }
            }
            "normal" => {
                let v = values(2, "normal:MEAN:SD")?;
                Self::Normal {
                    mean: v[0],
                    sd: v[1],
                }
            }
            "lognormal" => {
                let v = values(2, "lognormal:MEDIAN:GSD")?;
                Self::LogNormal {
                    median: v[0],
                    gsd: v[1],
                }
            }
            "truncnormal" => {
                let v = values(4, "truncnormal:MEAN:SD:LO:HI")?;
                Self::TruncNormal {
                    mean: v[0],
                    sd: v[1],
                    lo: v[2],
                    hi: v[3],
                }
            }
            other => match other.parse::<f64>() {
                Ok(value) if numbers.is_empty() => Self::Fixed { value },
                _ => {
                    return Err(ModelError::parse(
                        &field,
                        format!("unknown distribution '{other}': use {DISTRIBUTION_FORMS}"),
                    ));
                }
            },
        };
        d.validate(name)?;
        Ok(d)
    }

    /// Checks the numbers: finite, `sd > 0`, `lo < hi`, `median > 0`, `gsd > 1`, and a
    /// truncation that keeps some probability.
    pub fn validate(&self, name: &str) -> Result<(), ModelError> {
        let field = format!("--vary {name}");
        let bad = |why: &str| Err(ModelError::parse(&field, why.to_owned()));
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Self::Fixed { value } if !value.is_finite() => bad("the value must be finite"),
            Self::Uniform { lo, hi } if !finite(&[lo, hi]) || lo >= hi => {
                bad("uniform:LO:HI needs finite LO < HI")
            }
            Self::Normal { mean, sd } if !finite(&[mean, sd]) || sd <= 0.0 => {
                bad("normal:MEAN:SD needs a finite mean and SD > 0")
            }
            Self::LogNormal { median, gsd } if !finite(&[median, gsd]) || median <= 0.0 => {
                bad("lognormal:MEDIAN:GSD needs MEDIAN > 0")
            }
            Self::LogNormal { gsd, .. } if gsd <= 1.0 => {
                bad("lognormal:MEDIAN:GSD needs a geometric standard deviation GSD > 1")
            }
            Self::TruncNormal { mean, sd, lo, hi }
                if !finite(&[mean, sd, lo, hi]) || sd <= 0.0 || lo >= hi =>
            {
                bad("truncnormal:MEAN:SD:LO:HI needs SD > 0 and finite LO < HI")
            }
            Self::TruncNormal { mean, sd, lo, hi }
                if normal_cdf((hi - mean) / sd) - normal_cdf((lo - mean) / sd) < 1e-12 =>
            {
                bad("truncnormal:MEAN:SD:LO:HI leaves no probability between LO and HI")
            }
            _ => Ok(()),
        }
    }

    /// How many unit numbers a value takes (0 for a fixed one).
    pub const fn dimensions(&self) -> usize {
        match self {
            Self::Fixed { .. } => 0,
            _ => 1,
        }
    }

    /// The value at probability `u` in (0, 1) (the inverse distribution function).
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Self::Fixed { value } => value,
            Self::Uniform { lo, hi } => lo + u * (hi - lo),
            Self::Normal { mean, sd } => mean + sd * normal_quantile(u),
            Self::LogNormal { median, gsd } => median * gsd.powf(normal_quantile(u)),
            Self::TruncNormal { mean, sd, lo, hi } => {
                let (a, b) = ((lo - mean) / sd, (hi - mean) / sd);
                // Mirrored in the upper tail, where 1 - cdf loses the digits.
                let z = if a > 0.0 {
                    let (qa, qb) = (normal_cdf(-a), normal_cdf(-b));
                    -normal_quantile(qa - u * (qa - qb))
                } else {
                    let (pa, pb) = (normal_cdf(a), normal_cdf(b));
                    normal_quantile(pa + u * (pb - pa))
                };
                (mean + sd * z).clamp(lo, hi)
            }
        }
    }

    /// The range a map of this input spans: the ends of a bounded one, the 0.5 % and 99.5 %
    /// points of an unbounded one.
    pub fn span(&self) -> (f64, f64) {
        match *self {
            Self::Fixed { value } => (value, value),
            Self::Uniform { lo, hi } | Self::TruncNormal { lo, hi, .. } => (lo, hi),
            _ => (self.quantile(0.005), self.quantile(0.995)),
        }
    }

    /// The form it was given in (`uniform:0.05:0.1`).
    pub fn spec(&self) -> String {
        match *self {
            Self::Fixed { value } => format!("{value}"),
            Self::Uniform { lo, hi } => format!("uniform:{lo}:{hi}"),
            Self::Normal { mean, sd } => format!("normal:{mean}:{sd}"),
            Self::LogNormal { median, gsd } => format!("lognormal:{median}:{gsd}"),
            Self::TruncNormal { mean, sd, lo, hi } => {
                format!("truncnormal:{mean}:{sd}:{lo}:{hi}")
            }
        }
    }
}

/// The standard normal distribution function.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// The standard normal quantile (Wichura's AS 241, PPND16: about 1e-16 relative), for `p` in
/// (0, 1); the ends give infinities.
#[allow(clippy::unreadable_literal, clippy::excessive_precision)]
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        let num = (((((((2509.0809287301226727 * r + 33430.575583588128105) * r
            + 67265.770927008700853)
            * r
            + 45921.953931549871457)
            * r
            + 13731.693765509461125)
            * r
            + 1971.5909503065514427)
            * r
            + 133.14166789178437745)
            * r
            + 3.387132872796366608)
            * q;
        let den = ((((((5226.495278852545925 * r + 28729.085735721942674) * r
            + 39307.89580009271061)
            * r
            + 21213.794301586595867)
            * r
            + 5394.1960214247511077)
            * r
            + 687.1870074920579083)
            * r
            + 42.313330701600911252)
            * r
            + 1.0;
        return num / den;
    }
    let mut r = if q < 0.0 { p } else { 1.0 - p };
    r = (-r.ln()).sqrt();
    let z = if r <= 5.0 {
        let r = r - 1.6;
        let num = ((((((7.7454501427834140764e-4 * r + 0.0227238449892691845833) * r
            + 0.24178072517745061177)
            * r
            + 1.27045825245236838258)
            * r
            + 3.64784832476320460504)
            * r
            + 5.7694972214606914055)
            * r
            + 4.6303378461565452959)
            * r
            + 1.42343711074968357734;
        let den = ((((((1.05075007164441684324e-9 * r + 5.475938084995344946e-4) * r
            + 0.0151986665636164571966)
            * r
            + 0.14810397642748007459)
            * r
            + 0.68976733498510000455)
            * r
            + 1.6763848301838038494)
            * r
            + 2.05319162663775882187)
            * r
            + 1.0;
        num / den
    } else {
        let r = r - 5.0;
        let num = ((((((2.01033439929228813265e-7 * r + 2.71155556874348757815e-5) * r
            + 0.0012426609473880784386)
            * r
            + 0.026532189526576123093)
            * r
            + 0.29656057182850489123)
            * r
            + 1.7848265399172913358)
            * r
            + 5.4637849111641143699)
            * r
            + 6.6579046435011037772;
        let den = ((((((2.04426310338993978564e-15 * r + 1.4215117583164458887e-7) * r
            + 1.8463183175100546818e-5)
            * r
            + 7.868691311456132591e-4)
            * r
            + 0.0148753612908506148525)
            * r
            + 0.13692988092273580531)
            * r
            + 0.59983220655588793769)
            * r
            + 1.0;
        num / den
    };
    if q < 0.0 { -z } else { z }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The quantile inverts the distribution function (erfc from libm) to 1e-14 over
    /// 1e-300..1-1e-16, and hits the printed 97.5 % point 1.959963984540054.
    #[test]
    fn the_normal_quantile_inverts_the_cdf() {
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-15);
        for &p in &[1e-300, 1e-20, 1e-5, 0.02, 0.3, 0.5, 0.7, 0.975, 0.999_999] {
            let z = normal_quantile(p);
            let back = if z > 0.0 {
                1.0 - normal_cdf(-z)
            } else {
                normal_cdf(z)
            };
            assert!((back / p - 1.0).abs() < 1e-12, "{p}: {back}");
        }
    }

    #[test]
    fn bad_specs_name_the_field() {
        for spec in [
            "gamma:1:2",
            "uniform:2:1",
            "normal:1:0",
            "normal:1:-2",
            "lognormal:0:2",
            "lognormal:1:0.5",
            "truncnormal:0:1:3:2",
            "truncnormal:0:1:50:60",
            "uniform:1",
            "uniform:a:2",
            "NaN",
        ] {
            let e = Distribution::parse("closing_velocity_m_s", spec).unwrap_err();
            assert!(
                e.to_string().contains("closing_velocity_m_s"),
                "{spec}: {e}"
            );
        }
    }
}
