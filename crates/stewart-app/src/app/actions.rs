//! The sessions' actions: run the identification and the calibration, apply a calibration to the
//! model, make a practice experiment, save a figure. A failed action keeps what is shown and says why.

use stewart_model::calibrate::CalibrationSettings;
use stewart_model::sysid::Session;

use super::StewartApp;
use crate::command::{CalibrationCommand, SysidCommand};
use crate::sessions::calibration::{BROWSER_MAX_WORK, CalibrationSession, make_experiment};
use crate::sessions::sysid::{SysidRun, check_browser_size};

impl StewartApp {
    /// Saves a figure (a browser download, or a file natively) and keeps it as the last export.
    pub(super) fn save_figure(&mut self, e: crate::figure::Export) {
        use crate::figure::Format;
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

    /// Runs a calibrate view action; a failure keeps what is shown and says why.
    pub(super) fn calibration(&mut self, command: CalibrationCommand) {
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
                match &mut self.sessions.calibration {
                    Some(session) if session.data.len() * session.data.channels().len() * settings.starts * settings.free.len().max(1) > BROWSER_MAX_WORK => {
                        let n = session.data.len() * session.data.channels().len();
                        self.notice(format!("{n} measured values x {} starts x {} free parameters is more than the app fits at once ({BROWSER_MAX_WORK}, to keep the page responsive): fewer starts or free parameters, resample the record, or use `stewart calibrate`.", settings.starts, settings.free.len()));
                    }
                    Some(session) => session.run(&start, &settings),
                    None => self.notice("Load a measurement first (open a CSV, drop or paste one, or make an experiment).".to_owned()),
                }
            }
            CalibrationCommand::Apply => {
                let Some(session) = &self.sessions.calibration else {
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
                    self.sessions.calibration =
                        Some(CalibrationSession::new(name, data, Some(truth), &model));
                }
                Err(e) => self.notice(format!("The experiment was not made: {e}")),
            },
            CalibrationCommand::Reveal => {
                if let Some(s) = &mut self.sessions.calibration {
                    s.revealed = true;
                }
            }
            CalibrationCommand::Clear => self.sessions.calibration = None,
            CalibrationCommand::OpenFile => {
                if let Err(e) = crate::platform::open_file_picker() {
                    self.notice(e);
                }
            }
        }
    }

    /// Runs an identification action; a failed one keeps the run shown (if any) and says why.
    pub(super) fn sysid(&mut self, command: SysidCommand) {
        let settings = &self.persisted.sysid;
        match command {
            SysidCommand::Run => {
                let run = check_browser_size(settings)
                    .and_then(|()| Session::simulate(settings).map_err(|e| e.to_string()))
                    .map(|s| SysidRun::new(s, settings));
                match run {
                    Ok(r) => self.sessions.sysid = Some(Ok(r)),
                    Err(e) => {
                        if self.sessions.sysid.is_none() {
                            self.sessions.sysid = Some(Err(e.clone()));
                        }
                        self.notice(format!("The chirp test did not run: {e}"));
                    }
                }
            }
            SysidCommand::Reestimate => {
                if let Some(Ok(run)) = &self.sessions.sysid {
                    match run.reestimate(settings) {
                        Ok(r) => self.sessions.sysid = Some(Ok(r)),
                        Err(e) => self.notice(format!("The estimate was not redone: {e}")),
                    }
                }
            }
            SysidCommand::Refit => {
                if let Some(Ok(run)) = &mut self.sessions.sysid {
                    run.refit(settings);
                }
            }
            SysidCommand::OrderScan => {
                if let Some(Ok(run)) = &mut self.sessions.sysid
                    && let Some(fit) = run.fitted()
                {
                    run.scan = Some(Session::order_scan(fit, 8));
                }
            }
        }
    }
}
