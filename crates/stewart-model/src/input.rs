//! The actuator force Fa(t): step, impulse, ramp, sine, chirps, half-sine impact pulse, tabulated history.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::error::{ModelError, check_range};

/// Largest force amplitude accepted [N].
pub const MAX_FORCE_N: f64 = 1e12;
/// Largest frequency accepted [Hz].
pub const MAX_FREQUENCY_HZ: f64 = 1e7;
/// Largest duration accepted [s].
pub const MAX_DURATION_S: f64 = 1e7;
/// Most rows accepted in a tabulated force history.
pub const MAX_TABLE_ROWS: usize = 10_000_000;

/// How a chirp's frequency rises with time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChirpSweep {
    /// `f(t) = f0 + (f1 - f0) t / T`
    #[default]
    Linear,
    /// `f(t) = f0 (f1 / f0)^(t / T)`
    Logarithmic,
}

/// The input force Fa(t) applied to m1 from t = 0 on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum InputSignal {
    /// Fa = 0 (free response from the initial conditions). A struct variant without fields,
    /// not a unit one: serde refuses unknown keys beside the tag only for struct variants.
    None {},
    /// Fa = amplitude for t >= 0.
    Step {
        /// [N]
        amplitude_n: f64,
    },
    /// A Dirac impulse at t = 0: v1 jumps by impulse / m1.
    Impulse {
        /// [N s]
        impulse_n_s: f64,
    },
    /// Fa = rate * t.
    Ramp {
        /// [N/s]
        rate_n_per_s: f64,
    },
    /// Fa = amplitude * sin(2 pi f t).
    Sine {
        /// [N]
        amplitude_n: f64,
        /// [Hz]
        frequency_hz: f64,
    },
    /// Fa = amplitude * sin(phase(t)) for 0 <= t <= duration, 0 after.
    Chirp {
        /// [N]
        amplitude_n: f64,
        /// Start frequency [Hz].
        f0_hz: f64,
        /// End frequency [Hz].
        f1_hz: f64,
        /// [s]
        duration_s: f64,
        /// Linear or logarithmic.
        #[serde(default)]
        sweep: ChirpSweep,
    },
    /// Half-sine impact: Fa = peak * sin(pi t / duration) for 0 <= t <= duration, 0 after.
    Pulse {
        /// [N]
        peak_n: f64,
        /// [s]
        duration_s: f64,
    },
    /// A tabulated force history, linearly interpolated, held at its ends.
    Table {
        /// Sample times, strictly increasing [s].
        t_s: Vec<f64>,
        /// Forces at those times [N].
        fa_n: Vec<f64>,
    },
}

impl Default for InputSignal {
    fn default() -> Self {
        Self::Step {
            amplitude_n: 1000.0,
        }
    }
}

/// How the simulator represents an input over a stretch of time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Generator {
    /// `Fa = a + b (t - t_start)`: exact for constants, ramps and first-order hold.
    Poly { a: f64, b: f64 },
    /// `Fa = amplitude sin(omega (t - t_start) + phase)`: exact for sines.
    Osc {
        omega_rad_s: f64,
        amplitude: f64,
        phase: f64,
    },
}

/// The representation of a whole signal: exact generator segments, or samples with first-order hold.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Plan {
    /// Segments `(t_start, generator)`, sorted; the last one lasts forever. The first starts at 0.
    Exact(Vec<(f64, Generator)>),
    /// Sampled on the time grid and held linearly between samples.
    Sampled,
}

