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
    /// The docking test and what the facility does to it.
    Docking,
    /// Calibrating the model to a measured test.
    Calibrate,
}

impl View {
    /// All views in menu order.
    pub const ALL: [Self; 9] = [
        Self::Time,
        Self::Modes,
        Self::Frf,
        Self::Whatif,
        Self::Derive,
        Self::Motor,
        Self::Sysid,
        Self::Docking,
        Self::Calibrate,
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
            Self::Docking => "docking",
            Self::Calibrate => "calibrate",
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
            Self::Docking => "Docking",
            Self::Calibrate => "Calibrate",
        }
    }
}

impl stewart_model::names::Named for View {
    const KIND: &'static str = "view";
    const ALL: &'static [Self] = &View::ALL;

    fn name(self) -> &'static str {
        View::name(self)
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

/// What the docking view's map shows in colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapQuantity {
    /// Emulated minus ideal restitution.
    #[default]
    RestitutionError,
    /// The emulated restitution.
    Restitution,
    /// Emulated over ideal peak contact force.
    PeakForceRatio,
}

impl MapQuantity {
    /// All, in menu order.
    pub const ALL: [Self; 3] = [
        Self::RestitutionError,
        Self::Restitution,
        Self::PeakForceRatio,
    ];

    /// The menu label.
    pub fn label(self) -> &'static str {
        match self {
            Self::RestitutionError => "restitution error (emulated - ideal)",
            Self::Restitution => "emulated restitution",
            Self::PeakForceRatio => "peak force ratio (emulated / ideal)",
        }
    }
}

/// The docking view's map settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DockingMapSettings {
    /// The x axis.
    pub x: stewart_model::docking::MapAxis,
    /// The y axis.
    pub y: stewart_model::docking::MapAxis,
    /// What the colours show.
    pub quantity: MapQuantity,
}

impl Default for DockingMapSettings {
    fn default() -> Self {
        use stewart_model::docking::{MapAxis, MapVariable};
        Self {
            x: MapAxis {
                variable: MapVariable::Delay,
                lo: 0.0,
                hi: 0.03,
                points: 41,
                log: false,
            },
            y: MapAxis {
                variable: MapVariable::ContactStiffness,
                lo: 1e4,
                hi: 1e6,
                points: 31,
                log: true,
            },
            quantity: MapQuantity::RestitutionError,
        }
    }
}

/// The docking view's dispersion choices: which inputs vary, how many samples, how drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct DispersionChoices {
    /// The IDSS closing rate, 0.05 to 0.10 m/s.
    pub closing_rate: bool,
    /// The contact's stiffness and damping +-30 % (assumed).
    pub contact: bool,
    /// The last calibration's estimates with their covariance.
    pub calibrated: bool,
    /// Samples.
    pub samples: usize,
    /// A scrambled Sobol sequence instead of pseudo-random points.
    pub sobol: bool,
    /// The seed.
    pub seed: u64,
    /// Which metric's histogram is shown (an index into the model's `METRICS`).
    pub metric: usize,
    /// First-order Sobol indices (pick-freeze: samples x (groups + 2) runs) instead of rank
    /// correlations.
    pub sobol_indices: bool,
    /// Each sample's loop stability verdict too.
    pub stability: bool,
    /// A capture envelope over the closing rate and the contact stiffness, this many points a
    /// side (0: none).
    pub envelope_points: usize,
}

/// The most points a side of the app's capture envelope.
pub const MAX_APP_ENVELOPE_POINTS: usize = 41;

impl Default for DispersionChoices {
    fn default() -> Self {
        Self {
            closing_rate: true,
            contact: true,
            calibrated: false,
            samples: 500,
            sobol: true,
            seed: 1,
            metric: 2,
            sobol_indices: false,
            stability: false,
            envelope_points: 0,
        }
    }
}

/// The most samples the app runs in one dispersion.
pub const MAX_APP_DISPERSION_SAMPLES: usize = 20_000;

/// The calibrate view's choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CalibrationChoices {
    /// The free parameters.
    pub free: Vec<stewart_model::ParamName>,
    /// Starting values that differ from the model's [SI].
    pub start_values: Vec<(stewart_model::ParamName, f64)>,
    /// Least-squares starts.
    pub starts: usize,
}

impl Default for CalibrationChoices {
    fn default() -> Self {
        Self {
            free: Self::default_free(),
            start_values: Vec::new(),
            starts: 1,
        }
    }
}

impl CalibrationChoices {
    /// The free parameters a new user starts with: c1 (what the paper says must be measured)
    /// and k4 (the adjustable coil spring).
    pub fn default_free() -> Vec<stewart_model::ParamName> {
        vec![stewart_model::ParamName::C1, stewart_model::ParamName::K4]
    }

    /// The starting model: the scenario's parameters with the chosen starting values.
    pub fn start(&self, model: &stewart_model::Parameters) -> stewart_model::Parameters {
        let mut p = *model;
        for (name, v) in &self.start_values {
            if self.free.contains(name) {
                *p.get_mut(*name) = *v;
            }
        }
        p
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
    /// The docking view's map settings.
    pub docking_map: DockingMapSettings,
    /// The calibrate view's choices.
    pub calibration: CalibrationChoices,
    /// The docking view's dispersion choices.
    pub dispersion: DispersionChoices,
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
            docking_map: DockingMapSettings::default(),
            calibration: CalibrationChoices::default(),
            dispersion: DispersionChoices::default(),
        }
    }
}

/// The storage key.
pub const STORAGE_KEY: &str = "stewart_dock_state_v1";
/// The storage key that marks a visitor who has seen (and closed) the start screen.
pub const WELCOME_KEY: &str = "stewart_dock_welcome_seen";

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

    /// The end of the shared timeline [s]: the docking run's in the docking view, else the
    /// time response's.
    pub fn timeline_end_s(&self) -> f64 {
        if self.view == View::Docking {
            self.scenario.docking.t_end_s
        } else {
            self.scenario.simulation.t_end_s
        }
    }

    /// The text stored.
    pub fn to_storage_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}
