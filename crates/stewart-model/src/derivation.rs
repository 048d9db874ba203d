//! The paper's Sections III-IV as a worked calculation: every stiffness and mass recomputed from
//! geometry and materials (12EI/L^3, 192EI/l^3, I-beam inertia by parallel axes, the 51.7 deg
//! actuator projection, series and parallel springs, the spring's effective mass m/3), each line
//! checked against the paper's printed numbers.

use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::PI;

use crate::error::{ModelError, check_positive, check_range};
use crate::params::Parameters;

/// Metres per inch.
pub const M_PER_IN: f64 = 0.0254;

/// How an inclined actuator's stiffness projects onto the vertical.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// The paper: `k_comp sin(theta)` and `k_bend cos(theta)`, combined in series.
    #[default]
    Paper,
    /// The standard inclined strut: `k_comp sin^2(theta) + k_bend cos^2(theta)`, in parallel.
    InclinedStrut,
}

/// Every input of the derivation, with the paper's values as defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DerivationInputs {
    /// Young's modulus of the actuator steel [Pa].
    pub steel_modulus_pa: f64,
    /// Diameter of the actuator's lead-screw cylinder [m].
    pub lead_screw_diameter_m: f64,
    /// Length of the lead-screw cylinder, lower to upper sphere centre [m].
    pub lead_screw_length_m: f64,
    /// Diameter of the cylinder joining the housing to the lower sphere [m].
    pub bottom_cylinder_diameter_m: f64,
    /// Length of that cylinder [m].
    pub bottom_cylinder_length_m: f64,
    /// A third bending element in series, inferred (not printed) so that the two printed cylinders
    /// give the printed k_eq,bend; None leaves it out [N/m].
    pub extra_bending_stiffness_n_per_m: Option<f64>,
    /// Axial (compression) stiffness of one actuator, printed without its derivation [N/m].
    pub actuator_compression_n_per_m: f64,
    /// Angle of the actuators from the horizontal [deg].
    pub actuator_angle_deg: f64,
    /// Number of actuators in parallel.
    pub actuator_count: f64,
    /// How the actuator stiffness projects onto the vertical.
    pub projection: Projection,
    /// Vertical stiffness of one ATI Omega160 force-moment sensor [N/m].
    pub sensor_stiffness_n_per_m: f64,
    /// Number of sensors in parallel.
    pub sensor_count: f64,
    /// Young's modulus of the AL 6061 crossbeam [Pa].
    pub aluminium_modulus_pa: f64,
    /// I-beam flange width b1 = b3 [in].
    pub flange_width_in: f64,
    /// I-beam flange thickness h1 = h3 [in].
    pub flange_thickness_in: f64,
    /// I-beam web thickness b2 [in].
    pub web_thickness_in: f64,
    /// I-beam web height h2 [in].
    pub web_height_in: f64,
    /// Length of the fixed-fixed crossbeam [m].
    pub crossbeam_length_m: f64,
    /// The coil spring's stiffness k4 (selected, not derived) [N/m].
    pub coil_spring_stiffness_n_per_m: f64,
    /// Crossbeam mass [kg].
    pub crossbeam_mass_kg: f64,
    /// Coil spring mass [kg].
    pub coil_spring_mass_kg: f64,
    /// Fraction of the spring's mass that moves with m3 (1/3 for a uniform spring).
    pub spring_mass_fraction: f64,
    /// Long I-beam mass [kg].
    pub long_ibeam_mass_kg: f64,
    /// Short I-beam mass [kg].
    pub short_ibeam_mass_kg: f64,
    /// Load ring mass [kg].
    pub load_ring_mass_kg: f64,
    /// Mass of the three ATI sensors together [kg].
    pub sensors_mass_kg: f64,
    /// Platform mass [kg].
    pub platform_mass_kg: f64,
    /// Mass of the six actuators together [kg].
    pub actuators_mass_kg: f64,
}

/// The series element the printed k_eq,bend implies beyond the two printed cylinders [N/m]:
/// `1 / (1/4.48786e5 - 1/5.75788e5 - 1/5.513e9)`.
pub fn inferred_extra_bending_n_per_m() -> f64 {
    1.0 / (1.0 / 4.48786e5 - 1.0 / 5.75788e5 - 1.0 / 5.513e9)
}

impl Default for DerivationInputs {
    fn default() -> Self {
        Self::paper()
    }
}

impl DerivationInputs {
    /// The paper's inputs.
    pub fn paper() -> Self {
        Self {
            steel_modulus_pa: 200e9,
            lead_screw_diameter_m: 0.063,
            lead_screw_length_m: 1.477158,
            bottom_cylinder_diameter_m: 0.0316,
            bottom_cylinder_length_m: 0.0277,
            extra_bending_stiffness_n_per_m: Some(inferred_extra_bending_n_per_m()),
            actuator_compression_n_per_m: 2.9288e8,
            actuator_angle_deg: 51.7,
            actuator_count: 6.0,
            projection: Projection::Paper,
            sensor_stiffness_n_per_m: 1.2e8,
            sensor_count: 3.0,
            aluminium_modulus_pa: 69e9,
            flange_width_in: 3.332,
            flange_thickness_in: 0.359,
            web_thickness_in: 0.232,
            web_height_in: 5.282,
            crossbeam_length_m: 1.172,
            coil_spring_stiffness_n_per_m: 50_787.0,
            crossbeam_mass_kg: 7.3819146,
            coil_spring_mass_kg: 4.92517,
            spring_mass_fraction: 1.0 / 3.0,
            long_ibeam_mass_kg: 8.44277,
            short_ibeam_mass_kg: 3.5228,
            load_ring_mass_kg: 209.4593,
            sensors_mass_kg: 8.16,
            platform_mass_kg: 801.419,
            actuators_mass_kg: 1357.5,
        }
    }

