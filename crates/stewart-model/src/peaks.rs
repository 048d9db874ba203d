//! Peaks of a simulated response: the largest |value| of each displacement and velocity, of the
//! force in each element and of the base reaction, with the time it occurs.

use serde::Serialize;

use crate::params::Parameters;
use crate::simulation::{Sample, TimeSeries};
use crate::system::base_reaction_n;

/// The signed value at the largest |value| and its time.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Peak {
    /// The value (with its sign) where |value| is largest.
    pub value: f64,
    /// When [s].
    #[serde(rename = "t")]
    pub t_s: f64,
}

impl Peak {
    #[inline(always)]
    fn observe(&mut self, v: f64, t_s: f64) {
        if v.abs() > self.value.abs() {
            *self = Self { value: v, t_s };
        }
    }
}

/// The peaks of one response.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResponsePeaks {
    /// x1, x2, x3 [m].
    pub x_m: [Peak; 3],
    /// v1, v2, v3 [m/s].
    pub v_m_per_s: [Peak; 3],
    /// Forces in k1 (k1 x1), k2 (k2 (x1 - x2)), k3 (k3 (x2 - x3)), k4 (k4 x3), c1 (c1 x1') [N].
    pub element_n: [Peak; 5],
    /// The base reaction `k1 x1 + c1 x1' + k4 x3` [N].
    pub base_reaction_n: Peak,
}

impl ResponsePeaks {
    /// Takes one sample into account.
    #[inline]
    pub fn observe(&mut self, p: &Parameters, s: &Sample) {
        let (x, v, t) = (&s.x_m, &s.v_m_per_s, s.t_s);
        for i in 0..3 {
            self.x_m[i].observe(x[i], t);
            self.v_m_per_s[i].observe(v[i], t);
        }
        let f = [
            p.k1_n_per_m * x[0],
            p.k2_n_per_m * (x[0] - x[1]),
            p.k3_n_per_m * (x[1] - x[2]),
            p.k4_n_per_m * x[2],
            p.c1_n_s_per_m * v[0],
        ];
        for (slot, value) in self.element_n.iter_mut().zip(f) {
            slot.observe(value, t);
        }
        self.base_reaction_n.observe(base_reaction_n(p, x, v), t);
    }

    /// The peaks of a stored history.
    pub fn of_series(p: &Parameters, series: &TimeSeries) -> Self {
        let mut out = Self::default();
        for k in 0..series.len() {
            if let Some(s) = series.sample(k) {
                out.observe(p, &s);
            }
        }
        out
    }
}
