//! The app under egui_kittest for the UI tests: wall-clock figures hidden so snapshots are stable.

use egui_kittest::Harness;
use stewart_app::StewartApp;
use stewart_app::state::View;

/// A fresh app in a window of this size [points].
pub fn app_harness(width: f32, height: f32) -> Harness<'static, StewartApp> {
    Harness::builder()
        .with_size(egui::vec2(width, height))
        .build_eframe(|cc| {
            let mut app = StewartApp::from_creation(cc, None);
            app.hide_timing = true;
            app
        })
}

/// The app on a view, its animation paused, after two frames.
#[allow(dead_code)] // not every test file opens a view
pub fn view_harness(view: View, width: f32, height: f32) -> Harness<'static, StewartApp> {
    let mut h = app_harness(width, height);
    h.state_mut().set_view(view);
    h.state_mut().playback.playing = false;
    h.run_steps(2);
    h
}
