//! The app shell: the state it owns, the frame loop and the handle tests and the web page use.
//! Each frame the views draw from a read-only `ViewCtx` and queue commands; `apply` (the only
//! writer of the persisted state and the sessions) applies them; the derived state is brought up
//! to date with what changed; and if anything did, egui draws the frame again at once, so no
//! frame shows results older than its edits.
//!
//! `apply.rs` handles each command, `actions.rs` runs the sessions' actions (identification,
//! calibration, the docking map, saving), `load.rs` opens links and dropped or pasted files.

mod actions;
mod apply;
mod load;

use stewart_model::scenario::Scenario;
use stewart_model::{ParamName, Parameters};

use crate::command::{AppCommand, Playback, StackMotion, SysidCommand};
use crate::context::ViewCtx;
use crate::derived::Derived;
use crate::sessions::Sessions;
use crate::sessions::map::MAP_FRAME_BUDGET_MS;
use crate::state::{Persisted, STORAGE_KEY, View, WELCOME_KEY};
use crate::views::Views;

/// How often the page draws a frame while workers compute (to move the progress bar).
pub const WORKER_FRAME_INTERVAL: std::time::Duration = std::time::Duration::from_millis(1000);

/// How long a notice stays on screen [s] (unless dismissed sooner).
pub const NOTICE_SECONDS: f64 = 10.0;

/// Where each parameter's value came from, when recorded (the scenario's `sources`).
type Sources = std::collections::BTreeMap<ParamName, String>;

/// The app.
pub struct StewartApp {
    /// What is saved and shared (written only by `apply`).
    persisted: Persisted,
    /// What follows from it (brought up to date each frame).
    pub derived: Derived,
    /// What the user started (written only by `apply`).
    pub sessions: Sessions,
    /// Animation state.
    playback: Playback,
    /// Each view's own UI state.
    pub views: Views,
    /// Says the results that changed once an edit settles (the page's live region).
    announcer: crate::access::Announcer,
    /// The last thing the live region said.
    pub announced: Option<String>,
    /// The high-contrast theme is on (and whether the visuals were last set for it).
    pub high_contrast: bool,
    visuals_for: Option<bool>,
    /// One-line notices for the user (bad link, corrupt storage, rejected upload ...).
    notices: Vec<String>,
    /// When each notice was first shown [s of egui time] (it fades after [`NOTICE_SECONDS`]).
    notice_since: Vec<f64>,
    /// The state last written to storage (saved again when `persisted` differs from it).
    saved: Option<Persisted>,
    /// True once a frame with computed results has been drawn.
    pub ready: bool,
    /// Parameters and their sources before each "apply to model", for undo.
    undo: Vec<(Parameters, Sources)>,
    /// Hide wall-clock figures (rendered snapshots must not depend on timing).
    pub hide_timing: bool,
    /// The open lesson step (0-based); its text is derived.
    lesson: Option<usize>,
    /// What the user had before the lesson opened: put back when it closes (a lesson's own
    /// settings are never saved as the user's).
    before_lesson: Option<Persisted>,
    /// Whether the start screen is open (on a first visit, or from "Start here").
    pub welcome: bool,
    /// The start screen was closed: remember in storage that this visitor has seen it.
    welcome_to_store: bool,
    /// egui's context, to ask for a frame when something outside egui (the web handle)
    /// changed the state.
    egui_ctx: Option<egui::Context>,
    /// The last figure or data file saved (the tests read it).
    pub last_export: Option<crate::figure::Export>,
    /// Keep saved figures in `last_export` only, without writing files (for tests).
    pub dry_run_saves: bool,
    /// The workers maps and dispersions are handed to in pieces (the browser's Web Workers,
    /// started with the first map or dispersion); None: the page computes them over frames.
    pub pool: Option<crate::sessions::pieces::Pool>,
    /// How many workers to start (None: one per core; 0: none, the page computes).
    pub workers_wanted: Option<usize>,
    /// Frames drawn so far (the browser test counts those a job's run costs the page).
    pub frames: u64,
    /// How long the last frame's user interface took to build (the views, their figures and
    /// egui's layout, a recompute included when the frame did one) [ms]; painting comes after.
    pub last_frame_ms: f64,
    /// Workers were started once (they are not started again after failing).
    workers_started: bool,
    /// The page's frames are held to one per [`WORKER_FRAME_INTERVAL`] (input excepted) while
    /// the workers compute ([`crate::platform::hold_frames`]).
    frames_held: bool,
}

