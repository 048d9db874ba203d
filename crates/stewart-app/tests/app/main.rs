//! The app's tests, one binary (each links wgpu once): views driven natively with real clicks
//! and keys, figures and their files, layouts, lessons and rendered snapshots.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod access;
mod calibrate_view;
mod common;
mod docking_view;
mod figures;
mod layout;
mod lessons;
mod sysid_views;
mod ui;
mod views;
mod workers;
