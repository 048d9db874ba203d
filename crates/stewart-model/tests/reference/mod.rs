//! Reference results computed without the engine's algorithms (closed forms, independent methods).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use stewart_model::Parameters;

/// Roots of det(K - lambda M) = 0 from the cubic's closed (trigonometric) form, ascending: w^2.
pub fn eigenvalues_by_cubic(p: &Parameters) -> [f64; 3] {
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let (m1, m2, m3) = (p.m1_kg, p.m2_kg, p.m3_kg);
    let (a11, a22, a33) = (k1 + k2, k2 + k3, k3 + k4);
    let c3 = -m1 * m2 * m3;
    let c2 = a11 * m2 * m3 + m1 * (a22 * m3 + a33 * m2);
    let c1 = -(a11 * (a22 * m3 + a33 * m2) + m1 * (a22 * a33 - k3 * k3)) + k2 * k2 * m3;
    let c0 = a11 * (a22 * a33 - k3 * k3) - k2 * k2 * a33;
    // x^3 + a x^2 + b x + c = 0
    let (a, b, c) = (c2 / c3, c1 / c3, c0 / c3);
    let q = (a * a - 3.0 * b) / 9.0;
    let r = (2.0 * a * a * a - 9.0 * a * b + 27.0 * c) / 54.0;
    let theta = (r / q.powf(1.5)).clamp(-1.0, 1.0).acos();
    let s = -2.0 * q.sqrt();
    let mut roots = [
        s * (theta / 3.0).cos() - a / 3.0,
        s * ((theta + 2.0 * std::f64::consts::PI) / 3.0).cos() - a / 3.0,
        s * ((theta - 2.0 * std::f64::consts::PI) / 3.0).cos() - a / 3.0,
    ];
    roots.sort_by(f64::total_cmp);
    roots
}

/// The static deflection per newton at m1 from the spring network: k1 in parallel with the chain
/// k2-k3-k4 in series; the chain's displacement divides in proportion to the compliances.
pub fn static_deflection_by_network(p: &Parameters) -> [f64; 3] {
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let chain_compliance = 1.0 / k2 + 1.0 / k3 + 1.0 / k4;
    let x1 = 1.0 / (k1 + 1.0 / chain_compliance);
    let x2 = x1 * (1.0 / k3 + 1.0 / k4) / chain_compliance;
    let x3 = x1 * (1.0 / k4) / chain_compliance;
    [x1, x2, x3]
}

/// Relative difference scaled by a reference magnitude.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.abs().max(f64::MIN_POSITIVE)
}
