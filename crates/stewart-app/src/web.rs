//! The web entry point, the panic hook that shows the message on the page, and `window.stewartApp`,
//! the handle the browser tests drive the app through.

use stewart_model::names::Named as _;
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::app::StewartApp;
use crate::command::{AppCommand, CalibrationCommand, SysidCommand};
use crate::state::View;

/// The handle exported to JavaScript as `window.stewartApp`.
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
}

#[wasm_bindgen]
impl WebHandle {
    /// True once the first frame has been drawn with computed derived.
    pub fn ready(&self) -> bool {
        self.runner.app_mut::<StewartApp>().is_some_and(|a| a.ready)
    }

    /// The panic message, or null.
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// The current scenario as JSON text (the CLI's `--scenario` document).
    pub fn scenario(&self) -> Option<String> {
        self.runner
            .app_mut::<StewartApp>()
            .map(|a| a.scenario().to_json())
    }

    /// Applies a parameter edit like a user's; null, or the error message.
    pub fn set_parameter(&self, name: &str, value: f64) -> Option<String> {
        let Some(mut app) = self.runner.app_mut::<StewartApp>() else {
            return Some("the app is not running".to_owned());
        };
        let result = stewart_model::ParamName::parse(name)
            .map_err(|e| e.to_string())
            .and_then(|n| app.set_parameter(n, value));
        drop(app);
        self.request_repaint();
        result.err()
    }

    /// The open view's name.
    pub fn view(&self) -> Option<String> {
        self.runner
            .app_mut::<StewartApp>()
            .map(|a| a.persisted().view.name().to_owned())
    }

