//! Every change a view may ask for. Views queue commands while they draw; the app applies them
//! after the frame's views have drawn (the only place that writes the persisted state).

use stewart_model::derivation::DerivationInputs;
use stewart_model::scenario::Scenario;
use stewart_model::sysid::SysidSettings;
use stewart_model::{ParamName, Parameters};

use crate::state::{DockingMapSettings, PlotToggles, View, WhatIf};
use crate::units::Units;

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

/// The animation of the stack and the shared time cursor (not saved).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    /// Playing or paused.
    pub playing: bool,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// The time cursor shared by the stack and the plots [s].
    pub t_s: f64,
    /// Displacement exaggeration [px per m]; None picks one so the largest motion is visible.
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

/// The identification view's actions (run on demand, never in the recompute).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SysidCommand {
    /// Run the simulated chirp test, estimate and fit.
    Run,
    /// Estimate again (new Welch settings) and fit.
    Reestimate,
    /// Fit again (new fit settings), same data.
    Refit,
    /// The model-order aid: the error against 1..=8 poles.
    OrderScan,
}

/// The calibrate view's actions (on demand, never in the recompute).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationCommand {
    /// Run the least squares on the loaded data.
    Run,
    /// Put the reported estimates into the model (undoable), with their source.
    Apply,
    /// Synthesise a practice experiment from hidden true values (this seed).
    MakeExperiment(u64),
    /// Show the hidden true values.
    Reveal,
    /// Forget the loaded data.
    Clear,
    /// Open the file picker (a browser file dialog).
    OpenFile,
}

/// A change requested by a view (or by the web handle, or a dropped file).
#[derive(Debug, Clone, PartialEq)]
pub enum AppCommand {
    /// One parameter [SI]; rejected with a notice if out of range.
    SetParameter(ParamName, f64),
    /// All parameters (validated again when applied).
    SetParameters(Parameters),
    /// A whole scenario (validated when applied; a notice if it is not valid).
    SetScenario(Box<Scenario>),
    /// The derivation's inputs.
    SetDerivationInputs(DerivationInputs),
    /// The open view.
    SetView(View),
    /// SI or US customary.
    SetUnits(Units),
    /// The time view's extra plots.
    SetToggles(PlotToggles),
    /// The what-if sweep.
    SetWhatIf(WhatIf),
    /// FRF magnitudes in dB.
    SetFrfDb(bool),
    /// The identification settings.
    SetSysidSettings(Box<SysidSettings>),
    /// An identification action.
    Sysid(SysidCommand),
    /// The docking test's settings (validated when applied; a notice if they are not valid).
    SetDocking(stewart_model::docking::DockingSettings),
    /// The docking map's axes and quantity.
    SetDockingMap(DockingMapSettings),
    /// Start computing the docking map (spread over frames), or stop it.
    RunDockingMap(bool),
    /// The dispersion's choices.
    SetDispersion(crate::state::DispersionChoices),
    /// Start the dispersion (spread over frames), or stop it.
    RunDispersion(bool),
    /// Load the dispersion's worst case into the scenario as one run.
    LoadDispersionWorst,
    /// The calibrate view's choices.
    SetCalibrationChoices(crate::state::CalibrationChoices),
    /// A calibrate view action.
    Calibration(CalibrationCommand),
    /// Open lesson step i (0-based), or close the lessons.
    Lesson(Option<usize>),
    /// Open (true) or close the start screen; closed, it is not shown on the next visit.
    Welcome(bool),
    /// The high-contrast theme on (true) or off.
    HighContrast(bool),
    /// The animation and the time cursor.
    SetPlayback(Playback),
    /// Freeze the current scenario as baseline A.
    FreezeBaseline,
    /// Drop baseline A.
    ClearBaseline,
    /// Push the derivation's k1..k4, m1..m3 into the parameters (undoable).
    ApplyDerivation,
    /// Undo the last "apply to model".
    UndoApply,
    /// A dropped or pasted text: a scenario JSON, a force history, a time series, or
    /// identification data (told apart by their content). `name` says where it came from.
    LoadText {
        /// "pasted text" or the file's name.
        name: String,
        /// The text.
        text: String,
    },
    /// Save a text file for the user (a browser download, or a file natively).
    Download {
        /// File name.
        filename: String,
        /// MIME type.
        mime: &'static str,
        /// Contents.
        text: String,
    },
    /// Save a plot as a figure or its data (from its "Export" menu).
    SaveFigure(Box<crate::figure::Export>),
    /// A one-line notice for the user.
    Notice(String),
    /// Dismiss notice i.
    DismissNotice(usize),
}
