//! Stewart Dock's app: a thin egui layer that draws what the engine (`stewart-model`) computes.

pub mod analysis;
pub mod app;
pub mod derive_view;
pub mod frf_view;
pub mod modes_view;
pub mod motor_view;
pub mod params_panel;
pub mod platform;
pub mod plot_axes;
pub mod stack_view;
pub mod state;
pub mod sysid_view;
pub mod time_view;
pub mod top_bar;
pub mod units;
#[cfg(target_arch = "wasm32")]
pub mod web;
pub mod whatif_view;

pub use app::StewartApp;
