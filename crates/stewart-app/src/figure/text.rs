//! A figure in words, for a screen reader: what is plotted against what (with units), each
//! series' range and peak, a heat map's extremes, the labels drawn on it and the facts its view
//! adds (resonances, the stability boundary, the ideal against the emulated contact).

use super::model::{Figure, Series};
use crate::units::{Style, format_number};

/// How many series are described one by one; the rest are counted.
pub const MAX_DESCRIBED_SERIES: usize = 8;

/// A number as the description writes it.
pub fn num(v: f64) -> String {
    format_number(v, Style::Short)
}

/// The extremes of one series, in the values the axes stand for (log axes undone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes {
    /// The smallest y, and its x.
    pub min: [f64; 2],
    /// The largest y, and its x.
    pub max: [f64; 2],
    /// The finite points.
    pub points: usize,
}

/// The extremes of a series' finite points, or none without any.
pub fn extremes(fig: &Figure, s: &Series) -> Option<Extremes> {
    let mut e: Option<Extremes> = None;
    for p in &s.points {
        let (x, y) = (fig.x.value(p[0]), fig.y.value(p[1]));
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let e = e.get_or_insert(Extremes {
            min: [x, y],
            max: [x, y],
            points: 0,
        });
        e.points += 1;
        if y < e.min[1] {
            e.min = [x, y];
        }
        if y > e.max[1] {
            e.max = [x, y];
        }
    }
    e
}

/// The figure's text alternative: one paragraph.
pub fn describe(fig: &Figure) -> String {
    let mut parts = vec![format!(
        "{}: {} against {}.",
        fig.title,
        fig.y.label(),
        fig.x.label()
    )];
    let x_name = &fig.x.name;
    let unit_of = |s: &Series| s.unit.clone().unwrap_or_else(|| fig.y.unit.clone());
    let with_unit = |v: f64, u: &str| {
        if u.is_empty() || u == "-" {
            num(v)
        } else {
            format!("{} {u}", num(v))
        }
    };
    let mut empty = 0;
    for s in fig.series.iter().take(MAX_DESCRIBED_SERIES) {
        let u = unit_of(s);
        match extremes(fig, s) {
            Some(e) if e.points == 1 => parts.push(format!(
                "{}: {} at {x_name} {}.",
                s.name,
                with_unit(e.max[1], &u),
                with_unit(e.max[0], &fig.x.unit)
            )),
            Some(e) => parts.push(format!(
                "{}: {} points, lowest {} at {x_name} {}, highest {} at {x_name} {}.",
                s.name,
                e.points,
                with_unit(e.min[1], &u),
                with_unit(e.min[0], &fig.x.unit),
                with_unit(e.max[1], &u),
                with_unit(e.max[0], &fig.x.unit)
            )),
            None => empty += 1,
        }
    }
    if empty > 0 {
        parts.push(format!("{empty} series with nothing to plot."));
    }
    if fig.series.len() > MAX_DESCRIBED_SERIES {
        parts.push(format!(
            "{} more series in the data table.",
            fig.series.len() - MAX_DESCRIBED_SERIES
        ));
    }
    if let Some(h) = &fig.heat_map {
        let cells: Vec<(f64, f64, f64)> =
            h.y.iter()
                .enumerate()
                .flat_map(|(r, y)| {
                    h.x.iter().enumerate().filter_map(move |(c, x)| {
                        h.values
                            .get(r * h.x.len() + c)
                            .copied()
                            .flatten()
                            .filter(|v| v.is_finite())
                            .map(|v| (fig.x.value(*x), fig.y.value(*y), v))
                    })
                })
                .collect();
        let total = h.x.len() * h.y.len();
        let lo = cells.iter().min_by(|a, b| a.2.total_cmp(&b.2));
        let hi = cells.iter().max_by(|a, b| a.2.total_cmp(&b.2));
        match (lo, hi) {
            (Some(lo), Some(hi)) => parts.push(format!(
                "{} over {} x {} cells ({} computed): lowest {} at {} {}, {} {}; highest {} at {} {}, {} {}.",
                h.quantity,
                h.x.len(),
                h.y.len(),
                if cells.len() == total {
                    "all".to_owned()
                } else {
                    format!("{} of {total}", cells.len())
                },
                num(lo.2),
                fig.x.name,
                num(lo.0),
                fig.y.name,
                num(lo.1),
                num(hi.2),
                fig.x.name,
                num(hi.0),
                fig.y.name,
                num(hi.1),
            )),
            _ => parts.push(format!("{}: no cell computed yet.", h.quantity)),
        }
    }
    let labels: Vec<&str> = fig
        .marks
        .iter()
        .filter_map(|m| match m {
            super::model::Mark::Text { text, .. } => Some(text.as_str()),
            super::model::Mark::VLine { .. } => None,
        })
        .collect();
    if !labels.is_empty() {
        parts.push(format!("Labelled: {}.", labels.join("; ")));
    }
    parts.extend(fig.facts.iter().cloned());
    parts.join(" ")
}

/// The figure's data as a table: the header and the rows of its CSV.
pub fn table(fig: &Figure) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fig.to_csv();
    let mut rows = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes())
        .into_records()
        .filter_map(Result::ok)
        .map(|r| r.iter().map(str::to_owned).collect::<Vec<_>>());
    let head = rows.next().unwrap_or_default();
    (head, rows.collect())
}
