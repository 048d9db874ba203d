//! The motor's chirp test simulated exactly, and input/output records read from and written to CSV.
//!
//! The motor's chirp test (the paper's Figures 9 and 10): a chirp torque into a transfer function,
//! simulated exactly at the samples, with optional seeded measurement noise on the encoder output;
//! and measured input/output records read from and written to CSV (`t,input,output`).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::input::{ChirpSweep, chirp_phase_rad, parse_number};
use crate::motor::TransferFunction;

/// The most samples a chirp test or a record may have.
pub const MAX_RECORD_SAMPLES: usize = 10_000_000;
/// Held sub-steps per sample in the chirp simulation.
pub const SUBSTEPS: usize = 16;

/// The settings of a simulated chirp test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChirpTest {
    /// Linear or logarithmic frequency rise.
    pub sweep: ChirpSweep,
    /// Torque amplitude [N m] (the paper: within +/-10 N m). Saved states and scenarios of
    /// earlier versions name it `amplitude_nm`.
    #[serde(alias = "amplitude_nm")]
    pub amplitude_n_m: f64,
    /// Start frequency [Hz].
    pub f0_hz: f64,
    /// End frequency [Hz].
    pub f1_hz: f64,
    /// Duration [s].
    pub duration_s: f64,
    /// Sample rate of torque command and encoder [Hz].
    pub sample_rate_hz: f64,
    /// Standard deviation of white Gaussian noise added to the encoder output (output units).
    pub noise_std: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for ChirpTest {
    fn default() -> Self {
        Self {
            sweep: ChirpSweep::Logarithmic,
            amplitude_n_m: 10.0,
            f0_hz: 0.05,
            f1_hz: 200.0,
            duration_s: 120.0,
            sample_rate_hz: 2000.0,
            noise_std: 0.0,
            seed: 1,
        }
    }
}

/// Uniformly sampled input and output records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Records {
    /// Sample times [s], uniformly spaced.
    pub time_s: Vec<f64>,
    /// Input (commanded torque [N m]).
    pub input: Vec<f64>,
    /// Output (encoder position, in the transfer function's units).
    pub output: Vec<f64>,
}

