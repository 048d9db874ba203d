//! Layouts by width: a phone gets one column with a bar of three panes (the view itself on
//! screen, not only the top bar), a tablet collapsible parameters, a desktop all three side by
//! side; and a rendered phone snapshot.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use egui_kittest::kittest::Queryable as _;
use stewart_app::state::View;
use stewart_app::views::{Layout, MEDIUM_MAX_WIDTH, NARROW_MAX_WIDTH};

#[test]
fn the_layout_follows_the_width() {
    assert_eq!(Layout::for_width(390.0), Layout::Narrow);
    assert_eq!(Layout::for_width(NARROW_MAX_WIDTH), Layout::Narrow);
    assert_eq!(Layout::for_width(NARROW_MAX_WIDTH + 1.0), Layout::Medium);
    assert_eq!(Layout::for_width(1024.0), Layout::Medium);
    assert_eq!(Layout::for_width(MEDIUM_MAX_WIDTH + 1.0), Layout::Wide);
    assert_eq!(Layout::for_width(1920.0), Layout::Wide);
}

#[test]
fn a_phone_shows_one_pane_at_a_time() {
    let mut h = common::view_harness(View::Time, 390.0, 844.0);
    // The view pane first: the time view's settings, not the parameter panel.
    h.get_by_label("Input and simulation settings");
    assert!(h.query_by_label("Reset to paper").is_none());
    h.get_by_label("Parameters").click();
    h.run_steps(2);
    h.get_by_label("Reset to paper");
    assert!(h.query_by_label("Input and simulation settings").is_none());
    h.get_by_label("Stack").click();
    h.run_steps(2);
    h.get_by_label("Rewind");
    assert!(h.query_by_label("Reset to paper").is_none());
    h.get_by_label("Time response").click();
    h.run_steps(2);
    h.snapshot("phone_time_view");
}

#[test]
fn a_tablet_opens_the_parameters_on_demand() {
    let mut h = common::view_harness(View::Modes, 1024.0, 768.0);
    assert!(h.query_by_label("Reset to paper").is_none());
    h.get_by_label("Show parameters").click();
    h.run_steps(2);
    h.get_by_label("Reset to paper");
    h.get_by_label("Rewind");
}
