//! Measured data for calibration: time records `t,Fa,<outputs>` and frequency responses
//! `frequency_hz,re,im` (or `magnitude,phase_deg`) of one output per Fa, read from CSV with every
//! error naming its line.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::input::csv_rows;
use crate::names::Named;

/// Most samples (rows) a calibration file may hold.
pub const MAX_ROWS: usize = 1_000_000;

/// A measured output: a displacement, velocity or acceleration of one mass, or the sensors' force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// x1 [m]
    X1,
    /// x2 [m]
    X2,
    /// x3 [m]
    X3,
    /// v1 [m/s]
    V1,
    /// v2 [m/s]
    V2,
    /// v3 [m/s]
    V3,
    /// a1 [m/s^2]
    A1,
    /// a2 [m/s^2]
    A2,
    /// a3 [m/s^2]
    A3,
    /// The force-moment sensors' force `k2 (x1 - x2)` [N].
    FSensor,
}

/// What a channel measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    /// Displacement of mass `i` (0-based).
    Displacement(usize),
    /// Velocity of mass `i`.
    Velocity(usize),
    /// Acceleration of mass `i`.
    Acceleration(usize),
    /// `k2 (x1 - x2)`.
    SensorForce,
}

impl Channel {
    /// All ten, in file order.
    pub const ALL: [Self; 10] = [
        Self::X1,
        Self::X2,
        Self::X3,
        Self::V1,
        Self::V2,
        Self::V3,
        Self::A1,
        Self::A2,
        Self::A3,
        Self::FSensor,
    ];

    /// The column name (`x1`, `a3`, `f_sensor`).
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::X1 => "x1",
            Self::X2 => "x2",
            Self::X3 => "x3",
            Self::V1 => "v1",
            Self::V2 => "v2",
            Self::V3 => "v3",
            Self::A1 => "a1",
            Self::A2 => "a2",
            Self::A3 => "a3",
            Self::FSensor => "f_sensor",
        }
    }

    /// The SI unit.
    pub const fn unit(self) -> &'static str {
        match self.kind() {
            ChannelKind::Displacement(_) => "m",
            ChannelKind::Velocity(_) => "m/s",
            ChannelKind::Acceleration(_) => "m/s^2",
            ChannelKind::SensorForce => "N",
        }
    }

    /// What it measures.
    pub const fn kind(self) -> ChannelKind {
        match self {
            Self::X1 => ChannelKind::Displacement(0),
            Self::X2 => ChannelKind::Displacement(1),
            Self::X3 => ChannelKind::Displacement(2),
            Self::V1 => ChannelKind::Velocity(0),
            Self::V2 => ChannelKind::Velocity(1),
            Self::V3 => ChannelKind::Velocity(2),
            Self::A1 => ChannelKind::Acceleration(0),
            Self::A2 => ChannelKind::Acceleration(1),
            Self::A3 => ChannelKind::Acceleration(2),
            Self::FSensor => ChannelKind::SensorForce,
        }
    }

    fn from_column(name: &str) -> Option<Self> {
        let n = name.trim().trim_matches('"').to_ascii_lowercase();
        Self::ALL
            .into_iter()
            .find(|c| n == c.as_str() || n == column_name(*c))
    }
}

impl Named for Channel {
    const KIND: &'static str = "output";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }

    /// A column or `--output` name: `x1`, `x1_m`, `v2_m_per_s`, `a3_m_per_s2`, `f_sensor`,
    /// `f_sensor_n` (case-insensitive, quotes ignored).
    fn find(name: &str) -> Option<Self> {
        Self::from_column(name)
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The largest magnitude a measured value may have: the least squares sum squares of thousands
/// of them, which must stay finite.
pub const MAX_DATA_MAGNITUDE: f64 = 1e100;

/// A measured time record: uniformly sampled times, the actuator force (linear between samples)
/// and one or more measured outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeRecord {
    /// Sample times, uniformly spaced [s].
    pub t_s: Vec<f64>,
    /// The actuator force Fa at those times [N].
    pub fa_n: Vec<f64>,
    /// The measured outputs, each as long as `t_s` [SI].
    pub channels: Vec<(Channel, Vec<f64>)>,
}

impl TimeRecord {
    /// The sample interval [s].
    pub fn dt_s(&self) -> f64 {
        match (self.t_s.first(), self.t_s.last()) {
            (Some(a), Some(b)) if self.t_s.len() > 1 => (b - a) / (self.t_s.len() - 1) as f64,
            _ => 0.0,
        }
    }

