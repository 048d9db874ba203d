//! The app shell: state, recomputation on every edit, the layout of panels and views.

use stewart_model::modal::ModalAnalysis;
use stewart_model::scenario::{Scenario, parse_fragment};
use stewart_model::simulation::{EnergyTracking, Simulator, TimeSeries};
use stewart_model::{ParamName, Parameters};

use crate::state::{Persisted, STORAGE_KEY, View};
use crate::units::Units;

/// Everything computed from the scenario, recomputed on every edit.
#[derive(Debug, Default)]
pub struct Results {
    /// Modal analysis of the current parameters.
    pub modal: Option<ModalAnalysis>,
    /// The time response.
    pub series: TimeSeries,
    /// The time view's channels, derived and decimated.
    pub plot: crate::time_view::PlotData,
    /// Every analysis the views show.
    pub analysis: Option<crate::analysis::Analysis>,
    /// Why the last recompute failed, if it did.
    pub error: Option<String>,
    /// Wall time of the last full recompute [ms].
    pub recompute_ms: f64,
    /// How many recomputes have run.
    pub count: u64,
}

/// What the stack animates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum StackMotion {
    /// The time response at the cursor.
    #[default]
    Time,
    /// Damped mode i (0-based), slowed to a watchable rate.
    Mode(usize),
    /// The operating deflection shape at a frequency [Hz], slowed likewise.
    Frequency(f64),
}

/// A frozen baseline A: its scenario and analyses, overlaid on the live B.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// The scenario frozen.
    pub scenario: Scenario,
    /// Its analyses.
    pub analysis: crate::analysis::Analysis,
    /// Every time-plot channel of A (simulated with energies), for the overlays.
    pub plot: crate::time_view::PlotData,
}

/// The animation of the stack and the shared time cursor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    /// Playing or paused.
    pub playing: bool,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// The time cursor shared by the stack and the plots [s].
    pub t_s: f64,
    /// Displacement exaggeration; None picks one so the largest motion is clearly visible.
    pub exaggeration: Option<f64>,
    /// What the stack shows.
    pub motion: StackMotion,
    /// Phase of a mode or frequency animation [rad].
    pub phase_rad: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            playing: true,
            speed: 0.01,
            t_s: 0.0,
            exaggeration: None,
            motion: StackMotion::Time,
            phase_rad: 0.0,
        }
    }
}

/// The app.
pub struct StewartApp {
    /// What is saved and shared.
    pub persisted: Persisted,
    /// What is computed from it.
    pub results: Results,
    /// Animation state.
    pub playback: Playback,
    /// Text typed into each parameter's field (display units), and its error.
    pub fields: crate::params_panel::Fields,
    /// One-line notices for the user (bad link, corrupt storage, rejected upload ...).
    pub notices: Vec<String>,
    /// Set when the scenario changed and results are stale.
    dirty: bool,
    /// Set when the persisted state changed and must be saved.
    unsaved: bool,
    /// True once a frame with computed results has been drawn.
    pub ready: bool,
    /// Text area for pasting a CSV force history or a scenario JSON.
    pub paste_buffer: String,
    /// The frozen baseline A, if any.
    pub baseline: Option<Baseline>,
    /// Parameters before each "apply to model", for undo.
    pub undo: Vec<Parameters>,
    /// Hide wall-clock figures (rendered snapshots must not depend on timing).
    pub hide_timing: bool,
    /// The damped poles (Re [1/s], Im/2pi [Hz]) of recent parameter sets, oldest first.
    pub pole_trail: std::collections::VecDeque<[[f64; 2]; 3]>,
    /// The motor view's data (Table III), computed when first shown.
    pub motor: Option<Result<crate::motor_view::MotorData, String>>,
    /// The system identification view's runs (on demand, never in the recompute).
    pub sysid: crate::sysid_view::SysidPanel,
}

impl Default for StewartApp {
    fn default() -> Self {
        Self::new(Persisted::default())
    }
}

impl StewartApp {
    /// An app on the given state.
    pub fn new(persisted: Persisted) -> Self {
        let mut app = Self {
            fields: crate::params_panel::Fields::from_params(
                &persisted.scenario.parameters,
                persisted.units,
            ),
            persisted,
            results: Results::default(),
            playback: Playback::default(),
            notices: Vec::new(),
            dirty: true,
            unsaved: false,
            ready: false,
            paste_buffer: String::new(),
            baseline: None,
            undo: Vec::new(),
            pole_trail: std::collections::VecDeque::new(),
            hide_timing: false,
            motor: None,
            sysid: crate::sysid_view::SysidPanel::default(),
        };
        app.recompute();
        app
    }

    /// Builds the app from eframe's creation context: stored state, then the URL fragment.
    pub fn from_creation(cc: &eframe::CreationContext<'_>, fragment: Option<String>) -> Self {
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
        if let Some(fragment) = fragment {
            app.open_fragment(&fragment);
        }
        app
    }

