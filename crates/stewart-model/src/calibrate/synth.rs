//! Synthetic experiments for teaching and tests: the exact simulator's response of a "true" model
//! to a test force, sampled, with seeded Gaussian noise on every channel.

use num_complex::Complex64;
use rand::SeedableRng as _;
use rand_distr::{Distribution as _, Normal};
use serde::{Deserialize, Serialize};

use super::data::{Channel, ChannelKind, FrequencyRecord, TimeRecord};
use super::model;
use crate::error::{ModelError, check_positive, check_range};
use crate::input::InputSignal;
use crate::modal::static_deflection;
use crate::params::Parameters;
use crate::simulation::{EnergyTracking, InitialConditions, SimulationSettings, Simulator};
use crate::system::DerivedOutputs;

/// The test force of a synthetic experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum TestForce {
    /// Hold `force_n` (the stack at rest under it), release it at t = 0: a free decay.
    Release {
        /// [N]
        force_n: f64,
    },
    /// Any input signal of the simulator (sampled and held linearly, as the data file will be).
    Signal {
        /// The force.
        signal: InputSignal,
    },
}

/// A synthetic time-domain experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Experiment {
    /// The test force.
    pub force: TestForce,
    /// Sample interval [s].
    pub dt_s: f64,
    /// Record length [s].
    pub t_end_s: f64,
    /// The measured channels.
    pub outputs: Vec<Channel>,
    /// Noise standard deviation as a fraction of each channel's RMS (about its mean).
    pub noise_fraction: f64,
    /// Noise standard deviations given per channel [channel unit] (override the fraction).
    pub noise: Vec<(Channel, f64)>,
    /// The noise seed.
    pub seed: u64,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            force: TestForce::Release { force_n: 1000.0 },
            dt_s: 1e-3,
            t_end_s: 2.0,
            outputs: vec![Channel::X1, Channel::A1],
            noise_fraction: 0.01,
            noise: Vec::new(),
            seed: 1,
        }
    }
}

impl Experiment {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        check_positive("dt_s", self.dt_s, 1.0, "s")?;
        check_positive("t_end_s", self.t_end_s, 1e4, "s")?;
        let n = self.t_end_s / self.dt_s;
        if !(8.0..=2e6).contains(&n) {
            return Err(ModelError::out_of_range(
                "t_end_s / dt_s",
                n,
                "from 8 to 2e6 samples",
            ));
        }
        check_range("noise_fraction", self.noise_fraction, 0.0, 10.0, "")?;
        if self.outputs.is_empty() {
            return Err(ModelError::parse("outputs", "name at least one channel"));
        }
        for (c, s) in &self.noise {
            check_range(&format!("noise {c}"), *s, 0.0, 1e12, c.unit())?;
        }
        match &self.force {
            TestForce::Release { force_n } => {
                check_range("release force_n", *force_n, -1e9, 1e9, "N")?;
            }
            TestForce::Signal { signal } => {
                signal.validate()?;
                if matches!(signal, InputSignal::Impulse { .. }) {
                    return Err(ModelError::parse(
                        "test force",
                        "an impulse cannot be sampled into a data file: use a pulse or a release",
                    ));
                }
            }
        }
        Ok(())
    }
}

fn noisy(values: &mut [f64], sigma: f64, rng: &mut rand::rngs::StdRng) {
    if let Ok(normal) = Normal::new(0.0, sigma) {
        for v in values {
            *v += normal.sample(rng);
        }
    }
}

fn spread(y: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len().max(1) as f64).sqrt()
}

/// The experiment's record from the model `truth`, simulated by the exact simulator, with noise.
/// Returns the record and the noise standard deviation of each channel.
pub fn synthesize_time(
    truth: &Parameters,
    exp: &Experiment,
) -> Result<(TimeRecord, Vec<f64>), ModelError> {
    exp.validate()?;
    truth.validate()?;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (exp.t_end_s / exp.dt_s + 1e-9).floor() as usize;
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 * exp.dt_s).collect();
    let fa: Vec<f64> = match &exp.force {
        TestForce::Release { force_n } => t
            .iter()
            .map(|t| if *t == 0.0 { *force_n } else { 0.0 })
            .collect(),
        TestForce::Signal { signal } => t.iter().map(|t| signal.force_n(*t)).collect(),
    };
    let x0 = static_deflection(truth)?.map(|d| d * fa[0]);
    let input = InputSignal::Table {
        t_s: t.clone(),
        fa_n: fa.clone(),
    };
    let settings = SimulationSettings {
        t_end_s: t[steps],
        dt_s: exp.dt_s,
    };
    let sim = Simulator::new(
        truth,
        &input,
        &InitialConditions {
            x_m: x0,
            v_m_per_s: [0.0; 3],
        },
        &settings,
        EnergyTracking::Off,
    )?;
    let mut channels: Vec<(Channel, Vec<f64>)> = exp
        .outputs
        .iter()
        .map(|c| (*c, Vec::with_capacity(t.len())))
        .collect();
    sim.run(|s| {
        let d = DerivedOutputs::new(truth, &s.x_m, &s.v_m_per_s, s.fa_n);
        for (c, v) in &mut channels {
            v.push(match c.kind() {
                ChannelKind::Displacement(i) => s.x_m[i],
                ChannelKind::Velocity(i) => s.v_m_per_s[i],
                ChannelKind::Acceleration(i) => d.acceleration_m_per_s2[i],
                ChannelKind::SensorForce => d.forces.k2_n,
            });
        }
    })?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(exp.seed);
    let mut sigmas = Vec::with_capacity(channels.len());
    for (c, v) in &mut channels {
        v.truncate(t.len());
        let sigma = exp
            .noise
            .iter()
            .find(|(n, _)| n == c)
            .map_or_else(|| exp.noise_fraction * spread(v), |(_, s)| *s);
        noisy(v, sigma, &mut rng);
        sigmas.push(sigma);
    }
    let record = TimeRecord {
        t_s: t,
        fa_n: fa,
        channels,
    };
    record.validate()?;
    Ok((record, sigmas))
}

/// A measured frequency response of `output` from the model `truth` on `points` log-spaced
/// frequencies, each value multiplied by `1 + noise` with complex Gaussian noise of standard
/// deviation `noise_fraction` per part.
pub fn synthesize_frequency(
    truth: &Parameters,
    output: Channel,
    f_min_hz: f64,
    f_max_hz: f64,
    points: usize,
    noise_fraction: f64,
    seed: u64,
) -> Result<FrequencyRecord, ModelError> {
    truth.validate()?;
    check_range("noise_fraction", noise_fraction, 0.0, 1.0, "")?;
    let frequency_hz = crate::frf::log_space(f_min_hz, f_max_hz, points)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let normal = Normal::new(0.0, noise_fraction.max(0.0))
        .map_err(|e| ModelError::Numerical(e.to_string()))?;
    let mut response = Vec::with_capacity(frequency_hz.len());
    for f in &frequency_hz {
        let (h, _) =
            model::response_with_sensitivities(truth, output, std::f64::consts::TAU * f, &[])?;
        let e = Complex64::new(1.0 + normal.sample(&mut rng), normal.sample(&mut rng));
        response.push(h * e);
    }
    let record = FrequencyRecord {
        output,
        frequency_hz,
        response,
    };
    record.validate()?;
    Ok(record)
}
