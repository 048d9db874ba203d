//! The paper's equations as matrices (M, C, K, first-order A, B) and the outputs derived from a state.
//!
//! `m1 x1'' + c1 x1' + k1 x1 + k2 (x1 - x2) = Fa`
//! `m2 x2'' + k2 (x2 - x1) + k3 (x2 - x3) = 0`
//! `m3 x3'' + k3 (x3 - x2) + k4 x3 = 0`
//!
//! State order: x1, x2, x3, v1, v2, v3. Note: the paper's printed state-space form omits the
//! `+ k2/m2 x1` coupling term in the second row; the matrices here follow the equations above.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::params::Parameters;

/// 3x3 matrix of f64.
pub type Mat3 = Matrix3<f64>;
/// 6x6 first-order system matrix.
pub type Mat6 = SMatrix<f64, 6, 6>;
/// 6-element state (x1, x2, x3, v1, v2, v3).
pub type State6 = SVector<f64, 6>;

/// The mass matrix M = diag(m1, m2, m3) [kg].
pub fn mass_matrix(p: &Parameters) -> Mat3 {
    Mat3::from_diagonal(&Vector3::new(p.m1_kg, p.m2_kg, p.m3_kg))
}

/// The damping matrix C: only c1 (ground to m1) [N s/m].
pub fn damping_matrix(p: &Parameters) -> Mat3 {
    let mut c = Mat3::zeros();
    c[(0, 0)] = p.c1_n_s_per_m;
    c
}

/// The stiffness matrix K [N/m]: tridiagonal, from the chain ground-k1-m1-k2-m2-k3-m3-k4-frame.
pub fn stiffness_matrix(p: &Parameters) -> Mat3 {
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    Mat3::new(k1 + k2, -k2, 0.0, -k2, k2 + k3, -k3, 0.0, -k3, k3 + k4)
}

/// The first-order system `s' = A s + B Fa` with s = (x1, x2, x3, v1, v2, v3).
pub fn state_matrices(p: &Parameters) -> (Mat6, State6) {
    let m_inv = Vector3::new(1.0 / p.m1_kg, 1.0 / p.m2_kg, 1.0 / p.m3_kg);
    let k = stiffness_matrix(p);
    let c = damping_matrix(p);
    let mut a = Mat6::zeros();
    for i in 0..3 {
        a[(i, i + 3)] = 1.0;
        for j in 0..3 {
            a[(i + 3, j)] = -k[(i, j)] * m_inv[i];
            a[(i + 3, j + 3)] = -c[(i, j)] * m_inv[i];
        }
    }
    let mut b = State6::zeros();
    b[3] = m_inv[0];
    (a, b)
}

/// Forces in each element [N], positive in tension... i.e. the spring force `k * stretch` with the
/// sign convention of the equations (`k2 (x1 - x2)` acts downwards on m1 when positive).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ElementForces {
    /// `k1 x1` [N]
    pub k1_n: f64,
    /// `k2 (x1 - x2)` [N]
    pub k2_n: f64,
    /// `k3 (x2 - x3)` [N]
    pub k3_n: f64,
    /// `k4 x3` [N]
    pub k4_n: f64,
    /// `c1 v1` [N]
    pub c1_n: f64,
}

impl ElementForces {
    /// The element names in the order of [`ElementForces::as_array`].
    pub const NAMES: [&'static str; 5] = ["k1", "k2", "k3", "k4", "c1"];

    /// The forces in the order k1, k2, k3, k4, c1.
    pub fn as_array(&self) -> [f64; 5] {
        [self.k1_n, self.k2_n, self.k3_n, self.k4_n, self.c1_n]
    }
}

/// Everything derived from one state and the input force at that instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DerivedOutputs {
    /// x1'', x2'', x3'' [m/s^2]
    pub acceleration_m_per_s2: [f64; 3],
    /// The force in each spring and the damper [N].
    pub forces: ElementForces,
    /// The force the passive elements put into the ground and the fixed frame:
    /// `k1 x1 + c1 v1 + k4 x3` [N]. Equal to Fa in static equilibrium.
    pub base_reaction_n: f64,
    /// `1/2 m_i v_i^2` for each mass [J].
    pub kinetic_j: [f64; 3],
    /// `1/2 k stretch^2` for k1..k4 [J].
    pub potential_j: [f64; 4],
}

