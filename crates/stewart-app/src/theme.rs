//! The app's themes (the system's light or dark, and a high-contrast one, each checked for
//! 4.5:1 text and 3:1 graphics), the colours every view shares for errors, notices and markers,
//! the contrast ratio they are checked by, and the touch target size.

use egui::{Color32, Theme, Visuals};

/// Red for errors, legible on the theme's panels.
pub fn error(v: &Visuals) -> Color32 {
    v.error_fg_color
}

/// Amber for notices and warnings, legible on the theme's panels.
pub fn notice(v: &Visuals) -> Color32 {
    v.warn_fg_color
}

/// Green for what agrees, legible on the theme's panels.
pub fn good(v: &Visuals) -> Color32 {
    if v.dark_mode {
        Color32::from_rgb(90, 180, 100)
    } else {
        Color32::from_rgb(0, 110, 40)
    }
}

/// The marker colour a figure is built with (a saved figure keeps it; on screen it is made
/// legible on the theme's plot background).
pub const MARKER_COLOR: Color32 = Color32::from_rgb(240, 190, 60);

/// Yellow for cursors and markers (graphics: 3:1 on the plots' background).
pub fn marker(v: &Visuals) -> Color32 {
    if v.dark_mode {
        Color32::from_rgb(240, 190, 60)
    } else {
        Color32::from_rgb(176, 112, 0)
    }
}

/// The WCAG 2.1 relative luminance of an sRGB colour (alpha ignored).
pub fn luminance(c: Color32) -> f64 {
    let lin = |u: u8| {
        let s = f64::from(u) / 255.0;
        if s <= 0.040_45 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c.r()) + 0.7152 * lin(c.g()) + 0.0722 * lin(c.b())
}

/// The WCAG 2.1 contrast ratio of two colours, 1 to 21.
pub fn contrast(a: Color32, b: Color32) -> f64 {
    let (la, lb) = (luminance(a), luminance(b));
    (la.max(lb) + 0.05) / (la.min(lb) + 0.05)
}

/// `c` made legible as a graphic on `background` (3:1, or `ratio`): brightened on a dark
/// background, darkened on a light one, its hue kept; unchanged when it already is.
pub fn legible(c: Color32, background: Color32, ratio: f64) -> Color32 {
    if contrast(c, background) >= ratio {
        return c;
    }
    let dark_bg = luminance(background) < 0.18;
    let hsva = egui::ecolor::Hsva::from(c);
    // Walk value (then saturation, on a dark background) until the ratio is met.
    for i in 1..=40 {
        let t = f32::from(u8::try_from(i).unwrap_or(40)) / 40.0;
        let mut h = hsva;
        if dark_bg {
            h.v = hsva.v + (1.0 - hsva.v) * (t * 2.0).min(1.0);
            h.s = hsva.s * (1.0 - (t * 2.0 - 1.0).max(0.0) * 0.7);
        } else {
            h.v = hsva.v * (1.0 - t * 0.8);
        }
        let out = Color32::from(h);
        if contrast(out, background) >= ratio {
            return out;
        }
    }
    if dark_bg {
        Color32::WHITE
    } else {
        Color32::BLACK
    }
}

/// The system's dark theme with its weak text, error and warning colours made legible.
pub fn dark() -> Visuals {
    let mut v = Visuals::dark();
    v.weak_text_color = Some(Color32::from_gray(150));
    v.error_fg_color = Color32::from_rgb(255, 100, 100);
    v
}

/// The system's light theme with its weak text, error and warning colours made legible.
pub fn light() -> Visuals {
    let mut v = Visuals::light();
    v.weak_text_color = Some(Color32::from_gray(96));
    v.error_fg_color = Color32::from_rgb(180, 0, 0);
    v.warn_fg_color = Color32::from_rgb(150, 80, 0);
    v.hyperlink_color = Color32::from_rgb(0, 85, 170);
    v
}

/// White on black, outlines on every control, a bright focus and selection.
pub fn high_contrast() -> Visuals {
    let mut v = Visuals::dark();
    let (black, white) = (Color32::BLACK, Color32::WHITE);
    v.override_text_color = Some(white);
    v.weak_text_color = Some(Color32::from_gray(210));
    v.panel_fill = black;
    v.window_fill = black;
    v.extreme_bg_color = black;
    v.faint_bg_color = Color32::from_gray(20);
    v.window_stroke = egui::Stroke::new(1.5, white);
    v.error_fg_color = Color32::from_rgb(255, 120, 120);
    v.warn_fg_color = Color32::from_rgb(255, 200, 0);
    v.hyperlink_color = Color32::from_rgb(120, 200, 255);
    v.selection.bg_fill = Color32::from_rgb(0, 70, 160);
    v.selection.stroke = egui::Stroke::new(2.0, white);
    for (w, bg) in [
        (&mut v.widgets.noninteractive, black),
        (&mut v.widgets.inactive, Color32::from_gray(30)),
        (&mut v.widgets.hovered, Color32::from_gray(60)),
        (&mut v.widgets.active, Color32::from_gray(80)),
        (&mut v.widgets.open, Color32::from_gray(40)),
    ] {
        w.bg_fill = bg;
        w.weak_bg_fill = bg;
        w.fg_stroke = egui::Stroke::new(w.fg_stroke.width.max(1.5), white);
    }
    for w in [
        &mut v.widgets.inactive,
        &mut v.widgets.hovered,
        &mut v.widgets.active,
        &mut v.widgets.open,
    ] {
        w.bg_stroke = egui::Stroke::new(1.5, white);
    }
    v.widgets.noninteractive.bg_stroke = egui::Stroke::new(1.0, Color32::from_gray(160));
    v
}

/// Sets the themes: the system's light and dark ones, or high contrast in both.
pub fn apply(ctx: &egui::Context, high_contrast_on: bool) {
    if high_contrast_on {
        ctx.set_visuals_of(Theme::Dark, high_contrast());
        ctx.set_visuals_of(Theme::Light, high_contrast());
    } else {
        ctx.set_visuals_of(Theme::Dark, dark());
        ctx.set_visuals_of(Theme::Light, light());
    }
}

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
