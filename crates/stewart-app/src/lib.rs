//! Stewart Dock's app: a thin egui layer that draws what the engine (`stewart-model`) computes.
//!
//! Data flow, one way: a view draws from a read-only [`context::ViewCtx`] and sends
//! [`command::AppCommand`]s -> the app applies them (the only writer of the persisted state and of
//! the [`sessions::Sessions`]) -> the [`derived::Derived`] state catches up with what changed ->
//! the frame is drawn again with it.

pub mod access;
pub mod app;
pub mod command;
pub mod context;
pub mod derived;
pub mod figure;
pub mod fonts;
pub mod lessons;
pub mod platform;
pub mod sessions;
pub mod state;
pub mod theme;
pub mod units;
pub mod views;
#[cfg(target_arch = "wasm32")]
pub mod web;
#[cfg(target_arch = "wasm32")]
pub mod web_access;
#[cfg(target_arch = "wasm32")]
pub mod web_workers;

pub use app::StewartApp;
