//! The model's parameters (m1..m3, k1..k4, c1) with the paper's values as defaults, and their validation.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::names::Named;
use crate::numfmt::format_value;

/// Smallest non-zero stiffness or damping accepted, and smallest mass (SI units).
pub const MIN_MAGNITUDE: f64 = 1e-6;
/// Largest stiffness, damping or mass accepted (SI units).
pub const MAX_MAGNITUDE: f64 = 1e13;

/// c1 is not given by the paper (it must be found by experiment): this default is an assumption.
pub const ASSUMED_C1_N_S_PER_M: f64 = 1e4;

/// The seven parameters of the three-mass model, in SI units.
///
/// `m1 x1'' + c1 x1' + k1 x1 + k2 (x1 - x2) = Fa`,
/// `m2 x2'' + k2 (x2 - x1) + k3 (x2 - x3) = 0`,
/// `m3 x3'' + k3 (x3 - x2) + k4 x3 = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Parameters {
    /// Mass of the actuators, platform and force-moment sensors [kg].
    #[serde(rename = "m1")]
    pub m1_kg: f64,
    /// Mass of the load ring, short and long I-beams [kg].
    #[serde(rename = "m2")]
    pub m2_kg: f64,
    /// Mass of the crossbeam plus a third of the coil spring [kg].
    #[serde(rename = "m3")]
    pub m3_kg: f64,
    /// Lumped stiffness of the six actuators, ground to m1 [N/m].
    #[serde(rename = "k1")]
    pub k1_n_per_m: f64,
    /// Vertical stiffness of the three force-moment sensors, m1 to m2 [N/m].
    #[serde(rename = "k2")]
    pub k2_n_per_m: f64,
    /// Bending stiffness of the crossbeam, m2 to m3 [N/m].
    #[serde(rename = "k3")]
    pub k3_n_per_m: f64,
    /// Coil spring stiffness, m3 to the fixed frame [N/m].
    #[serde(rename = "k4")]
    pub k4_n_per_m: f64,
    /// Viscous damping of the ball joints and lead screws, ground to m1 [N s/m] (assumed).
    #[serde(rename = "c1")]
    pub c1_n_s_per_m: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Self::paper()
    }
}

impl Parameters {
    /// The paper's values (Sections III-IV), with the assumed c1.
    pub const fn paper() -> Self {
        Self {
            m1_kg: 2167.079,
            m2_kg: 221.42487,
            m3_kg: 9.023637933,
            k1_n_per_m: 1.667e6,
            k2_n_per_m: 3.6e8,
            k3_n_per_m: 7.5037e7,
            k4_n_per_m: 50_787.0,
            c1_n_s_per_m: ASSUMED_C1_N_S_PER_M,
        }
    }

    /// The value of one parameter.
    pub fn get(&self, name: ParamName) -> f64 {
        match name {
            ParamName::M1 => self.m1_kg,
            ParamName::M2 => self.m2_kg,
            ParamName::M3 => self.m3_kg,
            ParamName::K1 => self.k1_n_per_m,
            ParamName::K2 => self.k2_n_per_m,
            ParamName::K3 => self.k3_n_per_m,
            ParamName::K4 => self.k4_n_per_m,
            ParamName::C1 => self.c1_n_s_per_m,
        }
    }

    /// A mutable reference to one parameter.
    pub fn get_mut(&mut self, name: ParamName) -> &mut f64 {
        match name {
            ParamName::M1 => &mut self.m1_kg,
            ParamName::M2 => &mut self.m2_kg,
            ParamName::M3 => &mut self.m3_kg,
            ParamName::K1 => &mut self.k1_n_per_m,
            ParamName::K2 => &mut self.k2_n_per_m,
            ParamName::K3 => &mut self.k3_n_per_m,
            ParamName::K4 => &mut self.k4_n_per_m,
            ParamName::C1 => &mut self.c1_n_s_per_m,
        }
    }

    /// A copy with one parameter changed, validated; `self` is untouched on error.
    pub fn with(&self, name: ParamName, value: f64) -> Result<Self, ModelError> {
        name.check(value)?;
        let mut next = *self;
        *next.get_mut(name) = value;
        next.validate()?;
        Ok(next)
    }

    /// Checks every field's range and that the system can be solved (every mass tied to the ground).
    pub fn validate(&self) -> Result<(), ModelError> {
        for name in ParamName::ALL {
            name.check(self.get(name))?;
        }
        // The static problem K x = F has a unique solution iff every mass is connected to the
        // ground through springs: ground -k1- m1 -k2- m2 -k3- m3 -k4- frame.
        let k = [
            self.k1_n_per_m,
            self.k2_n_per_m,
            self.k3_n_per_m,
            self.k4_n_per_m,
        ];
        let grounded_from_below = [
            k[0] > 0.0,
            k[0] > 0.0 && k[1] > 0.0,
            k[0] > 0.0 && k[1] > 0.0 && k[2] > 0.0,
        ];
        let grounded_from_above = [
            k[3] > 0.0 && k[2] > 0.0 && k[1] > 0.0,
            k[3] > 0.0 && k[2] > 0.0,
            k[3] > 0.0,
        ];
        for i in 0..3 {
            if !(grounded_from_below[i] || grounded_from_above[i]) {
                return Err(ModelError::Unsolvable(format!(
                    "m{} is not tied to the ground or the frame by any chain of non-zero springs (check k1..k4)",
                    i + 1
                )));
            }
        }
        Ok(())
    }
}

/// The names of the seven parameters, as used in JSON, the CLI's `--set` and the app.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamName {
    /// m1 [kg]
    M1,
    /// m2 [kg]
    M2,
    /// m3 [kg]
    M3,
    /// k1 [N/m]
    K1,
    /// k2 [N/m]
    K2,
    /// k3 [N/m]
    K3,
    /// k4 [N/m]
    K4,
    /// c1 [N s/m]
    C1,
}

