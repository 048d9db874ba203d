//! The app shell. Each frame: the views draw from a read-only `ViewCtx` and queue commands; the
//! app applies them (the only writer of the persisted state, and the only place that marks it
//! changed or to be saved); recomputes what changed; and, if anything did, has egui redraw the
//! frame at once, so no frame shows results older than its edits.

use stewart_model::Parameters;
use stewart_model::calibrate::{CalibrationSettings, Measurement};
use stewart_model::scenario::{Scenario, parse_fragment};
use stewart_model::series_csv::SeriesTable;
use stewart_model::sysid::chirp::{CsvKind, csv_kind};
use stewart_model::sysid::{InputKind, Session};
use stewart_model::{InputSignal, ParamName};

use crate::command::{AppCommand, CalibrationCommand, Playback, StackMotion, SysidCommand};
use crate::context::ViewCtx;
use crate::results::calibration::{CalibrationSession, make_experiment};
use crate::results::docking::{DockingData, MAP_FRAME_BUDGET_MS, MapState};
use crate::results::motor::MotorData;
use crate::results::sysid::{SysidRun, check_browser_size};
use crate::results::{Baseline, Results};
use crate::state::{Persisted, STORAGE_KEY, View};
use crate::views::Views;

/// Most measured values x starts x free parameters the app calibrates at once (the fit runs on
/// the page's thread; the CLI has no such limit). 2,000 samples x 2 channels x 2 free: 8,000.
pub const BROWSER_MAX_WORK: usize = 800_000;

/// Where each parameter's value came from, when recorded (the scenario's `sources`).
type Sources = std::collections::BTreeMap<ParamName, String>;

/// The app.
pub struct StewartApp {
    /// What is saved and shared (written only by [`Self::apply`]).
    persisted: Persisted,
    /// What is computed from it.
    pub results: Results,
    /// Animation state.
    playback: Playback,
    /// Each view's own UI state.
    pub views: Views,
    /// One-line notices for the user (bad link, corrupt storage, rejected upload ...).
    notices: Vec<String>,
    /// Set when the persisted state changed and results are stale.
    dirty: bool,
    /// Set when the persisted state changed and must be saved.
    unsaved: bool,
    /// Set when the docking results are stale (computed only while the docking view is open).
    docking_dirty: bool,
    /// True once a frame with computed results has been drawn.
    pub ready: bool,
    /// Parameters and their sources before each "apply to model", for undo.
    undo: Vec<(Parameters, Sources)>,
    /// Hide wall-clock figures (rendered snapshots must not depend on timing).
    pub hide_timing: bool,
    /// The open lesson step (0-based), and its text for the scenario on screen.
    lesson: Option<(usize, String)>,
    /// The lesson's text must be written again (the scenario or the step changed).
    lesson_dirty: bool,
    /// egui's context, to ask for a frame when something outside egui (the web handle)
    /// changed the state.
    egui_ctx: Option<egui::Context>,
    /// The last figure or data file saved (the tests read it).
    pub last_export: Option<crate::figure_ui::Export>,
    /// Keep saved figures in `last_export` only, without writing files (for tests).
    pub dry_run_saves: bool,
}

impl Default for StewartApp {
    fn default() -> Self {
        Self::new(Persisted::default())
    }
}

impl StewartApp {
    /// An app on the given state, its results computed.
    pub fn new(persisted: Persisted) -> Self {
        let mut app = Self {
            persisted,
            results: Results::default(),
            playback: Playback::default(),
            views: Views::default(),
            notices: Vec::new(),
            dirty: true,
            unsaved: false,
            docking_dirty: true,
            ready: false,
            undo: Vec::new(),
            hide_timing: false,
            lesson: None,
            lesson_dirty: false,
            egui_ctx: None,
            last_export: None,
            dry_run_saves: false,
        };
        app.recompute_if_needed();
        app
    }

