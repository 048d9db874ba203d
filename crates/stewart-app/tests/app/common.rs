//! The app under egui_kittest for the UI tests: wall-clock figures hidden so snapshots are stable.

use egui_kittest::Harness;
use stewart_app::StewartApp;
use stewart_app::command::{AppCommand, Playback};
use stewart_app::state::View;

/// A fresh app in a window of this size [points], as a returning visitor sees it (no start
/// screen).
pub fn app_harness(width: f32, height: f32) -> Harness<'static, StewartApp> {
    let mut h = first_visit_harness(width, height);
    h.state_mut().welcome = false;
    h
}

/// The app as a first visitor opens it: nothing stored, no link, so the start screen is open.
pub fn first_visit_harness(width: f32, height: f32) -> Harness<'static, StewartApp> {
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
    h.state_mut().run_commands([AppCommand::SetView(view)]);
    pause(&mut h);
    h.run_steps(2);
    h
}

/// Pauses the animation, as the Pause button does.
#[allow(dead_code)]
pub fn pause(h: &mut Harness<'static, StewartApp>) {
    edit_playback(h, |p| p.playing = false);
}

/// Changes the playback as a view would (through a command).
#[allow(dead_code)]
pub fn edit_playback(h: &mut Harness<'static, StewartApp>, edit: impl FnOnce(&mut Playback)) {
    let mut p = *h.state().playback();
    edit(&mut p);
    h.state_mut().run_commands([AppCommand::SetPlayback(p)]);
}

/// Computes a docking map of `x_points` x `y_points` cells, as "Compute map" does, frame by frame
/// until it is done (at most 200 frames).
#[allow(dead_code)] // not every test file computes a map
pub fn compute_map(h: &mut Harness<'static, StewartApp>, x_points: usize, y_points: usize) {
    let mut m = h.state().persisted().docking_map;
    m.x.points = x_points;
    m.y.points = y_points;
    h.state_mut().run_commands([
        AppCommand::SetDockingMap(m),
        AppCommand::RunDockingMap(true),
    ]);
    finish_map(h);
}

/// Runs frames until the docking map in progress is done (at most 200 frames).
#[allow(dead_code)] // not every test file computes a map
pub fn finish_map(h: &mut Harness<'static, StewartApp>) {
    for _ in 0..200 {
        h.run_steps(1);
        if h.state()
            .sessions
            .docking_map
            .as_ref()
            .is_some_and(|m| m.done)
        {
            break;
        }
    }
}

/// A saved figure's CSV: its header and its rows as numbers (NaN where a cell is empty).
pub fn csv_rows(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let head = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (head, rows)
}
