//! The versioned JSON scenario (everything a user can set) and its URL-fragment encoding.

use base64::Engine as _;
use serde::{Deserialize, Serialize};

use crate::derivation::DerivationInputs;
use crate::docking::DockingSettings;
use crate::error::ModelError;
use crate::input::InputSignal;
use crate::params::{ParamName, Parameters};
use crate::simulation::{InitialConditions, SimulationSettings};

/// The scenario format version this build reads and writes.
pub const SCENARIO_VERSION: u32 = 1;
/// Largest scenario document accepted [bytes].
pub const MAX_SCENARIO_BYTES: usize = 16 * 1024 * 1024;
/// Longest parameter source text [bytes].
pub const MAX_SOURCE_BYTES: usize = 300;
/// Largest URL fragment accepted [bytes].
pub const MAX_FRAGMENT_BYTES: usize = 256 * 1024;

/// Everything a user can set, as one document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Format version; must be [`SCENARIO_VERSION`].
    pub version: u32,
    /// A short name.
    pub name: String,
    /// What the scenario shows.
    pub description: String,
    /// m1..m3, k1..k4, c1 in SI units.
    pub parameters: Parameters,
    /// The inputs of the paper's derivation.
    pub derivation: DerivationInputs,
    /// The input force.
    pub input: InputSignal,
    /// Initial displacements and velocities.
    pub initial: InitialConditions,
    /// Time span and step.
    pub simulation: SimulationSettings,
    /// The docking test (vehicle, contact, facility); missing = the defaults.
    pub docking: DockingSettings,
    /// Where a parameter's value came from when it is neither the paper's nor the default
    /// assumption, by parameter name (`"c1": "calibrated from test.csv (least squares ...)"`).
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub sources: std::collections::BTreeMap<ParamName, String>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            version: SCENARIO_VERSION,
            name: "Paper default".to_owned(),
            description: "The paper's parameters with the assumed c1 = 1e4 N s/m, a 1 kN step."
                .to_owned(),
            parameters: Parameters::paper(),
            derivation: DerivationInputs::paper(),
            input: InputSignal::default(),
            initial: InitialConditions::default(),
            simulation: SimulationSettings::default(),
            docking: DockingSettings::default(),
            sources: std::collections::BTreeMap::new(),
        }
    }
}

impl Scenario {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.version != SCENARIO_VERSION {
            return Err(ModelError::out_of_range(
                "version",
                f64::from(self.version),
                format!("{SCENARIO_VERSION} (the only version this build reads)"),
            ));
        }
        self.parameters.validate()?;
        self.derivation.validate()?;
        self.input.validate()?;
        self.initial.validate()?;
        self.simulation.validate()?;
        self.docking.validate()?;
        for (name, text) in &self.sources {
            if text.len() > MAX_SOURCE_BYTES || text.chars().any(char::is_control) {
                return Err(ModelError::parse(
                    format!("sources.{name}"),
                    format!("a one-line text of at most {MAX_SOURCE_BYTES} bytes"),
                ));
            }
        }
        Ok(())
    }

    /// Where `name`'s value came from, if the scenario records it.
    pub fn source_of(&self, name: ParamName) -> Option<&str> {
        self.sources.get(&name).map(String::as_str)
    }

    /// Parses and validates a JSON document; missing fields take their defaults.
    pub fn from_json(text: &str) -> Result<Self, ModelError> {
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(ModelError::TooLarge {
                what: "scenario size".to_owned(),
                requested: format!("{} bytes", text.len()),
                limit: format!("{MAX_SCENARIO_BYTES} bytes"),
            });
        }
        // Check the version first, so an unknown version is reported as such.
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| ModelError::parse("scenario JSON", e.to_string()))?;
        if !value.is_object() {
            return Err(ModelError::parse(
                "scenario JSON",
                "expected an object { ... }",
            ));
        }
        if let Some(v) = value.get("version") {
            match v.as_u64() {
                Some(n) if n == u64::from(SCENARIO_VERSION) => {}
                _ => {
                    return Err(ModelError::parse(
                        "scenario JSON",
                        format!("unknown version {v}: this build reads version {SCENARIO_VERSION}"),
                    ));
                }
            }
        }
        let raw_input = value.get("input").cloned();
        let scenario: Self = serde_path_to_error::deserialize(value).map_err(|e| {
            let mut path = e.path().to_string();
            let inner = e.into_inner().to_string();
            // serde reads an internally tagged enum (the input) as a whole: find the field.
            if path == "input"
                && let Some(field) = input_field_at_fault(&raw_input)
            {
                path = format!("input.{field}");
            }
            if path == "." || path.is_empty() {
                ModelError::parse("scenario JSON", inner)
            } else {
                ModelError::parse("scenario JSON", format!("{path}: {inner}"))
            }
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The document as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The URL fragment that opens the app on this scenario: `#scenario=<base64url JSON>[&view=NAME]`.
    pub fn to_fragment(&self, view: Option<&str>) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        let encoded = base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(json.as_bytes());
        match view {
            Some(v) => format!("#scenario={encoded}&view={v}"),
            None => format!("#scenario={encoded}"),
        }
    }
}