    /// The measured values of one channel.
    pub fn channel(&self, c: Channel) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|(n, _)| *n == c)
            .map(|(_, v)| v.as_slice())
    }

    /// Checks the shape: at least 8 samples, uniform increasing times, finite values, lengths equal.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check_counts()?;
        check_uniform(&self.t_s, 2)
    }

    /// The checks other than the times': enough samples, equal lengths, an output.
    fn check_counts(&self) -> Result<(), ModelError> {
        let n = self.t_s.len();
        if n < 8 {
            return Err(ModelError::parse(
                "calibration data",
                format!("{n} samples: at least 8 are needed"),
            ));
        }
        if self.fa_n.len() != n || self.channels.iter().any(|(_, v)| v.len() != n) {
            return Err(ModelError::parse(
                "calibration data",
                "the columns differ in length",
            ));
        }
        if self.channels.is_empty() {
            return Err(ModelError::parse(
                "calibration data",
                "no measured output: add a column x1, x2, x3, v1, v2, v3, a1, a2, a3 or f_sensor",
            ));
        }
        let columns = std::iter::once(("Fa".to_owned(), &self.fa_n)).chain(
            self.channels
                .iter()
                .map(|(c, v)| (c.as_str().to_owned(), v)),
        );
        for (name, values) in columns {
            if let Some((k, v)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_DATA_MAGNITUDE))
            {
                return Err(ModelError::out_of_range(
                    format!("{name} sample {}", k + 1),
                    *v,
                    "a finite number of magnitude at most 1e100 (its squares must stay finite)",
                ));
            }
        }
        Ok(())
    }

    /// Reads `t,Fa,<outputs>` CSV (header first; unit suffixes `_s`, `_n`, `_m` ... accepted).
    pub fn from_csv(text: &str) -> Result<Self, ModelError> {
        let mut columns: Vec<Column> = Vec::new();
        let mut record = Self {
            t_s: Vec::new(),
            fa_n: Vec::new(),
            channels: Vec::new(),
        };
        let mut header_line = 0;
        for row in csv_rows(text) {
            let (line, row) = row?;
            if columns.is_empty() {
                header_line = line;
                columns = time_header(&row, line)?;
                record.channels = columns
                    .iter()
                    .filter_map(|c| match c {
                        Column::Output(ch) => Some((*ch, Vec::new())),
                        _ => None,
                    })
                    .collect();
                continue;
            }
            if row.len() != columns.len() {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!(
                        "{} fields, but the header on line {header_line} names {}",
                        row.len(),
                        columns.len()
                    ),
                ));
            }
            if record.t_s.len() >= MAX_ROWS {
                return Err(ModelError::TooLarge {
                    what: "calibration rows".to_owned(),
                    requested: "more".to_owned(),
                    limit: MAX_ROWS.to_string(),
                });
            }
            let mut out = 0;
            for (field, column) in row.iter().zip(&columns) {
                let v = number(field, line, column.name())?;
                match column {
                    Column::Time => record.t_s.push(v),
                    Column::Force => record.fa_n.push(v),
                    Column::Output(_) => {
                        record.channels[out].1.push(v);
                        out += 1;
                    }
                }
            }
            if let [.., a, b] = record.t_s[..]
                && b <= a
            {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!("t = {b} s does not increase (the line before has {a} s)"),
                ));
            }
        }
        if columns.is_empty() {
            return Err(ModelError::parse(
                "calibration data",
                "the file is empty: expected a header t,Fa,<outputs>",
            ));
        }
        // The times first, with the file's line numbers; then the rest of `validate`.
        check_uniform(&record.t_s, header_line + 1)?;
        record.check_counts()?;
        Ok(record)
    }

    /// The record as CSV (`t_s,fa_n,x1_m,...`), values in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("t_s,fa_n");
        for (c, _) in &self.channels {
            let _ = write!(out, ",{}", column_name(*c));
        }
        out.push('\n');
        for k in 0..self.t_s.len() {
            let _ = write!(out, "{},{}", self.t_s[k], self.fa_n[k]);
            for (_, v) in &self.channels {
                let _ = write!(out, ",{}", v[k]);
            }
            out.push('\n');
        }
        out
    }
}

/// The CSV column name of a channel, with its unit: `x1_m`, `v1_m_per_s`, `a1_m_per_s2`, `f_sensor_n`.
pub fn column_name(c: Channel) -> String {
    let suffix = match c.kind() {
        ChannelKind::Displacement(_) => "m",
        ChannelKind::Velocity(_) => "m_per_s",
        ChannelKind::Acceleration(_) => "m_per_s2",
        ChannelKind::SensorForce => "n",
    };
    format!("{}_{suffix}", c.as_str())
}

