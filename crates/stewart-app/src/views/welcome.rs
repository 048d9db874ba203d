//! The start screen of a first visit: what Stewart Dock is, and three ways in (a lesson, the
//! docking test, the model's parameters). A returning visitor does not see it; "Start here" in
//! the top bar opens it again.

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::state::View;

/// Draws the start screen over the page when it is open.
pub fn ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    if !ctx.welcome {
        return;
    }
    let width = (ui.ctx().content_rect().width() - 32.0).clamp(240.0, 560.0);
    let mut chosen: Option<Vec<AppCommand>> = None;
    let modal = egui::Modal::new(egui::Id::unique("welcome")).show(ui.ctx(), |ui| {
        ui.set_width(width);
        ui.heading("Stewart Dock");
        ui.label(
            "A simulator of the Stewart platform that NASA uses to test spacecraft docking, in \
             the docking direction. Three masses on springs: the actuators and platform (m1), \
             the load ring (m2) and the crossbeam with the coil spring (m3), after Herrera et \
             al.'s paper. Change a stiffness or a mass and every plot follows at once.",
        );
        ui.add_space(8.0);
        ui.strong("Three ways in");
        ui.add_space(4.0);
        let big = |ui: &mut egui::Ui, title: &str, what: &str| {
            let r = ui.add(
                egui::Button::new(egui::RichText::new(title).strong().size(16.0))
                    .min_size(egui::vec2(width, 44.0)),
            );
            ui.weak(what);
            ui.add_space(6.0);
            r.clicked()
        };
        if big(
            ui,
            "Begin the lessons",
            "Seven short steps for a class: how the stack bounces, its modes, damping, the coil \
             spring, what a docking test with a delay does, and how a compensator undoes it.",
        ) {
            chosen = Some(vec![AppCommand::Lesson(Some(0))]);
        }
        if big(
            ui,
            "Run a docking test",
            "The vehicle meets the docking mechanism on the platform, with the facility's \
             computer, delay and servo in the loop: does the emulated bounce match the real one?",
        ) {
            chosen = Some(vec![AppCommand::SetView(View::Docking)]);
        }
        if big(
            ui,
            "Change the model",
            "The masses, stiffnesses and damping on the left; the time response, the modes and \
             the frequency response of what you set.",
        ) {
            chosen = Some(vec![AppCommand::SetView(View::Time)]);
        }
        ui.horizontal(|ui| {
            if ui.button("Close").clicked() {
                chosen = Some(Vec::new());
            }
            ui.weak("\"Start here\" in the top bar opens this again.");
        });
    });
    if modal.should_close() && chosen.is_none() {
        chosen = Some(Vec::new());
    }
    if let Some(commands) = chosen {
        ctx.send(AppCommand::Welcome(false));
        for c in commands {
            ctx.send(c);
        }
    }
}