    /// Opens a view by name; null, or the error message.
    pub fn set_view(&self, name: &str) -> Option<String> {
        let Some(view) = <View as stewart_model::names::Named>::find(name) else {
            return Some(format!("unknown view '{name}'"));
        };
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            app.run_commands([AppCommand::SetView(view)]);
        }
        self.request_repaint();
        None
    }

    /// Wall time of the last full recompute of everything the views show [ms].
    pub fn last_recompute_ms(&self) -> f64 {
        self.runner
            .app_mut::<StewartApp>()
            .map_or(f64::NAN, |a| a.derived.recompute_ms)
    }

    /// What the modes view shows, as JSON: natural frequencies, damping ratios, static deflection.
    pub fn modal_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let a = app.derived.analysis.as_ref()?;
        let m = &a.modal;
        let value = serde_json::json!({
            "frf_points": a.frf.frequency_hz.len(),
            "natural_frequencies_hz": m.natural_frequencies_hz,
            "damping_ratios": m.damping_ratios,
            "static_deflection_m_per_n": m.static_deflection_m_per_n,
        });
        Some(value.to_string())
    }

    /// The system identification view's last fit, as JSON: poles [rad/s], rms error, samples,
    /// the worst pole error against Table III, and the wall times [ms]; None before a run.
    pub fn sysid_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let Some(Ok(run)) = &app.sessions.sysid else {
            return None;
        };
        let f = run.fitted()?;
        let value = serde_json::json!({
            "poles": f.result.model.poles,
            "rms_error": f.result.rms_error,
            "samples": f.data.frequency_hz.len(),
            "worst_pole_error": f.worst_pole_error,
            "simulate_ms": run.session.simulate_ms,
            "estimate_ms": run.session.estimate_ms,
            "fit_ms": f.fit_ms,
        });
        Some(value.to_string())
    }

    /// Runs the chirp test, estimate and fit with the current settings; returns the error, if any.
    pub fn sysid_run(&self) -> Option<String> {
        let mut app = self.runner.app_mut::<StewartApp>()?;
        let before = app.notices().len();
        app.run_commands([AppCommand::Sysid(SysidCommand::Run)]);
        let error = (app.notices().len() > before)
            .then(|| app.notices().last().cloned())
            .flatten();
        drop(app);
        self.request_repaint();
        error
    }

    /// The motor view's poles, zeros and right-half-plane zeros (Table III), as JSON.
    pub fn motor_summary(&self) -> Option<String> {
        let report = stewart_model::motor::MotorReport::new(
            &stewart_model::motor::TransferFunction::table_iii(),
        )
        .ok()?;
        serde_json::to_string(&report).ok()
    }

    /// Sets one docking setting by its `stewart dock --set` name, like the view's slider; null,
    /// or the error message (the settings are then unchanged).
    pub fn set_docking(&self, name: &str, value: f64) -> Option<String> {
        let Some(mut app) = self.runner.app_mut::<StewartApp>() else {
            return Some("the app is not running".to_owned());
        };
        let mut d = app.scenario().docking;
        let result = match d.set(name, value) {
            Ok(true) => d.validate().map_err(|e| e.to_string()),
            Ok(false) => Err(format!("unknown docking setting '{name}'")),
            Err(e) => Err(e.to_string()),
        };
        if result.is_ok() {
            app.run_commands([AppCommand::SetDocking(d)]);
        }
        drop(app);
        self.request_repaint();
        result.err()
    }

    /// Chooses the docking compensator by its `stewart dock --compensation` name, like the
    /// view's radio row; null, or the error message naming the ones there are.
    pub fn set_compensator(&self, name: &str) -> Option<String> {
        use stewart_model::names::Named as _;
        let c = match stewart_model::docking::Compensator::parse(name) {
            Ok(c) => c,
            Err(e) => return Some(e.to_string()),
        };
        let Some(mut app) = self.runner.app_mut::<StewartApp>() else {
            return Some("the app is not running".to_owned());
        };
        let mut d = app.scenario().docking;
        d.compensator = c;
        app.run_commands([AppCommand::SetDocking(d)]);
        drop(app);
        self.request_repaint();
        None
    }

    /// The docking view's run as `stewart dock --json` prints it; null until the view has run.
    pub fn docking_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let Some(Ok(d)) = &app.derived.docking else {
            return None;
        };
        let mut value = serde_json::to_value(d.run.report()).ok()?;
        value["compute_ms"] = serde_json::json!(d.compute_ms);
        Some(value.to_string())
    }

    /// Starts the docking map with the view's axes (it fills in over frames, as the button does).
    pub fn docking_map_run(&self) {
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            app.run_commands([AppCommand::RunDockingMap(true)]);
        }
        self.request_repaint();
    }

    /// The docking map once complete, as `stewart dock --map ... --json` prints it, with its
    /// wall time `compute_ms`; null while it runs.
    pub fn docking_map_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let m = app.sessions.docking_map.as_ref().filter(|m| m.done)?;
        let mut value = serde_json::to_value(m.map()).ok()?;
        value["compute_ms"] = serde_json::json!(m.compute_ms);
        value["wall_ms"] = serde_json::json!(m.wall_ms);
        value["error"] = serde_json::json!(m.error);
        Some(value.to_string())
    }

    /// Starts the dispersion with the view's choices (as its button does).
    pub fn dispersion_run(&self) {
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            app.run_commands([AppCommand::RunDispersion(true)]);
        }
        self.request_repaint();
    }

    /// Sets the dispersion's sample count (as the view's field does); null, or the error.
    pub fn set_dispersion_samples(&self, samples: usize) -> Option<String> {
        let mut app = self.runner.app_mut::<StewartApp>()?;
        let mut c = app.persisted().dispersion;
        c.samples = samples;
        app.run_commands([AppCommand::SetDispersion(c)]);
        drop(app);
        self.request_repaint();
        None
    }

    /// The dispersion once complete, as `stewart dock --vary ... --json` prints it, with the
    /// page's compute time `compute_ms` and the wall time `wall_ms`; null while it runs.
    pub fn dispersion_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let d = app.sessions.dispersion.as_ref().filter(|d| d.done)?;
        let mut value = d
            .report
            .as_ref()
            .and_then(|r| serde_json::to_value(r).ok())
            .unwrap_or_else(|| serde_json::json!({}));
        value["compute_ms"] = serde_json::json!(d.compute_ms);
        value["wall_ms"] = serde_json::json!(d.wall_ms);
        value["error"] = serde_json::json!(d.error);
        Some(value.to_string())
    }

    /// Plays or pauses the animation (as the stack's play button does).
    pub fn set_playing(&self, playing: bool) {
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            let mut p = *app.playback();
            p.playing = playing;
            app.run_commands([AppCommand::SetPlayback(p)]);
        }
        self.request_repaint();
    }

    /// Replaces the Web Workers by `count` new ones (negative: one per core; 0: none, the page
    /// computes maps and dispersions itself).
    pub fn set_workers(&self, count: i32) {
        if let Some(mut app) = self.runner.app_mut::<StewartApp>()
            && let Some(ctx) = app.egui_context()
        {
            app.set_workers(usize::try_from(count).ok(), &ctx);
        }
        self.request_repaint();
    }

    /// Frames (egui passes) the app has drawn.
    pub fn frames(&self) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        self.runner
            .app_mut::<StewartApp>()
            .map_or(f64::NAN, |a| a.frames as f64)
    }

    /// The workers as JSON: how many, how many are ready, the pieces out, why any failed.
    pub fn workers(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let value = match &app.pool {
            Some(p) => serde_json::json!({
                "count": p.count(),
                "ready": p.ready(),
                "pieces_out": p.pieces_out(),
                "busy_ms": p.busy_ms(),
                "failures": p.failures,
            }),
            None => serde_json::json!({"count": 0, "ready": 0, "pieces_out": 0, "failures": []}),
        };
        Some(value.to_string())
    }

    /// Loads a measurement for calibration as a dropped or pasted file named `name` would be.
    pub fn calibration_load(&self, name: &str, text: &str) {
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            app.run_commands([AppCommand::LoadText {
                name: name.to_owned(),
                text: text.to_owned(),
            }]);
        }
        self.request_repaint();
    }

    /// Sets the free parameters (comma separated names); null, or the error message.
    pub fn calibration_free(&self, names: &str) -> Option<String> {
        let free: Result<Vec<_>, _> = names
            .split(',')
            .filter(|n| !n.trim().is_empty())
            .map(stewart_model::ParamName::parse)
            .collect();
        let free = match free {
            Ok(f) => f,
            Err(e) => return Some(e.to_string()),
        };
        let mut app = self.runner.app_mut::<StewartApp>()?;
        let mut choices = app.persisted().calibration.clone();
        choices.free = free;
        app.run_commands([AppCommand::SetCalibrationChoices(choices)]);
        drop(app);
        self.request_repaint();
        None
    }

    /// Runs a calibrate view action: `run`, `apply`, `reveal`, `clear`, or `experiment:SEED`.
    pub fn calibration_action(&self, action: &str) -> Option<String> {
        let command = match action.split_once(':') {
            None if action == "run" => CalibrationCommand::Run,
            None if action == "apply" => CalibrationCommand::Apply,
            None if action == "reveal" => CalibrationCommand::Reveal,
            None if action == "clear" => CalibrationCommand::Clear,
            Some(("experiment", seed)) => match seed.parse() {
                Ok(s) => CalibrationCommand::MakeExperiment(s),
                Err(_) => return Some(format!("bad seed '{seed}'")),
            },
            _ => return Some(format!("unknown action '{action}'")),
        };
        if let Some(mut app) = self.runner.app_mut::<StewartApp>() {
            app.run_commands([AppCommand::Calibration(command)]);
        }
        self.request_repaint();
        None
    }

    /// What the calibrate view holds: null when nothing is loaded; else the data's name, size and
    /// channels, and the last run as `stewart calibrate --json` prints it (with `compute_ms`),
    /// its error, and the true values once revealed.
    pub fn calibration_summary(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let s = app.sessions.calibration.as_ref()?;
        let channels: Vec<&str> = s.data.channels().iter().map(|c| c.as_str()).collect();
        let mut v = serde_json::json!({
            "name": s.name,
            "samples": s.data.len(),
            "channels": channels,
            "run": null,
            "error": null,
            "truth": null,
            "quick": s.quick,
        });
        match &s.run {
            Some(Ok(run)) => {
                let mut r = serde_json::to_value(&run.report).ok()?;
                r["compute_ms"] = serde_json::json!(run.compute_ms);
                v["run"] = r;
            }
            Some(Err(e)) => v["error"] = serde_json::json!(e),
            None => {}
        }
        if s.revealed {
            v["truth"] = serde_json::to_value(s.truth).ok()?;
        }
        Some(v.to_string())
    }

    /// The open lesson step as `{"step" (1-based), "title", "view", "text"}`, or null.
    pub fn lesson(&self) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        let (i, text) = app.lesson()?;
        let l = crate::lessons::LESSONS.get(i)?;
        Some(
            serde_json::json!({"step": i + 1, "title": l.title, "view": l.view.name(), "text": text})
                .to_string(),
        )
    }

    /// Whether the animation is playing.
    pub fn playing(&self) -> Option<bool> {
        self.runner
            .app_mut::<StewartApp>()
            .map(|a| a.playback().playing)
    }

    /// Whether the high-contrast theme is on.
    pub fn high_contrast(&self) -> Option<bool> {
        self.runner.app_mut::<StewartApp>().map(|a| a.high_contrast)
    }

    /// What the accessibility mirror has cost: `{syncs, total_ms, max_ms, elements}`.
    pub fn access_stats(&self) -> String {
        serde_json::to_string(&crate::web_access::stats()).unwrap_or_default()
    }

    /// The last frame, as JSON `{ui_ms, recompute_ms, figures: [[id, points], ...], view_rect}`:
    /// how long its user interface took to build (views, figures, layout; a recompute included
    /// if it did one), the last recompute's time, each figure it built with the points it holds,
    /// and where the view itself was drawn (CSS px at zoom 1).
    pub fn frame_report(&self) -> String {
        let Some(app) = self.runner.app_mut::<StewartApp>() else {
            return "null".to_owned();
        };
        serde_json::json!({
            "ui_ms": app.last_frame_ms,
            "recompute_ms": app.derived.recompute_ms,
            "figures": app.figure_points_drawn(),
            "view_rect": app.view_rect(),
        })
        .to_string()
    }

    /// The ids of the plots on screen, as a JSON array.
    pub fn figures(&self) -> String {
        let ids = self
            .runner
            .app_mut::<StewartApp>()
            .map(|a| a.figures_drawn())
            .unwrap_or_default();
        serde_json::to_string(&ids).unwrap_or_default()
    }

    /// Saves plot `id` as "svg", "png" or "csv" (a download, as its Export menu does); null, or
    /// the error message.
    pub fn save_figure(&self, id: &str, format: &str) -> Option<String> {
        let app = self.runner.app_mut::<StewartApp>()?;
        app.request_figure(id, format).err()
    }

    /// The notices shown to the user, newline separated.
    pub fn notices(&self) -> String {
        self.runner
            .app_mut::<StewartApp>()
            .map(|a| a.notices().join("\n"))
            .unwrap_or_default()
    }

    /// The widgets on the canvas as JSON, `[{role, name, value, toggled, focused, disabled,
    /// rect: [left, top, width, height] in CSS px}]`, from the last frame's accessibility tree: the
    /// browser tests find a control here and press it with real events. The first call turns the
    /// tree on; call again after a frame.
    pub fn widgets(&self) -> String {
        let widgets = self
            .runner
            .app_mut::<StewartApp>()
            .map(|a| a.access_widgets())
            .unwrap_or_default();
        serde_json::to_string(&widgets).unwrap_or_default()
    }

    /// Where plot `id` was last drawn, as JSON `{bounds: [x0, x1, y0, y1], rect: [left, top,
    /// width, height], colours: [[r, g, b], ...]}` (plot coordinates; CSS px; the shown series'
    /// colours on screen), or null.
    pub fn plot_placed(&self, id: &str) -> Option<String> {
        let (bounds, rect, colours) = self.runner.app_mut::<StewartApp>()?.plot_placed(id)?;
        Some(serde_json::json!({ "bounds": bounds, "rect": rect, "colours": colours }).to_string())
    }

    /// egui's pixels per point: the screen's density (2 on a high-density screen) times the zoom.
    pub fn pixels_per_point(&self) -> f32 {
        self.runner
            .app_mut::<StewartApp>()
            .map_or(1.0, |a| a.pixels_per_point())
    }

    /// Asks eframe for a new frame, so a change made through the handle is drawn.
    fn request_repaint(&self) {
        if let Some(app) = self.runner.app_mut::<StewartApp>() {
            app.request_repaint();
        }
    }
}