/// What kind of quantity a parameter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A mass in kg.
    Mass,
    /// A stiffness in N/m.
    Stiffness,
    /// A viscous damping in N s/m.
    Damping,
}

impl ParamName {
    /// All seven, in the order m1, m2, m3, k1, k2, k3, k4, c1.
    pub const ALL: [Self; 8] = [
        Self::M1,
        Self::M2,
        Self::M3,
        Self::K1,
        Self::K2,
        Self::K3,
        Self::K4,
        Self::C1,
    ];

    /// The short name (`m1`, `k4`, `c1` ...).
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::M1 => "m1",
            Self::M2 => "m2",
            Self::M3 => "m3",
            Self::K1 => "k1",
            Self::K2 => "k2",
            Self::K3 => "k3",
            Self::K4 => "k4",
            Self::C1 => "c1",
        }
    }

    /// Mass, stiffness or damping.
    pub const fn kind(self) -> ParamKind {
        match self {
            Self::M1 | Self::M2 | Self::M3 => ParamKind::Mass,
            Self::K1 | Self::K2 | Self::K3 | Self::K4 => ParamKind::Stiffness,
            Self::C1 => ParamKind::Damping,
        }
    }

    /// The SI unit.
    pub const fn unit(self) -> &'static str {
        match self.kind() {
            ParamKind::Mass => "kg",
            ParamKind::Stiffness => "N/m",
            ParamKind::Damping => "N s/m",
        }
    }

    /// What the parameter is physically (the paper's Table I).
    pub const fn description(self) -> &'static str {
        match self {
            Self::M1 => "Combined mass of actuators, platform, and force-moment sensors.",
            Self::M2 => "Combined mass of load ring, short I-beam, and long I-beam.",
            Self::M3 => {
                "Combined mass of crossbeam and coil spring (a third of the spring's mass)."
            }
            Self::K1 => {
                "Combined lumped stiffness of the six actuators (bending and compression), ground to m1."
            }
            Self::K2 => "Vertical stiffness of the three force-moment sensors, m1 to m2.",
            Self::K3 => "Lumped bending stiffness of the crossbeam, m2 to m3.",
            Self::K4 => "Coil spring stiffness, m3 to the fixed frame (the adjustable component).",
            Self::C1 => {
                "Combined viscous damping of the upper and lower ball joints and lead screw. Not given by the paper: the default 1e4 N s/m is an assumption."
            }
        }
    }

    /// What it is, in a few words (a screen reader says them after the name).
    pub const fn noun(self) -> &'static str {
        match self {
            Self::M1 => "mass of actuators, platform and force sensors",
            Self::M2 => "mass of load ring and I-beams",
            Self::M3 => "mass of crossbeam and a third of the coil spring",
            Self::K1 => "actuator stiffness, ground to m1",
            Self::K2 => "force sensor stiffness, m1 to m2",
            Self::K3 => "crossbeam stiffness, m2 to m3",
            Self::K4 => "coil spring stiffness",
            Self::C1 => "joint damping, an assumed value",
        }
    }

    /// The paper's value (c1: the assumed default).
    pub fn paper_value(self) -> f64 {
        Parameters::paper().get(self)
    }

    /// The allowed range in words.
    pub fn allowed(self) -> String {
        match self.kind() {
            ParamKind::Mass => format!(
                "a finite mass from {} to {} kg",
                format_value(MIN_MAGNITUDE),
                format_value(MAX_MAGNITUDE)
            ),
            ParamKind::Stiffness | ParamKind::Damping => format!(
                "0 or a finite value from {} to {} {}",
                format_value(MIN_MAGNITUDE),
                format_value(MAX_MAGNITUDE),
                self.unit()
            ),
        }
    }

    /// Checks one value against this parameter's range.
    pub fn check(self, value: f64) -> Result<f64, ModelError> {
        let in_band = value.is_finite() && (MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&value);
        let ok = match self.kind() {
            ParamKind::Mass => in_band,
            ParamKind::Stiffness | ParamKind::Damping => in_band || value == 0.0,
        };
        if ok {
            Ok(value)
        } else {
            Err(ModelError::out_of_range(
                self.as_str(),
                value,
                self.allowed(),
            ))
        }
    }
}

impl Named for ParamName {
    const KIND: &'static str = "parameter";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }
}

impl std::fmt::Display for ParamName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values_validate() {
        assert_eq!(Parameters::paper().validate(), Ok(()));
    }

    #[test]
    fn bad_values_are_rejected_with_the_field_name() {
        let p = Parameters::paper();
        for (name, bad) in [
            (ParamName::M1, -1.0),
            (ParamName::M2, 0.0),
            (ParamName::K4, f64::NAN),
            (ParamName::C1, -3.0),
            (ParamName::K1, 1e14),
            (ParamName::K3, 1e-9),
        ] {
            let err = p
                .with(name, bad)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(err.starts_with(name.as_str()), "{err}");
        }
    }

    #[test]
    fn ungrounded_systems_are_rejected() {
        let mut p = Parameters::paper();
        p.k1_n_per_m = 0.0;
        assert_eq!(p.validate(), Ok(()), "grounded through k4");
        p.k4_n_per_m = 0.0;
        assert!(matches!(p.validate(), Err(ModelError::Unsolvable(_))));
        let mut q = Parameters::paper();
        q.k3_n_per_m = 0.0;
        q.k4_n_per_m = 0.0;
        assert!(
            matches!(q.validate(), Err(ModelError::Unsolvable(_))),
            "m3 is free"
        );
    }
}
