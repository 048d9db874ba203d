//! The calibration's model: the exact simulated outputs of a time record (first-order hold on Fa,
//! matrix exponentials) or the exact frequency response, with their analytic sensitivities to the
//! logarithm of each free parameter (forward sensitivity equations, discretised exactly).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_complex::Complex64;

use super::data::{Channel, ChannelKind, FrequencyRecord, TimeRecord};
use crate::error::ModelError;
use crate::params::{MAX_MAGNITUDE, MIN_MAGNITUDE, ParamName, Parameters};
use crate::system::{Mat6, State6, damping_matrix, mass_matrix, state_matrices, stiffness_matrix};

type Mat14 = SMatrix<f64, 14, 14>;
type Mat8 = SMatrix<f64, 8, 8>;
type Vec6 = SVector<f64, 6>;

/// `p` with each free parameter set to `exp(theta_j)` (clamped to the allowed magnitudes).
pub(super) fn with_theta(p: &Parameters, free: &[ParamName], theta: &[f64]) -> Parameters {
    let mut q = *p;
    for (name, t) in free.iter().zip(theta) {
        // exp(ln 1e13) can round just above the allowed range.
        *q.get_mut(*name) = t.exp().clamp(MIN_MAGNITUDE, MAX_MAGNITUDE);
    }
    q
}

/// `p dK/dp`, `p dC/dp`, `p dM/dp` of one parameter: the part of each matrix it scales.
fn scaled_derivatives(
    p: &Parameters,
    name: ParamName,
) -> (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let mut dk = Matrix3::zeros();
    let mut dc = Matrix3::zeros();
    let mut dm = Matrix3::zeros();
    let spring = |dk: &mut Matrix3<f64>, i: usize, j: usize, k: f64| {
        dk[(i, i)] += k;
        dk[(j, j)] += k;
        dk[(i, j)] -= k;
        dk[(j, i)] -= k;
    };
    match name {
        ParamName::M1 => dm[(0, 0)] = p.m1_kg,
        ParamName::M2 => dm[(1, 1)] = p.m2_kg,
        ParamName::M3 => dm[(2, 2)] = p.m3_kg,
        ParamName::K1 => dk[(0, 0)] = p.k1_n_per_m,
        ParamName::K2 => spring(&mut dk, 0, 1, p.k2_n_per_m),
        ParamName::K3 => spring(&mut dk, 1, 2, p.k3_n_per_m),
        ParamName::K4 => dk[(2, 2)] = p.k4_n_per_m,
        ParamName::C1 => dc[(0, 0)] = p.c1_n_s_per_m,
    }
    (dk, dc, dm)
}

/// `p dA/dp` and `p dB/dp` of the first-order form `s' = A s + B Fa`.
fn state_derivatives(p: &Parameters, name: ParamName) -> (Mat6, State6) {
    let (dk, dc, dm) = scaled_derivatives(p, name);
    let k = stiffness_matrix(p);
    let c = damping_matrix(p);
    let m_inv = Vector3::new(1.0 / p.m1_kg, 1.0 / p.m2_kg, 1.0 / p.m3_kg);
    // A_lower = -M^-1 [K C], B_lower = M^-1 e1; d(M^-1) = -M^-1 dM M^-1.
    let mut da = Mat6::zeros();
    let mut db = State6::zeros();
    for i in 0..3 {
        let dmi = -dm[(i, i)] * m_inv[i] * m_inv[i];
        for j in 0..3 {
            da[(i + 3, j)] = -dk[(i, j)] * m_inv[i] - k[(i, j)] * dmi;
            da[(i + 3, j + 3)] = -dc[(i, j)] * m_inv[i] - c[(i, j)] * dmi;
        }
        if i == 0 {
            db[3] = dmi;
        }
    }
    (da, db)
}

/// The simulated outputs of a record (one vector per channel, the record's order) and, when asked,
/// their derivatives by `ln p_j` for each free parameter (`[channel][parameter][sample]`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prediction {
    /// Model outputs per channel.
    pub outputs: Vec<Vec<f64>>,
    /// `d output / d ln p_j` per channel and free parameter (empty when not asked).
    pub sensitivities: Vec<Vec<Vec<f64>>>,
}

fn check_step(a: &Mat6, h: f64) -> Result<(), ModelError> {
    // The simulator's limit: the exponential stays accurate with scaling and squaring below it.
    let norm = a.norm() * h;
    crate::simulation::check_exponent_norm(norm, h).map_err(|_| {
        ModelError::Numerical(format!(
            "the sample step {h:e} s is far too long for the model's fastest modes (||A|| h = {norm:e}): resample the record finer"
        ))
    })
}

