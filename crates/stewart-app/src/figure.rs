//! A plot as data (titled axes with units, series, marks, an optional heat map), written as an SVG
//! figure drawn from that data and as CSV with the units in the header. The views build one per
//! plot and `figure_ui` draws the same one on screen, so a saved figure holds what was plotted.

use std::fmt::Write as _;

use egui::Color32;

/// How an axis maps its quantity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Plot coordinates are the values.
    Linear,
    /// Plot coordinates are log10 of the values (as the on-screen plot draws them); ticks at
    /// decades, the CSV holds the values themselves.
    Log10,
}

/// One axis: what it shows, in which unit, on which scale.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The quantity ("t", "frequency").
    pub name: String,
    /// Its unit ("s", "Hz"); empty for a pure number.
    pub unit: String,
    /// Linear or log10.
    pub scale: Scale,
    /// A label other than "name [unit]" (several quantities on one axis).
    pub label_override: Option<String>,
}

impl Axis {
    /// A linear axis labelled "name [unit]".
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            scale: Scale::Linear,
            label_override: None,
        }
    }

    /// The same axis on a log10 scale.
    #[must_use]
    pub fn log10(mut self) -> Self {
        self.scale = Scale::Log10;
        self
    }

    /// The same axis with its own label text.
    #[must_use]
    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label_override = Some(label.into());
        self
    }

    /// The label drawn along the axis: "name [unit]", "name [-]" for a pure number.
    pub fn label(&self) -> String {
        self.label_override.clone().unwrap_or_else(|| {
            let unit = if self.unit.is_empty() {
                "-"
            } else {
                &self.unit
            };
            format!("{} [{unit}]", self.name)
        })
    }

    /// A plot coordinate as the value it stands for.
    pub fn value(&self, coordinate: f64) -> f64 {
        match self.scale {
            Scale::Linear => coordinate,
            Scale::Log10 => 10f64.powf(coordinate),
        }
    }
}

/// A marker drawn at every point of a series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Marker {
    /// A filled dot.
    Dot,
    /// An open circle.
    Ring,
    /// A diagonal cross.
    Cross,
}

/// One plotted series: a line, markers, or both.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The legend's name (also its CSV column).
    pub name: String,
    /// Its unit when it differs from the y axis's.
    pub unit: Option<String>,
    /// The points in plot coordinates.
    pub points: Vec<[f64; 2]>,
    /// Its colour.
    pub color: Color32,
    /// Line width [px]; 0 for markers only.
    pub width: f32,
    /// Dashed (a baseline, a reference).
    pub dashed: bool,
    /// Markers at the points, with their radius [px].
    pub marker: Option<(Marker, f32)>,
}

/// Something drawn over the data that is not data: a cursor line, a label.
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// A vertical line at x (plot coordinates).
    VLine {
        /// Where.
        x: f64,
        /// Its colour.
        color: Color32,
        /// Its width [px].
        width: f32,
    },
    /// A text at a point (plot coordinates), its baseline there.
    Text {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// What it says.
        text: String,
        /// Which end of the text is at x.
        anchor: Anchor,
    },
}

/// Which end of a text sits at its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts there (runs to the right).
    Start,
    /// The text ends there.
    End,
}

/// How a heat map's values map to colours: `ramp` runs from `lo` to `hi` (values beyond are
/// drawn at the ends).
#[derive(Clone, Debug, PartialEq)]
pub struct ColourScale {
    /// The value of the first colour.
    pub lo: f64,
    /// The value of the last colour.
    pub hi: f64,
    /// Colours from lo to hi, evenly spaced.
    pub ramp: Vec<Color32>,
}

/// A grid of coloured cells (a map over two parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    /// The quantity in the cells, with its unit ("restitution [-]").
    pub quantity: String,
    /// Cell centres along x (plot coordinates), increasing.
    pub x: Vec<f64>,
    /// Cell centres along y (plot coordinates), increasing.
    pub y: Vec<f64>,
    /// Row-major values, `y.len()` rows of `x.len()`; None where nothing was computed.
    pub values: Vec<Option<f64>>,
    /// The cells' colours, in the same order.
    pub colors: Vec<Color32>,
    /// The colour bar drawn beside the map.
    pub scale: Option<ColourScale>,
}