/// One measured frequency response: an output per Fa at a set of frequencies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrequencyRecord {
    /// Which output the response is of (receptance for x, mobility for v, accelerance for a).
    pub output: Channel,
    /// Frequencies, strictly increasing [Hz].
    pub frequency_hz: Vec<f64>,
    /// The response at those frequencies [output unit per N].
    pub response: Vec<Complex64>,
}

impl FrequencyRecord {
    /// Checks the shape: at least 4 points, positive increasing frequencies, finite nonzero values.
    pub fn validate(&self) -> Result<(), ModelError> {
        let n = self.frequency_hz.len();
        if n < 4 || self.response.len() != n {
            return Err(ModelError::parse(
                "frequency response",
                format!("{n} points: at least 4 are needed, with a response for each"),
            ));
        }
        for (k, (f, h)) in self.frequency_hz.iter().zip(&self.response).enumerate() {
            if !(f.is_finite() && *f > 0.0) {
                return Err(ModelError::out_of_range(
                    format!("frequency_hz (point {})", k + 1),
                    *f,
                    "a finite frequency above 0 Hz",
                ));
            }
            if !(h.re.is_finite() && h.im.is_finite()) || h.norm() == 0.0 {
                return Err(ModelError::parse(
                    format!("frequency response point {}", k + 1),
                    "the response must be finite and nonzero",
                ));
            }
            if k > 0 && *f <= self.frequency_hz[k - 1] {
                return Err(ModelError::parse(
                    format!("frequency response point {}", k + 1),
                    "frequencies must increase",
                ));
            }
        }
        Ok(())
    }

    /// Reads `frequency_hz,re,im` or `frequency_hz,magnitude,phase_deg` CSV of `output` per Fa.
    pub fn from_csv(text: &str, output: Channel) -> Result<Self, ModelError> {
        let mut polar: Option<bool> = None;
        let mut rec = Self {
            output,
            frequency_hz: Vec::new(),
            response: Vec::new(),
        };
        for row in csv_rows(text) {
            let (line, row) = row?;
            let Some(is_polar) = polar else {
                let names: Vec<String> = row.iter().map(|f| f.to_ascii_lowercase()).collect();
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                polar = Some(match names[..] {
                    ["frequency_hz", "re", "im"] => false,
                    ["frequency_hz", "magnitude", "phase_deg"] => true,
                    _ => {
                        return Err(ModelError::parse(
                            format!("CSV line {line}"),
                            "expected the header frequency_hz,re,im or frequency_hz,magnitude,phase_deg",
                        ));
                    }
                });
                continue;
            };
            if row.len() != 3 {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!("{} fields, expected 3", row.len()),
                ));
            }
            if rec.frequency_hz.len() >= MAX_ROWS {
                return Err(ModelError::TooLarge {
                    what: "frequency response rows".to_owned(),
                    requested: "more".to_owned(),
                    limit: MAX_ROWS.to_string(),
                });
            }
            let f = number(&row[0], line, "frequency_hz")?;
            let (a, b) = if is_polar {
                (
                    number(&row[1], line, "magnitude")?,
                    number(&row[2], line, "phase_deg")?,
                )
            } else {
                (number(&row[1], line, "re")?, number(&row[2], line, "im")?)
            };
            if let Some(prev) = rec.frequency_hz.last()
                && f <= *prev
            {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!("frequency {f} Hz does not increase (the line before has {prev} Hz)"),
                ));
            }
            if f <= 0.0 {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!("frequency {f} Hz: must be above 0"),
                ));
            }
            let h = if is_polar {
                Complex64::from_polar(a, b.to_radians())
            } else {
                Complex64::new(a, b)
            };
            if h.norm() == 0.0 {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    "the response is 0 (it must be nonzero to be fitted on a log scale)",
                ));
            }
            rec.frequency_hz.push(f);
            rec.response.push(h);
        }
        if polar.is_none() {
            return Err(ModelError::parse(
                "frequency response",
                "the file is empty: expected a header frequency_hz,re,im",
            ));
        }
        rec.validate()?;
        Ok(rec)
    }

    /// The record as `frequency_hz,re,im` CSV.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("frequency_hz,re,im\n");
        for (f, h) in self.frequency_hz.iter().zip(&self.response) {
            let _ = writeln!(out, "{f},{},{}", h.re, h.im);
        }
        out
    }
}

/// True if the first non-comment line of `text` is a frequency-response header.
pub fn is_frequency_header(text: &str) -> bool {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| {
            let l = l.to_ascii_lowercase().replace(' ', "");
            l.starts_with("frequency_hz,re,im") || l.starts_with("frequency_hz,magnitude,phase_deg")
        })
}

