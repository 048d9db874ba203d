//! The platform run's energy balance: the work of the held actuator force, the structure's and the contact spring's energy, and the energy the damping dissipates, each integrated exactly.
//!
//! Between two changes of a held input or of the contact mode the state moves as
//! `z(t) = exp(A t) z0`, so the energy a damping `c` dissipates over a step of length `h`,
//! `int c v(t)^2 dt`, is the quadratic form `z0' W(h) z0` with
//! `W(h) = int_0^h exp(A' t) Q exp(A t) dt` (`Q` holding `c` at the velocity), which is the
//! product of two blocks of one matrix exponential (Van Loan 1978):
//! `exp([[-A', Q], [0, A]] h) = [[F11, F12], [0, F22]]`, `W = F22' F12`. It is computed on the
//! balanced system (the engine's `D^-1 A D`), per contact mode and standard step, and afresh for
//! the part steps an event leaves. A contact that opens with its spring still compressed (the
//! Kelvin-Voigt force reaching zero while `d > 0`) loses `k d^2 / 2` at the release: counted as
//! dissipated. The actuator force is held over each control period, so its work there is
//! `Fa (x1(end) - x1(start))`, exactly.

use nalgebra::{DMatrix, SMatrix, SVector};

type Mat<const N: usize> = SMatrix<f64, N, N>;
type Vect<const N: usize> = SVector<f64, N>;

/// The dissipation bookkeeping of one run.
#[derive(Debug, Clone)]
pub(crate) struct Audit<const N: usize> {
    /// The dissipation matrix per contact mode (on `z`).
    q: [Mat<N>; 3],
    /// The balancing scales of the engine's matrices.
    scales: Vect<N>,
    /// `W(h)` per mode and standard step.
    cache: [[Option<Mat<N>>; 2]; 3],
    /// The energy dissipated so far [J].
    pub dissipated_j: f64,
}

impl<const N: usize> Audit<N> {
    /// The audit of dampings `q` per mode (`zᵀ q z` the power dissipated).
    pub fn new(q: [Mat<N>; 3], scales: Vect<N>) -> Self {
        Self {
            q,
            scales,
            cache: [[None; 2]; 3],
            dissipated_j: 0.0,
        }
    }

    /// Adds the energy dissipated from `z0` over `h` in `mode` (`a` its system matrix);
    /// `standard`: the step is the standard `piece`'s whole length (cached).
    pub fn step(&mut self, mode: usize, a: &Mat<N>, z0: &Vect<N>, h: f64, standard: Option<usize>) {
        if h <= 0.0 {
            return;
        }
        let w = match standard {
            Some(piece) => {
                if self.cache[mode][piece].is_none() {
                    self.cache[mode][piece] = Some(self.gram(mode, a, h));
                }
                self.cache[mode][piece].unwrap_or_else(Mat::<N>::zeros)
            }
            None => self.gram(mode, a, h),
        };
        self.dissipated_j += z0.dot(&(w * z0));
    }

    /// `W(h)` for `mode` by Van Loan's exponential on the balanced system:
    /// `z = D y`, so `W_z = D^-1 W_y D^-1` with `W_y` of `(D^-1 A D, D Q D)`.
    fn gram(&self, mode: usize, a: &Mat<N>, h: f64) -> Mat<N> {
        let d = &self.scales;
        let ab = Mat::<N>::from_fn(|i, j| a[(i, j)] * d[j] / d[i]);
        let qb = Mat::<N>::from_fn(|i, j| self.q[mode][(i, j)] * d[i] * d[j]);
        let mut m = DMatrix::<f64>::zeros(2 * N, 2 * N);
        for i in 0..N {
            for j in 0..N {
                m[(i, j)] = -ab[(j, i)] * h;
                m[(i, N + j)] = qb[(i, j)] * h;
                m[(N + i, N + j)] = ab[(i, j)] * h;
            }
        }
        let e = m.exp();
        let f12 = e.view((0, N), (N, N));
        let f22 = e.view((N, N), (N, N));
        let wy = f22.transpose() * f12;
        Mat::<N>::from_fn(|i, j| 0.5 * (wy[(i, j)] + wy[(j, i)]) / (d[i] * d[j]))
    }
}

/// The platform run's energy balance [J]: `work = (energy_end - energy_start) + dissipated`
/// up to rounding.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyBalance {
    /// The work of the actuator force on m1.
    pub actuator_work_j: f64,
    /// The structure's and the contact spring's energy at the start.
    pub energy_start_j: f64,
    /// The same at the end.
    pub energy_end_j: f64,
    /// The energy dissipated by c1 and the contact damping (and lost at releases).
    pub dissipated_j: f64,
    /// The largest held actuator force magnitude [N].
    pub peak_actuator_force_n: f64,
}

impl EnergyBalance {
    /// `work - (end - start) - dissipated` [J].
    pub fn residual_j(&self) -> f64 {
        self.actuator_work_j - (self.energy_end_j - self.energy_start_j) - self.dissipated_j
    }

    /// The largest of the terms [J]: the scale a residual is judged against.
    pub fn scale_j(&self) -> f64 {
        [
            self.actuator_work_j,
            self.energy_start_j,
            self.energy_end_j,
            self.dissipated_j,
        ]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
    }
}
