//! Opening what comes from outside: a link's fragment, and a dropped or pasted text (a scenario,
//! a force history or time series, identification data, a measurement to calibrate to).

use stewart_model::InputSignal;
use stewart_model::calibrate::Measurement;
use stewart_model::files::{FileKind, Hint, classify};
use stewart_model::scenario::{Scenario, parse_fragment};
use stewart_model::series_csv::SeriesTable;
use stewart_model::sysid::{InputKind, Session};

use super::StewartApp;
use crate::command::AppCommand;
use crate::sessions::calibration::CalibrationSession;
use crate::sessions::sysid::SysidRun;
use crate::state::View;

impl StewartApp {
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
                    match <View as stewart_model::names::Named>::find(&v) {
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
                self.sessions.calibration =
                    Some(CalibrationSession::new(what.to_owned(), data, None, &model));
                self.persisted.view = View::Calibrate;
                self.notice(msg);
            }
            Err(e) => self.notice(format!("{what} was not loaded: {e}")),
        }
    }

    /// Loads a dropped or pasted text: identification data, a time series or force history, or a
    /// scenario JSON; a bad one keeps what there was and says why, naming the line.
    pub(super) fn load_text(&mut self, what: &str, text: &str) {
        let hint = if self.persisted.view == View::Calibrate {
            Hint::Calibrating
        } else {
            Hint::None
        };
        match classify(text, hint) {
            FileKind::CalibrationRecord | FileKind::CalibrationResponse => {
                self.load_calibration(what, text);
            }
            FileKind::SysidRecords | FileKind::SysidResponse => {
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
                        self.sessions.sysid = Some(Ok(SysidRun::new(session, settings)));
                        self.notice(format!("{msg} (from {what})."));
                        self.persisted.view = View::Sysid;
                    }
                    Err(e) => self.notice(format!("{what} was not loaded: {e}")),
                }
            }
            FileKind::TimeSeries => {
                match SeriesTable::from_csv(text).and_then(|t| t.force_history()) {
                    Ok(input) => {
                        self.load_input(what, input, "the force history of the time series")
                    }
                    Err(e) => self.notice(format!("{what} was not loaded: {e}")),
                }
            }
            FileKind::Scenario => match Scenario::from_json(text) {
                Ok(s) => {
                    self.set_scenario(s);
                    self.notice(format!("Loaded the scenario from {what}."));
                }
                Err(e) => self.notice(format!("{what} was not loaded: {e}")),
            },
            FileKind::ForceHistory => match InputSignal::from_csv(text) {
                Ok(input) => self.load_input(what, input, "the force history"),
                Err(e) => self.notice(format!("{what} was not loaded: {e}")),
            },
        }
    }

    /// Puts a loaded force history into the scenario (validated first).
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
}
