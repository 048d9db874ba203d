//! The views. Each is a struct that owns its own UI state and draws with
//! `fn ui(&mut self, ctx: &mut ViewCtx, ui: &mut egui::Ui)`: it reads what the context shares and
//! sends `AppCommand`s for every change; none of them knows the app. `Views` lays them out.

pub mod calibrate;
pub mod derive;
pub mod docking;
pub mod frf;
pub mod modes;
pub mod motor;
pub mod params;
pub mod stack;
pub mod sysid;
pub mod time;
pub mod top_bar;
pub mod whatif;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::state::View;

/// Red for errors.
pub const ERROR_COLOR: egui::Color32 = egui::Color32::from_rgb(220, 60, 60);
/// Amber for notices and warnings.
pub const NOTICE_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 160, 40);
/// Yellow for cursors and markers.
pub const MARKER_COLOR: egui::Color32 = egui::Color32::from_rgb(240, 190, 60);

/// Every view's state, and the layout: top bar, parameters (left), stack (right), the open view.
#[derive(Default)]
pub struct Views {
    /// The top bar (tabs, link, files).
    pub top_bar: top_bar::TopBar,
    /// The parameter panel.
    pub params: params::ParamsPanel,
    /// The animated stack.
    pub stack: stack::StackView,
    /// Time response.
    pub time: time::TimeView,
    /// Modes.
    pub modes: modes::ModesView,
    /// Frequency response.
    pub frf: frf::FrfView,
    /// What-if.
    pub whatif: whatif::WhatIfView,
    /// Derivation.
    pub derive: derive::DeriveView,
    /// Motor.
    pub motor: motor::MotorView,
    /// System identification.
    pub sysid: sysid::SysidView,
    /// The docking test.
    pub docking: docking::DockingView,
    /// Calibration to a measured test.
    pub calibrate: calibrate::CalibrateView,
}

impl Views {
    /// Draws every panel and the open view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        egui::Panel::top("top_bar").show(ui, |ui| self.top_bar.ui(ctx, ui));
        egui::Panel::left("parameters")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.params.ui(ctx, ui));
            });
        egui::Panel::right("stack")
            .resizable(true)
            .default_size(260.0)
            .show(ui, |ui| self.stack.ui(ctx, ui));
        egui::CentralPanel::default().show(ui, |ui| {
            notices_ui(ctx, ui);
            match ctx.persisted.view {
                View::Time => self.time.ui(ctx, ui),
                View::Modes => self.modes.ui(ctx, ui),
                View::Frf => self.frf.ui(ctx, ui),
                View::Whatif => self.whatif.ui(ctx, ui),
                View::Derive => self.derive.ui(ctx, ui),
                View::Motor => self.motor.ui(ctx, ui),
                View::Sysid => self.sysid.ui(ctx, ui),
                View::Docking => self.docking.ui(ctx, ui),
                View::Calibrate => self.calibrate.ui(ctx, ui),
            }
        });
    }
}

/// The notices (each dismissable) and the recompute error, if any.
fn notices_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    let mut dismiss = None;
    for (i, n) in ctx.notices.iter().enumerate() {
        ui.horizontal_wrapped(|ui| {
            ui.colored_label(NOTICE_COLOR, format!("Notice: {n}"));
            if ui.small_button("dismiss").clicked() {
                dismiss = Some(i);
            }
        });
    }
    if let Some(i) = dismiss {
        ctx.send(AppCommand::DismissNotice(i));
    }
    if let Some(e) = &ctx.results.error {
        ui.colored_label(ERROR_COLOR, format!("Cannot compute: {e}"));
    }
}
