//! Starts Stewart Dock: a native window, or (on wasm32) the web app in `#the_canvas_id`.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    env_logger::init();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("Stewart Dock"),
        ..Default::default()
    };
    eframe::run_native(
        "Stewart Dock",
        options,
        Box::new(|cc| Ok(Box::new(stewart_app::StewartApp::from_creation(cc, None)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    stewart_app::web::start();
}
