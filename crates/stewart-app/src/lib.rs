//! Stewart Dock's app: a thin egui layer that draws what the engine (`stewart-model`) computes.
//!
//! Data flow, one way: a view draws from a read-only [`context::ViewCtx`] and sends
//! [`command::AppCommand`]s -> the app applies them (the only writer of the persisted state) ->
//! [`results::Results`] are recomputed -> the frame is drawn again with them.

pub mod app;
pub mod command;
pub mod context;
pub mod figure;
pub mod figure_ui;
pub mod fonts;
pub mod lessons;
pub mod platform;
pub mod plot_axes;
pub mod results;
pub mod state;
pub mod units;
pub mod views;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use app::StewartApp;