    /// Checks every input's range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let pos =
            |f: &str, v: f64, max: f64, unit: &str| check_positive(f, v, max, unit).map(|_| ());
        pos("steel_modulus_pa", self.steel_modulus_pa, 1e13, "Pa")?;
        pos(
            "aluminium_modulus_pa",
            self.aluminium_modulus_pa,
            1e13,
            "Pa",
        )?;
        for (f, v) in [
            ("lead_screw_diameter_m", self.lead_screw_diameter_m),
            ("lead_screw_length_m", self.lead_screw_length_m),
            (
                "bottom_cylinder_diameter_m",
                self.bottom_cylinder_diameter_m,
            ),
            ("bottom_cylinder_length_m", self.bottom_cylinder_length_m),
            ("crossbeam_length_m", self.crossbeam_length_m),
        ] {
            pos(f, v, 1e3, "m")?;
        }
        for (f, v) in [
            ("flange_width_in", self.flange_width_in),
            ("flange_thickness_in", self.flange_thickness_in),
            ("web_thickness_in", self.web_thickness_in),
            ("web_height_in", self.web_height_in),
        ] {
            pos(f, v, 1e4, "in")?;
        }
        if let Some(k) = self.extra_bending_stiffness_n_per_m {
            pos("extra_bending_stiffness_n_per_m", k, 1e15, "N/m")?;
        }
        pos(
            "actuator_compression_n_per_m",
            self.actuator_compression_n_per_m,
            1e15,
            "N/m",
        )?;
        check_range(
            "actuator_angle_deg",
            self.actuator_angle_deg,
            1.0,
            89.0,
            "deg",
        )?;
        for (f, v) in [
            ("actuator_count", self.actuator_count),
            ("sensor_count", self.sensor_count),
        ] {
            if !(v.is_finite() && (1.0..=1000.0).contains(&v) && v.fract() == 0.0) {
                return Err(ModelError::out_of_range(
                    f,
                    v,
                    "a whole number from 1 to 1000",
                ));
            }
        }
        pos(
            "sensor_stiffness_n_per_m",
            self.sensor_stiffness_n_per_m,
            1e15,
            "N/m",
        )?;
        pos(
            "coil_spring_stiffness_n_per_m",
            self.coil_spring_stiffness_n_per_m,
            1e13,
            "N/m",
        )?;
        for (f, v) in [
            ("crossbeam_mass_kg", self.crossbeam_mass_kg),
            ("coil_spring_mass_kg", self.coil_spring_mass_kg),
            ("long_ibeam_mass_kg", self.long_ibeam_mass_kg),
            ("short_ibeam_mass_kg", self.short_ibeam_mass_kg),
            ("load_ring_mass_kg", self.load_ring_mass_kg),
            ("sensors_mass_kg", self.sensors_mass_kg),
            ("platform_mass_kg", self.platform_mass_kg),
            ("actuators_mass_kg", self.actuators_mass_kg),
        ] {
            check_range(f, v, 0.0, 1e12, "kg")?;
        }
        check_range(
            "spring_mass_fraction",
            self.spring_mass_fraction,
            0.0,
            1.0,
            "",
        )?;
        Ok(())
    }
}

/// One input of the derivation as a UI lists it: the key of its line, its label and unit, the
/// paper's printed value, and how to read and edit it in [`DerivationInputs`].
#[derive(Debug, Clone, Copy)]
pub struct InputField {
    /// The key of the derivation line that shows it ([`DerivationStep::key`]).
    pub key: &'static str,
    /// Its label (the line's symbol).
    pub label: &'static str,
    /// Its unit (empty for a count or a fraction).
    pub unit: &'static str,
    /// The paper's printed value, if it prints one.
    pub printed: Option<&'static str>,
    /// The value the derivation uses (the inferred extra element: infinitely stiff when left out).
    pub get: fn(&DerivationInputs) -> f64,
    /// The field to edit; None when it is switched off (the extra bending element left out).
    pub get_mut: fn(&mut DerivationInputs) -> Option<&mut f64>,
}

/// The input fields, one constant each, in the derivation's order.
mod field {
    use super::InputField;

