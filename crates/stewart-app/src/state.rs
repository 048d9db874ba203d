//! What the app remembers between visits (scenario, view, units, plot toggles), and the views.

use serde::{Deserialize, Serialize};
use stewart_model::scenario::Scenario;

use crate::units::Units;

/// The views, with the names used by `#view=NAME`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// Time response.
    #[default]
    Time,
    /// Mode shapes.
    Modes,
    /// Frequency response.
    Frf,
    /// The k4 what-if.
    Whatif,
    /// The paper's derivation.
    Derive,
    /// The motor transfer function.
    Motor,
    /// System identification.
    Sysid,
}

impl View {
    /// All views in menu order.
    pub const ALL: [Self; 7] = [
        Self::Time,
        Self::Modes,
        Self::Frf,
        Self::Whatif,
        Self::Derive,
        Self::Motor,
        Self::Sysid,
    ];

    /// The `#view=` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Time => "time",
            Self::Modes => "modes",
            Self::Frf => "frf",
            Self::Whatif => "whatif",
            Self::Derive => "derive",
            Self::Motor => "motor",
            Self::Sysid => "sysid",
        }
    }

    /// The tab title.
    pub fn title(self) -> &'static str {
        match self {
            Self::Time => "Time response",
            Self::Modes => "Modes",
            Self::Frf => "Frequency response",
            Self::Whatif => "What-if",
            Self::Derive => "Derivation",
            Self::Motor => "Motor",
            Self::Sysid => "System ID",
        }
    }

    /// Parses a `#view=` name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

/// Which extra plots the time view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct PlotToggles {
    /// v1, v2, v3.
    pub velocities: bool,
    /// a1, a2, a3.
    pub accelerations: bool,
    /// Forces in k1..k4, c1 and the base reaction.
    pub forces: bool,
    /// Energies and the balance.
    pub energies: bool,
}

/// The what-if sweep's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WhatIf {
    /// The parameter swept (k4 by default: the coil spring is the adjustable component).
    pub parameter: stewart_model::ParamName,
    /// First value [SI].
    pub from: f64,
    /// Last value [SI].
    pub to: f64,
    /// Number of values (log spaced).
    pub points: usize,
}

impl Default for WhatIf {
    fn default() -> Self {
        Self {
            parameter: stewart_model::ParamName::K4,
            from: 1e3,
            to: 1e7,
            points: 16,
        }
    }
}

/// Everything saved in the browser's storage on every change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Persisted {
    /// The scenario, the same document as the CLI's `--scenario`.
    pub scenario: Scenario,
    /// The open view.
    pub view: View,
    /// SI or US customary.
    pub units: Units,
    /// Extra time plots.
    pub toggles: PlotToggles,
    /// The what-if sweep.
    pub whatif: WhatIf,
    /// Frequency response magnitudes in dB rather than m/N.
    pub frf_db: bool,
    /// The system identification settings (chirp test, estimate, fit).
    pub sysid: stewart_model::sysid::SysidSettings,
}

impl Default for Persisted {
    fn default() -> Self {
        Self {
            scenario: Scenario::default(),
            view: View::Time,
            units: Units::Si,
            toggles: PlotToggles::default(),
            whatif: WhatIf::default(),
            frf_db: false,
            sysid: stewart_model::sysid::SysidSettings::default(),
        }
    }
}

/// The storage key.
pub const STORAGE_KEY: &str = "stewart_dock_state_v1";

impl Persisted {
    /// Reads a stored state; a corrupt or invalid one is an error (the caller falls back to defaults).
    pub fn from_storage_text(text: &str) -> Result<Self, String> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let scenario_text = value
            .get("scenario")
            .map(ToString::to_string)
            .unwrap_or_else(|| "{}".to_owned());
        let scenario = Scenario::from_json(&scenario_text).map_err(|e| e.to_string())?;
        let mut state: Self = serde_json::from_value(value).map_err(|e| e.to_string())?;
        state.scenario = scenario;
        Ok(state)
    }

    /// The text stored.
    pub fn to_storage_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}
