//! The top bar: view tabs, sharing (copy link), downloads and uploads, the recompute time.

use stewart_model::series_csv;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::state::View;
use crate::views::layout::Layout;

/// The top bar's own state: the text area for pasting.
#[derive(Debug, Default)]
pub struct TopBar {
    /// A CSV force history, time series or identification data, or a scenario JSON, pasted.
    pub paste: String,
}

impl TopBar {
    /// Draws the bar: view tabs (a menu on a phone), the medium layout's parameter toggle, the
    /// link, the file menu, the recompute time.
    pub fn ui(
        &mut self,
        ctx: &mut ViewCtx<'_>,
        ui: &mut egui::Ui,
        layout: Layout,
        params_open: &mut bool,
    ) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("Stewart Dock");
            // Filled like a selected tab, so it stands out from the other buttons in either theme.
            let selection = ui.visuals().selection;
            if ui
                .add(
                    egui::Button::new(
                        egui::RichText::new("Start here")
                            .color(selection.stroke.color)
                            .strong(),
                    )
                    .fill(selection.bg_fill),
                )
                .on_hover_text(
                    "what this is, and three ways in: a lesson, a docking test, the model",
                )
                .clicked()
            {
                ctx.send(AppCommand::Welcome(true));
            }
            ui.separator();
            if layout == Layout::Medium {
                let label = if *params_open {
                    "Hide parameters"
                } else {
                    "Show parameters"
                };
                if ui.selectable_label(*params_open, label).clicked() {
                    *params_open = !*params_open;
                }
                ui.separator();
            }
            if layout == Layout::Narrow {
                let mut view = ctx.persisted.view;
                egui::ComboBox::from_label("view")
                    .selected_text(view.title())
                    .show_ui(ui, |ui| {
                        for v in View::ALL {
                            ui.selectable_value(&mut view, v, v.title());
                        }
                    });
                if view != ctx.persisted.view {
                    ctx.send(AppCommand::SetView(view));
                }
            } else {
                for view in View::ALL {
                    let selected = ctx.persisted.view == view;
                    if ui.selectable_label(selected, view.title()).clicked() && !selected {
                        ctx.send(AppCommand::SetView(view));
                    }
                }
            }
            ui.separator();
            if ui
                .button("Copy link")
                .on_hover_text("a link that opens this scenario and view")
                .clicked()
            {
                let fragment = ctx.scenario().to_fragment(Some(ctx.persisted.view.name()));
                crate::platform::set_location_fragment(&fragment);
                let url = crate::platform::page_url_without_fragment() + &fragment;
                ui.ctx().copy_text(url);
                ctx.notice("Link copied to the clipboard (and put in the address bar).");
            }
            if ui
                .selectable_label(ctx.high_contrast, "High contrast")
                .on_hover_text("black and white, with stronger outlines and brighter curves")
                .clicked()
            {
                ctx.send(AppCommand::HighContrast(!ctx.high_contrast));
            }
            ui.menu_button("File", |ui| self.file_menu_ui(ctx, ui));
            ui.menu_button("Lessons", |ui| {
                for (i, l) in crate::lessons::LESSONS.iter().enumerate() {
                    if ui.button(format!("{}. {}", i + 1, l.title)).clicked() {
                        ctx.send(AppCommand::Lesson(Some(i)));
                        ui.close();
                    }
                }
            });
        });
    }

    fn file_menu_ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        if ui.button("Download scenario (JSON)").clicked() {
            ctx.send(AppCommand::Download {
                filename: "stewart-scenario.json".to_owned(),
                mime: "application/json",
                text: ctx.scenario().to_json(),
            });
            ui.close();
        }
        if ui.button("Export time plot (CSV)").clicked() {
            ctx.send(AppCommand::Download {
                filename: "stewart-time-response.csv".to_owned(),
                mime: "text/csv",
                text: series_csv::to_csv(&ctx.scenario().parameters, &ctx.derived.series),
            });
            ui.close();
        }
        ui.separator();
        ui.label("Upload: drop a scenario .json or a t,Fa .csv file on the window,");
        ui.label("or paste either below and press Load.");
        ui.add(
            egui::TextEdit::multiline(&mut self.paste)
                .desired_rows(4)
                .desired_width(320.0),
        );
        if ui.button("Load pasted text").clicked() {
            ctx.send(AppCommand::LoadText {
                name: "pasted text".to_owned(),
                text: std::mem::take(&mut self.paste),
            });
            ui.close();
        }
    }
}
