//! The views. Each is a struct that owns its own UI state and draws with
//! `fn ui(&mut self, ctx: &mut ViewCtx, ui: &mut egui::Ui)`: it reads what the context shares and
//! sends `AppCommand`s for every change; none of them knows the app. `Views` lays them out.

pub mod calibrate;
pub mod derive;
pub mod docking;
pub mod field;
pub mod frf;
pub mod layout;
pub mod modes;
pub mod motor;
pub mod params;
pub mod stack;
pub mod sysid;
pub mod time;
pub mod top_bar;
pub mod welcome;
pub mod whatif;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::state::View;
pub use layout::{Layout, MEDIUM_MAX_WIDTH, NARROW_MAX_WIDTH, Pane};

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
    /// The layout of the last frame.
    pub layout: Option<Layout>,
    /// The narrow layout's pane.
    pub pane: Pane,
    /// The medium layout's parameter panel is open.
    pub params_open: bool,
    /// The view of the last frame (a new one brings the narrow layout's view pane forward).
    last_view: Option<View>,
}

/// The size of small text (legends, footnotes) [points].
pub const SMALL_TEXT: f32 = 11.5;

/// On a phone, controls a finger can hit everywhere, menus and lists included (44 px tall, wider
/// padding), and labels that a swipe scrolls instead of selecting their text; egui's own
/// spacing otherwise.
fn set_touch_style(ctx: &egui::Context, touch: bool) {
    ctx.all_styles_mut(|s| {
        let plain = egui::style::Spacing::default();
        if touch {
            s.spacing.interact_size.y = crate::theme::TOUCH_TARGET;
            s.spacing.button_padding = egui::vec2(10.0, 8.0);
            s.spacing.item_spacing = egui::vec2(10.0, 8.0);
            s.spacing.slider_width = plain.slider_width.max(160.0);
        } else {
            s.spacing.interact_size.y = plain.interact_size.y;
            s.spacing.button_padding = plain.button_padding;
            s.spacing.item_spacing = plain.item_spacing;
            s.spacing.slider_width = plain.slider_width;
        }
        s.interaction.selectable_labels = !touch;
        // Small text (legends, footnotes, small buttons) readable: egui's 9 px is too small.
        s.text_styles.insert(
            egui::TextStyle::Small,
            egui::FontId::proportional(SMALL_TEXT),
        );
    });
}

impl Views {
    /// Draws every panel and the open view, laid out for the window's width.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        let layout = Layout::for_width(ui.ctx().content_rect().width());
        if self.layout.map(|l| l == Layout::Narrow) != Some(layout == Layout::Narrow) {
            set_touch_style(ui.ctx(), layout == Layout::Narrow);
        }
        self.layout = Some(layout);
        welcome::ui(ctx, ui);
        if layout == Layout::Narrow {
            self.narrow_ui(ctx, ui);
            return;
        }
        egui::Panel::top("top_bar").show(ui, |ui| {
            self.top_bar.ui(ctx, ui, layout, &mut self.params_open)
        });
        if layout == Layout::Wide || self.params_open {
            egui::Panel::left("parameters")
                .resizable(true)
                .default_size(if layout == Layout::Wide { 330.0 } else { 300.0 })
                .show(ui, |ui| {
                    crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
                        .show(ui, |ui| self.params.ui(ctx, ui));
                });
        }
        egui::Panel::right(if layout == Layout::Wide {
            "stack"
        } else {
            "stack_medium"
        })
        .resizable(true)
        .default_size(if layout == Layout::Wide { 260.0 } else { 210.0 })
        .show(ui, |ui| self.stack.ui(ctx, ui));
        let view = egui::CentralPanel::default().show(ui, |ui| {
            lesson_ui(ctx, ui);
            notices_ui(ctx, ui);
            self.view_ui(ctx, ui);
        });
        remember_view_rect(ui.ctx(), view.response.rect);
    }

    /// The phone layout: the top bar, a bar of three panes, and the chosen pane full width.
    fn narrow_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        if self.last_view.is_some_and(|v| v != ctx.persisted.view) {
            self.pane = Pane::View;
        }
        self.last_view = Some(ctx.persisted.view);
        egui::Panel::top("top_bar_narrow").show(ui, |ui| {
            self.top_bar
                .ui(ctx, ui, Layout::Narrow, &mut self.params_open);
            ui.horizontal(|ui| {
                for (pane, title) in [
                    (Pane::Parameters, "Parameters"),
                    (Pane::View, ctx.persisted.view.title()),
                    (Pane::Stack, "Stack"),
                ] {
                    if ui.selectable_label(self.pane == pane, title).clicked() {
                        self.pane = pane;
                    }
                }
            });
        });
        let view = egui::CentralPanel::default().show(ui, |ui| {
            if self.pane == Pane::View {
                lesson_ui(ctx, ui);
            }
            notices_ui(ctx, ui);
            match self.pane {
                Pane::Parameters => {
                    crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
                        .id_salt("narrow_params")
                        .show(ui, |ui| self.params.ui(ctx, ui));
                }
                Pane::View => self.view_ui(ctx, ui),
                Pane::Stack => self.stack.ui(ctx, ui),
            }
        });
        remember_view_rect(ui.ctx(), view.response.rect);
    }

    fn view_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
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
    }
}

