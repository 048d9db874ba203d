//! The force sample's way to the vehicle simulation: seeded Gaussian noise and a low-pass filter of one or two exponential-smoothing stages.
//!
//! Each sample `x_k` (the tared reading at the start of period k) gets the noise
//! `sensor_noise_n * N(0, 1)` drawn in sample order from a generator seeded with `noise_seed`
//! (so sample k has the same noise on every path: with or without outputs, native or in the
//! browser, in a map cell or a single run), then passes the filter's stages, each
//! `y_k = b y_(k-1) + (1 - b) x_k`, `b = e^(-2 pi f_c T)` (unit gain at rest; starting from the
//! tared 0). The filter is linear and acts on the sample sequence, so it commutes with the
//! delay line: the stability verdicts put its stages where the sample is taken.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use super::settings::DockingSettings;

/// The noise and the filter a run's samples pass.
pub(crate) struct SensorPath {
    noise: Option<(StdRng, f64)>,
    filter: Option<(f64, u8)>,
    stages: [f64; 2],
}

impl SensorPath {
    /// The path of these settings.
    pub fn new(s: &DockingSettings) -> Self {
        Self {
            noise: (s.sensor_noise_n > 0.0)
                .then(|| (StdRng::seed_from_u64(s.noise_seed), s.sensor_noise_n)),
            filter: s.sensor_filter(),
            stages: [0.0; 2],
        }
    }

    /// The sample the vehicle simulation receives for the reading `x` (call once per sample,
    /// in order).
    pub fn pass(&mut self, x: f64) -> f64 {
        let mut y = x;
        if let Some((rng, sd)) = self.noise.as_mut() {
            let n: f64 = StandardNormal.sample(rng);
            y += *sd * n;
        }
        if let Some((b, order)) = self.filter {
            for stage in self.stages.iter_mut().take(usize::from(order)) {
                *stage = b * *stage + (1.0 - b) * y;
                y = *stage;
            }
        }
        y
    }
}