    /// Applies a URL fragment (`#scenario=...&view=...`); a bad one leaves the state and adds a notice.
    pub fn open_fragment(&mut self, fragment: &str) {
        let trimmed = fragment.trim();
        if trimmed.is_empty() || trimmed == "#" {
            return;
        }
        match parse_fragment(trimmed) {
            Ok(f) => {
                if let Some(s) = f.scenario {
                    self.set_scenario(s);
                }
                if let Some(v) = f.view {
                    match View::parse(&v) {
                        Some(view) => self.set_view(view),
                        None => self.notices.push(format!(
                            "The link asks for a view '{v}' that does not exist: expected one of {}.",
                            View::ALL.map(View::name).join(", ")
                        )),
                    }
                }
            }
            Err(e) => self.notices.push(format!(
                "The link could not be opened ({e}); showing the current scenario."
            )),
        }
    }

    /// The current scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.persisted.scenario
    }

    /// Replaces the scenario (already validated).
    pub fn set_scenario(&mut self, scenario: Scenario) {
        self.persisted.scenario = scenario;
        self.fields = crate::params_panel::Fields::from_params(
            &self.persisted.scenario.parameters,
            self.persisted.units,
        );
        self.playback.t_s = self
            .playback
            .t_s
            .min(self.persisted.scenario.simulation.t_end_s);
        self.mark_changed();
    }

    /// Applies a parameter edit like a user's; returns the error message if it is rejected.
    pub fn set_parameter(&mut self, name: ParamName, value_si: f64) -> Result<(), String> {
        let next = self
            .persisted
            .scenario
            .parameters
            .with(name, value_si)
            .map_err(|e| e.to_string())?;
        self.set_parameters(next);
        Ok(())
    }

    /// Replaces all parameters (already validated).
    pub fn set_parameters(&mut self, p: Parameters) {
        self.persisted.scenario.parameters = p;
        self.fields = crate::params_panel::Fields::from_params(&p, self.persisted.units);
        self.mark_changed();
    }

    /// Switches units and refreshes the fields.
    pub fn set_units(&mut self, units: Units) {
        self.persisted.units = units;
        self.fields =
            crate::params_panel::Fields::from_params(&self.persisted.scenario.parameters, units);
        self.unsaved = true;
    }

    /// Marks the persisted state changed (saved after this frame).
    pub fn touch(&mut self) {
        self.unsaved = true;
    }

    /// Opens a view.
    pub fn set_view(&mut self, view: View) {
        self.persisted.view = view;
        self.unsaved = true;
    }

    /// Marks the scenario changed: results are recomputed before the next frame is drawn.
    pub fn mark_changed(&mut self) {
        self.dirty = true;
        self.unsaved = true;
    }

    /// Recomputes everything the views show, if anything changed.
    pub fn recompute_if_needed(&mut self) {
        if self.dirty {
            self.recompute();
        }
    }

    fn recompute(&mut self) {
        let start = web_time::Instant::now();
        let s = &self.persisted.scenario;
        self.results.error = None;
        match ModalAnalysis::new(&s.parameters) {
            Ok(m) => self.results.modal = Some(m),
            Err(e) => {
                self.results.modal = None;
                self.results.error = Some(e.to_string());
            }
        }
        // The exact energy integrals cost two block exponentials and two products a step: only
        // when the energies are shown.
        let toggles = self.persisted.toggles;
        let energy = if toggles.energies {
            EnergyTracking::On
        } else {
            EnergyTracking::Off
        };
        match Simulator::new(&s.parameters, &s.input, &s.initial, &s.simulation, energy)
            .and_then(|sim| sim.run_into(&mut self.results.series))
        {
            Ok(()) => {
                self.results.plot =
                    crate::time_view::PlotData::new(&s.parameters, &self.results.series, toggles)
            }
            Err(e) => {
                self.results.error = Some(e.to_string());
                self.results.plot = crate::time_view::PlotData::default();
            }
        }
        let s = &self.persisted.scenario;
        match crate::analysis::Analysis::with_derivation(
            s,
            &self.results.series,
            &self.persisted.whatif,
            self.results.analysis.as_ref(),
        ) {
            Ok(a) => {
                let poles = crate::whatif_view::pole_points(&a.modal.damped);
                if self.pole_trail.back() != Some(&poles) {
                    self.pole_trail.push_back(poles);
                    if self.pole_trail.len() > 300 {
                        self.pole_trail.pop_front();
                    }
                }
                self.results.analysis = Some(a);
            }
            Err(e) => {
                self.results.analysis = None;
                self.results.error.get_or_insert(e);
            }
        }
        self.results.recompute_ms = start.elapsed().as_secs_f64() * 1e3;
        self.results.count += 1;
        self.dirty = false;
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

    /// The link that reopens the app on this scenario and view.
    pub fn link_fragment(&self) -> String {
        self.persisted
            .scenario
            .to_fragment(Some(self.persisted.view.name()))
    }

    /// Draws the whole app.
    pub fn ui_all(&mut self, ui: &mut egui::Ui) {
        self.recompute_if_needed();
        self.advance_playback(ui.ctx());
        egui::Panel::top("top_bar").show(ui, |ui| crate::top_bar::top_bar_ui(self, ui));
        egui::Panel::left("parameters")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .show(ui, |ui| crate::params_panel::params_panel_ui(self, ui));
            });
        egui::Panel::right("stack")
            .resizable(true)
            .default_size(260.0)
            .show(ui, |ui| crate::stack_view::stack_view_ui(self, ui));
        egui::CentralPanel::default().show(ui, |ui| {
            self.notices_ui(ui);
            match self.persisted.view {
                View::Time => crate::time_view::time_view_ui(self, ui),
                View::Modes => crate::modes_view::modes_view_ui(self, ui),
                View::Frf => crate::frf_view::frf_view_ui(self, ui),
                View::Whatif => crate::whatif_view::whatif_view_ui(self, ui),
                View::Derive => crate::derive_view::derive_view_ui(self, ui),
                View::Motor => crate::motor_view::motor_view_ui(self, ui),
                View::Sysid => crate::sysid_view::sysid_view_ui(self, ui),
            }
        });
        self.ready = self.results.count > 0;
    }

    fn notices_ui(&mut self, ui: &mut egui::Ui) {
        let mut dismiss = None;
        for (i, n) in self.notices.iter().enumerate() {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(
                    egui::Color32::from_rgb(230, 160, 40),
                    format!("Notice: {n}"),
                );
                if ui.small_button("dismiss").clicked() {
                    dismiss = Some(i);
                }
            });
        }
        if let Some(i) = dismiss {
            self.notices.remove(i);
        }
        if let Some(e) = &self.results.error {
            ui.colored_label(
                egui::Color32::from_rgb(220, 60, 60),
                format!("Cannot compute: {e}"),
            );
        }
    }

    /// Freezes the current scenario as baseline A.
    pub fn freeze_baseline(&mut self) {
        let Some(analysis) = self.results.analysis.clone() else {
            self.notices
                .push("Nothing to freeze: the current scenario cannot be analysed.".to_owned());
            return;
        };
        self.baseline = Some(Baseline {
            scenario: self.persisted.scenario.clone(),
            analysis,
            plot: baseline_plot(&self.persisted.scenario),
        });
    }

    /// Pushes the derivation's k1..k4 and m1..m3 into the parameters (c1 kept); undoable.
    pub fn apply_derivation(&mut self) -> Result<(), String> {
        let Some(Ok(d)) = self.results.analysis.as_ref().map(|a| a.derivation.clone()) else {
            return Err("the derivation has no result to apply".to_owned());
        };
        let mut p = d.parameters;
        p.c1_n_s_per_m = self.persisted.scenario.parameters.c1_n_s_per_m;
        p.validate().map_err(|e| e.to_string())?;
        self.undo.push(self.persisted.scenario.parameters);
        self.set_parameters(p);
        Ok(())
    }

    /// Undoes the last "apply to model".
    pub fn undo_apply(&mut self) {
        if let Some(p) = self.undo.pop() {
            self.set_parameters(p);
        }
    }

    /// Sets the what-if settings (validated by the sweep itself when it runs).
    pub fn set_whatif(&mut self, w: crate::state::WhatIf) {
        self.persisted.whatif = w;
        self.mark_changed();
    }

    fn advance_playback(&mut self, ctx: &egui::Context) {
        let t_end = self.persisted.scenario.simulation.t_end_s;
        if self.playback.playing && self.playback.motion != StackMotion::Time {
            // Any mode or frequency is shown at 0.7 cycles per second, so 470 Hz is watchable.
            let dt = f64::from(ctx.input(|i| i.stable_dt)).min(0.1);
            self.playback.phase_rad = (self.playback.phase_rad
                + dt * 2.0 * std::f64::consts::PI * 0.7)
                % (2.0 * std::f64::consts::PI);
            ctx.request_repaint();
        } else if self.playback.playing {
            let dt = f64::from(ctx.input(|i| i.stable_dt)).min(0.1);
            self.playback.t_s += dt * self.playback.speed;
            if self.playback.t_s > t_end {
                self.playback.t_s = 0.0;
            }
            ctx.request_repaint();
        }
        self.playback.t_s = self.playback.t_s.clamp(0.0, t_end);
    }
}

/// Every time-plot channel of a scenario (energies included), computed once when it is frozen.
fn baseline_plot(s: &Scenario) -> crate::time_view::PlotData {
    let all = crate::state::PlotToggles {
        velocities: true,
        accelerations: true,
        forces: true,
        energies: true,
    };
    Simulator::new(
        &s.parameters,
        &s.input,
        &s.initial,
        &s.simulation,
        EnergyTracking::On,
    )
    .and_then(|sim| sim.run_collect())
    .map(|series| crate::time_view::PlotData::new(&s.parameters, &series, all))
    .unwrap_or_default()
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