    pub(super) const E_STEEL: InputField = InputField {
        key: "e_steel",
        label: "E (steel)",
        unit: "Pa",
        printed: Some("200e9"),
        get: |i| i.steel_modulus_pa,
        get_mut: |i| Some(&mut i.steel_modulus_pa),
    };
    pub(super) const D_LS: InputField = InputField {
        key: "d_ls",
        label: "d (lead screw)",
        unit: "m",
        printed: Some("0.063"),
        get: |i| i.lead_screw_diameter_m,
        get_mut: |i| Some(&mut i.lead_screw_diameter_m),
    };
    pub(super) const L_LS: InputField = InputField {
        key: "l_ls",
        label: "L (lead screw)",
        unit: "m",
        printed: Some("1.477158"),
        get: |i| i.lead_screw_length_m,
        get_mut: |i| Some(&mut i.lead_screw_length_m),
    };
    pub(super) const D_BC: InputField = InputField {
        key: "d_bc",
        label: "d (bottom cylinder)",
        unit: "m",
        printed: Some("0.0316"),
        get: |i| i.bottom_cylinder_diameter_m,
        get_mut: |i| Some(&mut i.bottom_cylinder_diameter_m),
    };
    pub(super) const L_BC: InputField = InputField {
        key: "l_bc",
        label: "L (bottom cylinder)",
        unit: "m",
        printed: Some("0.0277"),
        get: |i| i.bottom_cylinder_length_m,
        get_mut: |i| Some(&mut i.bottom_cylinder_length_m),
    };
    pub(super) const K_EXTRA: InputField = InputField {
        key: "k_extra",
        label: "k_extra,bend (inferred)",
        unit: "N/m",
        printed: None,
        get: |i| i.extra_bending_stiffness_n_per_m.unwrap_or(f64::INFINITY),
        get_mut: |i| i.extra_bending_stiffness_n_per_m.as_mut(),
    };
    pub(super) const K_EQ_COMP: InputField = InputField {
        key: "k_eq_comp",
        label: "k_eq,comp",
        unit: "N/m",
        printed: Some("2.9288e8"),
        get: |i| i.actuator_compression_n_per_m,
        get_mut: |i| Some(&mut i.actuator_compression_n_per_m),
    };
    pub(super) const THETA: InputField = InputField {
        key: "theta",
        label: "theta",
        unit: "deg",
        printed: Some("51.7"),
        get: |i| i.actuator_angle_deg,
        get_mut: |i| Some(&mut i.actuator_angle_deg),
    };
    pub(super) const N_ACT: InputField = InputField {
        key: "n_act",
        label: "actuators",
        unit: "",
        printed: Some("6"),
        get: |i| i.actuator_count,
        get_mut: |i| Some(&mut i.actuator_count),
    };
    pub(super) const K_SENSOR: InputField = InputField {
        key: "k_sensor",
        label: "k (one ATI Omega160)",
        unit: "N/m",
        printed: Some("1.2e8"),
        get: |i| i.sensor_stiffness_n_per_m,
        get_mut: |i| Some(&mut i.sensor_stiffness_n_per_m),
    };
    pub(super) const N_SENSOR: InputField = InputField {
        key: "n_sensor",
        label: "sensors",
        unit: "",
        printed: Some("3"),
        get: |i| i.sensor_count,
        get_mut: |i| Some(&mut i.sensor_count),
    };
    pub(super) const E_AL: InputField = InputField {
        key: "e_al",
        label: "E (AL 6061)",
        unit: "Pa",
        printed: Some("69e9"),
        get: |i| i.aluminium_modulus_pa,
        get_mut: |i| Some(&mut i.aluminium_modulus_pa),
    };
    pub(super) const B1: InputField = InputField {
        key: "b1",
        label: "b1 = b3 (flange width)",
        unit: "in",
        printed: Some("3.332"),
        get: |i| i.flange_width_in,
        get_mut: |i| Some(&mut i.flange_width_in),
    };
    pub(super) const H1: InputField = InputField {
        key: "h1",
        label: "h1 = h3 (flange thickness)",
        unit: "in",
        printed: Some("0.359"),
        get: |i| i.flange_thickness_in,
        get_mut: |i| Some(&mut i.flange_thickness_in),
    };
    pub(super) const B2: InputField = InputField {
        key: "b2",
        label: "b2 (web thickness)",
        unit: "in",
        printed: Some("0.232"),
        get: |i| i.web_thickness_in,
        get_mut: |i| Some(&mut i.web_thickness_in),
    };
    pub(super) const H2: InputField = InputField {
        key: "h2",
        label: "h2 (web height)",
        unit: "in",
        printed: Some("5.282"),
        get: |i| i.web_height_in,
        get_mut: |i| Some(&mut i.web_height_in),
    };
    pub(super) const L_BEAM: InputField = InputField {
        key: "l_beam",
        label: "l (crossbeam)",
        unit: "m",
        printed: Some("1.172"),
        get: |i| i.crossbeam_length_m,
        get_mut: |i| Some(&mut i.crossbeam_length_m),
    };
    pub(super) const K4: InputField = InputField {
        key: "k4",
        label: "k4",
        unit: "N/m",
        printed: Some("50787"),
        get: |i| i.coil_spring_stiffness_n_per_m,
        get_mut: |i| Some(&mut i.coil_spring_stiffness_n_per_m),
    };
    pub(super) const M_CROSSBEAM: InputField = InputField {
        key: "m_crossbeam",
        label: "crossbeam",
        unit: "kg",
        printed: Some("7.3819146"),
        get: |i| i.crossbeam_mass_kg,
        get_mut: |i| Some(&mut i.crossbeam_mass_kg),
    };
    pub(super) const M_SPRING: InputField = InputField {
        key: "m_spring",
        label: "coil spring",
        unit: "kg",
        printed: Some("4.92517"),
        get: |i| i.coil_spring_mass_kg,
        get_mut: |i| Some(&mut i.coil_spring_mass_kg),
    };
    pub(super) const SPRING_FRACTION: InputField = InputField {
        key: "spring_fraction",
        label: "effective fraction",
        unit: "",
        printed: None,
        get: |i| i.spring_mass_fraction,
        get_mut: |i| Some(&mut i.spring_mass_fraction),
    };
    pub(super) const M_LONG: InputField = InputField {
        key: "m_long",
        label: "long I-beam",
        unit: "kg",
        printed: Some("8.44277"),
        get: |i| i.long_ibeam_mass_kg,
        get_mut: |i| Some(&mut i.long_ibeam_mass_kg),
    };
    pub(super) const M_SHORT: InputField = InputField {
        key: "m_short",
        label: "short I-beam",
        unit: "kg",
        printed: Some("3.5228"),
        get: |i| i.short_ibeam_mass_kg,
        get_mut: |i| Some(&mut i.short_ibeam_mass_kg),
    };
    pub(super) const M_RING: InputField = InputField {
        key: "m_ring",
        label: "load ring",
        unit: "kg",
        printed: Some("209.4593"),
        get: |i| i.load_ring_mass_kg,
        get_mut: |i| Some(&mut i.load_ring_mass_kg),
    };
    pub(super) const M_ATI: InputField = InputField {
        key: "m_ati",
        label: "3 x ATI's",
        unit: "kg",
        printed: Some("8.16"),
        get: |i| i.sensors_mass_kg,
        get_mut: |i| Some(&mut i.sensors_mass_kg),
    };
    pub(super) const M_PLATFORM: InputField = InputField {
        key: "m_platform",
        label: "platform",
        unit: "kg",
        printed: Some("801.419"),
        get: |i| i.platform_mass_kg,
        get_mut: |i| Some(&mut i.platform_mass_kg),
    };
    pub(super) const M_ACTUATORS: InputField = InputField {
        key: "m_actuators",
        label: "6 x actuators",
        unit: "kg",
        printed: Some("1357.5"),
        get: |i| i.actuators_mass_kg,
        get_mut: |i| Some(&mut i.actuators_mass_kg),
    };
}