fn view_rect_id() -> egui::Id {
    egui::Id::unique("view_rect")
}

fn remember_view_rect(ctx: &egui::Context, r: egui::Rect) {
    ctx.data_mut(|d| d.insert_temp(view_rect_id(), [r.left(), r.top(), r.width(), r.height()]));
}

/// Where the last frame drew the view itself (the central panel, between the parameters and the
/// stack): left, top, width, height in points. The browser tests look at its pixels.
pub fn view_rect(ctx: &egui::Context) -> Option<[f32; 4]> {
    ctx.data(|d| d.get_temp(view_rect_id()))
}

/// The open lesson step: its title, its text (numbers computed for the model on screen), back,
/// next, close, and the link to the step.
fn lesson_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    let Some((i, text)) = ctx.lesson else {
        return;
    };
    let Some(lesson) = crate::lessons::LESSONS.get(i) else {
        return;
    };
    let n = crate::lessons::LESSONS.len();
    egui::Frame::group(ui.style())
        .stroke(egui::Stroke::new(1.5, crate::theme::marker(ui.visuals())))
        .show(ui, |ui| {
            // The text folds away (on a phone it would cover a third of the screen).
            let folded_id = egui::Id::unique("lesson_text_folded");
            let mut folded = ui.data(|d| d.get_temp::<bool>(folded_id).unwrap_or(false));
            ui.horizontal_wrapped(|ui| {
                ui.strong(format!("Lesson {} of {n}: {}", i + 1, lesson.title));
                if ui
                    .add(crate::theme::small_button(
                        ui,
                        egui::Button::new(if folded {
                            "show the text"
                        } else {
                            "hide the text"
                        }),
                    ))
                    .clicked()
                {
                    folded = !folded;
                    ui.data_mut(|d| d.insert_temp(folded_id, folded));
                }
            });
            if !folded {
                ui.label(text);
            }
            ui.horizontal_wrapped(|ui| {
                if ui.add_enabled(i > 0, egui::Button::new("< Back")).clicked() {
                    ctx.send(AppCommand::Lesson(Some(i - 1)));
                }
                if ui
                    .add_enabled(i + 1 < n, egui::Button::new("Next >"))
                    .clicked()
                {
                    ctx.send(AppCommand::Lesson(Some(i + 1)));
                }
                if ui.button("Close the lesson").clicked() {
                    ctx.send(AppCommand::Lesson(None));
                }
                if let Some(name) = lesson.highlight {
                    ui.weak(format!(
                        "(the highlighted control: {name}, in the parameters)"
                    ));
                }
                ui.weak(format!("link to this step: #lesson={}", i + 1));
            });
        });
    ui.add_space(4.0);
}

/// The notices, over the page at the bottom of the window (they move no control; each is
/// dismissable and fades by itself after [`crate::app::NOTICE_SECONDS`]), and the recompute
/// error, if any, in place.
fn notices_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    let mut dismiss = None;
    if !ctx.notices.is_empty() {
        let width = (ui.ctx().content_rect().width() - 24.0).clamp(160.0, 640.0);
        egui::Area::new(egui::Id::unique("notices"))
            .order(egui::Order::Foreground)
            .anchor(egui::Align2::CENTER_BOTTOM, egui::vec2(0.0, -12.0))
            .show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.set_max_width(width);
                    for (i, n) in ctx.notices.iter().enumerate() {
                        ui.horizontal_wrapped(|ui| {
                            ui.colored_label(
                                crate::theme::notice(ui.visuals()),
                                format!("Notice: {n}"),
                            );
                            if ui
                                .add(crate::theme::small_button(ui, egui::Button::new("dismiss")))
                                .clicked()
                            {
                                dismiss = Some(i);
                            }
                        });
                    }
                });
            });
    }
    if let Some(i) = dismiss {
        ctx.send(AppCommand::DismissNotice(i));
    }
    if let Some(e) = &ctx.derived.error {
        ui.colored_label(
            crate::theme::error(ui.visuals()),
            format!("Cannot compute: {e}"),
        );
    }
}
