//! A plot as data: titled axes with units, series, marks, an optional heat map.

use egui::Color32;

/// The width of a heat map's cells along one axis, from their centres `c` (evenly spaced):
/// 1 for a single cell.
pub fn cell_step(c: &[f64]) -> f64 {
    match c {
        [first, .., last] => {
            #[allow(clippy::cast_precision_loss)]
            let n = (c.len() - 1) as f64;
            (last - first) / n
        }
        _ => 1.0,
    }
}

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
    /// Sentences its view adds to its text alternative (resonances, a boundary, a verdict).
    pub facts: Vec<String>,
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
            facts: Vec::new(),
            auto_colors: 0,
        }
    }

    /// The points it holds: every series' points and the heat map's cells.
    pub fn point_count(&self) -> usize {
        self.series.iter().map(|s| s.points.len()).sum::<usize>()
            + self.heat_map.as_ref().map_or(0, |h| h.values.len())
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
    pub(super) fn slug(&self) -> String {
        self.id
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect()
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
                    let half = cell_step(c) / 2.0;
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
}