impl DerivationInputs {
    /// Every editable input, in the order the derivation shows them.
    pub const FIELDS: &'static [InputField] = &[
        field::E_STEEL,
        field::D_LS,
        field::L_LS,
        field::D_BC,
        field::L_BC,
        field::K_EXTRA,
        field::K_EQ_COMP,
        field::THETA,
        field::N_ACT,
        field::K_SENSOR,
        field::N_SENSOR,
        field::E_AL,
        field::B1,
        field::H1,
        field::B2,
        field::H2,
        field::L_BEAM,
        field::K4,
        field::M_CROSSBEAM,
        field::M_SPRING,
        field::SPRING_FRACTION,
        field::M_LONG,
        field::M_SHORT,
        field::M_RING,
        field::M_ATI,
        field::M_PLATFORM,
        field::M_ACTUATORS,
    ];

    /// The input behind a derivation line's key, if the line is an input.
    pub fn field(key: &str) -> Option<&'static InputField> {
        Self::FIELDS.iter().find(|f| f.key == key)
    }

    /// The editable value behind a derivation line's key: None if the line is not an input or
    /// the input is switched off.
    pub fn value_mut(&mut self, key: &str) -> Option<&mut f64> {
        Self::field(key).and_then(|f| (f.get_mut)(self))
    }
}

/// How a line compares with the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// An input value (given, not computed).
    Input,
    /// The paper's arithmetic on its own printed operands gives its printed result, to the printed precision.
    Agrees,
    /// Off by about one unit in the last printed digit (a rounding or truncation slip).
    LastDigit,
    /// It does not: the printed result does not follow from the printed operands.
    Disagrees,
    /// Nothing printed to compare with.
    NotPrinted,
}

/// One line of the worked calculation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivationStep {
    /// Stable identifier (`k_ls_bend`, `k3`, `m1` ...).
    pub key: String,
    /// The paper's symbol.
    pub symbol: String,
    /// The formula as text.
    pub formula: String,
    /// The unit of the value.
    pub unit: String,
    /// The value recomputed from the current inputs.
    pub value: f64,
    /// The paper's printed value, as printed.
    pub printed: Option<String>,
    /// The printed value as a number.
    pub printed_value: Option<f64>,
    /// This line's formula applied to the paper's own printed operands.
    pub from_printed_operands: Option<f64>,
    /// `(from_printed_operands - printed) / printed`.
    pub line_relative_error: Option<f64>,
    /// The relative tolerance implied by the printed digits of the operands and the result.
    pub tolerance: Option<f64>,
    /// `(value - printed) / printed`: how far the current inputs put this line from the paper.
    pub relative_difference: Option<f64>,
    /// The verdict on the paper's arithmetic for this line.
    pub agreement: Agreement,
    /// A remark, where one is due.
    pub note: Option<String>,
}

/// The whole calculation and its results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Derivation {
    /// The inputs used.
    pub inputs: DerivationInputs,
    /// Every line in the paper's order.
    pub steps: Vec<DerivationStep>,
    /// The derived k1..k4, m1..m3 (c1 is not derived: the paper's assumed default).
    pub parameters: Parameters,
    /// Places where the paper's printed numbers do not follow from its printed inputs, and its typos.
    pub discrepancies: Vec<String>,
}