impl InputSignal {
    /// The short kind name (`step`, `sine` ...).
    pub fn kind_name(&self) -> &'static str {
        match self {
            Self::None {} => "none",
            Self::Step { .. } => "step",
            Self::Impulse { .. } => "impulse",
            Self::Ramp { .. } => "ramp",
            Self::Sine { .. } => "sine",
            Self::Chirp { .. } => "chirp",
            Self::Pulse { .. } => "pulse",
            Self::Table { .. } => "table",
        }
    }

    /// Checks every field; the error names the field and its range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let force =
            |field: &str, v: f64| check_range(field, v, -MAX_FORCE_N, MAX_FORCE_N, "N").map(|_| ());
        let freq =
            |field: &str, v: f64| check_range(field, v, 0.0, MAX_FREQUENCY_HZ, "Hz").map(|_| ());
        let duration = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= MAX_DURATION_S {
                Ok(())
            } else {
                Err(ModelError::out_of_range(
                    field,
                    v,
                    format!("a duration greater than 0 and at most {MAX_DURATION_S:e} s"),
                ))
            }
        };
        match self {
            Self::None {} => Ok(()),
            Self::Step { amplitude_n } => force("input.amplitude_n", *amplitude_n),
            Self::Impulse { impulse_n_s } => check_range(
                "input.impulse_n_s",
                *impulse_n_s,
                -MAX_FORCE_N,
                MAX_FORCE_N,
                "N s",
            )
            .map(|_| ()),
            Self::Ramp { rate_n_per_s } => check_range(
                "input.rate_n_per_s",
                *rate_n_per_s,
                -MAX_FORCE_N,
                MAX_FORCE_N,
                "N/s",
            )
            .map(|_| ()),
            Self::Sine {
                amplitude_n,
                frequency_hz,
            } => {
                force("input.amplitude_n", *amplitude_n)?;
                freq("input.frequency_hz", *frequency_hz)
            }
            Self::Chirp {
                amplitude_n,
                f0_hz,
                f1_hz,
                duration_s,
                sweep,
            } => {
                force("input.amplitude_n", *amplitude_n)?;
                freq("input.f0_hz", *f0_hz)?;
                freq("input.f1_hz", *f1_hz)?;
                duration("input.duration_s", *duration_s)?;
                if *sweep == ChirpSweep::Logarithmic {
                    for (field, f) in [("input.f0_hz", *f0_hz), ("input.f1_hz", *f1_hz)] {
                        if f <= 0.0 {
                            return Err(ModelError::out_of_range(
                                field,
                                f,
                                "a frequency greater than 0 Hz for a logarithmic chirp",
                            ));
                        }
                    }
                }
                Ok(())
            }
            Self::Pulse { peak_n, duration_s } => {
                force("input.peak_n", *peak_n)?;
                duration("input.duration_s", *duration_s)
            }
            Self::Table { t_s, fa_n } => validate_table(t_s, fa_n),
        }
    }

    /// Fa at time t [N] (t < 0 gives 0; the impulse is not a force and gives 0).
    pub fn force_n(&self, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        match self {
            Self::None {} | Self::Impulse { .. } => 0.0,
            Self::Step { amplitude_n } => *amplitude_n,
            Self::Ramp { rate_n_per_s } => rate_n_per_s * t,
            Self::Sine {
                amplitude_n,
                frequency_hz,
            } => amplitude_n * (2.0 * PI * frequency_hz * t).sin(),
            Self::Chirp {
                amplitude_n,
                f0_hz,
                f1_hz,
                duration_s,
                sweep,
            } => {
                if t > *duration_s {
                    0.0
                } else {
                    amplitude_n * chirp_phase_rad(*f0_hz, *f1_hz, *duration_s, *sweep, t).sin()
                }
            }
            Self::Pulse { peak_n, duration_s } => {
                if t > *duration_s {
                    0.0
                } else {
                    peak_n * (PI * t / duration_s).sin()
                }
            }
            Self::Table { t_s, fa_n } => interpolate(t_s, fa_n, t),
        }
    }

    /// The impulse applied at t = 0 [N s] (0 for every other kind).
    pub fn impulse_n_s(&self) -> f64 {
        match self {
            Self::Impulse { impulse_n_s } => *impulse_n_s,
            _ => 0.0,
        }
    }

    /// How the simulator represents this signal.
    pub(crate) fn plan(&self) -> Plan {
        let zero = Generator::Poly { a: 0.0, b: 0.0 };
        match self {
            Self::None {} | Self::Impulse { .. } => Plan::Exact(vec![(0.0, zero)]),
            Self::Step { amplitude_n } => Plan::Exact(vec![(
                0.0,
                Generator::Poly {
                    a: *amplitude_n,
                    b: 0.0,
                },
            )]),
            Self::Ramp { rate_n_per_s } => Plan::Exact(vec![(
                0.0,
                Generator::Poly {
                    a: 0.0,
                    b: *rate_n_per_s,
                },
            )]),
            Self::Sine {
                amplitude_n,
                frequency_hz,
            } => Plan::Exact(vec![(
                0.0,
                Generator::Osc {
                    omega_rad_s: 2.0 * PI * frequency_hz,
                    amplitude: *amplitude_n,
                    phase: 0.0,
                },
            )]),
            Self::Pulse { peak_n, duration_s } => Plan::Exact(vec![
                (
                    0.0,
                    Generator::Osc {
                        omega_rad_s: PI / duration_s,
                        amplitude: *peak_n,
                        phase: 0.0,
                    },
                ),
                (*duration_s, zero),
            ]),
            Self::Chirp { .. } | Self::Table { .. } => Plan::Sampled,
        }
    }

    /// Parses the CLI's input spec: `step:AMP_N`, `impulse:IMPULSE_NS`, `sine:AMP_N,FREQ_HZ`,
    /// `chirp:AMP_N,F0_HZ,F1_HZ,DURATION_S[,log]`, `pulse:PEAK_N,DURATION_S`, `ramp:RATE_N_PER_S`, `none`.
    /// (`file:PATH.csv` is read by the caller with [`InputSignal::from_csv`].)
    pub fn parse_spec(spec: &str) -> Result<Self, ModelError> {
        let spec = spec.trim();
        let (kind, args) = spec.split_once(':').unwrap_or((spec, ""));
        let numbers: Vec<&str> = if args.trim().is_empty() {
            Vec::new()
        } else {
            args.split(',').map(str::trim).collect()
        };
        let num = |i: usize, name: &str| -> Result<f64, ModelError> {
            let text = numbers.get(i).ok_or_else(|| {
                ModelError::parse(
                    "input spec",
                    format!("'{kind}' needs {name} as argument {}", i + 1),
                )
            })?;
            parse_number(text).ok_or_else(|| {
                ModelError::parse("input spec", format!("{name} '{text}' is not a number"))
            })
        };
        let expect_args = |n: usize, m: usize| -> Result<(), ModelError> {
            if numbers.len() < n || numbers.len() > m {
                Err(ModelError::parse(
                    "input spec",
                    format!(
                        "'{kind}' takes {n} comma-separated values, got {}",
                        numbers.len()
                    ),
                ))
            } else {
                Ok(())
            }
        };
        let signal = match kind.to_ascii_lowercase().as_str() {
            "none" => {
                expect_args(0, 0)?;
                Self::None {}
            }
            "step" => {
                expect_args(1, 1)?;
                Self::Step {
                    amplitude_n: num(0, "AMP_N")?,
                }
            }
            "impulse" => {
                expect_args(1, 1)?;
                Self::Impulse {
                    impulse_n_s: num(0, "IMPULSE_NS")?,
                }
            }
            "ramp" => {
                expect_args(1, 1)?;
                Self::Ramp {
                    rate_n_per_s: num(0, "RATE_N_PER_S")?,
                }
            }
            "sine" => {
                expect_args(2, 2)?;
                Self::Sine {
                    amplitude_n: num(0, "AMP_N")?,
                    frequency_hz: num(1, "FREQ_HZ")?,
                }
            }
            "chirp" => {
                expect_args(4, 5)?;
                let sweep = match numbers.get(4).map(|s| s.to_ascii_lowercase()) {
                    None => ChirpSweep::Linear,
                    Some(s) if s == "lin" || s == "linear" => ChirpSweep::Linear,
                    Some(s) if s == "log" || s == "logarithmic" => ChirpSweep::Logarithmic,
                    Some(s) => {
                        return Err(ModelError::parse(
                            "input spec",
                            format!("chirp sweep '{s}' must be 'lin' or 'log'"),
                        ));
                    }
                };
                Self::Chirp {
                    amplitude_n: num(0, "AMP_N")?,
                    f0_hz: num(1, "F0_HZ")?,
                    f1_hz: num(2, "F1_HZ")?,
                    duration_s: num(3, "DURATION_S")?,
                    sweep,
                }
            }
            "pulse" => {
                expect_args(2, 2)?;
                Self::Pulse {
                    peak_n: num(0, "PEAK_N")?,
                    duration_s: num(1, "DURATION_S")?,
                }
            }
            other => {
                return Err(ModelError::UnknownName {
                    kind: "input kind",
                    name: other.to_owned(),
                    expected: "none, step, impulse, ramp, sine, chirp, pulse, file".to_owned(),
                });
            }
        };
        signal.validate()?;
        Ok(signal)
    }

    /// Reads a tabulated force history from CSV text with columns `t,Fa` (a header line is optional).
    pub fn from_csv(text: &str) -> Result<Self, ModelError> {
        let mut t_s = Vec::new();
        let mut fa_n = Vec::new();
        for row in csv_rows(text) {
            let (line, record) = row?;
            if record.len() < 2 {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    "expected two columns t,Fa",
                ));
            }
            let (a, b) = (&record[0], &record[1]);
            match (parse_number(a), parse_number(b)) {
                (Some(t), Some(f)) => {
                    if t_s.len() >= MAX_TABLE_ROWS {
                        return Err(ModelError::TooLarge {
                            what: "CSV rows".to_owned(),
                            requested: format!("more than {MAX_TABLE_ROWS}"),
                            limit: MAX_TABLE_ROWS.to_string(),
                        });
                    }
                    t_s.push(t);
                    fa_n.push(f);
                }
                _ if t_s.is_empty() && parse_number(a).is_none() => {} // a header line
                _ => {
                    return Err(ModelError::parse(
                        format!("CSV line {line}"),
                        format!("'{a},{b}' is not two numbers t,Fa"),
                    ));
                }
            }
        }
        validate_table(&t_s, &fa_n)?;
        Ok(Self::Table { t_s, fa_n })
    }
}