impl ChirpTest {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = |name: &str, v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ModelError::out_of_range(name, v, what))
            }
        };
        positive(
            "amplitude_n_m",
            self.amplitude_n_m,
            "a torque greater than 0 N m",
        )?;
        positive("f0_hz", self.f0_hz, "a frequency greater than 0 Hz")?;
        positive("duration_s", self.duration_s, "a time greater than 0 s")?;
        positive(
            "sample_rate_hz",
            self.sample_rate_hz,
            "a rate greater than 0 Hz",
        )?;
        if !(self.f1_hz.is_finite() && self.f1_hz > self.f0_hz) {
            return Err(ModelError::out_of_range(
                "f1_hz",
                self.f1_hz,
                format!("a frequency above f0_hz = {} Hz", self.f0_hz),
            ));
        }
        if self.f1_hz > self.sample_rate_hz / 2.0 {
            return Err(ModelError::out_of_range(
                "f1_hz",
                self.f1_hz,
                format!(
                    "at most half the sample rate ({} Hz), or the chirp aliases",
                    self.sample_rate_hz / 2.0
                ),
            ));
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err(ModelError::out_of_range(
                "noise_std",
                self.noise_std,
                "a standard deviation of at least 0",
            ));
        }
        let samples = self.samples();
        if !(samples.is_finite() && samples <= MAX_RECORD_SAMPLES as f64) {
            return Err(ModelError::TooLarge {
                what: "chirp samples (duration x sample rate)".to_owned(),
                requested: format!("{samples:.0}"),
                limit: MAX_RECORD_SAMPLES.to_string(),
            });
        }
        if samples < 16.0 {
            return Err(ModelError::out_of_range(
                "duration_s",
                self.duration_s,
                "a duration of at least 16 samples",
            ));
        }
        Ok(())
    }

    fn samples(&self) -> f64 {
        (self.duration_s * self.sample_rate_hz).floor() + 1.0
    }

    /// The commanded torque at time t [N m].
    pub fn torque_nm(&self, t_s: f64) -> f64 {
        self.amplitude_n_m
            * chirp_phase_rad(self.f0_hz, self.f1_hz, self.duration_s, self.sweep, t_s).sin()
    }

    /// The torque at sub-steps j = 0, 1, 2, ... of length h [s], asked for in order: equal to
    /// `torque_nm(j h)`, but the log chirp's exponential advances by one multiplication per
    /// sub-step (recomputed exactly at every SUBSTEPS-th), which halves the chirp test's time.
    pub fn torque_sequence(&self, h: f64) -> impl FnMut(usize) -> f64 + '_ {
        let ratio = self.f1_hz / self.f0_hz;
        let log = self.sweep == ChirpSweep::Logarithmic && (ratio - 1.0).abs() >= 1e-12;
        let rate = if log {
            ratio.ln() / self.duration_s
        } else {
            0.0
        };
        let scale = if log {
            2.0 * std::f64::consts::PI * self.f0_hz / rate
        } else {
            0.0
        };
        let factor = (rate * h).exp();
        let mut last: Option<usize> = None;
        let mut growth = 1.0;
        move |j: usize| {
            #[allow(clippy::cast_precision_loss)]
            let t = j as f64 * h;
            if !log {
                return self.torque_nm(t);
            }
            growth = match last {
                Some(prev) if prev + 1 == j && !j.is_multiple_of(SUBSTEPS) => growth * factor,
                _ => (rate * t).exp(),
            };
            last = Some(j);
            self.amplitude_n_m * (scale * (growth - 1.0)).sin()
        }
    }

    /// The instantaneous chirp frequency at time t [Hz].
    pub fn frequency_at_hz(&self, t_s: f64) -> f64 {
        match self.sweep {
            ChirpSweep::Linear => self.f0_hz + (self.f1_hz - self.f0_hz) * t_s / self.duration_s,
            ChirpSweep::Logarithmic => {
                self.f0_hz * (self.f1_hz / self.f0_hz).powf(t_s / self.duration_s)
            }
        }
    }

    /// Runs the test on a transfer function: exact response to the sampled torque held linearly
    /// between samples, plus the seeded noise.
    pub fn run(&self, plant: &TransferFunction) -> Result<Records, ModelError> {
        self.validate()?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = self.samples() as usize;
        let dt = 1.0 / self.sample_rate_hz;
        #[allow(clippy::cast_precision_loss)]
        let time_s: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let input: Vec<f64> = time_s.iter().map(|t| self.torque_nm(*t)).collect();
        // The torque is the continuous chirp; the encoder samples the position. Sixteen held
        // sub-steps per sample keep the hold's error below 2e-4 up to a quarter of the rate.
        #[allow(clippy::cast_precision_loss)]
        let h = dt / SUBSTEPS as f64;
        #[allow(clippy::cast_precision_loss)]
        let mut output =
            plant
                .state_space()?
                .simulate_oversampled(self.torque_sequence(h), n, dt, SUBSTEPS)?;
        if self.noise_std > 0.0 {
            let normal = Normal::new(0.0, self.noise_std).map_err(|e| {
                ModelError::out_of_range("noise_std", self.noise_std, e.to_string())
            })?;
            let mut rng = StdRng::seed_from_u64(self.seed);
            for y in &mut output {
                *y += normal.sample(&mut rng);
            }
        }
        Ok(Records {
            time_s,
            input,
            output,
        })
    }
}

