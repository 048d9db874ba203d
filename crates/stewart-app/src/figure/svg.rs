//! A figure as a standalone SVG document, drawn from its data: frame, grid, ticks with labels, axis
//! labels with units, one path per series, the marks, a heat map and its colour bar, and the legend
//! outside the plot area.

use std::fmt::Write as _;

use egui::Color32;

use super::model::{Anchor, Bounds, ColourScale, Figure, HeatMap, Mark, Marker, Series, cell_step};
use super::ticks::ticks;
use crate::units::format_full as num;

/// The SVG's size without the legend [px] (PNG pixels are twice these).
pub const SVG_PLOT_WIDTH: f64 = 720.0;
/// The SVG's height [px].
pub const SVG_HEIGHT: f64 = 420.0;

/// Where the parts of an SVG figure go.
struct SvgLayout {
    /// The colour bar's width [px] (0 without one).
    bar_w: f64,
    /// Width and height [px].
    size: [f64; 2],
}

/// The plot area [px] and the data bounds it shows.
struct Area {
    left: f64,
    top: f64,
    pw: f64,
    ph: f64,
    b: Bounds,
}

impl Area {
    /// x in pixels. Far outside points are held a little beyond the frame (the clip hides them),
    /// so every coordinate written is a finite number.
    fn sx(&self, x: f64) -> f64 {
        let b = &self.b;
        (self.left + (x - b.x[0]) / (b.x[1] - b.x[0]) * self.pw).clamp(-1e4, 1e4)
    }

    /// y in pixels (held like x).
    fn sy(&self, y: f64) -> f64 {
        let b = &self.b;
        (self.top + (b.y[1] - y) / (b.y[1] - b.y[0]) * self.ph).clamp(-1e4, 1e4)
    }
}

impl Figure {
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

    /// The figure as a standalone SVG document showing `bounds` (the plot's view; the data's
    /// when None): frame, grid, ticks with labels, axis labels with units, one `<path>` per
    /// series (its points in order, a new subpath after a non-finite one), the marks, and the
    /// legend outside the plot area, to the right.
    pub fn to_svg(&self, bounds: Option<Bounds>) -> String {
        let SvgLayout {
            bar_w,
            size: [w, h],
        } = self.svg_layout();
        let (left, top) = (78.0, 34.0);
        let a = Area {
            left,
            top,
            pw: SVG_PLOT_WIDTH - left - 16.0,
            ph: h - top - 52.0,
            b: self.svg_bounds(bounds),
        };
        let mut o = String::with_capacity(
            4096 + 16 * self.series.iter().map(|s| s.points.len()).sum::<usize>(),
        );
        self.svg_head(&mut o, &a, w, h);
        self.svg_axes(&mut o, &a, h);
        self.svg_data(&mut o, &a);
        if let Some((hm, scale)) = self
            .heat_map
            .as_ref()
            .and_then(|m| Some((m, m.scale.as_ref()?)))
        {
            colour_bar_svg(&mut o, hm, scale, SVG_PLOT_WIDTH + 8.0, a.top, a.ph);
        }
        self.svg_legend(&mut o, &a, bar_w);
        o.push_str("</svg>\n");
        o
    }

    /// The bounds drawn: `bounds` if usable, else the data's, else the unit square.
    fn svg_bounds(&self, bounds: Option<Bounds>) -> Bounds {
        let usable = |b: &Bounds| {
            let span = |r: [f64; 2]| r[1] - r[0];
            b.x.iter().chain(&b.y).all(|v| v.is_finite())
                && span(b.x).is_finite()
                && span(b.y).is_finite()
                && span(b.x) > b.x[0].abs().max(b.x[1].abs()) * 1e-12
                && span(b.y) > b.y[0].abs().max(b.y[1].abs()) * 1e-12
        };
        bounds
            .filter(usable)
            .or_else(|| Some(self.data_bounds()).filter(usable))
            .unwrap_or(Bounds {
                x: [0.0, 1.0],
                y: [0.0, 1.0],
            })
    }

    /// The document's opening, title, background and definitions (the clip path, the markers).
    fn svg_head(&self, o: &mut String, a: &Area, w: f64, h: f64) {
        // Ids unique to this figure, so several figures can share one HTML page.
        let uid = self.slug();
        let (left, top, pw, ph) = (a.left, a.top, a.pw, a.ph);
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
    }

    /// The grid, the frame, the ticks and their labels, and the axis labels.
    fn svg_axes(&self, o: &mut String, a: &Area, h: f64) {
        let (left, top, pw, ph) = (a.left, a.top, a.pw, a.ph);
        let (sx, sy) = (|x| a.sx(x), |y| a.sy(y));
        let b = &a.b;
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
    }

    /// The heat map, the series and the marks, clipped to the plot area.
    fn svg_data(&self, o: &mut String, a: &Area) {
        let uid = self.slug();
        let (top, ph) = (a.top, a.ph);
        let (sx, sy) = (|x| a.sx(x), |y| a.sy(y));
        // The data, clipped to the plot area.
        let _ = writeln!(o, "<g clip-path=\"url(#{uid}-plot-area)\">");
        if let Some(hm) = &self.heat_map {
            heat_map_svg(o, hm, a);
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
    }

    /// The legend, outside the plot area so that it covers no data.
    fn svg_legend(&self, o: &mut String, a: &Area, bar_w: f64) {
        let top = a.top;
        let legend: Vec<&Series> = self.series.iter().filter(|s| !s.name.is_empty()).collect();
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
    }
}

fn heat_map_svg(o: &mut String, h: &HeatMap, a: &Area) {
    let (sx, sy) = (|x| a.sx(x), |y| a.sy(y));
    let (dx, dy) = (cell_step(&h.x), cell_step(&h.y));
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