fn show_error_on_page(message: &str) {
    let Some(document) = web_sys::window().and_then(|w| w.document()) else {
        return;
    };
    if let Some(el) = document.get_element_by_id("loading_text") {
        el.set_inner_html("");
        let _ = el.set_attribute("style", "display:block");
        el.set_text_content(Some(&format!("Stewart Dock stopped: {message}")));
    }
}

/// Starts the app in `#the_canvas_id` and exports `window.stewartApp`.
pub fn start() {
    // In a Web Worker (no window) this wasm only answers pieces: see `worker_answer`.
    if web_sys::window().is_none() {
        return;
    }
    eframe::WebLogger::init(log::LevelFilter::Warn).ok();
    let runner = eframe::WebRunner::new();
    let handle = WebHandle {
        runner: runner.clone(),
    };
    if let Some(window) = web_sys::window() {
        let _ = js_sys::Reflect::set(
            &window,
            &JsValue::from_str("stewartApp"),
            &JsValue::from(handle),
        );
    }
    // A worker's message puts its reply in and hands out the next piece at once.
    let pumper = runner.clone();
    crate::web_workers::set_message_hook(Box::new(move || {
        if let Some(mut app) = pumper.app_mut::<StewartApp>() {
            app.pump_workers();
        }
    }));
    let fragment = crate::platform::location_fragment();
    wasm_bindgen_futures::spawn_local(async move {
        let Some(document) = web_sys::window().and_then(|w| w.document()) else {
            return;
        };
        let Some(canvas) = document
            .get_element_by_id("the_canvas_id")
            .and_then(|c| c.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            show_error_on_page("the page has no canvas #the_canvas_id");
            return;
        };
        let result = runner
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| Ok(Box::new(StewartApp::from_creation(cc, fragment)))),
            )
            .await;
        match result {
            Ok(()) => {
                if let Some(el) = document.get_element_by_id("loading_text") {
                    el.remove();
                }
            }
            Err(e) => show_error_on_page(&format!(
                "{e:?} (this browser may lack WebAssembly or WebGL)"
            )),
        }
        // Show a later panic on the page, too.
        let watcher = runner.clone();
        let closure = Closure::<dyn FnMut()>::new(move || {
            if let Some(summary) = watcher.panic_summary() {
                show_error_on_page(&summary.message());
            }
        });
        if let Some(window) = web_sys::window() {
            let _ = window.set_interval_with_callback_and_timeout_and_arguments_0(
                closure.as_ref().unchecked_ref(),
                500,
            );
        }
        closure.forget();
    });
}

thread_local! {
    /// This instance's piece worker (in a Web Worker: the job it last built).
    static PIECE_WORKER: std::cell::RefCell<stewart_model::docking::PieceWorker> =
        std::cell::RefCell::default();
}

/// What `worker.js` calls in a Web Worker: answers one piece's request (JSON) with its reply.
#[wasm_bindgen]
pub fn worker_answer(request: &str) -> String {
    PIECE_WORKER.with_borrow_mut(|w| w.answer(request))
}
