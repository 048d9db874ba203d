//! What a figure is saved as (SVG, PNG, CSV) and the file it becomes.

use super::model::{Bounds, Figure};

/// What a figure is saved as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Vector figure.
    Svg,
    /// The SVG rasterised at twice its size (in the browser).
    Png,
    /// The data.
    Csv,
}

impl Format {
    /// Every format, in menu order.
    pub const ALL: [Self; 3] = [Self::Svg, Self::Png, Self::Csv];

    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Svg => "svg",
            Self::Png => "png",
            Self::Csv => "csv",
        }
    }
}

impl stewart_model::names::Named for Format {
    const KIND: &'static str = "figure format";
    const ALL: &'static [Self] = &Format::ALL;

    fn name(self) -> &'static str {
        self.extension()
    }
}

/// A figure saved by the user: the file's name and, for SVG and CSV, its text; for PNG the SVG
/// to rasterise and its size [px].
#[derive(Clone, Debug, PartialEq)]
pub struct Export {
    /// The file name.
    pub filename: String,
    /// The format.
    pub format: Format,
    /// SVG or CSV text (PNG: the SVG it is drawn from).
    pub text: String,
    /// The SVG's size [px].
    pub size: [f64; 2],
}

/// The file a figure becomes in a format, showing `bounds` (its data's when None).
pub fn export(fig: &Figure, format: Format, bounds: Option<Bounds>) -> Export {
    let svg = || fig.to_svg(bounds);
    let text = match format {
        Format::Svg | Format::Png => svg(),
        Format::Csv => fig.to_csv(),
    };
    Export {
        filename: fig.file_name(format.extension()),
        format,
        text,
        size: fig.svg_size(),
    }
}