impl DerivedOutputs {
    /// Computes accelerations, element forces, base reaction and energies.
    pub fn new(p: &Parameters, x_m: &[f64; 3], v_m_per_s: &[f64; 3], fa_n: f64) -> Self {
        let forces = ElementForces {
            k1_n: p.k1_n_per_m * x_m[0],
            k2_n: p.k2_n_per_m * (x_m[0] - x_m[1]),
            k3_n: p.k3_n_per_m * (x_m[1] - x_m[2]),
            k4_n: p.k4_n_per_m * x_m[2],
            c1_n: p.c1_n_s_per_m * v_m_per_s[0],
        };
        let acceleration_m_per_s2 = [
            (fa_n - forces.c1_n - forces.k1_n - forces.k2_n) / p.m1_kg,
            (forces.k2_n - forces.k3_n) / p.m2_kg,
            (forces.k3_n - forces.k4_n) / p.m3_kg,
        ];
        let m = [p.m1_kg, p.m2_kg, p.m3_kg];
        let kinetic_j = [0, 1, 2].map(|i| 0.5 * m[i] * v_m_per_s[i] * v_m_per_s[i]);
        let stretch = [x_m[0], x_m[0] - x_m[1], x_m[1] - x_m[2], x_m[2]];
        let k = [p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m];
        let potential_j = [0, 1, 2, 3].map(|i| 0.5 * k[i] * stretch[i] * stretch[i]);
        Self {
            acceleration_m_per_s2,
            forces,
            base_reaction_n: forces.k1_n + forces.c1_n + forces.k4_n,
            kinetic_j,
            potential_j,
        }
    }

    /// Total kinetic energy [J].
    pub fn kinetic_total_j(&self) -> f64 {
        self.kinetic_j.iter().sum()
    }

    /// Total potential energy [J].
    pub fn potential_total_j(&self) -> f64 {
        self.potential_j.iter().sum()
    }
}

/// The force into the ground and the fixed frame: `k1 x1 + c1 x1' + k4 x3` [N].
pub fn base_reaction_n(p: &Parameters, x_m: &[f64; 3], v_m_per_s: &[f64; 3]) -> f64 {
    p.k1_n_per_m * x_m[0] + p.c1_n_s_per_m * v_m_per_s[0] + p.k4_n_per_m * x_m[2]
}

/// The total mechanical energy `1/2 v' M v + 1/2 x' K x` [J].
pub fn mechanical_energy_j(p: &Parameters, x_m: &[f64; 3], v_m_per_s: &[f64; 3]) -> f64 {
    let d = DerivedOutputs::new(p, x_m, v_m_per_s, 0.0);
    d.kinetic_total_j() + d.potential_total_j()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn quadratic_forms_match_element_energies() {
        let p = Parameters::paper();
        let x = [1e-4, -2e-4, 3e-4];
        let v = [0.1, -0.3, 0.2];
        let xv = Vector3::from(x);
        let vv = Vector3::from(v);
        let by_matrix = 0.5 * (vv.transpose() * mass_matrix(&p) * vv)[0]
            + 0.5 * (xv.transpose() * stiffness_matrix(&p) * xv)[0];
        assert_relative_eq!(
            mechanical_energy_j(&p, &x, &v),
            by_matrix,
            max_relative = 1e-13
        );
    }

    #[test]
    fn accelerations_match_first_order_form() {
        let p = Parameters::paper();
        let (a, b) = state_matrices(&p);
        let s = State6::new(1e-4, -2e-4, 3e-4, 0.1, -0.3, 0.2);
        let fa = 1234.0;
        let ds = a * s + b * fa;
        let d = DerivedOutputs::new(&p, &[s[0], s[1], s[2]], &[s[3], s[4], s[5]], fa);
        for i in 0..3 {
            assert_relative_eq!(d.acceleration_m_per_s2[i], ds[i + 3], max_relative = 1e-12);
        }
    }
}
