//! The top bar: view tabs, sharing (copy link), downloads and uploads.

use crate::app::StewartApp;
use crate::state::View;

/// Draws the top bar.
pub fn top_bar_ui(app: &mut StewartApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        ui.strong("Stewart Dock");
        ui.separator();
        for view in View::ALL {
            let selected = app.persisted.view == view;
            if ui.selectable_label(selected, view.title()).clicked() {
                app.set_view(view);
            }
        }
        ui.separator();
        if ui
            .button("Copy link")
            .on_hover_text("a link that opens this scenario and view")
            .clicked()
        {
            let fragment = app.link_fragment();
            crate::platform::set_location_fragment(&fragment);
            let url = crate::platform::page_url_without_fragment() + &fragment;
            ui.ctx().copy_text(url);
            app.notices
                .push("Link copied to the clipboard (and put in the address bar).".to_owned());
        }
        ui.menu_button("File", |ui| {
            if ui.button("Download scenario (JSON)").clicked() {
                let text = app.scenario().to_json();
                report(
                    app,
                    crate::platform::download("stewart-scenario.json", "application/json", &text),
                );
                ui.close();
            }
            if ui.button("Export time plot (CSV)").clicked() {
                let text = crate::time_view::csv_of_series(app);
                report(
                    app,
                    crate::platform::download("stewart-time-response.csv", "text/csv", &text),
                );
                ui.close();
            }
            ui.separator();
            ui.label("Upload: drop a scenario .json or a t,Fa .csv file on the window,");
            ui.label("or paste either below and press Load.");
            ui.add(
                egui::TextEdit::multiline(&mut app.paste_buffer)
                    .desired_rows(4)
                    .desired_width(320.0),
            );
            if ui.button("Load pasted text").clicked() {
                let text = std::mem::take(&mut app.paste_buffer);
                crate::time_view::load_text(app, "pasted text", &text);
                ui.close();
            }
        });
        if !app.hide_timing {
            ui.separator();
            ui.label(format!("recompute {:.2} ms", app.results.recompute_ms))
                .on_hover_text("wall time of the last full recompute of everything the views show");
        }
    });
}

fn report(app: &mut StewartApp, result: Result<String, String>) {
    match result {
        Ok(msg) => app.notices.push(msg),
        Err(e) => app.notices.push(format!("Download failed: {e}")),
    }
}
