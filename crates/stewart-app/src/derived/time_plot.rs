//! The time view's channels, derived from a simulated history and decimated for drawing (min and
//! max per bucket, so peaks survive), computed once per recompute.

use stewart_model::Parameters;
use stewart_model::simulation::{TimeSeries, energy_balance_residual_j};
use stewart_model::system::{DerivedOutputs, mechanical_energy_j};

use crate::state::PlotToggles;
use crate::units::Quantity;

/// Points kept per plotted line.
pub const MAX_POINTS: usize = 2000;

/// One plotted channel: name, quantity, decimated (t, value) in SI.
#[derive(Debug, Clone)]
pub struct Channel {
    /// Legend name.
    pub name: &'static str,
    /// For units.
    pub quantity: Quantity,
    /// (t [s], value [SI]).
    pub points: Vec<[f64; 2]>,
}

/// Every channel the time view can show.
#[derive(Debug, Clone, Default)]
pub struct PlotData {
    /// x1, x2, x3.
    pub displacement: Vec<Channel>,
    /// Fa.
    pub force_input: Vec<Channel>,
    /// v1, v2, v3.
    pub velocity: Vec<Channel>,
    /// a1, a2, a3.
    pub acceleration: Vec<Channel>,
    /// k1..k4, c1, base reaction.
    pub forces: Vec<Channel>,
    /// kinetic, potential, dissipated, input work, balance residual.
    pub energy: Vec<Channel>,
    /// Kinetic energy per mass and potential energy per spring.
    pub energy_elements: Vec<Channel>,
}

/// At most `max_points` of (t, y): per bucket its minimum and maximum, in time order.
pub fn min_max_decimate(t: &[f64], y: &[f64], max_points: usize) -> Vec<[f64; 2]> {
    let n = t.len().min(y.len());
    if n <= max_points {
        return (0..n).map(|k| [t[k], y[k]]).collect();
    }
    let buckets = (max_points / 2).max(1);
    let mut out = Vec::with_capacity(max_points + 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1).min(n);
        let (mut kmin, mut kmax) = (lo, lo);
        for k in lo..hi {
            if y[k] < y[kmin] {
                kmin = k;
            }
            if y[k] > y[kmax] {
                kmax = k;
            }
        }
        let (a, b2) = if kmin <= kmax {
            (kmin, kmax)
        } else {
            (kmax, kmin)
        };
        out.push([t[a], y[a]]);
        if b2 != a {
            out.push([t[b2], y[b2]]);
        }
    }
    out
}

impl PlotData {
    /// The channels of one plot by its id (`x`, `fa`, `v`, `a`, `forces`, `energy`, `energy_elements`).
    pub fn group(&self, id: &str) -> &[Channel] {
        match id {
            "x" => &self.displacement,
            "fa" => &self.force_input,
            "v" => &self.velocity,
            "a" => &self.acceleration,
            "forces" => &self.forces,
            "energy" => &self.energy,
            "energy_elements" => &self.energy_elements,
            _ => &[],
        }
    }

    /// Derives and decimates the channels the toggles ask for from a simulated history.
    pub fn new(p: &Parameters, s: &TimeSeries, toggles: PlotToggles) -> Self {
        let t = &s.t_s;
        let ch = |name, quantity, y: &[f64]| Channel {
            name,
            quantity,
            points: min_max_decimate(t, y, MAX_POINTS),
        };
        let mut out = Self {
            displacement: vec![
                ch("x1", Quantity::Displacement, &s.x_m[0]),
                ch("x2", Quantity::Displacement, &s.x_m[1]),
                ch("x3", Quantity::Displacement, &s.x_m[2]),
            ],
            force_input: vec![ch("Fa", Quantity::Force, &s.fa_n)],
            ..Self::default()
        };
        if toggles.velocities {
            out.velocity = vec![
                ch("v1", Quantity::Velocity, &s.v_m_per_s[0]),
                ch("v2", Quantity::Velocity, &s.v_m_per_s[1]),
                ch("v3", Quantity::Velocity, &s.v_m_per_s[2]),
            ];
        }
        if !(toggles.accelerations || toggles.forces || toggles.energies) {
            return out;
        }
        let n = s.len();
        let mut cols: Vec<Vec<f64>> = (0..21).map(|_| Vec::with_capacity(n)).collect();
        let e0 = s
            .sample(0)
            .map_or(0.0, |s0| mechanical_energy_j(p, &s0.x_m, &s0.v_m_per_s));
        for k in 0..n {
            let Some(sample) = s.sample(k) else { break };
            let d = DerivedOutputs::new(p, &sample.x_m, &sample.v_m_per_s, sample.fa_n);
            let f = d.forces.as_array();
            let values = [
                d.acceleration_m_per_s2[0],
                d.acceleration_m_per_s2[1],
                d.acceleration_m_per_s2[2],
                f[0],
                f[1],
                f[2],
                f[3],
                f[4],
                d.base_reaction_n,
                d.kinetic_total_j(),
                d.potential_total_j(),
                sample.dissipated_j,
                sample.work_j,
                energy_balance_residual_j(p, &sample, e0),
                d.kinetic_j[0],
                d.kinetic_j[1],
                d.kinetic_j[2],
                d.potential_j[0],
                d.potential_j[1],
                d.potential_j[2],
                d.potential_j[3],
            ];
            for (c, v) in cols.iter_mut().zip(values) {
                c.push(v);
            }
        }
        if toggles.accelerations {
            out.acceleration = vec![
                ch("a1", Quantity::Acceleration, &cols[0]),
                ch("a2", Quantity::Acceleration, &cols[1]),
                ch("a3", Quantity::Acceleration, &cols[2]),
            ];
        }
        if toggles.forces {
            out.forces = vec![
                ch("k1 x1", Quantity::Force, &cols[3]),
                ch("k2 (x1-x2)", Quantity::Force, &cols[4]),
                ch("k3 (x2-x3)", Quantity::Force, &cols[5]),
                ch("k4 x3", Quantity::Force, &cols[6]),
                ch("c1 v1", Quantity::Force, &cols[7]),
                ch("base reaction", Quantity::Force, &cols[8]),
            ];
        }
        if toggles.energies {
            out.energy = vec![
                ch("kinetic", Quantity::Energy, &cols[9]),
                ch("potential", Quantity::Energy, &cols[10]),
                ch("dissipated by c1", Quantity::Energy, &cols[11]),
                ch("work by Fa", Quantity::Energy, &cols[12]),
                ch("balance residual", Quantity::Energy, &cols[13]),
            ];
            out.energy_elements = vec![
                ch("kinetic m1", Quantity::Energy, &cols[14]),
                ch("kinetic m2", Quantity::Energy, &cols[15]),
                ch("kinetic m3", Quantity::Energy, &cols[16]),
                ch("potential k1", Quantity::Energy, &cols[17]),
                ch("potential k2", Quantity::Energy, &cols[18]),
                ch("potential k3", Quantity::Energy, &cols[19]),
                ch("potential k4", Quantity::Energy, &cols[20]),
            ];
        }
        out
    }
}