/// The rectangle shown, in plot coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// x from, to.
    pub x: [f64; 2],
    /// y from, to.
    pub y: [f64; 2],
}

/// A figure: what one plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The plot's id, also the saved file's name ("frf_mag" -> "stewart-frf_mag.svg").
    pub id: String,
    /// The title above it.
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Lines and labels over the data.
    pub marks: Vec<Mark>,
    /// A heat map under the series.
    pub heat_map: Option<HeatMap>,
    /// Coordinates the default view must include (beyond the data).
    pub include: Vec<[f64; 2]>,
    auto_colors: usize,
}

/// The colour egui_plot gives its i-th automatically coloured item (so a figure looks as it did).
pub fn auto_color(i: usize) -> Color32 {
    #[allow(clippy::cast_precision_loss)]
    let h = (i as f32 * 0.618_034).fract();
    egui::ecolor::Hsva::new(h, 0.85, 0.5, 1.0).into()
}

impl Figure {
    /// An empty figure.
    pub fn new(id: impl Into<String>, title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            id: id.into(),
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            marks: Vec::new(),
            heat_map: None,
            include: Vec::new(),
            auto_colors: 0,
        }
    }

    /// The next automatic colour.
    pub fn next_color(&mut self) -> Color32 {
        let c = auto_color(self.auto_colors);
        self.auto_colors += 1;
        c
    }

    /// Adds a solid line in the next automatic colour; returns it for styling.
    pub fn line(&mut self, name: impl Into<String>, points: Vec<[f64; 2]>) -> &mut Series {
        let color = self.next_color();
        self.push(Series {
            name: name.into(),
            unit: None,
            points,
            color,
            width: 1.5,
            dashed: false,
            marker: None,
        })
    }

    /// Adds markers only, in the next automatic colour.
    pub fn points(
        &mut self,
        name: impl Into<String>,
        points: Vec<[f64; 2]>,
        marker: Marker,
        radius: f32,
    ) -> &mut Series {
        let s = self.line(name, points);
        s.width = 0.0;
        s.marker = Some((marker, radius));
        s
    }

    /// Adds a series as given.
    pub fn push(&mut self, series: Series) -> &mut Series {
        self.series.push(series);
        let last = self.series.len() - 1;
        &mut self.series[last]
    }

    /// Adds a mark.
    pub fn mark(&mut self, mark: Mark) {
        self.marks.push(mark);
    }

    /// The saved file's name for a format's extension.
    pub fn file_name(&self, extension: &str) -> String {
        format!("stewart-{}.{extension}", self.slug())
    }

    /// The id with everything but ASCII letters and digits turned into `_` (file names, SVG ids).
    fn slug(&self) -> String {
        self.id
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect()
    }

    /// The SVG's widths (legend, colour bar) and size [px]: the plot area's 720 x 420, a colour
    /// bar beside a heat map, the legend to the right, taller when the legend needs it.
    fn svg_layout(&self) -> SvgLayout {
        let legend = self.series.iter().filter(|s| !s.name.is_empty());
        let (count, longest) = legend.fold((0usize, 0usize), |(n, l), s| {
            (n + 1, l.max(s.name.chars().count()))
        });
        #[allow(clippy::cast_precision_loss)]
        let legend_w = if count == 0 {
            0.0
        } else {
            (40.0 + 6.5 * longest as f64).clamp(90.0, 260.0)
        };
        let bar_w = if self.heat_map.as_ref().is_some_and(|m| m.scale.is_some()) {
            90.0
        } else {
            0.0
        };
        #[allow(clippy::cast_precision_loss)]
        let legend_h = 34.0 + 18.0 * count as f64 + 16.0;
        SvgLayout {
            bar_w,
            size: [SVG_PLOT_WIDTH + bar_w + legend_w, SVG_HEIGHT.max(legend_h)],
        }
    }

    /// The size of the figure's SVG [px] (a PNG has twice as many pixels each way).
    pub fn svg_size(&self) -> [f64; 2] {
        self.svg_layout().size
    }

    /// The rectangle holding every finite point, the heat map's cells and the included
    /// coordinates, widened by 5 % (relative to the value when flat); always finite and wide.
    pub fn data_bounds(&self) -> Bounds {
        let mut x = [f64::INFINITY, f64::NEG_INFINITY];
        let mut y = x;
        let add = |p: [f64; 2], x: &mut [f64; 2], y: &mut [f64; 2]| {
            if p[0].is_finite() {
                x[0] = x[0].min(p[0]);
                x[1] = x[1].max(p[0]);
            }
            if p[1].is_finite() {
                y[0] = y[0].min(p[1]);
                y[1] = y[1].max(p[1]);
            }
        };
        for s in &self.series {
            for p in &s.points {
                if p[0].is_finite() && p[1].is_finite() {
                    add(*p, &mut x, &mut y);
                }
            }
        }
        for p in &self.include {
            add(*p, &mut x, &mut y);
        }
        if let Some(h) = &self.heat_map {
            for (axis, c) in [(&mut x, &h.x), (&mut y, &h.y)] {
                if let (Some(first), Some(last)) = (c.first(), c.last()) {
                    let half = if c.len() > 1 {
                        (last - first) / (c.len() - 1) as f64 / 2.0
                    } else {
                        0.5
                    };
                    axis[0] = axis[0].min(first - half);
                    axis[1] = axis[1].max(last + half);
                }
            }
        }
        let widen = |r: [f64; 2], margin: bool| {
            // Half of f64's range either way, so that spans and margins stay finite.
            let r = [r[0].max(-f64::MAX / 4.0), r[1].min(f64::MAX / 4.0)];
            if !(r[0].is_finite() && r[1].is_finite() && r[1] >= r[0]) {
                return [0.0, 1.0];
            }
            let flat = (r[0].abs().max(r[1].abs()) * 1e-9).max(1e-300);
            if r[1] - r[0] <= flat {
                let c = 0.5 * (r[0] + r[1]);
                let d = (c.abs() * 0.05).clamp(1.0, f64::MAX / 4.0);
                return [c - d, c + d];
            }
            let m = if margin { 0.05 * (r[1] - r[0]) } else { 0.0 };
            [r[0] - m, r[1] + m]
        };
        let grid = self.heat_map.is_none();
        Bounds {
            x: widen(x, grid),
            y: widen(y, grid),
        }
    }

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

    /// The figure as a standalone SVG document showing `bounds` (the plot's view; the data's
    /// when None): frame, grid, ticks with labels, axis labels with units, one `<path>` per
    /// series (its points in order, a new subpath after a non-finite one), the marks, and the
    /// legend outside the plot area, to the right.
    pub fn to_svg(&self, bounds: Option<Bounds>) -> String {
        let usable = |b: &Bounds| {
            let span = |r: [f64; 2]| r[1] - r[0];
            b.x.iter().chain(&b.y).all(|v| v.is_finite())
                && span(b.x).is_finite()
                && span(b.y).is_finite()
                && span(b.x) > b.x[0].abs().max(b.x[1].abs()) * 1e-12
                && span(b.y) > b.y[0].abs().max(b.y[1].abs()) * 1e-12
        };
        let b = bounds
            .filter(usable)
            .or_else(|| Some(self.data_bounds()).filter(usable))
            .unwrap_or(Bounds {
                x: [0.0, 1.0],
                y: [0.0, 1.0],
            });
        // Ids unique to this figure, so several figures can share one HTML page.
        let uid = self.slug();
        let legend: Vec<&Series> = self.series.iter().filter(|s| !s.name.is_empty()).collect();
        let SvgLayout {
            bar_w,
            size: [w, h],
        } = self.svg_layout();
        let (left, top) = (78.0, 34.0);
        let (pw, ph) = (SVG_PLOT_WIDTH - left - 16.0, h - top - 52.0);
        // Far outside points are held a little beyond the frame (the clip hides them), so
        // every coordinate written is a finite number.
        let sx = |x: f64| (left + (x - b.x[0]) / (b.x[1] - b.x[0]) * pw).clamp(-1e4, 1e4);
        let sy = |y: f64| (top + (b.y[1] - y) / (b.y[1] - b.y[0]) * ph).clamp(-1e4, 1e4);
        let mut o = String::with_capacity(
            4096 + 16 * self.series.iter().map(|s| s.points.len()).sum::<usize>(),
        );
        let _ = writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="Helvetica, Arial, sans-serif" font-size="12">"#
        );
        let _ = writeln!(o, "<title>{}</title>", xml(&self.title));
        let _ = writeln!(o, r#"<rect width="{w:.0}" height="{h:.0}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="20" font-size="14" font-weight="bold" text-anchor="middle">{}</text>"#,
            left + pw / 2.0,
            xml(&self.title)
        );
        let _ = writeln!(
            o,
            r#"<defs><clipPath id="{uid}-plot-area"><rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}"/></clipPath>"#
        );
        for (i, s) in self.series.iter().enumerate() {
            if let Some((m, r)) = s.marker {
                let _ = writeln!(
                    o,
                    "<marker id=\"{uid}-m{i}\" viewBox=\"{0} {0} {1} {1}\" refX=\"0\" refY=\"0\" markerWidth=\"{1}\" markerHeight=\"{1}\" markerUnits=\"userSpaceOnUse\" overflow=\"visible\">{2}</marker>",
                    -f64::from(r) - 1.0,
                    2.0 * f64::from(r) + 2.0,
                    marker_svg(m, f64::from(r), s.color)
                );
            }
        }
        o.push_str("</defs>\n");
        // Grid and ticks.
        let xt = ticks(b.x, self.x.scale);
        let yt = ticks(b.y, self.y.scale);
        o.push_str("<g class=\"grid\" stroke=\"#dddddd\" stroke-width=\"1\">\n");
        for t in &xt {
            let _ = writeln!(
                o,
                r#"<line x1="{0:.2}" y1="{top:.2}" x2="{0:.2}" y2="{1:.2}"/>"#,
                sx(t.at),
                top + ph
            );
        }
        for t in &yt {
            let _ = writeln!(
                o,
                r#"<line x1="{left:.2}" y1="{0:.2}" x2="{1:.2}" y2="{0:.2}"/>"#,
                sy(t.at),
                left + pw
            );
        }
        o.push_str("</g>\n<g class=\"axes\" stroke=\"black\" stroke-width=\"1\">\n");
        let _ = writeln!(
            o,
            r#"<rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}" fill="none"/>"#
        );
        for t in &xt {
            let len = if t.label.is_some() { 5.0 } else { 3.0 };
            let _ = writeln!(
                o,
                r#"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}"/>"#,
                sx(t.at),
                top + ph,
                top + ph + len
            );
        }
        for t in &yt {
            let len = if t.label.is_some() { 5.0 } else { 3.0 };
            let _ = writeln!(
                o,
                r#"<line x1="{0:.2}" y1="{1:.2}" x2="{2:.2}" y2="{1:.2}"/>"#,
                left - len,
                sy(t.at),
                left
            );
        }
        o.push_str("</g>\n<g class=\"tick-labels\" fill=\"black\">\n");
        for t in &xt {
            if let Some(l) = &t.label {
                let _ = writeln!(
                    o,
                    r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
                    sx(t.at),
                    top + ph + 18.0,
                    xml(l)
                );
            }
        }
        for t in &yt {
            if let Some(l) = &t.label {
                let _ = writeln!(
                    o,
                    r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#,
                    left - 8.0,
                    sy(t.at) + 4.0,
                    xml(l)
                );
            }
        }
        o.push_str("</g>\n");
        let _ = writeln!(
            o,
            r#"<text class="x-label" x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            left + pw / 2.0,
            h - 12.0,
            xml(&self.x.label())
        );
        let _ = writeln!(
            o,
            r#"<text class="y-label" x="0" y="0" transform="translate(16 {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
            top + ph / 2.0,
            xml(&self.y.label())
        );
        // The data, clipped to the plot area.
        let _ = writeln!(o, "<g clip-path=\"url(#{uid}-plot-area)\">");
        if let Some(hm) = &self.heat_map {
            heat_map_svg(&mut o, hm, &sx, &sy);
        }
        for (i, s) in self.series.iter().enumerate() {
            let mut d = String::with_capacity(16 * s.points.len());
            let mut pen_down = false;
            for p in &s.points {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    pen_down = false;
                    continue;
                }
                let _ = write!(
                    d,
                    "{}{:.2} {:.2}",
                    if pen_down {
                        " L"
                    } else if d.is_empty() {
                        "M"
                    } else {
                        " M"
                    },
                    sx(p[0]),
                    sy(p[1])
                );
                pen_down = true;
            }
            let stroke = if s.width > 0.0 {
                hex(s.color)
            } else {
                "none".to_owned()
            };
            let dash = if s.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let markers = if s.marker.is_some() {
                format!(
                    r#" marker-start="url(#{uid}-m{i})" marker-mid="url(#{uid}-m{i})" marker-end="url(#{uid}-m{i})""#
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                o,
                r#"<path class="series" data-name="{}" d="{d}" fill="none" stroke="{stroke}" stroke-width="{:.1}" stroke-linejoin="round"{dash}{markers}/>"#,
                xml(&s.name),
                s.width.max(1.0)
            );
        }
        for m in &self.marks {
            let finite = match m {
                Mark::VLine { x, .. } => x.is_finite(),
                Mark::Text { x, y, .. } => x.is_finite() && y.is_finite(),
            };
            if !finite {
                continue;
            }
            match m {
                Mark::VLine { x, color, width } => {
                    let _ = writeln!(
                        o,
                        r#"<line class="mark" x1="{0:.2}" y1="{top:.1}" x2="{0:.2}" y2="{1:.1}" stroke="{2}" stroke-width="{3:.1}"/>"#,
                        sx(*x),
                        top + ph,
                        hex(*color),
                        width
                    );
                }
                Mark::Text { x, y, text, anchor } => {
                    let (dx, a) = match anchor {
                        Anchor::Start => (3.0, "start"),
                        Anchor::End => (-3.0, "end"),
                    };
                    let _ = writeln!(
                        o,
                        r#"<text class="mark" x="{:.2}" y="{:.2}" font-size="11" text-anchor="{a}">{}</text>"#,
                        sx(*x) + dx,
                        sy(*y) - 3.0,
                        xml(text)
                    );
                }
            }
        }
        o.push_str("</g>\n");
        if let Some((hm, scale)) = self
            .heat_map
            .as_ref()
            .and_then(|m| Some((m, m.scale.as_ref()?)))
        {
            colour_bar_svg(&mut o, hm, scale, SVG_PLOT_WIDTH + 8.0, top, ph);
        }
        // The legend, outside the plot area so that it covers no data.
        if !legend.is_empty() {
            o.push_str("<g class=\"legend\">\n");
            let lx = SVG_PLOT_WIDTH + bar_w;
            for (k, s) in legend.iter().enumerate() {
                let y = top + 8.0 + 18.0 * k as f64;
                let dash = if s.dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                if s.width > 0.0 {
                    let _ = writeln!(
                        o,
                        r#"<line x1="{lx:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{}" stroke-width="2"{dash}/>"#,
                        lx + 24.0,
                        hex(s.color)
                    );
                }
                if let Some((m, r)) = s.marker {
                    let _ = writeln!(
                        o,
                        r#"<g transform="translate({:.1} {y:.1})">{}</g>"#,
                        lx + 12.0,
                        marker_svg(m, f64::from(r).min(5.0), s.color)
                    );
                }
                let _ = writeln!(
                    o,
                    r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                    lx + 30.0,
                    y + 4.0,
                    xml(&s.name)
                );
            }
            o.push_str("</g>\n");
        }
        o.push_str("</svg>\n");
        o
    }
}