    /// Builds the app from eframe's creation context: stored state, then the URL fragment.
    pub fn from_creation(cc: &eframe::CreationContext<'_>, fragment: Option<String>) -> Self {
        cc.egui_ctx.set_fonts(crate::fonts::definitions());
        let mut notices = Vec::new();
        let mut persisted = Persisted::default();
        if let Some(storage) = cc.storage
            && let Some(text) = storage.get_string(STORAGE_KEY)
        {
            match Persisted::from_storage_text(&text) {
                Ok(p) => persisted = p,
                Err(e) => notices.push(format!(
                    "The saved state could not be read ({e}); starting from the paper's defaults."
                )),
            }
        }
        let mut app = Self::new(persisted);
        app.notices = notices;
        app.egui_ctx = Some(cc.egui_ctx.clone());
        if let Some(fragment) = fragment {
            app.open_fragment(&fragment);
        }
        app
    }

    /// What is saved and shared.
    pub fn persisted(&self) -> &Persisted {
        &self.persisted
    }

    /// The current scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.persisted.scenario
    }

    /// The animation and time cursor.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// The notices shown.
    pub fn notices(&self) -> &[String] {
        &self.notices
    }

    /// Asks egui for a new frame (after a change made outside a frame, e.g. by the web handle).
    pub fn request_repaint(&self) {
        if let Some(ctx) = &self.egui_ctx {
            ctx.request_repaint();
        }
    }

    /// The open lesson step (0-based) and its text.
    pub fn lesson(&self) -> Option<(usize, &str)> {
        self.lesson.as_ref().map(|(i, t)| (*i, t.as_str()))
    }

    /// True when an "apply to model" can be undone.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Applies a URL fragment (`#scenario=...&view=...`); a bad one leaves the state and adds a notice.
    pub fn open_fragment(&mut self, fragment: &str) {
        let trimmed = fragment.trim();
        if trimmed.is_empty() || trimmed == "#" {
            return;
        }
        match parse_fragment(trimmed) {
            Ok(f) => {
                let mut commands = Vec::new();
                if let Some(n) = f.lesson {
                    self.apply([AppCommand::Lesson(Some(n.saturating_sub(1)))]);
                    self.recompute_if_needed();
                    return;
                }
                if let Some(s) = f.scenario {
                    commands.push(AppCommand::SetScenario(Box::new(s)));
                }
                if let Some(v) = f.view {
                    match View::parse(&v) {
                        Some(view) => commands.push(AppCommand::SetView(view)),
                        None => commands.push(AppCommand::Notice(format!(
                            "The link asks for a view '{v}' that does not exist: expected one of {}.",
                            View::ALL.map(View::name).join(", ")
                        ))),
                    }
                }
                self.apply(commands);
            }
            Err(e) => self.notices.push(format!(
                "The link could not be opened ({e}); showing the current scenario."
            )),
        }
        self.recompute_if_needed();
    }

    /// Applies commands as if a view had sent them this frame, then recomputes (for tests and
    /// the web handle).
    pub fn run_commands(&mut self, commands: impl IntoIterator<Item = AppCommand>) {
        self.apply(commands);
        self.recompute_if_needed();
    }

    /// Applies a parameter edit like a user's; returns the error message if it is rejected.
    pub fn set_parameter(&mut self, name: ParamName, value_si: f64) -> Result<(), String> {
        self.persisted
            .scenario
            .parameters
            .with(name, value_si)
            .map_err(|e| e.to_string())?;
        self.run_commands([AppCommand::SetParameter(name, value_si)]);
        Ok(())
    }

    /// The link that reopens the app on this scenario and view.
    pub fn link_fragment(&self) -> String {
        self.persisted
            .scenario
            .to_fragment(Some(self.persisted.view.name()))
    }

    /// The command handler: the only writer of the persisted state. Returns whether any command
    /// was applied (the frame is then drawn again).
    fn apply(&mut self, commands: impl IntoIterator<Item = AppCommand>) -> bool {
        let mut any = false;
        for command in commands {
            self.apply_one(command);
            any = true;
        }
        any
    }

    /// Marks the scenario changed: recomputed before the frame is drawn again, saved after it.
    fn mark_changed(&mut self) {
        self.dirty = true;
        self.docking_dirty = true;
        self.unsaved = true;
    }

    /// The end of the shared timeline [s]: the docking run's in the docking view, else the
    /// time response's.
    pub fn timeline_end_s(&self) -> f64 {
        timeline_end_s(&self.persisted)
    }

    fn notice(&mut self, text: String) {
        if self.notices.last() != Some(&text) {
            self.notices.push(text);
        }
    }

    fn apply_one(&mut self, command: AppCommand) {
        match command {
            AppCommand::SetParameter(name, value) => {
                match self.persisted.scenario.parameters.with(name, value) {
                    Ok(p) => self.set_parameters(p),
                    Err(e) => self.notice(format!("Not applied: {e}")),
                }
            }
            AppCommand::SetParameters(p) => match p.validate() {
                Ok(()) => self.set_parameters(p),
                Err(e) => self.notice(format!("Not applied: {e}")),
            },
            AppCommand::SetScenario(s) => match s.validate() {
                Ok(()) => self.set_scenario(*s),
                Err(e) => self.notice(format!("Not applied: {e}")),
            },
            AppCommand::SetDerivationInputs(inputs) => match inputs.validate() {
                Ok(()) => {
                    self.persisted.scenario.derivation = inputs;
                    self.mark_changed();
                }
                Err(e) => self.notice(format!("Derivation input not applied: {e}")),
            },
            AppCommand::SetView(view) => {
                let was = self.persisted.view;
                self.persisted.view = view;
                self.unsaved = true;
                if view == View::Docking && was != View::Docking {
                    // A docking lasts about a second: start it from the top at a tenth of real time.
                    self.playback.t_s = 0.0;
                    self.playback.speed = self.playback.speed.max(0.1);
                }
                self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
            }
            AppCommand::SetDocking(d) => match d.validate() {
                Ok(()) => {
                    self.persisted.scenario.docking = d;
                    self.docking_dirty = true;
                    self.unsaved = true;
                    self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
                }
                Err(e) => self.notice(format!("Not applied: {e}")),
            },
            AppCommand::SetDockingMap(m) => {
                self.persisted.docking_map = m;
                self.unsaved = true;
            }
            AppCommand::RunDockingMap(true) => {
                let p = &self.persisted;
                match MapState::start(&p.scenario.parameters, &p.scenario.docking, &p.docking_map) {
                    Ok(m) => self.results.docking_map = Some(m),
                    Err(e) => self.notice(format!("The map was not started: {e}")),
                }
            }
            AppCommand::RunDockingMap(false) => {
                if let Some(m) = &mut self.results.docking_map
                    && !m.done
                {
                    self.results.docking_map = None;
                }
            }
            AppCommand::SetUnits(units) => {
                self.persisted.units = units;
                self.unsaved = true;
            }
            AppCommand::SetToggles(t) => {
                self.persisted.toggles = t;
                self.mark_changed();
            }
            AppCommand::SetWhatIf(w) => {
                self.persisted.whatif = w;
                self.mark_changed();
            }
            AppCommand::SetFrfDb(db) => {
                self.persisted.frf_db = db;
                self.unsaved = true;
            }
            AppCommand::SetSysidSettings(s) => {
                self.persisted.sysid = *s;
                self.unsaved = true;
            }
            AppCommand::Sysid(c) => self.sysid(c),
            AppCommand::SetPlayback(p) => {
                let t_end = self.timeline_end_s();
                self.playback = p;
                self.playback.t_s = self.playback.t_s.clamp(0.0, t_end);
            }
            AppCommand::FreezeBaseline => match &self.results.analysis {
                Some(a) => {
                    self.results.baseline = Some(Baseline::freeze(&self.persisted.scenario, a));
                }
                None => self.notice(
                    "Nothing to freeze: the current scenario cannot be analysed.".to_owned(),
                ),
            },
            AppCommand::ClearBaseline => self.results.baseline = None,
            AppCommand::ApplyDerivation => self.apply_derivation(),
            AppCommand::UndoApply => {
                if let Some((p, sources)) = self.undo.pop() {
                    self.set_parameters(p);
                    self.persisted.scenario.sources = sources;
                }
            }
            AppCommand::SetCalibrationChoices(c) => {
                self.persisted.calibration = c;
                self.unsaved = true;
            }
            AppCommand::Calibration(c) => self.calibration(c),
            AppCommand::Lesson(None) => self.lesson = None,
            AppCommand::Lesson(Some(i)) => match crate::lessons::LESSONS.get(i) {
                Some(l) => {
                    self.set_scenario((l.scenario)());
                    self.apply_one(AppCommand::SetView(l.view));
                    self.lesson = Some((i, String::new()));
                    self.lesson_dirty = true;
                    crate::platform::set_location_fragment(&format!("#lesson={}", i + 1));
                }
                None => self.notice(format!(
                    "There is no lesson step {}: the steps are 1 to {}.",
                    i + 1,
                    crate::lessons::LESSONS.len()
                )),
            },
            AppCommand::LoadText { name, text } => self.load_text(&name, &text),
            AppCommand::Download {
                filename,
                mime,
                text,
            } => {
                let msg = crate::platform::download(&filename, mime, &text)
                    .unwrap_or_else(|e| format!("Download failed: {e}"));
                self.notices.push(msg);
            }
            AppCommand::SaveFigure(e) => self.save_figure(*e),
            AppCommand::Notice(text) => self.notice(text),
            AppCommand::DismissNotice(i) => {
                if i < self.notices.len() {
                    self.notices.remove(i);
                }
            }
        }
    }

    /// The ids of the plots drawn in the last frame (each has an "Export" menu).
    pub fn figures_drawn(&self) -> Vec<String> {
        self.egui_ctx
            .as_ref()
            .map(crate::figure_ui::drawn)
            .unwrap_or_default()
    }

    /// Saves plot `id` as its "Export" menu would, when it is next drawn; an unknown id or format
    /// is an error naming the ones there are.
    pub fn request_figure(&self, id: &str, format: &str) -> Result<(), String> {
        let Some(format) = crate::figure_ui::Format::parse(format) else {
            return Err(format!("unknown figure format '{format}': svg, png or csv"));
        };
        let drawn = self.figures_drawn();
        if !drawn.iter().any(|d| d == id) {
            return Err(format!(
                "no plot '{id}' on screen; the plots are: {}",
                drawn.join(", ")
            ));
        }
        let ctx = self.egui_ctx.as_ref().ok_or("the app has not drawn yet")?;
        crate::figure_ui::request(ctx, id, format);
        Ok(())
    }

    /// Saves a figure (a browser download, or a file natively) and keeps it as the last export.
    fn save_figure(&mut self, e: crate::figure_ui::Export) {
        use crate::figure_ui::Format;
        if !self.dry_run_saves {
            let result = match e.format {
                Format::Svg => crate::platform::download(&e.filename, "image/svg+xml", &e.text),
                Format::Csv => crate::platform::download(&e.filename, "text/csv", &e.text),
                Format::Png => crate::platform::download_png(&e.filename, &e.text, e.size),
            };
            self.notices
                .push(result.unwrap_or_else(|err| format!("Saving {} failed: {err}", e.filename)));
        }
        self.last_export = Some(e);
    }

    /// New parameters; a value that changes loses its recorded source (it is now the user's).
    fn set_parameters(&mut self, p: Parameters) {
        let old = self.persisted.scenario.parameters;
        self.persisted
            .scenario
            .sources
            .retain(|name, _| old.get(*name) == p.get(*name));
        self.persisted.scenario.parameters = p;
        self.mark_changed();
    }

    fn set_scenario(&mut self, scenario: Scenario) {
        self.persisted.scenario = scenario;
        self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
        self.mark_changed();
    }

    /// Pushes the derivation's k1..k4 and m1..m3 into the parameters (c1 kept); undoable.
    fn apply_derivation(&mut self) {
        let Some(Ok(d)) = self.results.analysis.as_ref().map(|a| &a.derivation) else {
            self.notice("The derivation has no result to apply.".to_owned());
            return;
        };
        let mut p = d.parameters;
        p.c1_n_s_per_m = self.persisted.scenario.parameters.c1_n_s_per_m;
        if let Err(e) = p.validate() {
            self.notice(format!("Not applied: {e}"));
            return;
        }
        self.push_undo();
        self.set_parameters(p);
    }

    fn push_undo(&mut self) {
        let s = &self.persisted.scenario;
        self.undo.push((s.parameters, s.sources.clone()));
    }

    /// Runs a calibrate view action; a failure keeps what is shown and says why.
    fn calibration(&mut self, command: CalibrationCommand) {
        let model = self.persisted.scenario.parameters;
        match command {
            CalibrationCommand::Run => {
                let choices = &self.persisted.calibration;
                let settings = CalibrationSettings {
                    free: choices.free.clone(),
                    starts: choices.starts,
                    ..CalibrationSettings::default()
                };
                let start = choices.start(&model);
                match &mut self.results.calibration {
                    Some(session) if session.data.len() * session.data.channels().len() * settings.starts * settings.free.len().max(1) > BROWSER_MAX_WORK => {
                        let n = session.data.len() * session.data.channels().len();
                        self.notice(format!("{n} measured values x {} starts x {} free parameters is more than the app fits at once ({BROWSER_MAX_WORK}, to keep the page responsive): fewer starts or free parameters, resample the record, or use `stewart calibrate`.", settings.starts, settings.free.len()));
                    }
                    Some(session) => session.run(&start, &settings),
                    None => self.notice("Load a measurement first (open a CSV, drop or paste one, or make an experiment).".to_owned()),
                }
            }
            CalibrationCommand::Apply => {
                let Some(session) = &self.results.calibration else {
                    return;
                };
                let Some(Ok(run)) = &session.run else {
                    self.notice("Run the calibration first: there is nothing to apply.".to_owned());
                    return;
                };
                let mut p = model;
                let mut sources = self.persisted.scenario.sources.clone();
                let mut applied = Vec::new();
                for name in &run.report.free {
                    if let Some(v) = run
                        .report
                        .parameters
                        .get(name.as_str())
                        .and_then(|e| e.estimate)
                    {
                        *p.get_mut(*name) = v;
                        sources.insert(*name, run.report.source_text(&session.name, *name));
                        applied.push(name.as_str());
                    }
                }
                if applied.is_empty() {
                    self.notice(
                        "Nothing applied: the data determined none of the free parameters."
                            .to_owned(),
                    );
                    return;
                }
                let msg = format!(
                    "Applied {} from {} to the model (undo with \"undo apply\").",
                    applied.join(", "),
                    session.name
                );
                if let Err(e) = p.validate() {
                    self.notice(format!("Not applied: {e}"));
                    return;
                }
                self.push_undo();
                self.set_parameters(p);
                self.persisted.scenario.sources = sources;
                self.notice(msg);
            }
            CalibrationCommand::MakeExperiment(seed) => match make_experiment(&model, seed) {
                Ok((truth, data)) => {
                    let name = format!("experiment {seed}");
                    self.results.calibration =
                        Some(CalibrationSession::new(name, data, Some(truth), &model));
                }
                Err(e) => self.notice(format!("The experiment was not made: {e}")),
            },
            CalibrationCommand::Reveal => {
                if let Some(s) = &mut self.results.calibration {
                    s.revealed = true;
                }
            }
            CalibrationCommand::Clear => self.results.calibration = None,
            CalibrationCommand::OpenFile => {
                if let Err(e) = crate::platform::open_file_picker() {
                    self.notice(e);
                }
            }
        }
    }

    /// Loads a measurement for calibration (a `t,Fa,<outputs>` record or a frequency response).
    fn load_calibration(&mut self, what: &str, text: &str) {
        match Measurement::from_csv(text, None) {
            Ok(data) => {
                let n = data.len();
                let channels: Vec<&str> = data.channels().iter().map(|c| c.as_str()).collect();
                let msg = format!(
                    "Loaded {n} samples of {} for calibration (from {what}).",
                    channels.join(", ")
                );
                let model = self.persisted.scenario.parameters;
                self.results.calibration =
                    Some(CalibrationSession::new(what.to_owned(), data, None, &model));
                self.persisted.view = View::Calibrate;
                self.unsaved = true;
                self.notice(msg);
            }
            Err(e) => self.notice(format!("{what} was not loaded: {e}")),
        }
    }

    /// Runs an identification action; a failed one keeps the run shown (if any) and says why.
    fn sysid(&mut self, command: SysidCommand) {
        let settings = &self.persisted.sysid;
        match command {
            SysidCommand::Run => {
                let run = check_browser_size(settings)
                    .and_then(|()| Session::simulate(settings).map_err(|e| e.to_string()))
                    .map(|s| SysidRun::new(s, settings));
                match run {
                    Ok(r) => self.results.sysid = Some(Ok(r)),
                    Err(e) => {
                        if self.results.sysid.is_none() {
                            self.results.sysid = Some(Err(e.clone()));
                        }
                        self.notice(format!("The chirp test did not run: {e}"));
                    }
                }
            }
            SysidCommand::Reestimate => {
                if let Some(Ok(run)) = &self.results.sysid {
                    match run.reestimate(settings) {
                        Ok(r) => self.results.sysid = Some(Ok(r)),
                        Err(e) => self.notice(format!("The estimate was not redone: {e}")),
                    }
                }
            }
            SysidCommand::Refit => {
                if let Some(Ok(run)) = &mut self.results.sysid {
                    run.refit(settings);
                }
            }
            SysidCommand::OrderScan => {
                if let Some(Ok(run)) = &mut self.results.sysid
                    && let Some(fit) = run.fitted()
                {
                    run.scan = Some(Session::order_scan(fit, 8));
                }
            }
        }
    }

    /// Loads a dropped or pasted text: identification data, a time series or force history, or a
    /// scenario JSON; a bad one keeps what there was and says why, naming the line.
    fn load_text(&mut self, what: &str, text: &str) {
        use stewart_model::calibrate::data::{is_frequency_header, is_time_record_header};
        let calibrating = self.persisted.view == View::Calibrate;
        if is_time_record_header(text)
            || (calibrating && (is_frequency_header(text) || !text.trim_start().starts_with('{')))
        {
            self.load_calibration(what, text);
            return;
        }
        match csv_kind(text) {
            CsvKind::Records | CsvKind::Response => {
                let settings = &self.persisted.sysid;
                match Session::from_csv(text, InputKind::Auto, &settings.welch, false) {
                    Ok(session) => {
                        let msg = match &session.records {
                            Some(r) => {
                                format!("Loaded {} records (t,input,output)", r.time_s.len())
                            }
                            None => format!(
                                "Loaded {} frequency response samples",
                                session
                                    .response
                                    .as_ref()
                                    .map_or(0, |d| d.frequency_hz.len())
                            ),
                        };
                        self.results.sysid = Some(Ok(SysidRun::new(session, settings)));
                        self.notice(format!("{msg} (from {what})."));
                        self.persisted.view = View::Sysid;
                        self.unsaved = true;
                    }
                    Err(e) => self.notice(format!("{what} was not loaded: {e}")),
                }
            }
            CsvKind::TimeSeries => {
                match SeriesTable::from_csv(text).and_then(|t| t.force_history()) {
                    Ok(input) => {
                        self.load_input(what, input, "the force history of the time series")
                    }
                    Err(e) => self.notice(format!("{what} was not loaded: {e}")),
                }
            }
            CsvKind::Other if text.trim_start().starts_with('{') => match Scenario::from_json(text)
            {
                Ok(s) => {
                    self.set_scenario(s);
                    self.notice(format!("Loaded the scenario from {what}."));
                }
                Err(e) => self.notice(format!("{what} was not loaded: {e}")),
            },
            CsvKind::Other => match InputSignal::from_csv(text) {
                Ok(input) => self.load_input(what, input, "the force history"),
                Err(e) => self.notice(format!("{what} was not loaded: {e}")),
            },
        }
    }

    fn load_input(&mut self, what: &str, input: InputSignal, described: &str) {
        let mut s = self.persisted.scenario.clone();
        s.input = input;
        match s.validate() {
            Ok(()) => {
                self.set_scenario(s);
                self.notice(format!("Loaded {described} from {what}."));
            }
            Err(e) => self.notice(format!("Not applied: {e}")),
        }
    }

    /// Recomputes everything the views show, if anything changed; computes the motor and
    /// identification data the first time their view is open.
    pub fn recompute_if_needed(&mut self) {
        if let Some((i, text)) = &mut self.lesson
            && (self.lesson_dirty || self.dirty || self.docking_dirty)
        {
            *text = crate::lessons::text(*i, &self.persisted.scenario);
            self.lesson_dirty = false;
        }
        if self.dirty {
            self.results.recompute(&self.persisted);
            self.dirty = false;
        }
        match self.persisted.view {
            View::Motor if self.results.motor.is_none() => {
                self.results.motor = Some(MotorData::new());
            }
            View::Docking if self.docking_dirty || self.results.docking.is_none() => {
                let s = &self.persisted.scenario;
                let data = DockingData::compute(&s.parameters, &s.docking);
                match (data, &self.results.docking) {
                    (Ok(d), _) => self.results.docking = Some(Ok(d)),
                    // Keep the last good run on screen; the error is shown above it.
                    (Err(e), Some(Ok(_))) => self.notice(format!("The docking did not run: {e}")),
                    (Err(e), _) => self.results.docking = Some(Err(e)),
                }
                self.docking_dirty = false;
            }
            View::Sysid if self.results.sysid.is_none() => self.sysid(SysidCommand::Run),
            _ => {}
        }
    }

    /// Saves to storage if the state changed.
    fn save_if_needed(&mut self, frame: &mut eframe::Frame) {
        if !self.unsaved {
            return;
        }
        if let Some(storage) = frame.storage_mut() {
            storage.set_string(STORAGE_KEY, self.persisted.to_storage_text());
            storage.flush();
        }
        self.unsaved = false;
    }

    /// Draws the whole app: views draw and queue commands, the app applies them and recomputes,
    /// and a frame whose commands changed anything is drawn again at once with the new results.
    pub fn ui_all(&mut self, ui: &mut egui::Ui) {
        self.recompute_if_needed();
        self.advance_map(ui.ctx());
        self.advance_playback(ui.ctx());
        let mut commands: Vec<AppCommand> = crate::platform::dropped_texts(ui.ctx())
            .into_iter()
            .map(|(name, text)| match text {
                Ok(text) => AppCommand::LoadText { name, text },
                Err(e) => AppCommand::Notice(format!("{name} could not be read as text: {e}")),
            })
            .chain(
                crate::platform::late_notices()
                    .into_iter()
                    .map(AppCommand::Notice),
            )
            .collect();
        crate::figure_ui::begin_frame(ui.ctx());
        {
            let mut ctx = ViewCtx::new(
                &self.persisted,
                &self.results,
                &self.playback,
                &self.notices,
                &mut commands,
            );
            ctx.can_undo = !self.undo.is_empty();
            ctx.hide_timing = self.hide_timing;
            ctx.lesson = self.lesson.as_ref().map(|(i, t)| (*i, t.as_str()));
            self.views.ui(&mut ctx, ui);
        }
        commands.extend(
            crate::figure_ui::take_exports(ui.ctx())
                .into_iter()
                .map(|e| AppCommand::SaveFigure(Box::new(e))),
        );
        if self.apply(commands) {
            self.recompute_if_needed();
            // Draw this frame again with the new state, so no frame shows stale results.
            ui.ctx().request_discard("a view changed the state");
            ui.ctx().request_repaint();
        }
        self.ready = self.results.count > 0;
    }

    /// Computes map cells for part of this frame while a map is running.
    fn advance_map(&mut self, ctx: &egui::Context) {
        if let Some(m) = &mut self.results.docking_map
            && !m.done
        {
            // At least 12 ms a frame, and as long as the last frame took (up to 100 ms), so that
            // on a slow renderer the map still gets about half the wall time.
            let frame_ms = f64::from(ctx.input(|i| i.unstable_dt)) * 1e3;
            m.advance(frame_ms.clamp(MAP_FRAME_BUDGET_MS, 100.0));
            ctx.request_repaint();
        }
    }

    fn advance_playback(&mut self, ctx: &egui::Context) {
        let t_end = self.timeline_end_s();
        let p = &mut self.playback;
        if p.playing && p.motion != StackMotion::Time {
            // Any mode or frequency is shown at 0.7 cycles per second, so 470 Hz is watchable.
            let dt = f64::from(ctx.input(|i| i.stable_dt)).min(0.1);
            p.phase_rad = (p.phase_rad + dt * 2.0 * std::f64::consts::PI * 0.7)
                % (2.0 * std::f64::consts::PI);
            ctx.request_repaint();
        } else if p.playing {
            let dt = f64::from(ctx.input(|i| i.stable_dt)).min(0.1);
            p.t_s += dt * p.speed;
            if p.t_s > t_end {
                p.t_s = 0.0;
            }
            ctx.request_repaint();
        }
        p.t_s = p.t_s.clamp(0.0, t_end);
    }
}

/// The end of the shared timeline [s] (see [`StewartApp::timeline_end_s`]).
pub fn timeline_end_s(p: &Persisted) -> f64 {
    if p.view == View::Docking {
        p.scenario.docking.t_end_s
    } else {
        p.scenario.simulation.t_end_s
    }
}

impl eframe::App for StewartApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.ui_all(ui);
        self.save_if_needed(frame);
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