/// The phase of a chirp at time t [rad].
pub fn chirp_phase_rad(f0_hz: f64, f1_hz: f64, duration_s: f64, sweep: ChirpSweep, t: f64) -> f64 {
    match sweep {
        ChirpSweep::Linear => 2.0 * PI * (f0_hz * t + 0.5 * (f1_hz - f0_hz) * t * t / duration_s),
        ChirpSweep::Logarithmic => {
            let ratio = f1_hz / f0_hz;
            if (ratio - 1.0).abs() < 1e-12 {
                2.0 * PI * f0_hz * t
            } else {
                let ln = ratio.ln();
                2.0 * PI * f0_hz * duration_s / ln * ((t / duration_s * ln).exp() - 1.0)
            }
        }
    }
}

fn validate_table(t_s: &[f64], fa_n: &[f64]) -> Result<(), ModelError> {
    if t_s.len() != fa_n.len() {
        return Err(ModelError::parse(
            "force table",
            format!("{} times but {} forces", t_s.len(), fa_n.len()),
        ));
    }
    if t_s.is_empty() {
        return Err(ModelError::parse("force table", "no rows t,Fa"));
    }
    if t_s.len() > MAX_TABLE_ROWS {
        return Err(ModelError::TooLarge {
            what: "force table rows".to_owned(),
            requested: t_s.len().to_string(),
            limit: MAX_TABLE_ROWS.to_string(),
        });
    }
    for (i, (&t, &f)) in t_s.iter().zip(fa_n).enumerate() {
        check_range(
            &format!("force table t (row {})", i + 1),
            t,
            -MAX_DURATION_S,
            MAX_DURATION_S,
            "s",
        )?;
        check_range(
            &format!("force table Fa (row {})", i + 1),
            f,
            -MAX_FORCE_N,
            MAX_FORCE_N,
            "N",
        )?;
        if i > 0 && t <= t_s[i - 1] {
            return Err(ModelError::parse(
                "force table",
                format!(
                    "times must increase strictly (row {} has t = {t} after {})",
                    i + 1,
                    t_s[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Linear interpolation in a sorted table, held constant beyond its ends.
fn interpolate(t_s: &[f64], fa_n: &[f64], t: f64) -> f64 {
    let (Some(&first_t), Some(&last_t)) = (t_s.first(), t_s.last()) else {
        return 0.0;
    };
    if t <= first_t {
        return fa_n[0];
    }
    if t >= last_t {
        return fa_n[fa_n.len() - 1];
    }
    let upper = t_s.partition_point(|&x| x <= t).min(t_s.len() - 1).max(1);
    let (t0, t1) = (t_s[upper - 1], t_s[upper]);
    let (f0, f1) = (fa_n[upper - 1], fa_n[upper]);
    f0 + (f1 - f0) * (t - t0) / (t1 - t0)
}

/// Parses a number in plain or engineering notation: `5.08e4`, `50.8k`, `2M`, `3m` (milli), `1.5u`.
pub fn parse_number(text: &str) -> Option<f64> {
    let text = text.trim();
    if text.is_empty() {
        return None;
    }
    if let Ok(v) = text.parse::<f64>() {
        return v.is_finite().then_some(v);
    }
    let last = text.chars().last()?;
    let factor = match last {
        'T' => 1e12,
        'G' => 1e9,
        'M' => 1e6,
        'k' | 'K' => 1e3,
        'm' => 1e-3,
        'u' | 'µ' => 1e-6,
        'n' => 1e-9,
        _ => return None,
    };
    let body = &text[..text.len() - last.len_utf8()];
    let v = body.trim().parse::<f64>().ok()? * factor;
    v.is_finite().then_some(v)
}

/// The CSV reader every numeric table in the engine uses: no header handling (the callers tell a
/// header from data), fields trimmed, `#` comments, rows of any length.
pub(crate) fn csv_reader(text: &str) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes())
}

/// The non-empty rows of a CSV text with their line numbers (a malformed row is an error naming
/// its line).
pub(crate) fn csv_rows(
    text: &str,
) -> impl Iterator<Item = Result<(usize, csv::StringRecord), ModelError>> + '_ {
    csv_reader(text)
        .into_records()
        .enumerate()
        .filter_map(|(index, row)| {
            let line = index + 1;
            match row {
                Err(e) => Some(Err(ModelError::parse(
                    format!("CSV line {line}"),
                    e.to_string(),
                ))),
                Ok(r) if r.iter().all(str::is_empty) => None,
                Ok(r) => Some(Ok((line, r))),
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn engineering_notation() {
        assert_eq!(parse_number("5.08e4"), Some(5.08e4));
        assert_eq!(parse_number("50.8k"), Some(50.8e3));
        assert_eq!(parse_number("2M"), Some(2e6));
        assert_eq!(parse_number("1.5u"), Some(1.5e-6));
        assert_eq!(parse_number("1.5µ"), Some(1.5e-6));
        assert_eq!(parse_number("k"), None);
        assert_eq!(parse_number("NaN"), None);
        assert_eq!(parse_number("inf"), None);
        assert_eq!(parse_number(""), None);
    }

    #[test]
    fn specs_parse_and_bad_specs_name_the_problem() {
        assert_eq!(
            InputSignal::parse_spec("sine:10,50"),
            Ok(InputSignal::Sine {
                amplitude_n: 10.0,
                frequency_hz: 50.0
            })
        );
        for bad in [
            "step",
            "step:abc",
            "sine:1",
            "warp:3",
            "pulse:1,-1",
            "chirp:1,0,10,1,log",
            "step:1e300",
        ] {
            assert!(InputSignal::parse_spec(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn csv_tables() {
        let s = InputSignal::from_csv("t,Fa\n0,0\n1,10\n2,10\n").ok();
        let Some(sig) = s else {
            panic!("valid CSV rejected")
        };
        assert!((sig.force_n(0.5) - 5.0).abs() < 1e-12);
        assert!((sig.force_n(5.0) - 10.0).abs() < 1e-12);
        for bad in [
            "",
            "t,Fa\n",
            "0,1\n0,2\n",
            "0,1\nx,2\n",
            "0\n",
            "0,1\n1,nan\n",
        ] {
            assert!(InputSignal::from_csv(bad).is_err(), "{bad:?}");
        }
    }
}