impl Default for StewartApp {
    fn default() -> Self {
        Self::new(Persisted::default())
    }
}

impl StewartApp {
    /// An app on the given state, its results computed (the state counts as saved).
    pub fn new(persisted: Persisted) -> Self {
        let mut app = Self {
            saved: Some(persisted.clone()),
            persisted,
            derived: Derived::default(),
            sessions: Sessions::default(),
            playback: Playback::default(),
            views: Views::default(),
            announcer: crate::access::Announcer::default(),
            announced: None,
            high_contrast: false,
            visuals_for: None,
            notices: Vec::new(),
            notice_since: Vec::new(),
            ready: false,
            undo: Vec::new(),
            hide_timing: false,
            lesson: None,
            before_lesson: None,
            welcome: false,
            welcome_to_store: false,
            egui_ctx: None,
            last_export: None,
            dry_run_saves: false,
            pool: None,
            workers_wanted: None,
            workers_started: false,
            frames_held: false,
            frames: 0,
            last_frame_ms: 0.0,
        };
        app.recompute_if_needed();
        app
    }

    /// Builds the app from eframe's creation context: stored state, then the URL fragment.
    pub fn from_creation(cc: &eframe::CreationContext<'_>, fragment: Option<String>) -> Self {
        cc.egui_ctx.set_fonts(crate::fonts::definitions());
        // In the browser the tree is always built: the page's mirror reads it to screen readers.
        #[cfg(target_arch = "wasm32")]
        {
            cc.egui_ctx
                .add_plugin(crate::access::AccessTree::mirrored_by(
                    crate::web_access::sync,
                ));
            cc.egui_ctx.enable_accesskit();
        }
        #[cfg(not(target_arch = "wasm32"))]
        cc.egui_ctx.add_plugin(crate::access::AccessTree::default());
        let mut notices = Vec::new();
        let mut persisted = Persisted::default();
        // A first visit (nothing stored, no link to open) starts on the start screen.
        let first_visit = cc.storage.is_none_or(|s| {
            s.get_string(STORAGE_KEY).is_none() && s.get_string(WELCOME_KEY).is_none()
        }) && fragment.is_none();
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
        app.welcome = first_visit;
        app.apply_preferences(
            crate::platform::prefers_reduced_motion(),
            crate::platform::prefers_more_contrast(),
        );
        if let Some(fragment) = fragment {
            app.open_fragment(&fragment);
        }
        app
    }

