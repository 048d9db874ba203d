//! A figure's data as CSV: units in the header, log10 axes written as the values themselves.

use super::model::{Figure, Series};
use crate::units::format_full as num;

impl Figure {
    /// The data as CSV: one column per series with its unit in the header, sharing the x
    /// column when every series has the same x; otherwise an x column before each series.
    /// Log10 axes are written as the values themselves. A heat map is written as x, y, value rows.
    pub fn to_csv(&self) -> String {
        // Flexible: a heat map's three columns and the series' columns share the file.
        let mut w = csv::WriterBuilder::new()
            .flexible(true)
            .from_writer(Vec::new());
        let x_head = self.x.label();
        let y_unit = |s: &Series| {
            let u = s.unit.as_deref().unwrap_or(&self.y.unit);
            if u.is_empty() {
                "-".to_owned()
            } else {
                u.to_owned()
            }
        };
        // Writing into a Vec cannot fail; a failed record would only shorten the file.
        if let Some(h) = &self.heat_map {
            let _ = w.write_record([x_head.as_str(), &self.y.label(), &h.quantity]);
            for (r, yc) in h.y.iter().enumerate() {
                for (c, xc) in h.x.iter().enumerate() {
                    let v = h.values.get(r * h.x.len() + c).copied().flatten();
                    let _ = w.write_record([
                        num(self.x.value(*xc)),
                        num(self.y.value(*yc)),
                        v.map_or_else(String::new, num),
                    ]);
                }
            }
        }
        let data: Vec<&Series> = self
            .series
            .iter()
            .filter(|s| !s.points.is_empty())
            .collect();
        if !data.is_empty() {
            if self.heat_map.is_some() {
                let _ = w.write_record([""]);
            }
            let shared = data.windows(2).all(|p| {
                p[0].points.len() == p[1].points.len()
                    && p[0]
                        .points
                        .iter()
                        .zip(&p[1].points)
                        .all(|(a, b)| a[0] == b[0])
            });
            let mut head = Vec::new();
            for (i, s) in data.iter().enumerate() {
                if i == 0 || !shared {
                    head.push(if shared {
                        x_head.clone()
                    } else {
                        format!("{x_head} ({})", s.name)
                    });
                }
                head.push(format!("{} [{}]", s.name, y_unit(s)));
            }
            let _ = w.write_record(&head);
            let rows = data.iter().map(|s| s.points.len()).max().unwrap_or(0);
            for r in 0..rows {
                let mut row = Vec::with_capacity(head.len());
                for (i, s) in data.iter().enumerate() {
                    let p = s.points.get(r);
                    if i == 0 || !shared {
                        row.push(p.map_or_else(String::new, |p| num(self.x.value(p[0]))));
                    }
                    row.push(p.map_or_else(String::new, |p| num(self.y.value(p[1]))));
                }
                let _ = w.write_record(&row);
            }
        }
        w.into_inner()
            .ok()
            .and_then(|b| String::from_utf8(b).ok())
            .unwrap_or_default()
    }
}
