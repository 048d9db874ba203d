//! The command handler: `apply` is the only writer of the persisted state and the sessions.

use stewart_model::Parameters;
use stewart_model::scenario::Scenario;

use super::StewartApp;
use crate::command::AppCommand;
use crate::sessions::Baseline;
use crate::sessions::map::MapState;
use crate::state::View;

impl StewartApp {
    /// The command handler: the only writer of the persisted state and the sessions. Returns
    /// whether any command was applied (the frame is then drawn again).
    pub(super) fn apply(&mut self, commands: impl IntoIterator<Item = AppCommand>) -> bool {
        let mut any = false;
        for command in commands {
            self.apply_one(command);
            any = true;
        }
        any
    }

    /// Adds a notice (not twice in a row).
    pub(super) fn notice(&mut self, text: String) {
        if self.notices.last() != Some(&text) {
            self.notices.push(text);
        }
    }

    /// Applies one command; a rejected one leaves the state and says why.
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
                }
                Err(e) => self.notice(format!("Derivation input not applied: {e}")),
            },
            AppCommand::SetView(view) => {
                let was = self.persisted.view;
                self.persisted.view = view;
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
                    self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
                }
                Err(e) => self.notice(format!("Not applied: {e}")),
            },
            AppCommand::SetDockingMap(m) => {
                self.persisted.docking_map = m;
            }
            AppCommand::RunDockingMap(true) => {
                let p = &self.persisted;
                match MapState::start(&p.scenario.parameters, &p.scenario.docking, &p.docking_map) {
                    Ok(m) => {
                        self.sessions.docking_map = Some(m);
                        self.start_on_workers();
                    }
                    Err(e) => self.notice(format!("The map was not started: {e}")),
                }
            }
            AppCommand::RunDockingMap(false) => {
                if let Some(m) = &mut self.sessions.docking_map
                    && !m.done
                {
                    self.sessions.docking_map = None;
                }
            }
            AppCommand::SetDispersion(c) => {
                self.persisted.dispersion = c;
            }
            AppCommand::RunDispersion(true) => {
                let p = &self.persisted;
                let report = self
                    .sessions
                    .calibration
                    .as_ref()
                    .and_then(|c| c.run.as_ref())
                    .and_then(|r| r.as_ref().ok())
                    .map(|r| &r.report);
                match crate::sessions::dispersion::DispersionState::start(
                    &p.scenario.parameters,
                    &p.scenario.docking,
                    &p.dispersion,
                    report,
                ) {
                    Ok(d) => {
                        self.sessions.dispersion = Some(d);
                        self.start_on_workers();
                    }
                    Err(e) => self.notice(format!("The dispersion was not started: {e}")),
                }
            }
            AppCommand::RunDispersion(false) => {
                if let Some(d) = &mut self.sessions.dispersion
                    && !d.done
                {
                    self.sessions.dispersion = None;
                }
            }
            AppCommand::LoadDispersionWorst => self.load_dispersion_worst(),
            AppCommand::SetUnits(units) => {
                self.persisted.units = units;
            }
            AppCommand::SetToggles(t) => {
                self.persisted.toggles = t;
            }
            AppCommand::SetWhatIf(w) => {
                self.persisted.whatif = w;
            }
            AppCommand::SetFrfDb(db) => {
                self.persisted.frf_db = db;
            }
            AppCommand::SetSysidSettings(s) => {
                self.persisted.sysid = *s;
            }
            AppCommand::Sysid(c) => self.sysid(c),
            AppCommand::SetPlayback(p) => {
                let t_end = self.timeline_end_s();
                self.playback = p;
                self.playback.t_s = self.playback.t_s.clamp(0.0, t_end);
            }
            AppCommand::FreezeBaseline => match &self.derived.analysis {
                Some(a) => {
                    self.sessions.baseline = Some(Baseline::freeze(&self.persisted.scenario, a));
                }
                None => self.notice(
                    "Nothing to freeze: the current scenario cannot be analysed.".to_owned(),
                ),
            },
            AppCommand::ClearBaseline => self.sessions.baseline = None,
            AppCommand::ApplyDerivation => self.apply_derivation(),
            AppCommand::UndoApply => {
                if let Some((p, sources)) = self.undo.pop() {
                    self.set_parameters(p);
                    self.persisted.scenario.sources = sources;
                }
            }
            AppCommand::SetCalibrationChoices(c) => {
                self.persisted.calibration = c;
            }
            AppCommand::Calibration(c) => self.calibration(c),
            AppCommand::HighContrast(on) => self.high_contrast = on,
            AppCommand::Welcome(open) => {
                if !open && self.welcome {
                    self.welcome_to_store = true;
                }
                self.welcome = open;
            }
            AppCommand::Lesson(None) => {
                self.lesson = None;
                if let Some(before) = self.before_lesson.take() {
                    self.persisted = before;
                    self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
                }
                crate::platform::set_location_fragment("#");
            }
            AppCommand::Lesson(Some(i)) => match crate::lessons::LESSONS.get(i) {
                Some(l) => {
                    if self.lesson.is_none() {
                        self.before_lesson = Some(self.persisted.clone());
                    }
                    self.set_scenario((l.scenario)());
                    self.apply_one(AppCommand::SetView(l.view));
                    self.lesson = Some(i);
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
                if i < self.notice_since.len() {
                    self.notice_since.remove(i);
                }
            }
        }
    }

    /// New parameters; a value that changes loses its recorded source (it is now the user's).
    pub(super) fn set_parameters(&mut self, p: Parameters) {
        let old = self.persisted.scenario.parameters;
        self.persisted
            .scenario
            .sources
            .retain(|name, _| old.get(*name) == p.get(*name));
        self.persisted.scenario.parameters = p;
    }

    /// The dispersion's worst case into the scenario: its inputs put in as one run, with the
    /// settings and model the dispersion started from.
    fn load_dispersion_worst(&mut self) {
        let Some(d) = &self.sessions.dispersion else {
            return;
        };
        let Some(w) = d.report.as_ref().and_then(|r| r.worst.as_ref()) else {
            return;
        };
        let values: Vec<(String, f64)> = w.inputs.iter().map(|(k, v)| (k.clone(), *v)).collect();
        match stewart_model::docking::dispersion::apply(&d.parameters, &d.settings, &values) {
            Ok((p, s)) => {
                self.set_parameters(p);
                self.persisted.scenario.docking = s;
                self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
            }
            Err(e) => self.notice(format!("The worst case was not loaded: {e}")),
        }
    }

    /// A new scenario (validated by the caller); the time cursor stays on the timeline.
    pub(super) fn set_scenario(&mut self, scenario: Scenario) {
        self.persisted.scenario = scenario;
        self.playback.t_s = self.playback.t_s.min(self.timeline_end_s());
    }

    /// Pushes the derivation's k1..k4 and m1..m3 into the parameters (c1 kept); undoable.
    fn apply_derivation(&mut self) {
        let Some(Ok(d)) = self.derived.analysis.as_ref().map(|a| &a.derivation) else {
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

    /// Remembers the parameters and their sources for "undo apply".
    pub(super) fn push_undo(&mut self) {
        let s = &self.persisted.scenario;
        self.undo.push((s.parameters, s.sources.clone()));
    }
}
