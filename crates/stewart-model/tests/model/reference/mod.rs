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

/// The number of generalised eigenvalues of (K, M) below `lambda`: the negative pivots of the
/// tridiagonal LDL' of K - lambda M (Sylvester's law of inertia).
fn eigenvalues_below(p: &Parameters, lambda: f64) -> usize {
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let diag = [
        k1 + k2 - lambda * p.m1_kg,
        k2 + k3 - lambda * p.m2_kg,
        k3 + k4 - lambda * p.m3_kg,
    ];
    let off = [-k2, -k3];
    let mut count = 0;
    let mut d = diag[0];
    for i in 0..3 {
        if i > 0 {
            let prev = if d == 0.0 { f64::MIN_POSITIVE } else { d };
            d = diag[i] - off[i - 1] * off[i - 1] / prev;
        }
        if d < 0.0 {
            count += 1;
        }
    }
    count
}

/// The undamped w^2 ascending, each to full relative precision, by bisection on the inertia count
/// (independent of the cubic's closed form, whose smallest root loses digits when the roots span
/// many decades, and of the engine's symmetric eigensolver).
pub fn eigenvalues_by_bisection(p: &Parameters) -> [f64; 3] {
    let (k1, k2, k3, k4) = (p.k1_n_per_m, p.k2_n_per_m, p.k3_n_per_m, p.k4_n_per_m);
    let (m1, m2, m3) = (p.m1_kg, p.m2_kg, p.m3_kg);
    // Gershgorin bound on M^-1 K (diagonal M): every eigenvalue lies in (0, hi].
    let hi = ((k1 + 2.0 * k2) / m1)
        .max((2.0 * k2 + 2.0 * k3) / m2)
        .max((2.0 * k3 + k4) / m3)
        * 1.01;
    let mut out = [0.0; 3];
    for (i, slot) in out.iter_mut().enumerate() {
        // Bisect in log space: the count of eigenvalues below lambda passes i + 1 at lambda_i.
        let (mut lo, mut up) = (hi * 1e-40, hi);
        for _ in 0..400 {
            let mid = (lo * up).sqrt();
            if eigenvalues_below(p, mid) > i {
                up = mid;
            } else {
                lo = mid;
            }
            if up - lo <= 1e-15 * up {
                break;
            }
        }
        *slot = 0.5 * (lo + up);
    }
    out
}
