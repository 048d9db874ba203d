//! The capture envelope: capture over a grid of two varied inputs' spans, the others at their
//! medians, with the boundary in each row found by bisection along x.

use super::inputs::{DispersionSettings, EnvelopeSpec};
use super::report::Envelope;
use super::sample::evaluate;
use crate::docking::settings::DockingSettings;
use crate::error::ModelError;
use crate::params::Parameters;

/// Bisection steps that place a boundary point to 2^-14 of a cell.
const BOUNDARY_BISECTIONS: usize = 14;

/// The grid's axes: each input's span (a bounded distribution's ends, else its 0.5 % and
/// 99.5 % points) in `spec.points` steps.
pub(super) fn envelope_axes(
    disp: &DispersionSettings,
    spec: &EnvelopeSpec,
) -> (Vec<f64>, Vec<f64>) {
    let axis = |name: &str| -> Vec<f64> {
        let (lo, hi) = disp
            .inputs
            .iter()
            .find(|i| i.name == name)
            .map_or((0.0, 0.0), |i| i.distribution.span());
        (0..spec.points)
            .map(|k| {
                #[allow(clippy::cast_precision_loss)]
                let t = k as f64 / (spec.points - 1) as f64;
                lo + t * (hi - lo)
            })
            .collect()
    };
    (axis(&spec.x), axis(&spec.y))
}

/// The envelope being computed, row by row.
#[derive(Debug, Clone)]
pub(super) struct EnvelopeJob {
    spec: EnvelopeSpec,
    x: Vec<f64>,
    pub(super) y: Vec<f64>,
}

impl EnvelopeJob {
    pub(super) fn new(spec: &EnvelopeSpec, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            spec: spec.clone(),
            x,
            y,
        }
    }

    /// Row `r`: capture in each cell and the boundary points where it changes.
    pub(super) fn row(
        &self,
        params: &Parameters,
        settings: &DockingSettings,
        disp: &DispersionSettings,
        r: usize,
    ) -> Result<(Vec<bool>, Vec<[f64; 2]>), ModelError> {
        let medians = disp.values(|_| 0.5);
        let y = self.y[r];
        let at = |x: f64| -> Result<bool, ModelError> {
            let mut v = medians.clone();
            for (name, value) in &mut v {
                if *name == self.spec.x {
                    *value = x;
                } else if *name == self.spec.y {
                    *value = y;
                }
            }
            Ok(evaluate(params, settings, &v, false)?.captured)
        };
        let cells: Vec<bool> = self.x.iter().map(|&x| at(x)).collect::<Result<_, _>>()?;
        let mut boundary = Vec::new();
        for c in 1..cells.len() {
            if cells[c] != cells[c - 1] {
                let (mut lo, mut hi) = (self.x[c - 1], self.x[c]);
                for _ in 0..BOUNDARY_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if at(mid)? == cells[c - 1] {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                boundary.push([0.5 * (lo + hi), y]);
            }
        }
        Ok((cells, boundary))
    }

    pub(super) fn into_envelope(self, rows: Vec<(Vec<bool>, Vec<[f64; 2]>)>) -> Envelope {
        let (captured, boundary): (Vec<Vec<bool>>, Vec<Vec<[f64; 2]>>) = rows.into_iter().unzip();
        Envelope {
            x_name: self.spec.x,
            y_name: self.spec.y,
            x: self.x,
            y: self.y,
            captured,
            boundary: boundary.into_iter().flatten().collect(),
        }
    }
}
