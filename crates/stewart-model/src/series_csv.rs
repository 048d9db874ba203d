//! The one CSV layout of a simulated time series (units in the column names), written by the CLI
//! and the app alike, and read back, together with the layouts that earlier versions wrote.

use std::io::Write;

use crate::error::ModelError;
use crate::input::{InputSignal, parse_number};
use crate::params::Parameters;
use crate::simulation::{Sample, TimeSeries};
use crate::system::DerivedOutputs;

/// The columns, in order: time, states, input, accelerations, base reaction, energies.
pub const COLUMNS: [&str; 16] = [
    "t_s",
    "x1_m",
    "x2_m",
    "x3_m",
    "v1_m_per_s",
    "v2_m_per_s",
    "v3_m_per_s",
    "fa_n",
    "a1_m_per_s2",
    "a2_m_per_s2",
    "a3_m_per_s2",
    "base_reaction_n",
    "kinetic_j",
    "potential_j",
    "dissipated_j",
    "work_j",
];

/// The names earlier versions gave the same columns: `t,x1,...,fa,...` (the CLI) and
/// `t_s,x1_m,...,fa_n,...` (the app, which wrote a subset of today's columns).
const OLD_NAMES: [(&str, &str); 16] = [
    ("t", "t_s"),
    ("x1", "x1_m"),
    ("x2", "x2_m"),
    ("x3", "x3_m"),
    ("v1", "v1_m_per_s"),
    ("v2", "v2_m_per_s"),
    ("v3", "v3_m_per_s"),
    ("fa", "fa_n"),
    ("a1", "a1_m_per_s2"),
    ("a2", "a2_m_per_s2"),
    ("a3", "a3_m_per_s2"),
    ("base_reaction", "base_reaction_n"),
    ("kinetic", "kinetic_j"),
    ("potential", "potential_j"),
    ("dissipated", "dissipated_j"),
    ("work", "work_j"),
];

/// The header line, with its newline.
pub fn header() -> String {
    let mut h = COLUMNS.join(",");
    h.push('\n');
    h
}

/// The values of one row, in [`COLUMNS`] order.
pub fn row(p: &Parameters, s: &Sample) -> [f64; 16] {
    let d = DerivedOutputs::new(p, &s.x_m, &s.v_m_per_s, s.fa_n);
    let a = d.acceleration_m_per_s2;
    [
        s.t_s,
        s.x_m[0],
        s.x_m[1],
        s.x_m[2],
        s.v_m_per_s[0],
        s.v_m_per_s[1],
        s.v_m_per_s[2],
        s.fa_n,
        a[0],
        a[1],
        a[2],
        d.base_reaction_n,
        d.kinetic_total_j(),
        d.potential_total_j(),
        s.dissipated_j,
        s.work_j,
    ]
}

/// Writes one row (shortest round-trip form of every value) and its newline.
pub fn write_row(out: &mut impl Write, p: &Parameters, s: &Sample) -> std::io::Result<()> {
    let v = row(p, s);
    write!(out, "{}", v[0])?;
    for x in &v[1..] {
        write!(out, ",{x}")?;
    }
    writeln!(out)
}

/// The whole series as CSV text, header first.
pub fn to_csv(p: &Parameters, series: &TimeSeries) -> String {
    let mut out = header().into_bytes();
    for k in 0..series.len() {
        if let Some(s) = series.sample(k) {
            // Writing to a Vec cannot fail.
            let _ = write_row(&mut out, p, &s);
        }
    }
    String::from_utf8(out).unwrap_or_default()
}

/// The canonical name of a header field (today's or an earlier version's), if it is a column.
pub fn canonical_name(field: &str) -> Option<&'static str> {
    let f = field.trim().trim_matches('"').to_ascii_lowercase();
    COLUMNS
        .iter()
        .copied()
        .find(|c| *c == f)
        .or_else(|| OLD_NAMES.iter().find(|(old, _)| *old == f).map(|p| p.1))
}