impl Records {
    /// Checks lengths, finiteness and uniform sampling; returns the sample interval [s].
    pub fn validate(&self) -> Result<f64, ModelError> {
        let n = self.time_s.len();
        if self.input.len() != n || self.output.len() != n {
            return Err(ModelError::parse(
                "records",
                "t, input and output must have the same length",
            ));
        }
        if n < 16 {
            return Err(ModelError::OutOfRange {
                field: "number of samples".to_owned(),
                value: n.to_string(),
                allowed: "at least 16 samples".to_owned(),
            });
        }
        for (name, column) in [
            ("t", &self.time_s),
            ("input", &self.input),
            ("output", &self.output),
        ] {
            if let Some(i) = column.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::out_of_range(
                    format!("{name} at sample {}", i + 1),
                    column[i],
                    "a finite number",
                ));
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let dt = (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64;
        if dt.is_nan() || dt <= 0.0 {
            return Err(ModelError::parse("records", "the times must increase"));
        }
        for (i, w) in self.time_s.windows(2).enumerate() {
            let step = w[1] - w[0];
            if (step - dt).abs() > 1e-3 * dt {
                return Err(ModelError::parse(
                    format!("t at sample {}", i + 2),
                    format!(
                        "the samples must be uniformly spaced (step {step} s, the mean step is {dt} s)"
                    ),
                ));
            }
        }
        Ok(dt)
    }

    /// Reads `t,input,output` rows (a header line and `#` comments allowed).
    pub fn from_csv(text: &str) -> Result<Self, ModelError> {
        let rows = read_numeric_rows(text, 3, "t,input,output")?;
        let mut records = Self::default();
        for r in rows.rows {
            records.time_s.push(r[0]);
            records.input.push(r[1]);
            records.output.push(r[2]);
        }
        records.validate()?;
        Ok(records)
    }

    /// Writes `t,input,output` with a header.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.time_s.len() * 48 + 32);
        out.push_str("t,input,output\n");
        for ((t, u), y) in self.time_s.iter().zip(&self.input).zip(&self.output) {
            out.push_str(&format!("{t},{u},{y}\n"));
        }
        out
    }
}

/// What a CSV text holds, told by its header line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvKind {
    /// `t,input,output` (first column `t` or `time...`, at least three columns).
    Records,
    /// Frequency response data (first column `f...`, e.g. `frequency_hz`).
    Response,
    /// A simulated time series (`t_s,x1_m,...,fa_n,...`, or an earlier version's `t,x1,...,fa`):
    /// see [`crate::series_csv`].
    TimeSeries,
    /// No header, or another one (such as a `t,Fa` force history).
    Other,
}

/// Tells records from response data by the first line that is not blank or a `#` comment.
pub fn csv_kind(text: &str) -> CsvKind {
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    let fields: Vec<String> = first
        .split(',')
        .map(|f| f.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    let head = fields.first().map_or("", String::as_str);
    if crate::series_csv::is_series_header(&fields) {
        CsvKind::TimeSeries
    } else if (head == "t" || head.starts_with("time")) && fields.len() >= 3 {
        CsvKind::Records
    } else if head.starts_with('f') {
        CsvKind::Response
    } else {
        CsvKind::Other
    }
}

/// Numeric CSV rows and the header line's names, if there was one.
pub(crate) struct NumericRows {
    pub header: Option<Vec<String>>,
    pub rows: Vec<Vec<f64>>,
}

/// Reads rows of at least `columns` numbers; one header line (non-numeric first field) and `#`
/// comments allowed; each error names its line.
pub(crate) fn read_numeric_rows(
    text: &str,
    columns: usize,
    layout: &str,
) -> Result<NumericRows, ModelError> {
    let mut header = None;
    let mut rows = Vec::new();
    for row in crate::input::csv_rows(text) {
        let (line, record) = row?;
        if rows.is_empty() && header.is_none() && parse_number(&record[0]).is_none() {
            header = Some(record.iter().map(|s| s.to_ascii_lowercase()).collect());
            continue;
        }
        if record.len() < columns {
            return Err(ModelError::parse(
                format!("CSV line {line}"),
                format!("expected {columns} columns {layout}"),
            ));
        }
        let mut row = Vec::with_capacity(columns);
        for field in record.iter().take(columns) {
            match parse_number(field) {
                Some(v) => row.push(v),
                None => {
                    return Err(ModelError::parse(
                        format!("CSV line {line}"),
                        format!("'{field}' is not a number (columns {layout})"),
                    ));
                }
            }
        }
        if rows.len() >= MAX_RECORD_SAMPLES {
            return Err(ModelError::TooLarge {
                what: "CSV rows".to_owned(),
                requested: format!("more than {MAX_RECORD_SAMPLES}"),
                limit: MAX_RECORD_SAMPLES.to_string(),
            });
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(ModelError::parse(
            "CSV",
            format!("no data rows; expected columns {layout}"),
        ));
    }
    Ok(NumericRows { header, rows })
}