/// True if the first non-comment line names a calibration time record: t, Fa, and only measured
/// outputs (x, v, a, f_sensor), at least one.
pub fn is_time_record_header(text: &str) -> bool {
    let Some(line) = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return false;
    };
    let fields: Vec<&str> = line.split(',').collect();
    fields.len() >= 3
        && is_time(fields[0])
        && is_force(fields[1])
        && fields[2..]
            .iter()
            .all(|f| Channel::from_column(f).is_some())
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Time,
    Force,
    Output(Channel),
}

impl Column {
    fn name(&self) -> &'static str {
        match self {
            Self::Time => "t",
            Self::Force => "Fa",
            Self::Output(c) => c.as_str(),
        }
    }
}

fn is_time(f: &str) -> bool {
    matches!(
        f.trim().trim_matches('"').to_ascii_lowercase().as_str(),
        "t" | "t_s"
    )
}

fn is_force(f: &str) -> bool {
    matches!(
        f.trim().trim_matches('"').to_ascii_lowercase().as_str(),
        "fa" | "fa_n"
    )
}

fn time_header(row: &csv::StringRecord, line: usize) -> Result<Vec<Column>, ModelError> {
    let fields: Vec<&str> = row.iter().collect();
    if fields.len() < 3 || !is_time(fields[0]) || !is_force(fields[1]) {
        return Err(ModelError::parse(
            format!("CSV line {line}"),
            "expected a header t,Fa,<outputs> (outputs among x1 x2 x3 v1 v2 v3 a1 a2 a3 f_sensor)",
        ));
    }
    let mut columns = vec![Column::Time, Column::Force];
    let mut seen = Vec::new();
    for f in &fields[2..] {
        match Channel::from_column(f) {
            Some(c) if seen.contains(&c) => {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!("the column {c} appears twice"),
                ));
            }
            Some(c) => {
                seen.push(c);
                columns.push(Column::Output(c));
            }
            None => {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!(
                        "unknown column '{f}': expected x1 x2 x3 v1 v2 v3 a1 a2 a3 f_sensor (SI units)"
                    ),
                ));
            }
        }
    }
    Ok(columns)
}

fn number(field: &str, line: usize, name: &str) -> Result<f64, ModelError> {
    match field.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(ModelError::parse(
            format!("CSV line {line}"),
            format!("{name} is not finite ('{field}')"),
        )),
        Err(_) => Err(ModelError::parse(
            format!("CSV line {line}"),
            if field.trim().is_empty() {
                format!("{name} is missing")
            } else {
                format!("{name} '{field}' is not a number")
            },
        )),
    }
}

/// Checks that times are uniform to 1e-6 of the step (the first data line is `first_line`).
fn check_uniform(t: &[f64], first_line: usize) -> Result<(), ModelError> {
    if t.len() < 2 {
        return Ok(());
    }
    let dt = t[1] - t[0];
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ModelError::parse(
            "calibration data",
            "the times do not increase",
        ));
    }
    for (k, w) in t.windows(2).enumerate() {
        let step = w[1] - w[0];
        if step <= 0.0 || (step - dt).abs() > 1e-6 * dt + 1e-12 * w[1].abs() {
            return Err(ModelError::parse(
                format!("CSV line {}", first_line + k + 1),
                format!(
                    "uneven time step {step} s (the first step is {dt} s): resample to a uniform step"
                ),
            ));
        }
    }
    Ok(())
}

/// The measured data: a time record or a frequency response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Measurement {
    /// `t,Fa,<outputs>`.
    Time(TimeRecord),
    /// `frequency_hz,re,im` of one output per Fa.
    Frequency(FrequencyRecord),
}

impl Measurement {
    /// Reads either layout (told apart by the header); `output` says what a frequency response is
    /// of (x1 if None).
    pub fn from_csv(text: &str, output: Option<Channel>) -> Result<Self, ModelError> {
        if is_frequency_header(text) {
            FrequencyRecord::from_csv(text, output.unwrap_or(Channel::X1)).map(Self::Frequency)
        } else {
            TimeRecord::from_csv(text).map(Self::Time)
        }
    }

    /// The channels it holds.
    pub fn channels(&self) -> Vec<Channel> {
        match self {
            Self::Time(r) => r.channels.iter().map(|(c, _)| *c).collect(),
            Self::Frequency(r) => vec![r.output],
        }
    }

    /// The number of samples (time) or frequencies.
    pub fn len(&self) -> usize {
        match self {
            Self::Time(r) => r.t_s.len(),
            Self::Frequency(r) => r.frequency_hz.len(),
        }
    }

    /// True if it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The data as CSV in its own layout.
    pub fn to_csv(&self) -> String {
        match self {
            Self::Time(r) => r.to_csv(),
            Self::Frequency(r) => r.to_csv(),
        }
    }
}
