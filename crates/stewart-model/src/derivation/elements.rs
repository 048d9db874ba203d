//! The derived elements, one function each (actuator bending and projection, k1, k2, the I-beam
//! inertia, k3, k4, m3, m2, m1), written line by line into a `Builder` with the paper's printed
//! values beside.

use std::collections::HashMap;
use std::f64::consts::PI;

use super::inputs::{
    DerivationInputs, InputField, M_PER_IN, Projection, field, inferred_extra_bending_n_per_m,
};
use super::step::{Agreement, DerivationStep};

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

pub(super) struct Builder {
    pub(super) steps: Vec<DerivationStep>,
    pub(super) values: HashMap<&'static str, f64>,
    /// The paper's chain (for operands the paper does not print), when building the user's chain.
    paper: Option<HashMap<&'static str, f64>>,
    printed: HashMap<&'static str, &'static str>,
    /// Keys of given values: taken as exact, so they add nothing to a line's rounding tolerance.
    inputs: std::collections::HashSet<&'static str>,
    /// Operands the paper's own lines do not have, with the neutral value its lines imply.
    absent_in_paper: HashMap<&'static str, f64>,
}

impl Builder {
    pub(super) fn get(&self, key: &str) -> f64 {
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

pub(super) fn build(
    inputs: &DerivationInputs,
    paper: Option<HashMap<&'static str, f64>>,
) -> Builder {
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