/// True if a header line names a time series: a time column, the force `fa` and at least one
/// more column (so a two-column `t,Fa` force history and `t,input,output` records are not one).
pub fn is_series_header(fields: &[String]) -> bool {
    let names: Vec<Option<&str>> = fields.iter().map(|f| canonical_name(f)).collect();
    names.first() == Some(&Some("t_s")) && names.contains(&Some("fa_n")) && fields.len() >= 3
}

/// A time series read from CSV: the time column and every known column present, by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SeriesTable {
    /// Canonical column names present (the first is `t_s`).
    pub names: Vec<&'static str>,
    /// One vector per name.
    pub columns: Vec<Vec<f64>>,
}

impl SeriesTable {
    /// Reads a time-series CSV in today's layout or an earlier one; columns it does not know are
    /// skipped. Errors name the line.
    pub fn from_csv(text: &str) -> Result<Self, ModelError> {
        let mut map: Vec<Option<usize>> = Vec::new();
        let mut table = Self::default();
        for row in crate::input::csv_rows(text) {
            let (line, record) = row?;
            if table.names.is_empty() {
                let fields: Vec<String> = record.iter().map(str::to_owned).collect();
                if !is_series_header(&fields) {
                    return Err(ModelError::parse(
                        format!("CSV line {line}"),
                        format!(
                            "a time series needs a header starting with t_s and naming fa_n ({})",
                            COLUMNS.join(",")
                        ),
                    ));
                }
                for f in &fields {
                    match canonical_name(f) {
                        Some(name) if !table.names.contains(&name) => {
                            map.push(Some(table.names.len()));
                            table.names.push(name);
                        }
                        _ => map.push(None),
                    }
                }
                table.columns = vec![Vec::new(); table.names.len()];
                continue;
            }
            if record.len() != map.len() {
                return Err(ModelError::parse(
                    format!("CSV line {line}"),
                    format!(
                        "{} fields where the header names {}",
                        record.len(),
                        map.len()
                    ),
                ));
            }
            if table.columns[0].len() >= crate::input::MAX_TABLE_ROWS {
                return Err(ModelError::TooLarge {
                    what: "CSV rows".to_owned(),
                    requested: format!("more than {}", crate::input::MAX_TABLE_ROWS),
                    limit: crate::input::MAX_TABLE_ROWS.to_string(),
                });
            }
            for (field, slot) in record.iter().zip(&map) {
                let Some(c) = slot else { continue };
                let Some(v) = parse_number(field) else {
                    return Err(ModelError::parse(
                        format!("CSV line {line}"),
                        format!("'{field}' in column {} is not a number", table.names[*c]),
                    ));
                };
                table.columns[*c].push(v);
            }
        }
        if table.columns.first().is_none_or(Vec::is_empty) {
            return Err(ModelError::parse("CSV", "no data rows in the time series"));
        }
        Ok(table)
    }

    /// A column by canonical name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| *n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The force history `t_s, fa_n` as a tabulated input (validated).
    pub fn force_history(&self) -> Result<InputSignal, ModelError> {
        let (Some(t), Some(fa)) = (self.column("t_s"), self.column("fa_n")) else {
            return Err(ModelError::parse(
                "time series",
                "it needs the columns t_s and fa_n",
            ));
        };
        let input = InputSignal::Table {
            t_s: t.to_vec(),
            fa_n: fa.to_vec(),
        };
        input.validate()?;
        Ok(input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn old_and_new_headers_name_the_same_columns() {
        let new: Vec<String> = COLUMNS.iter().map(|c| (*c).to_owned()).collect();
        let old: Vec<String> = OLD_NAMES.iter().map(|c| c.0.to_owned()).collect();
        assert!(is_series_header(&new) && is_series_header(&old));
        assert!(!is_series_header(&["t".to_owned(), "Fa".to_owned()]));
        assert!(!is_series_header(&[
            "t".to_owned(),
            "input".to_owned(),
            "output".to_owned()
        ]));
        for (o, n) in OLD_NAMES {
            assert_eq!(canonical_name(o), Some(n));
            assert_eq!(canonical_name(n), Some(n));
        }
    }
}