/// The relative half unit in the last printed digit of a number printed as text.
fn printed_precision(text: &str) -> Option<(f64, f64)> {
    let value: f64 = text.parse().ok()?;
    let mantissa = text.split(['e', 'E']).next()?;
    let exponent: i32 = text
        .split(['e', 'E'])
        .nth(1)
        .map_or(Some(0), |e| e.parse().ok())?;
    let decimals = mantissa.split('.').nth(1).map_or(0, str::len);
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    let ulp = 10f64.powi(exponent - decimals as i32);
    let rel = if value == 0.0 {
        f64::INFINITY
    } else {
        0.5 * ulp / value.abs()
    };
    Some((value, rel))
}

struct Builder {
    steps: Vec<DerivationStep>,
    values: HashMap<&'static str, f64>,
    /// The paper's chain (for operands the paper does not print), when building the user's chain.
    paper: Option<HashMap<&'static str, f64>>,
    printed: HashMap<&'static str, &'static str>,
    /// Keys of given values: taken as exact, so they add nothing to a line's rounding tolerance.
    inputs: std::collections::HashSet<&'static str>,
    /// Operands the paper's own lines do not have, with the neutral value its lines imply.
    absent_in_paper: HashMap<&'static str, f64>,
}

impl Builder {
    fn get(&self, key: &str) -> f64 {
        self.values.get(key).copied().unwrap_or(f64::NAN)
    }

    fn input(
        &mut self,
        key: &'static str,
        symbol: &str,
        unit: &str,
        value: f64,
        printed: Option<&'static str>,
    ) {
        self.values.insert(key, value);
        self.inputs.insert(key);
        if let Some(p) = printed {
            self.printed.insert(key, p);
        }
        let printed_value = printed.and_then(printed_precision).map(|p| p.0);
        self.steps.push(DerivationStep {
            key: key.to_owned(),
            symbol: symbol.to_owned(),
            formula: "input".to_owned(),
            unit: unit.to_owned(),
            value,
            printed: printed.map(str::to_owned),
            printed_value,
            from_printed_operands: None,
            line_relative_error: None,
            tolerance: None,
            relative_difference: printed_value.map(|p| relative(value, p)),
            agreement: Agreement::Input,
            note: None,
        });
    }

    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        key: &'static str,
        symbol: &str,
        formula: &str,
        unit: &str,
        printed: Option<&'static str>,
        operands: &[&'static str],
        f: impl Fn(&[f64]) -> f64,
    ) -> f64 {
        let chained: Vec<f64> = operands.iter().map(|k| self.get(k)).collect();
        let value = f(&chained);
        self.values.insert(key, value);
        if let Some(p) = printed {
            self.printed.insert(key, p);
        }
        let printed_parsed = printed.and_then(printed_precision);
        let (from_printed_operands, line_relative_error, tolerance, agreement) =
            match printed_parsed {
                Some((pv, result_rel)) => {
                    let mut rel_sum = result_rel;
                    let ops: Vec<f64> = operands
                        .iter()
                        .map(|k| {
                            if let Some(&v) = self.absent_in_paper.get(k) {
                                v
                            } else if let Some((v, r)) =
                                self.printed.get(k).and_then(|t| printed_precision(t))
                            {
                                if !self.inputs.contains(k) {
                                    rel_sum += r;
                                }
                                v
                            } else {
                                self.paper
                                    .as_ref()
                                    .and_then(|m| m.get(k).copied())
                                    .unwrap_or_else(|| self.get(k))
                            }
                        })
                        .collect();
                    let line = f(&ops);
                    let err = relative(line, pv);
                    let tol = rel_sum * 1.01 + 1e-12;
                    let agreement = if pv == 0.0 {
                        if line.abs() <= 1e-9 {
                            Agreement::Agrees
                        } else {
                            Agreement::Disagrees
                        }
                    } else if err.abs() <= tol {
                        Agreement::Agrees
                    } else if err.abs() <= 3.0 * tol {
                        Agreement::LastDigit
                    } else {
                        Agreement::Disagrees
                    };
                    (Some(line), Some(err), Some(tol), agreement)
                }
                None => (None, None, None, Agreement::NotPrinted),
            };
        let printed_value = printed_parsed.map(|p| p.0);
        self.steps.push(DerivationStep {
            key: key.to_owned(),
            symbol: symbol.to_owned(),
            formula: formula.to_owned(),
            unit: unit.to_owned(),
            value,
            printed: printed.map(str::to_owned),
            printed_value,
            from_printed_operands,
            line_relative_error,
            tolerance,
            relative_difference: printed_value.map(|p| relative(value, p)),
            agreement,
            note: None,
        });
        value
    }

    fn input_field(&mut self, field: &InputField, inputs: &DerivationInputs) {
        self.input(
            field.key,
            field.label,
            field.unit,
            (field.get)(inputs),
            field.printed,
        );
    }

    fn note(&mut self, text: String) {
        if let Some(last) = self.steps.last_mut() {
            last.note = Some(text);
        }
    }
}

fn relative(value: f64, reference: f64) -> f64 {
    if reference == 0.0 {
        value
    } else {
        (value - reference) / reference
    }
}