fn output_value(ch: Channel, p: &Parameters, a: &Mat6, b: &State6, s: &State6, fa: f64) -> f64 {
    match ch.kind() {
        ChannelKind::Displacement(i) => s[i],
        ChannelKind::Velocity(i) => s[3 + i],
        ChannelKind::Acceleration(i) => (a.row(3 + i) * s)[0] + b[3 + i] * fa,
        ChannelKind::SensorForce => p.k2_n_per_m * (s[0] - s[1]),
    }
}

/// The model's outputs for `record` (starting at rest in static equilibrium under the first Fa
/// sample) and, if `free` is not empty and `sensitivities` is set, their log-parameter derivatives.
pub fn predict_time(
    p: &Parameters,
    record: &TimeRecord,
    free: &[ParamName],
    sensitivities: bool,
) -> Result<Prediction, ModelError> {
    p.validate()?;
    let n = record.t_s.len();
    let h = record.dt_s();
    let (a, b) = state_matrices(p);
    check_step(&a, h)?;
    let k_inv = stiffness_matrix(p).try_inverse().ok_or_else(|| {
        ModelError::Unsolvable(
            "the stiffness matrix is singular (k1 = k4 = 0?): no static starting state".to_owned(),
        )
    })?;
    let f0 = record.fa_n.first().copied().unwrap_or(0.0);
    let x0 = k_inv * Vector3::new(f0, 0.0, 0.0);
    let mut s0 = State6::zeros();
    s0.fixed_rows_mut::<3>(0).copy_from(&x0);
    let channels: Vec<Channel> = record.channels.iter().map(|(c, _)| *c).collect();

    // The state alone: z = (s, F, slope) with F' = slope.
    let mut aug = Mat8::zeros();
    aug.fixed_view_mut::<6, 6>(0, 0).copy_from(&a);
    aug.fixed_view_mut::<6, 1>(0, 6).copy_from(&b);
    aug[(6, 7)] = 1.0;
    let e = (aug * h).exp();
    let phi: Mat6 = e.fixed_view::<6, 6>(0, 0).into_owned();
    let g0: Vec6 = e.fixed_view::<6, 1>(0, 6).into_owned();
    let g1: Vec6 = e.fixed_view::<6, 1>(0, 7).into_owned();
    if !phi.iter().all(|v| v.is_finite()) {
        return Err(ModelError::Numerical(
            "the step propagator is not finite".to_owned(),
        ));
    }
    let slope = |k: usize| (record.fa_n[k + 1] - record.fa_n[k]) / h;

    let mut outputs = vec![Vec::with_capacity(n); channels.len()];
    let keep_states = sensitivities && !free.is_empty();
    let mut states = Vec::with_capacity(if keep_states { n } else { 0 });
    let mut s = s0;
    for k in 0..n {
        let fa = record.fa_n[k];
        for (ci, ch) in channels.iter().enumerate() {
            outputs[ci].push(output_value(*ch, p, &a, &b, &s, fa));
        }
        if keep_states {
            states.push(s);
        }
        if k + 1 < n {
            s = phi * s + g0 * fa + g1 * slope(k);
        }
    }
    if outputs.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ModelError::Numerical(
            "the simulated outputs are not finite".to_owned(),
        ));
    }
    let mut sens = Vec::new();
    if keep_states {
        sens = vec![vec![Vec::with_capacity(n); free.len()]; channels.len()];
        for (j, name) in free.iter().enumerate() {
            let (da, db) = state_derivatives(p, *name);
            let mut big = Mat14::zeros();
            big.fixed_view_mut::<6, 6>(0, 0).copy_from(&a);
            big.fixed_view_mut::<6, 6>(6, 6).copy_from(&a);
            big.fixed_view_mut::<6, 6>(6, 0).copy_from(&da);
            big.fixed_view_mut::<6, 1>(0, 12).copy_from(&b);
            big.fixed_view_mut::<6, 1>(6, 12).copy_from(&db);
            big[(12, 13)] = 1.0;
            let e = (big * h).exp();
            let psi: Mat6 = e.fixed_view::<6, 6>(6, 0).into_owned();
            let phi_s: Mat6 = e.fixed_view::<6, 6>(6, 6).into_owned();
            let l0: Vec6 = e.fixed_view::<6, 1>(6, 12).into_owned();
            let l1: Vec6 = e.fixed_view::<6, 1>(6, 13).into_owned();
            // The static start moves with the stiffnesses: dx0 = -K^-1 (p dK/dp) x0.
            let (dk, _, _) = scaled_derivatives(p, *name);
            let dx0 = -(k_inv * (dk * x0));
            let mut ds = State6::zeros();
            ds.fixed_rows_mut::<3>(0).copy_from(&dx0);
            let is_k2 = *name == ParamName::K2;
            for k in 0..n {
                let fa = record.fa_n[k];
                let st = &states[k];
                for (ci, ch) in channels.iter().enumerate() {
                    let v = match ch.kind() {
                        ChannelKind::Displacement(i) => ds[i],
                        ChannelKind::Velocity(i) => ds[3 + i],
                        ChannelKind::Acceleration(i) => {
                            (a.row(3 + i) * ds)[0] + (da.row(3 + i) * st)[0] + db[3 + i] * fa
                        }
                        ChannelKind::SensorForce => {
                            let mut v = p.k2_n_per_m * (ds[0] - ds[1]);
                            if is_k2 {
                                v += p.k2_n_per_m * (st[0] - st[1]);
                            }
                            v
                        }
                    };
                    sens[ci][j].push(v);
                }
                if k + 1 < n {
                    ds = psi * st + phi_s * ds + l0 * fa + l1 * slope(k);
                }
            }
        }
        if sens.iter().flatten().flatten().any(|v| !v.is_finite()) {
            return Err(ModelError::Numerical(
                "the output sensitivities are not finite".to_owned(),
            ));
        }
    }
    Ok(Prediction {
        outputs,
        sensitivities: sens,
    })
}

