//! What a view gets each frame: shared references to everything it may read, and the queue for
//! the commands it sends. Views never see the app itself.

use stewart_model::scenario::Scenario;

use crate::command::{AppCommand, Playback};
use crate::derived::Derived;
use crate::sessions::{Baseline, Sessions};
use crate::state::Persisted;
use crate::units::Units;

/// The read-only state of one frame and the command queue.
pub struct ViewCtx<'a> {
    /// What is saved and shared.
    pub persisted: &'a Persisted,
    /// What follows from it.
    pub derived: &'a Derived,
    /// What the user started (baseline, identification, calibration, map).
    pub sessions: &'a Sessions,
    /// The animation and time cursor.
    pub playback: &'a Playback,
    /// The notices shown.
    pub notices: &'a [String],
    /// Whether "undo apply" has something to undo.
    pub can_undo: bool,
    /// Hide wall-clock figures (rendered snapshots must not depend on timing).
    pub hide_timing: bool,
    /// The open lesson step (0-based) and its text.
    pub lesson: Option<(usize, &'a str)>,
    /// Whether the start screen is open.
    pub welcome: bool,
    /// Whether the high-contrast theme is on.
    pub high_contrast: bool,
    commands: &'a mut Vec<AppCommand>,
}

impl<'a> ViewCtx<'a> {
    /// A context over the given state, queueing into `commands`.
    pub fn new(
        persisted: &'a Persisted,
        derived: &'a Derived,
        sessions: &'a Sessions,
        playback: &'a Playback,
        notices: &'a [String],
        commands: &'a mut Vec<AppCommand>,
    ) -> Self {
        Self {
            persisted,
            derived,
            sessions,
            playback,
            notices,
            can_undo: false,
            hide_timing: false,
            lesson: None,
            welcome: false,
            high_contrast: false,
            commands,
        }
    }

    /// Queues a command (applied after this frame's views have drawn).
    pub fn send(&mut self, command: AppCommand) {
        self.commands.push(command);
    }

    /// Queues a notice.
    pub fn notice(&mut self, text: impl Into<String>) {
        self.send(AppCommand::Notice(text.into()));
    }

    /// The current scenario.
    pub fn scenario(&self) -> &'a Scenario {
        &self.persisted.scenario
    }

    /// The display units.
    pub fn units(&self) -> Units {
        self.persisted.units
    }

    /// The end of the shared timeline [s] (the docking run's in the docking view).
    pub fn timeline_end_s(&self) -> f64 {
        self.persisted.timeline_end_s()
    }

    /// The parameter the open lesson step highlights.
    pub fn highlight(&self) -> Option<stewart_model::ParamName> {
        self.lesson
            .and_then(|(i, _)| crate::lessons::LESSONS.get(i))
            .and_then(|l| l.highlight)
    }

    /// The frozen baseline A, if any.
    pub fn baseline(&self) -> Option<&'a Baseline> {
        self.sessions.baseline.as_ref()
    }
}