fn series(k: &[f64]) -> f64 {
    1.0 / k.iter().map(|v| 1.0 / v).sum::<f64>()
}

fn build(inputs: &DerivationInputs, paper: Option<HashMap<&'static str, f64>>) -> Builder {
    let mut b = Builder {
        steps: Vec::new(),
        values: HashMap::new(),
        paper,
        printed: HashMap::new(),
        inputs: std::collections::HashSet::new(),
        absent_in_paper: HashMap::new(),
    };
    for element in [k1, k2, k3, k4, m3, m2, m1] {
        element(&mut b, inputs);
    }
    b
}

/// One actuator's bending stiffness k_eq,bend: the lead screw and the bottom cylinder
/// (12EI/L^3 each) and the inferred extra element, in series.
fn actuator_bending(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::E_STEEL, i);
    b.input_field(&field::D_LS, i);
    b.input_field(&field::L_LS, i);
    b.step(
        "i_ls",
        "I_z,LS",
        "pi d^4 / 64",
        "m^4",
        None,
        &["d_ls"],
        |v| PI * v[0].powi(4) / 64.0,
    );
    b.step(
        "k_ls_bend",
        "k_LS,bend",
        "12 E I_z / L^3",
        "N/m",
        Some("5.75788e5"),
        &["e_steel", "i_ls", "l_ls"],
        |v| 12.0 * v[0] * v[1] / v[2].powi(3),
    );
    b.input_field(&field::D_BC, i);
    b.input_field(&field::L_BC, i);
    b.step(
        "i_bc",
        "I_z,BottomCyl",
        "pi d^4 / 64",
        "m^4",
        None,
        &["d_bc"],
        |v| PI * v[0].powi(4) / 64.0,
    );
    b.step(
        "k_bc_bend",
        "k_BottomCyl,bend",
        "12 E I_z / L^3",
        "N/m",
        Some("5.513e9"),
        &["e_steel", "i_bc", "l_bc"],
        |v| 12.0 * v[0] * v[1] / v[2].powi(3),
    );
    b.note("12 x 200e9 x pi x 0.0316^4 / (64 x 0.0277^3) is 5.527e9 N/m, not the printed 5.513e9 (0.25 % apart).".to_owned());
    b.input_field(&field::K_EXTRA, i);
    // The paper's line has no such element: an infinitely stiff one in its check.
    b.absent_in_paper.insert("k_extra", f64::INFINITY);
    b.note(format!(
        "Not in the paper: the series element that the printed k_eq,bend implies beyond the two printed cylinders, 1/(1/4.48786e5 - 1/5.75788e5 - 1/5.513e9) = {:.5e} N/m. The paper mentions an upper cylinder whose numbers are not printed. Set to none to use the printed cylinders alone.",
        inferred_extra_bending_n_per_m()
    ));
    b.step(
        "k_eq_bend",
        "k_eq,bend",
        "1 / (1/k_LS,bend + 1/k_BottomCyl,bend) (+ 1/k_extra, inferred)",
        "N/m",
        Some("4.48786e5"),
        &["k_ls_bend", "k_bc_bend", "k_extra"],
        series,
    );
    b.note(
        "The two printed cylinders in series give 5.7573e5 N/m, not the printed 4.48786e5 N/m: the printed value does not follow from the printed inputs (28 % apart).".to_owned(),
    );
}

/// One actuator's vertical stiffness k_1-single: its compression and bending stiffnesses
/// projected onto the vertical at theta (the paper's way or the inclined strut's).
fn actuator_projection(b: &mut Builder, i: &DerivationInputs) {
    match i.projection {
        Projection::Paper => {
            b.step(
                "k_comp_y",
                "k_eq,comp-y",
                "k_eq,comp sin(theta)",
                "N/m",
                Some("2.2984e8"),
                &["k_eq_comp", "theta"],
                |v| v[0] * v[1].to_radians().sin(),
            );
            b.step(
                "k_bend_y",
                "k_eq,bend-y",
                "k_eq,bend cos(theta)",
                "N/m",
                Some("2.78148e5"),
                &["k_eq_bend", "theta"],
                |v| v[0] * v[1].to_radians().cos(),
            );
            b.step(
                "k1_single",
                "k_1-single",
                "1 / (1/k_eq,comp-y + 1/k_eq,bend-y)",
                "N/m",
                Some("2.77812e5"),
                &["k_comp_y", "k_bend_y"],
                series,
            );
        }
        Projection::InclinedStrut => {
            b.step(
                "k1_single",
                "k_1-single (inclined strut)",
                "k_eq,comp sin^2(theta) + k_eq,bend cos^2(theta)",
                "N/m",
                None,
                &["k_eq_comp", "k_eq_bend", "theta"],
                |v| {
                    let t = v[2].to_radians();
                    v[0] * t.sin().powi(2) + v[1] * t.cos().powi(2)
                },
            );
            b.note("Alternative, not the paper's: a strut's axial stiffness projects onto the vertical as sin^2 of its angle, and axial and lateral paths act in parallel.".to_owned());
        }
    }
}