/// Where the parts of an SVG figure go.
struct SvgLayout {
    /// The colour bar's width [px] (0 without one).
    bar_w: f64,
    /// Width and height [px].
    size: [f64; 2],
}

/// The SVG's size without the legend [px] (PNG pixels are twice these).
pub const SVG_PLOT_WIDTH: f64 = 720.0;
/// The SVG's height [px].
pub const SVG_HEIGHT: f64 = 420.0;

fn heat_map_svg(o: &mut String, h: &HeatMap, sx: &dyn Fn(f64) -> f64, sy: &dyn Fn(f64) -> f64) {
    let step = |c: &[f64]| {
        if c.len() > 1 {
            (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
        } else {
            1.0
        }
    };
    let (dx, dy) = (step(&h.x), step(&h.y));
    let _ = writeln!(
        o,
        "<g class=\"heat-map\" shape-rendering=\"crispEdges\" data-quantity=\"{}\">",
        xml(&h.quantity)
    );
    for (r, yc) in h.y.iter().enumerate() {
        for (c, xc) in h.x.iter().enumerate() {
            let k = r * h.x.len() + c;
            let color = h.colors.get(k).copied().unwrap_or(Color32::GRAY);
            let (x0, x1) = (sx(xc - dx / 2.0), sx(xc + dx / 2.0));
            let (y0, y1) = (sy(yc + dy / 2.0), sy(yc - dy / 2.0));
            let value = h
                .values
                .get(k)
                .copied()
                .flatten()
                .map_or_else(String::new, num);
            let _ = writeln!(
                o,
                r#"<rect class="cell" x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" data-value="{value}"/>"#,
                x0.min(x1),
                y0.min(y1),
                (x1 - x0).abs(),
                (y1 - y0).abs(),
                hex(color)
            );
        }
    }
    o.push_str("</g>\n");
}

/// The colour bar of a heat map: the ramp from lo (bottom) to hi (top), its values at the ends and
/// the middle, and the quantity along it.
fn colour_bar_svg(o: &mut String, h: &HeatMap, c: &ColourScale, x: f64, top: f64, height: f64) {
    let n = c.ramp.len().max(1);
    #[allow(clippy::cast_precision_loss)]
    let step = height / n as f64;
    let _ = writeln!(o, "<g class=\"colour-bar\">");
    for (i, colour) in c.ramp.iter().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        let y = top + height - step * (i + 1) as f64;
        let _ = writeln!(
            o,
            r#"<rect x="{x:.1}" y="{y:.2}" width="14" height="{:.2}" fill="{}"/>"#,
            step + 0.3,
            hex(*colour)
        );
    }
    let _ = writeln!(
        o,
        r#"<rect x="{x:.1}" y="{top:.1}" width="14" height="{height:.1}" fill="none" stroke="black"/>"#
    );
    for (v, y) in [
        (c.hi, top),
        (0.5 * (c.lo + c.hi), top + height / 2.0),
        (c.lo, top + height),
    ] {
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
            x + 18.0,
            y + 4.0,
            xml(&format!("{v:.3}"))
        );
    }
    let _ = writeln!(
        o,
        r#"<text x="0" y="0" font-size="11" text-anchor="middle" transform="translate({:.1} {:.1}) rotate(-90)">{}</text>"#,
        x + 74.0,
        top + height / 2.0,
        xml(&h.quantity)
    );
    o.push_str("</g>\n");
}

