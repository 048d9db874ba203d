//! Axes for plots of log10 values: a label at every decade, closer together than egui_plot's default.

use egui_plot::{AxisHints, GridMark};

/// The label of a log10 grid mark: `1e-2` at every decade, nothing between.
pub fn decade_label(mark: GridMark) -> String {
    if (mark.value - mark.value.round()).abs() < 1e-9 {
        format!("{:.0e}", 10f64.powf(mark.value))
    } else {
        String::new()
    }
}

/// An x axis of log10 values labelled `1e-2`, `1e-1`, ... every decade.
pub fn decades_x<'a>() -> AxisHints<'a> {
    AxisHints::new_x()
        .formatter(|m, _| decade_label(m))
        .label_spacing(28.0..=40.0)
}

/// A y axis of log10 values labelled every decade.
pub fn decades_y<'a>() -> AxisHints<'a> {
    AxisHints::new_y()
        .formatter(|m, _| decade_label(m))
        .label_spacing(12.0..=18.0)
}