/// The exact frequency response of `output` per Fa at `omega` and, for each of `free`, its
/// derivative by `ln p_j`.
pub fn response_with_sensitivities(
    p: &Parameters,
    output: Channel,
    omega_rad_s: f64,
    free: &[ParamName],
) -> Result<(Complex64, Vec<Complex64>), ModelError> {
    let w = omega_rad_s;
    let m = mass_matrix(p);
    let k = stiffness_matrix(p);
    let c = damping_matrix(p);
    let z: Matrix3<Complex64> =
        Matrix3::from_fn(|i, j| Complex64::new(k[(i, j)] - w * w * m[(i, j)], w * c[(i, j)]));
    let lu = z.lu();
    let x = lu
        .solve(&Vector3::new(
            Complex64::new(1.0, 0.0),
            Complex64::new(0.0, 0.0),
            Complex64::new(0.0, 0.0),
        ))
        .ok_or_else(|| {
            ModelError::Unsolvable(format!(
                "the dynamic stiffness is singular at {} Hz",
                w / std::f64::consts::TAU
            ))
        })?;
    let of = |x: &Vector3<Complex64>| -> Complex64 {
        match output.kind() {
            ChannelKind::Displacement(i) => x[i],
            ChannelKind::Velocity(i) => x[i] * Complex64::new(0.0, w),
            ChannelKind::Acceleration(i) => x[i] * (-w * w),
            ChannelKind::SensorForce => (x[0] - x[1]) * p.k2_n_per_m,
        }
    };
    let h = of(&x);
    let mut d = Vec::with_capacity(free.len());
    for name in free {
        let (dk, dc, dm) = scaled_derivatives(p, *name);
        let dz: Matrix3<Complex64> = Matrix3::from_fn(|i, j| {
            Complex64::new(dk[(i, j)] - w * w * dm[(i, j)], w * dc[(i, j)])
        });
        let rhs = -(dz * x);
        let dx = lu.solve(&rhs).ok_or_else(|| {
            ModelError::Unsolvable("the dynamic stiffness is singular".to_owned())
        })?;
        let mut dh = of(&dx);
        if output == Channel::FSensor && *name == ParamName::K2 {
            dh += (x[0] - x[1]) * p.k2_n_per_m;
        }
        d.push(dh);
    }
    Ok((h, d))
}

/// The model's response at every frequency of `record`.
pub fn predict_frequency(
    p: &Parameters,
    record: &FrequencyRecord,
) -> Result<Vec<Complex64>, ModelError> {
    p.validate()?;
    record
        .frequency_hz
        .iter()
        .map(|f| {
            response_with_sensitivities(p, record.output, std::f64::consts::TAU * f, &[])
                .map(|r| r.0)
        })
        .collect()
}