/// The field of an input object whose value does not read for its kind (a null, a string or a
/// list where a number belongs, an unknown sweep, ...): what serde cannot say of an internally
/// tagged enum.
fn input_field_at_fault(input: &Option<serde_json::Value>) -> Option<String> {
    use crate::input::{ChirpSweep, InputSignal};
    let object = input.as_ref()?.as_object()?;
    let template = match object.get("kind")?.as_str()? {
        "step" => InputSignal::Step { amplitude_n: 1.0 },
        "impulse" => InputSignal::Impulse { impulse_n_s: 1.0 },
        "ramp" => InputSignal::Ramp { rate_n_per_s: 1.0 },
        "sine" => InputSignal::Sine {
            amplitude_n: 1.0,
            frequency_hz: 1.0,
        },
        "chirp" => InputSignal::Chirp {
            amplitude_n: 1.0,
            f0_hz: 1.0,
            f1_hz: 2.0,
            duration_s: 1.0,
            sweep: ChirpSweep::Linear,
        },
        "pulse" => InputSignal::Pulse {
            peak_n: 1.0,
            duration_s: 1.0,
        },
        "table" => InputSignal::Table {
            t_s: vec![0.0],
            fa_n: vec![0.0],
        },
        _ => return None,
    };
    let template = serde_json::to_value(template).ok()?;
    // The template with one of the given fields in it: the first that does not read is the
    // field at fault (a wrong shape, or a name outside an enumeration such as the sweep's).
    template.as_object()?.keys().find_map(|k| {
        let given = object.get(k)?;
        let mut probe = template.clone();
        probe[k.as_str()] = given.clone();
        serde_json::from_value::<InputSignal>(probe)
            .is_err()
            .then(|| k.clone())
    })
}

/// What a URL fragment asks for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fragment {
    /// The scenario, if the fragment carries one.
    pub scenario: Option<Scenario>,
    /// The view name, if given.
    pub view: Option<String>,
    /// A lesson step (1-based), if given.
    pub lesson: Option<usize>,
}

/// Parses `#scenario=...&view=...&lesson=N` (each part optional). Never panics; bad input is an error.
pub fn parse_fragment(fragment: &str) -> Result<Fragment, ModelError> {
    if fragment.len() > MAX_FRAGMENT_BYTES {
        return Err(ModelError::TooLarge {
            what: "URL fragment".to_owned(),
            requested: format!("{} bytes", fragment.len()),
            limit: format!("{MAX_FRAGMENT_BYTES} bytes"),
        });
    }
    let body = fragment.strip_prefix('#').unwrap_or(fragment);
    let mut out = Fragment::default();
    for part in body.split('&').filter(|p| !p.is_empty()) {
        let (key, value) = part.split_once('=').unwrap_or((part, ""));
        match key {
            "scenario" => {
                let bytes = base64::engine::general_purpose::URL_SAFE_NO_PAD
                    .decode(value.trim_end_matches('=').as_bytes())
                    .map_err(|e| {
                        ModelError::parse("URL fragment", format!("scenario is not base64url: {e}"))
                    })?;
                let text = String::from_utf8(bytes)
                    .map_err(|_| ModelError::parse("URL fragment", "scenario is not UTF-8 text"))?;
                out.scenario = Some(Scenario::from_json(&text)?);
            }
            "view" => {
                if value.is_empty()
                    || value.len() > 32
                    || !value.chars().all(|c| c.is_ascii_alphanumeric())
                {
                    return Err(ModelError::parse(
                        "URL fragment",
                        "view must be a short name such as time or modes",
                    ));
                }
                out.view = Some(value.to_owned());
            }
            "lesson" => match value.parse::<usize>() {
                Ok(n) if (1..=99).contains(&n) && value.len() <= 2 => out.lesson = Some(n),
                _ => {
                    return Err(ModelError::parse(
                        "URL fragment",
                        "lesson must be a step number such as 1",
                    ));
                }
            },
            other => {
                return Err(ModelError::parse(
                    "URL fragment",
                    format!(
                        "unknown key '{}': expected scenario, view or lesson",
                        other.chars().take(32).collect::<String>()
                    ),
                ));
            }
        }
    }
    Ok(out)
}