/// k1: the actuators, each [`actuator_bending`] and projected ([`actuator_projection`]), in
/// parallel.
fn k1(b: &mut Builder, i: &DerivationInputs) {
    actuator_bending(b, i);
    b.input_field(&field::K_EQ_COMP, i);
    b.note("Printed without its derivation in the available text.".to_owned());
    b.input_field(&field::THETA, i);
    b.input_field(&field::N_ACT, i);
    actuator_projection(b, i);
    b.step(
        "k1",
        "k1",
        "n k_1-single (actuators in parallel)",
        "N/m",
        Some("1.667e6"),
        &["n_act", "k1_single"],
        |v| v[0] * v[1],
    );
}

/// k2: the force-moment sensors in parallel.
fn k2(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::K_SENSOR, i);
    b.input_field(&field::N_SENSOR, i);
    b.step(
        "k2",
        "k2",
        "n k_sensor (in parallel)",
        "N/m",
        Some("3.6e8"),
        &["n_sensor", "k_sensor"],
        |v| v[0] * v[1],
    );
}

/// The crossbeam I-beam's second moment of area I_total: flange and web areas, the centroid,
/// each part's own inertia moved to it by parallel axes, in in^4 and m^4.
fn ibeam_inertia(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::B1, i);
    b.input_field(&field::H1, i);
    b.input_field(&field::B2, i);
    b.input_field(&field::H2, i);
    b.step(
        "a1",
        "A1",
        "b1 h1",
        "in^2",
        Some("1.196188"),
        &["b1", "h1"],
        |v| v[0] * v[1],
    );
    b.step(
        "a2",
        "A2",
        "b2 h2",
        "in^2",
        Some("1.225424"),
        &["b2", "h2"],
        |v| v[0] * v[1],
    );
    b.step(
        "a3",
        "A3",
        "b3 h3",
        "in^2",
        Some("1.196188"),
        &["b1", "h1"],
        |v| v[0] * v[1],
    );
    b.step(
        "a_sum",
        "sum A_i",
        "A1 + A2 + A3",
        "in^2",
        Some("3.6178"),
        &["a1", "a2", "a3"],
        |v| v.iter().sum(),
    );
    b.step(
        "y1",
        "Y1",
        "h3 + h2 + h1/2",
        "in",
        Some("5.8205"),
        &["h1", "h2"],
        |v| v[0] + v[1] + 0.5 * v[0],
    );
    b.step(
        "y2",
        "Y2",
        "h3 + h2/2",
        "in",
        Some("3"),
        &["h1", "h2"],
        |v| v[0] + 0.5 * v[1],
    );
    b.step("y3", "Y3", "h3/2", "in", Some("0.1795"), &["h1"], |v| {
        0.5 * v[0]
    });
    b.step(
        "y_bar",
        "y_bar",
        "(Y1 A1 + Y2 A2 + Y3 A3) / sum A_i",
        "in",
        Some("3"),
        &["y1", "a1", "y2", "a2", "y3", "a3", "a_sum"],
        |v| (v[0] * v[1] + v[2] * v[3] + v[4] * v[5]) / v[6],
    );
    b.step(
        "i1",
        "I1",
        "b1 h1^3 / 12",
        "in^4",
        Some("0.012847"),
        &["b1", "h1"],
        |v| v[0] * v[1].powi(3) / 12.0,
    );
    b.step(
        "i2",
        "I2",
        "b2 h2^3 / 12",
        "in^4",
        Some("2.849062"),
        &["b2", "h2"],
        |v| v[0] * v[1].powi(3) / 12.0,
    );
    b.step(
        "i3",
        "I3",
        "b3 h3^3 / 12",
        "in^4",
        Some("0.012847"),
        &["b1", "h1"],
        |v| v[0] * v[1].powi(3) / 12.0,
    );
    b.step(
        "d1",
        "d1",
        "|Y1 - y_bar|",
        "in",
        Some("2.8205"),
        &["y1", "y_bar"],
        |v| (v[0] - v[1]).abs(),
    );
    b.step(
        "d2",
        "d2",
        "|Y2 - y_bar|",
        "in",
        Some("0"),
        &["y2", "y_bar"],
        |v| (v[0] - v[1]).abs(),
    );
    b.step(
        "d3",
        "d3",
        "|Y3 - y_bar|",
        "in",
        Some("2.8205"),
        &["y3", "y_bar"],
        |v| (v[0] - v[1]).abs(),
    );
    b.step(
        "i_total_in4",
        "I_total",
        "sum (I_i + A_i d_i^2) (parallel axes)",
        "in^4",
        Some("21.9066"),
        &["i1", "a1", "d1", "i2", "a2", "d2", "i3", "a3", "d3"],
        |v| v[0] + v[1] * v[2] * v[2] + v[3] + v[4] * v[5] * v[5] + v[6] + v[7] * v[8] * v[8],
    );
    b.step(
        "i_total",
        "I_total",
        "I_total [in^4] x 0.0254^4",
        "m^4",
        Some("9.1182e-6"),
        &["i_total_in4"],
        |v| v[0] * M_PER_IN.powi(4),
    );
}

/// k3: the crossbeam as a fixed-fixed beam, 192EI/l^3, with I from [`ibeam_inertia`].
fn k3(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::E_AL, i);
    ibeam_inertia(b, i);
    b.input_field(&field::L_BEAM, i);
    b.step(
        "k3",
        "k3 = k_t",
        "192 E I_z / l^3 (fixed-fixed beam)",
        "N/m",
        Some("7.5037e7"),
        &["e_al", "i_total", "l_beam"],
        |v| 192.0 * v[0] * v[1] / v[2].powi(3),
    );
}

