//! A plot as data: titled axes with units, series, marks, an optional heat map. The views build
//! one per plot; `ui` draws it on screen, `svg` and `csv` write the same one to a file, so a saved
//! figure holds what was plotted; `ticks` labels the axes for both.

pub mod csv;
pub mod export;
pub mod model;
pub mod svg;
pub mod text;
pub mod ticks;
pub mod ui;

pub use export::{Export, Format};
pub use model::{
    Anchor, Axis, Bounds, ColourScale, Figure, HeatMap, Mark, Marker, Scale, Series, auto_color,
};
pub use svg::{SVG_HEIGHT, SVG_PLOT_WIDTH};
pub use ticks::{Tick, ticks};
