//! The docking view: the settings with presets, ideal against emulated for every facility, the
//! loop's stability, the contact force, vehicle velocity and platform motion over time, and the map.
//! `settings.rs` draws the settings, `compensation.rs` the compensator's, `results.rs` the runs,
//! `map.rs` the map, `dispersion.rs` the dispersion.

mod compensation;
mod dispersion;
mod loop_details;
mod map;
mod progress;
mod results;
mod settings;

use crate::command::AppCommand;
use crate::context::ViewCtx;
pub use results::{figures, restitution_text};
pub use settings::{PRESETS, Preset, parse_with_unit};

/// The docking view's own state (the preset last chosen).
#[derive(Debug, Default)]
pub struct DockingView {
    /// The index of the preset last chosen.
    pub preset: usize,
    /// "Go to the map" was pressed: scroll to it this frame.
    scroll_to_map: bool,
}

impl DockingView {
    /// Draws the docking view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        crate::theme::page_scroll(ui, egui::ScrollArea::vertical())
            .auto_shrink([false, false])
            .show(ui, |ui| self.contents(ctx, ui));
    }

    fn contents(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        // Plots and the map take the view's width, whatever a wide row above would ask for.
        let width = ui.available_width();
        ui.set_max_width(width);
        ui.horizontal_wrapped(|ui| {
            ui.heading("Docking test: what the facility does to the contact");
            if ui
                .button("Go to the map")
                .on_hover_text("the map of one facility over two settings, below the runs")
                .clicked()
            {
                self.scroll_to_map = true;
            }
        });
        ui.label(
            "A vehicle closes on a unilateral spring-damper contact. The ideal docking is the vehicle \
             against a rigid target; the facility emulates it with hardware in the loop: the \
             platform carries the active half, the sensor k2 (x1 - x2) measures the force, and a \
             computer integrates the vehicle from the sampled, delayed force and commands the \
             platform to follow it. Values marked (assumed) have no public source.",
        );
        let current = ctx.scenario().docking;
        let mut next = current;
        settings::settings_ui(&mut self.preset, ui, &mut next);
        compensation::compensation_ui(ui, &mut next);
        loop_details::loop_details_ui(ui, &mut next);
        if next != current {
            ctx.send(AppCommand::SetDocking(next));
        }
        ui.separator();
        match &ctx.derived.docking {
            Some(Ok(d)) => {
                results::results_table(ui, d);
                results::stability_line(ui, d);
                if !ctx.hide_timing {
                    ui.weak(format!("computed in {:.1} ms", d.compute_ms));
                }
                if let Some(t) = results::plots_ui(ui, d, ctx.playback.t_s) {
                    let mut pb = *ctx.playback;
                    pb.t_s = t;
                    pb.playing = false;
                    ctx.send(AppCommand::SetPlayback(pb));
                }
            }
            Some(Err(e)) => {
                ui.colored_label(
                    crate::theme::error(ui.visuals()),
                    format!("The docking did not run: {e}"),
                );
            }
            None => {
                ui.label("computing ...");
            }
        }
        ui.separator();
        map::map_ui(ctx, ui, std::mem::take(&mut self.scroll_to_map));
        ui.separator();
        dispersion::dispersion_ui(ctx, ui);
    }
}