    /// The reader's system preferences: less motion starts the animation paused, more contrast
    /// starts the high-contrast theme.
    pub fn apply_preferences(&mut self, reduced_motion: bool, more_contrast: bool) {
        if reduced_motion {
            self.playback.playing = false;
        }
        if more_contrast {
            self.high_contrast = true;
        }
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

    /// The widgets of the last frame's accessibility tree. The first call turns the tree on, so
    /// it is empty until a frame has been drawn after it.
    pub fn access_widgets(&self) -> Vec<crate::access::Widget> {
        let Some(ctx) = &self.egui_ctx else {
            return Vec::new();
        };
        ctx.enable_accesskit();
        ctx.request_repaint();
        ctx.plugin_opt::<crate::access::AccessTree>()
            .map(|p| p.lock().widgets().to_vec())
            .unwrap_or_default()
    }

    /// Where plot `id` was last drawn: bounds `[x0, x1, y0, y1]`, rectangle `[left, top, width,
    /// height]` (points) and the colours its shown series were drawn in.
    pub fn plot_placed(&self, id: &str) -> Option<([f64; 4], [f32; 4], Vec<[u8; 3]>)> {
        let ctx = self.egui_ctx.as_ref()?;
        let colours = crate::figure::ui::placed_colours(ctx, id);
        crate::figure::ui::placed(ctx, id)
            .map(|(b, r)| ([b.x[0], b.x[1], b.y[0], b.y[1]], r, colours))
    }

    /// egui's pixels per point (the screen's density times the zoom).
    pub fn pixels_per_point(&self) -> f32 {
        self.egui_ctx
            .as_ref()
            .map_or(1.0, egui::Context::pixels_per_point)
    }

    /// Asks egui for a new frame (after a change made outside a frame, e.g. by the web handle).
    pub fn request_repaint(&self) {
        if let Some(ctx) = &self.egui_ctx {
            ctx.request_repaint();
        }
    }

    /// The open lesson step (0-based) and its text.
    pub fn lesson(&self) -> Option<(usize, &str)> {
        self.lesson.map(|i| (i, self.derived.lesson_text.as_str()))
    }

    /// True when an "apply to model" can be undone.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Applies commands as if a view had sent them this frame, then brings the derived state up
    /// to date (for tests and the web handle).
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

    /// The end of the shared timeline [s]: the docking run's in the docking view, else the
    /// time response's.
    pub fn timeline_end_s(&self) -> f64 {
        self.persisted.timeline_end_s()
    }

    /// Where the last frame drew the view itself (left, top, width, height in points).
    pub fn view_rect(&self) -> Option<[f32; 4]> {
        self.egui_ctx.as_ref().and_then(crate::views::view_rect)
    }

    /// Each figure drawn in the last frame (built for it) with the points it holds.
    pub fn figure_points_drawn(&self) -> Vec<(String, usize)> {
        self.egui_ctx
            .as_ref()
            .map(crate::figure::ui::drawn_points)
            .unwrap_or_default()
    }

    /// The ids of the plots drawn in the last frame (each has an "Export" menu).
    pub fn figures_drawn(&self) -> Vec<String> {
        self.egui_ctx
            .as_ref()
            .map(crate::figure::ui::drawn)
            .unwrap_or_default()
    }

    /// Saves plot `id` as its "Export" menu would, when it is next drawn; an unknown id or format
    /// is an error naming the ones there are.
    pub fn request_figure(&self, id: &str, format: &str) -> Result<(), String> {
        let Some(format) = <crate::figure::Format as stewart_model::names::Named>::find(format)
        else {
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
        crate::figure::ui::request(ctx, id, format);
        Ok(())
    }

    /// Brings the derived state up to date with the persisted state (each part only if what it
    /// reads changed), and starts the identification run the first time its view is open.
    pub fn recompute_if_needed(&mut self) {
        let notices = self.derived.update(&self.persisted, self.lesson);
        for n in notices {
            self.notice(n);
        }
        if self.persisted.view == View::Sysid && self.sessions.sysid.is_none() {
            self.sysid(SysidCommand::Run);
        }
    }

    /// Saves to storage if the state differs from what was saved last (not while a lesson is
    /// open: its settings are the lesson's, and closing it puts the user's back).
    fn save_if_needed(&mut self, frame: &mut eframe::Frame) {
        if self.welcome_to_store
            && let Some(storage) = frame.storage_mut()
        {
            storage.set_string(WELCOME_KEY, "seen".to_owned());
            storage.flush();
            self.welcome_to_store = false;
        }
        if self.lesson.is_some() || self.saved.as_ref() == Some(&self.persisted) {
            return;
        }
        if let Some(storage) = frame.storage_mut() {
            storage.set_string(STORAGE_KEY, self.persisted.to_storage_text());
            storage.flush();
        }
        self.saved = Some(self.persisted.clone());
    }

    /// Draws the whole app: views draw and queue commands, the app applies them and recomputes,
    /// and a frame whose commands changed anything is drawn again at once with the new derived.
    pub fn ui_all(&mut self, ui: &mut egui::Ui) {
        self.frames += 1;
        // A link pasted into the address bar of the open page (`#lesson=3`) opens like a new visit.
        if let Some(fragment) = crate::platform::fragment_changed() {
            self.open_fragment(&fragment);
        }
        self.recompute_if_needed();
        if self.visuals_for != Some(self.high_contrast) {
            crate::theme::apply(ui.ctx(), self.high_contrast);
            self.visuals_for = Some(self.high_contrast);
        }
        self.expire_notices(ui.ctx());
        self.advance_jobs(ui.ctx());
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
        crate::figure::ui::begin_frame(ui.ctx());
        {
            let mut ctx = ViewCtx::new(
                &self.persisted,
                &self.derived,
                &self.sessions,
                &self.playback,
                &self.notices,
                &mut commands,
            );
            ctx.can_undo = !self.undo.is_empty();
            ctx.hide_timing = self.hide_timing;
            ctx.lesson = self.lesson.map(|i| (i, self.derived.lesson_text.as_str()));
            ctx.welcome = self.welcome;
            ctx.high_contrast = self.high_contrast;
            self.views.ui(&mut ctx, ui);
        }
        self.announce(ui.ctx());
        commands.extend(
            crate::figure::ui::take_exports(ui.ctx())
                .into_iter()
                .map(|e| AppCommand::SaveFigure(Box::new(e))),
        );
        if self.apply(commands) {
            self.recompute_if_needed();
            // Draw this frame again with the new state, so no frame shows stale derived.
            ui.ctx().request_discard("a view changed the state");
            ui.ctx().request_repaint();
        }
        self.ready = self.derived.count > 0;
    }

    /// Drops the notices shown for [`NOTICE_SECONDS`]; keeps a frame coming while any is shown.
    fn expire_notices(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        self.notice_since.truncate(self.notices.len());
        self.notice_since.resize(self.notices.len(), now);
        let mut i = 0;
        while i < self.notices.len() {
            if now - self.notice_since[i] >= NOTICE_SECONDS {
                self.notices.remove(i);
                self.notice_since.remove(i);
            } else {
                i += 1;
            }
        }
        if !self.notices.is_empty() {
            ctx.request_repaint_after(std::time::Duration::from_millis(500));
        }
    }

    /// egui's context, once the app runs in eframe.
    pub fn egui_context(&self) -> Option<egui::Context> {
        self.egui_ctx.clone()
    }

    /// Starts the workers with the first map or dispersion (they are not started again once
    /// started, nor after they failed).
    fn ensure_workers(&mut self) {
        if !self.workers_started
            && self.pool.is_none()
            && let Some(ctx) = self.egui_ctx.clone()
        {
            self.workers_started = true;
            self.pool = crate::platform::spawn_workers(self.workers_wanted, &ctx)
                .map(crate::sessions::pieces::Pool::new);
        }
    }

    /// A map or dispersion was started: the workers (started now if need be) get their first
    /// pieces at once, not at the next frame.
    pub(crate) fn start_on_workers(&mut self) {
        self.ensure_workers();
        if let Some(pool) = &mut self.pool {
            pool.spare_one_for_the_frame();
        }
        self.pump_workers();
    }

    /// Puts the workers' replies in and hands out more pieces (each frame, and at once when a
    /// worker's message arrives); asks for a frame when a job completes. False when no worker
    /// is ready (the page computes the job itself).
    pub fn pump_workers(&mut self) -> bool {
        use crate::sessions::pieces::Pieced;
        let Some(pool) = self.pool.as_mut() else {
            self.hold_frames(false);
            return false;
        };
        let was_running = [
            self.sessions.docking_map.as_ref().is_some_and(|m| !m.done),
            self.sessions.dispersion.as_ref().is_some_and(|d| !d.done),
        ];
        let mut jobs: Vec<&mut dyn Pieced> = Vec::new();
        if let Some(m) = &mut self.sessions.docking_map {
            jobs.push(m);
        }
        if let Some(d) = &mut self.sessions.dispersion {
            jobs.push(d);
        }
        let by_workers = pool.pump(&mut jobs);
        let running = [
            self.sessions.docking_map.as_ref().is_some_and(|m| !m.done),
            self.sessions.dispersion.as_ref().is_some_and(|d| !d.done),
        ];
        if was_running != running
            && let Some(ctx) = &self.egui_ctx
        {
            ctx.request_repaint();
        }
        self.hold_frames(by_workers && running.contains(&true));
        by_workers
    }

    /// Holds the page's frames to one per [`WORKER_FRAME_INTERVAL`] (or lets them go): while
    /// the workers compute, a frame moves only the progress bar, and egui asks for two after
    /// each change (a software renderer spends hundreds of milliseconds of a core on each).
    fn hold_frames(&mut self, hold: bool) {
        if hold != self.frames_held {
            self.frames_held = hold;
            crate::platform::hold_frames(hold.then_some(WORKER_FRAME_INTERVAL));
        }
    }

    /// Replaces the workers by `wanted` new ones (None: one per core; 0: none, the page
    /// computes maps and dispersions itself); pieces the old ones had are handed out again.
    pub fn set_workers(&mut self, wanted: Option<usize>, ctx: &egui::Context) {
        if let Some(m) = &mut self.sessions.docking_map {
            m.requeue_all();
        }
        if let Some(d) = &mut self.sessions.dispersion {
            d.requeue_all();
        }
        self.workers_wanted = wanted;
        self.workers_started = true;
        self.pool =
            crate::platform::spawn_workers(wanted, ctx).map(crate::sessions::pieces::Pool::new);
    }

    /// Moves a running map or dispersion on: handed to the workers in pieces when any is
    /// ready (the page then only puts the replies in), else computed here for part of the frame.
    fn advance_jobs(&mut self, ctx: &egui::Context) {
        let running = self.sessions.docking_map.as_ref().is_some_and(|m| !m.done)
            || self.sessions.dispersion.as_ref().is_some_and(|d| !d.done);
        if !running {
            return;
        }
        self.ensure_workers();
        let by_workers = self.pump_workers();
        if by_workers {
            // The workers' messages move the job on between frames; a frame now and then
            // moves the progress bar (a frame costs the page a core the workers could use).
            ctx.request_repaint_after(WORKER_FRAME_INTERVAL);
            return;
        }
        // At least 12 ms a frame, and as long as the last frame took (up to 100 ms), so that
        // on a slow renderer the job still gets about half the wall time.
        let frame_ms = f64::from(ctx.input(|i| i.unstable_dt)) * 1e3;
        let budget_ms = frame_ms.clamp(MAP_FRAME_BUDGET_MS, 100.0);
        if let Some(m) = &mut self.sessions.docking_map
            && !m.done
        {
            m.advance(budget_ms);
        } else if let Some(d) = &mut self.sessions.dispersion
            && !d.done
        {
            d.advance(budget_ms);
        }
        ctx.request_repaint();
    }

    /// Puts the results that changed, once settled, in the live region.
    fn announce(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        let facts = self.derived.headline_facts();
        if let Some(sentence) = self.announcer.update(facts, now) {
            #[cfg(target_arch = "wasm32")]
            crate::web_access::announce(&sentence);
            self.announced = Some(sentence);
        } else if self.announcer.waiting() {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(
                crate::access::announce::SETTLE_S,
            ));
        }
    }

    /// Moves the time cursor or the animation phase on by the frame's time.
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

/// Puts a pointer move to the place of each press that arrives without one. eframe's web
/// `touchstart` sends only the press, so a visit's first touch found no widget under the finger
/// (egui tests what is under the pointer where it last moved) and a first swipe did not scroll.
pub fn pointer_at_presses(events: &mut Vec<egui::Event>) {
    let mut at: Option<egui::Pos2> = None;
    let mut i = 0;
    while i < events.len() {
        match events[i] {
            egui::Event::PointerMoved(p) => at = Some(p),
            egui::Event::PointerButton {
                pos, pressed: true, ..
            } if at != Some(pos) => {
                events.insert(i, egui::Event::PointerMoved(pos));
                at = Some(pos);
                i += 1;
            }
            _ => {}
        }
        i += 1;
    }
}

impl eframe::App for StewartApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let start = web_time::Instant::now();
        self.ui_all(ui);
        self.last_frame_ms = 1e3 * start.elapsed().as_secs_f64();
        self.save_if_needed(frame);
    }

    fn raw_input_hook(&mut self, _ctx: &egui::Context, raw_input: &mut egui::RawInput) {
        pointer_at_presses(&mut raw_input.events);
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
