//! The colours every view shares for errors, notices and markers, and the touch target size.

/// Red for errors.
pub const ERROR_COLOR: egui::Color32 = egui::Color32::from_rgb(220, 60, 60);
/// Amber for notices and warnings.
pub const NOTICE_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 160, 40);
/// Yellow for cursors and markers.
pub const MARKER_COLOR: egui::Color32 = egui::Color32::from_rgb(240, 190, 60);

/// The height of a control on a phone [points]: a finger's target.
pub const TOUCH_TARGET: f32 = 44.0;

/// A small button on a desktop; a full-size one where controls are touch-sized (a phone), so a
/// finger can hit it.
pub fn small_button<'a>(ui: &egui::Ui, button: egui::Button<'a>) -> egui::Button<'a> {
    if ui.spacing().interact_size.y >= TOUCH_TARGET {
        button
    } else {
        button.small()
    }
}

/// A page's scroll area: where controls are touch-sized (a phone) a finger's drag scrolls it from
/// the very first touch (egui's default waits until it has seen a touch, so the first swipe of a
/// visit did nothing); elsewhere egui's default.
pub fn page_scroll(ui: &egui::Ui, area: egui::ScrollArea) -> egui::ScrollArea {
    if ui.spacing().interact_size.y >= TOUCH_TARGET {
        area.scroll_source(egui::scroll_area::ScrollSource::ALL)
    } else {
        area
    }
}
