//! The app's fonts: egui's Ubuntu Light for all text (proportional and monospace) and egui's icon subset; egui's monospace Hack is left out of the build (about 0.3 MB).

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};

/// Ubuntu Light for every family, then the icons egui exposes in `special_emojis`.
///
/// The only monospace text is the equations of motion in the time view; the 0.3 MB Hack font
/// they would need costs more of the download than anything in the docking view.
pub fn definitions() -> FontDefinitions {
    let mut fonts = FontDefinitions::empty();
    fonts.font_data.insert(
        "Ubuntu-Light".to_owned(),
        Arc::new(FontData::from_static(epaint_default_fonts::UBUNTU_LIGHT)),
    );
    fonts.font_data.insert(
        "egui-icons".to_owned(),
        Arc::new(
            FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(FontTweak {
                scale: 0.90,
                ..Default::default()
            }),
        ),
    );
    let list = vec!["Ubuntu-Light".to_owned(), "egui-icons".to_owned()];
    fonts
        .families
        .insert(FontFamily::Proportional, list.clone());
    fonts.families.insert(FontFamily::Monospace, list);
    fonts
}