fn marker_svg(m: Marker, r: f64, color: Color32) -> String {
    let c = hex(color);
    match m {
        Marker::Dot => format!(r#"<circle r="{r:.1}" fill="{c}"/>"#),
        Marker::Ring => {
            format!(r#"<circle r="{r:.1}" fill="none" stroke="{c}" stroke-width="1.5"/>"#)
        }
        Marker::Cross => {
            let a = r * std::f64::consts::FRAC_1_SQRT_2;
            format!(
                r#"<path d="M{0:.1} {0:.1} L{a:.1} {a:.1} M{0:.1} {a:.1} L{a:.1} {0:.1}" stroke="{c}" stroke-width="1.5" fill="none"/>"#,
                -a
            )
        }
    }
}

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

fn decade_label(d: i64, m: u32) -> String {
    if (-3..=3).contains(&d) {
        let v = f64::from(m) * 10f64.powi(d as i32);
        let decimals = (-d).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{m}e{d}")
    }
}

/// A number written in full (shortest form that reads back the same).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn hex(c: Color32) -> String {
    format!("#{:02x}{:02x}{:02x}", c.r(), c.g(), c.b())
}

/// Text escaped for XML.
fn xml(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // Not allowed in XML 1.0.
            c if ((c as u32) < 0x20 && c != '\n' && c != '\t')
                || c == '\u{fffe}'
                || c == '\u{ffff}' => {}
            c => o.push(c),
        }
    }
    o
}
