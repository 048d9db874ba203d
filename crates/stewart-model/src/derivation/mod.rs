//! The paper's Sections III-IV as a worked calculation: every stiffness and mass recomputed from
//! geometry and materials (12EI/L^3, 192EI/l^3, I-beam inertia by parallel axes, the 51.7 deg
//! actuator projection, series and parallel springs, the spring's effective mass m/3), each line
//! checked against the paper's printed numbers. `inputs.rs` holds the inputs and their table,
//! `step.rs` a line of the calculation, `elements.rs` the elements, one function each.

mod elements;
mod inputs;
mod step;

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::params::Parameters;
pub use inputs::{
    DerivationInputs, InputField, M_PER_IN, Projection, inferred_extra_bending_n_per_m,
};
pub use step::{Agreement, DerivationStep};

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

impl Derivation {
    /// Runs the calculation on validated inputs. c1 (not derived) is taken from `c1_n_s_per_m`.
    pub fn new(inputs: &DerivationInputs, c1_n_s_per_m: f64) -> Result<Self, ModelError> {
        inputs.validate()?;
        let paper = elements::build(&DerivationInputs::paper(), None).values;
        let b = elements::build(inputs, Some(paper));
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
