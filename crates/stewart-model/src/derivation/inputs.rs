//! The derivation's inputs (geometry and materials, the paper's values as defaults), their
//! ranges, and the table of them a UI iterates.

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, check_positive, check_range};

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
/// Each input's entry of the table, by name (the elements name the inputs they read through these).
pub(super) mod field {
    use crate::derivation::inputs::InputField;

    pub(crate) const E_STEEL: InputField = InputField {
        key: "e_steel",
        label: "E (steel)",
        unit: "Pa",
        printed: Some("200e9"),
        get: |i| i.steel_modulus_pa,
        get_mut: |i| Some(&mut i.steel_modulus_pa),
    };
    pub(crate) const D_LS: InputField = InputField {
        key: "d_ls",
        label: "d (lead screw)",
        unit: "m",
        printed: Some("0.063"),
        get: |i| i.lead_screw_diameter_m,
        get_mut: |i| Some(&mut i.lead_screw_diameter_m),
    };
    pub(crate) const L_LS: InputField = InputField {
        key: "l_ls",
        label: "L (lead screw)",
        unit: "m",
        printed: Some("1.477158"),
        get: |i| i.lead_screw_length_m,
        get_mut: |i| Some(&mut i.lead_screw_length_m),
    };
    pub(crate) const D_BC: InputField = InputField {
        key: "d_bc",
        label: "d (bottom cylinder)",
        unit: "m",
        printed: Some("0.0316"),
        get: |i| i.bottom_cylinder_diameter_m,
        get_mut: |i| Some(&mut i.bottom_cylinder_diameter_m),
    };
    pub(crate) const L_BC: InputField = InputField {
        key: "l_bc",
        label: "L (bottom cylinder)",
        unit: "m",
        printed: Some("0.0277"),
        get: |i| i.bottom_cylinder_length_m,
        get_mut: |i| Some(&mut i.bottom_cylinder_length_m),
    };
    pub(crate) const K_EXTRA: InputField = InputField {
        key: "k_extra",
        label: "k_extra,bend (inferred)",
        unit: "N/m",
        printed: None,
        get: |i| i.extra_bending_stiffness_n_per_m.unwrap_or(f64::INFINITY),
        get_mut: |i| i.extra_bending_stiffness_n_per_m.as_mut(),
    };
    pub(crate) const K_EQ_COMP: InputField = InputField {
        key: "k_eq_comp",
        label: "k_eq,comp",
        unit: "N/m",
        printed: Some("2.9288e8"),
        get: |i| i.actuator_compression_n_per_m,
        get_mut: |i| Some(&mut i.actuator_compression_n_per_m),
    };
    pub(crate) const THETA: InputField = InputField {
        key: "theta",
        label: "theta",
        unit: "deg",
        printed: Some("51.7"),
        get: |i| i.actuator_angle_deg,
        get_mut: |i| Some(&mut i.actuator_angle_deg),
    };
    pub(crate) const N_ACT: InputField = InputField {
        key: "n_act",
        label: "actuators",
        unit: "",
        printed: Some("6"),
        get: |i| i.actuator_count,
        get_mut: |i| Some(&mut i.actuator_count),
    };
    pub(crate) const K_SENSOR: InputField = InputField {
        key: "k_sensor",
        label: "k (one ATI Omega160)",
        unit: "N/m",
        printed: Some("1.2e8"),
        get: |i| i.sensor_stiffness_n_per_m,
        get_mut: |i| Some(&mut i.sensor_stiffness_n_per_m),
    };
    pub(crate) const N_SENSOR: InputField = InputField {
        key: "n_sensor",
        label: "sensors",
        unit: "",
        printed: Some("3"),
        get: |i| i.sensor_count,
        get_mut: |i| Some(&mut i.sensor_count),
    };
    pub(crate) const E_AL: InputField = InputField {
        key: "e_al",
        label: "E (AL 6061)",
        unit: "Pa",
        printed: Some("69e9"),
        get: |i| i.aluminium_modulus_pa,
        get_mut: |i| Some(&mut i.aluminium_modulus_pa),
    };
    pub(crate) const B1: InputField = InputField {
        key: "b1",
        label: "b1 = b3 (flange width)",
        unit: "in",
        printed: Some("3.332"),
        get: |i| i.flange_width_in,
        get_mut: |i| Some(&mut i.flange_width_in),
    };
    pub(crate) const H1: InputField = InputField {
        key: "h1",
        label: "h1 = h3 (flange thickness)",
        unit: "in",
        printed: Some("0.359"),
        get: |i| i.flange_thickness_in,
        get_mut: |i| Some(&mut i.flange_thickness_in),
    };
    pub(crate) const B2: InputField = InputField {
        key: "b2",
        label: "b2 (web thickness)",
        unit: "in",
        printed: Some("0.232"),
        get: |i| i.web_thickness_in,
        get_mut: |i| Some(&mut i.web_thickness_in),
    };
    pub(crate) const H2: InputField = InputField {
        key: "h2",
        label: "h2 (web height)",
        unit: "in",
        printed: Some("5.282"),
        get: |i| i.web_height_in,
        get_mut: |i| Some(&mut i.web_height_in),
    };
    pub(crate) const L_BEAM: InputField = InputField {
        key: "l_beam",
        label: "l (crossbeam)",
        unit: "m",
        printed: Some("1.172"),
        get: |i| i.crossbeam_length_m,
        get_mut: |i| Some(&mut i.crossbeam_length_m),
    };
    pub(crate) const K4: InputField = InputField {
        key: "k4",
        label: "k4",
        unit: "N/m",
        printed: Some("50787"),
        get: |i| i.coil_spring_stiffness_n_per_m,
        get_mut: |i| Some(&mut i.coil_spring_stiffness_n_per_m),
    };
    pub(crate) const M_CROSSBEAM: InputField = InputField {
        key: "m_crossbeam",
        label: "crossbeam",
        unit: "kg",
        printed: Some("7.3819146"),
        get: |i| i.crossbeam_mass_kg,
        get_mut: |i| Some(&mut i.crossbeam_mass_kg),
    };
    pub(crate) const M_SPRING: InputField = InputField {
        key: "m_spring",
        label: "coil spring",
        unit: "kg",
        printed: Some("4.92517"),
        get: |i| i.coil_spring_mass_kg,
        get_mut: |i| Some(&mut i.coil_spring_mass_kg),
    };
    pub(crate) const SPRING_FRACTION: InputField = InputField {
        key: "spring_fraction",
        label: "effective fraction",
        unit: "",
        printed: None,
        get: |i| i.spring_mass_fraction,
        get_mut: |i| Some(&mut i.spring_mass_fraction),
    };
    pub(crate) const M_LONG: InputField = InputField {
        key: "m_long",
        label: "long I-beam",
        unit: "kg",
        printed: Some("8.44277"),
        get: |i| i.long_ibeam_mass_kg,
        get_mut: |i| Some(&mut i.long_ibeam_mass_kg),
    };
    pub(crate) const M_SHORT: InputField = InputField {
        key: "m_short",
        label: "short I-beam",
        unit: "kg",
        printed: Some("3.5228"),
        get: |i| i.short_ibeam_mass_kg,
        get_mut: |i| Some(&mut i.short_ibeam_mass_kg),
    };
    pub(crate) const M_RING: InputField = InputField {
        key: "m_ring",
        label: "load ring",
        unit: "kg",
        printed: Some("209.4593"),
        get: |i| i.load_ring_mass_kg,
        get_mut: |i| Some(&mut i.load_ring_mass_kg),
    };
    pub(crate) const M_ATI: InputField = InputField {
        key: "m_ati",
        label: "3 x ATI's",
        unit: "kg",
        printed: Some("8.16"),
        get: |i| i.sensors_mass_kg,
        get_mut: |i| Some(&mut i.sensors_mass_kg),
    };
    pub(crate) const M_PLATFORM: InputField = InputField {
        key: "m_platform",
        label: "platform",
        unit: "kg",
        printed: Some("801.419"),
        get: |i| i.platform_mass_kg,
        get_mut: |i| Some(&mut i.platform_mass_kg),
    };
    pub(crate) const M_ACTUATORS: InputField = InputField {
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
