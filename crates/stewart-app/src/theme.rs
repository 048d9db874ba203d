//! The colours every view shares for errors, notices and markers.

/// Red for errors.
pub const ERROR_COLOR: egui::Color32 = egui::Color32::from_rgb(220, 60, 60);
/// Amber for notices and warnings.
pub const NOTICE_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 160, 40);
/// Yellow for cursors and markers.
pub const MARKER_COLOR: egui::Color32 = egui::Color32::from_rgb(240, 190, 60);