/// k4: the coil spring (selected, not derived).
fn k4(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::K4, i);
    b.note("Selected, not derived: the coil spring is the adjustable component.".to_owned());
}

/// m3: the crossbeam and the moving fraction of the coil spring's mass.
fn m3(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::M_CROSSBEAM, i);
    b.input_field(&field::M_SPRING, i);
    b.input_field(&field::SPRING_FRACTION, i);
    b.note(
        "A uniform spring's effective mass is a third of its mass (Ueda & Sadamoto).".to_owned(),
    );
    b.step(
        "m3",
        "m3",
        "m_crossbeam + m_coil_spring / 3",
        "kg",
        Some("9.023637933"),
        &["m_crossbeam", "m_spring", "spring_fraction"],
        |v| v[0] + v[1] * v[2],
    );
}

/// m2: the two I-beams and the load ring.
fn m2(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::M_LONG, i);
    b.input_field(&field::M_SHORT, i);
    b.input_field(&field::M_RING, i);
    b.step(
        "m2",
        "m2",
        "m_long + m_short + m_ring",
        "kg",
        Some("221.42487"),
        &["m_long", "m_short", "m_ring"],
        |v| v.iter().sum(),
    );
}

/// m1: the sensors, the platform and the actuators.
fn m1(b: &mut Builder, i: &DerivationInputs) {
    b.input_field(&field::M_ATI, i);
    b.input_field(&field::M_PLATFORM, i);
    b.input_field(&field::M_ACTUATORS, i);
    b.step(
        "m1",
        "m1",
        "m_ATI + m_platform + m_actuators",
        "kg",
        Some("2167.079"),
        &["m_ati", "m_platform", "m_actuators"],
        |v| v.iter().sum(),
    );
}

impl Derivation {
    /// Runs the calculation on validated inputs. c1 (not derived) is taken from `c1_n_s_per_m`.
    pub fn new(inputs: &DerivationInputs, c1_n_s_per_m: f64) -> Result<Self, ModelError> {
        inputs.validate()?;
        let paper = build(&DerivationInputs::paper(), None).values;
        let b = build(inputs, Some(paper));
        let g = |k: &str| b.get(k);
        let parameters = Parameters {
            m1_kg: g("m1"),
            m2_kg: g("m2"),
            m3_kg: g("m3"),
            k1_n_per_m: g("k1"),
            k2_n_per_m: g("k2"),
            k3_n_per_m: g("k3"),
            k4_n_per_m: g("k4"),
            c1_n_s_per_m,
        };
        let mut discrepancies: Vec<String> = b
            .steps
            .iter()
            .filter(|s| matches!(s.agreement, Agreement::Disagrees | Agreement::LastDigit))
            .map(|s| {
                format!(
                    "{}{}: the paper prints {} {} but {} on its printed operands gives {:.6e} ({:+.3} %).",
                    if s.agreement == Agreement::LastDigit { "(last digit) " } else { "" },
                    s.symbol,
                    s.printed.as_deref().unwrap_or("?"),
                    s.unit,
                    s.formula,
                    s.from_printed_operands.unwrap_or(f64::NAN),
                    100.0 * s.line_relative_error.unwrap_or(f64::NAN)
                )
            })
            .collect();
        discrepancies.push(
            "State-space form: the printed matrix's second row omits the +k2/m2 x1 term (its (2,1) entry is printed 0); the equations are followed here.".to_owned(),
        );
        discrepancies.push(
            "Table III: the denominator is printed b3 s^3 + b2 s^2 + b3 s + b0; b1 s is meant."
                .to_owned(),
        );
        parameters.validate()?;
        Ok(Self {
            inputs: *inputs,
            steps: b.steps,
            parameters,
            discrepancies,
        })
    }

    /// The line with this key.
    pub fn step(&self, key: &str) -> Option<&DerivationStep> {
        self.steps.iter().find(|s| s.key == key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_table_is_the_input_lines() -> Result<(), ModelError> {
        let d = Derivation::new(&DerivationInputs::paper(), 0.0)?;
        let inputs: Vec<&DerivationStep> = d
            .steps
            .iter()
            .filter(|s| s.agreement == Agreement::Input)
            .collect();
        assert_eq!(inputs.len(), DerivationInputs::FIELDS.len());
        for (step, field) in inputs.iter().zip(DerivationInputs::FIELDS) {
            assert_eq!(step.key, field.key);
            assert_eq!(step.symbol, field.label);
            assert_eq!(step.unit, field.unit);
            assert_eq!(step.printed.as_deref(), field.printed);
            assert_eq!(step.value, (field.get)(&d.inputs));
        }
        let mut edited = DerivationInputs::paper();
        if let Some(v) = edited.value_mut("theta") {
            *v = 45.0;
        }
        assert_eq!(edited.actuator_angle_deg, 45.0);
        edited.extra_bending_stiffness_n_per_m = None;
        assert!(edited.value_mut("k_extra").is_none());
        assert!(edited.value_mut("k1").is_none());
        Ok(())
    }
}
