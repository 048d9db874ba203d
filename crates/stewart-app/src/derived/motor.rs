//! What the motor view draws, computed once (Table III does not change): poles and zeros, the
//! Bode data and the step responses of position and velocity.

use stewart_model::frf::log_space;
use stewart_model::motor::{MotorReport, TransferFunction};

/// Everything the motor view draws, computed once (Table III does not change).
#[derive(Debug, Clone)]
pub struct MotorData {
    /// Poles, zeros and the note on the typo.
    pub report: MotorReport,
    /// log10 of the Bode frequencies [Hz].
    pub log_f: Vec<f64>,
    /// |T| at each frequency.
    pub magnitude: Vec<f64>,
    /// Unwrapped phase [deg].
    pub phase_deg: Vec<f64>,
    /// (t [s], encoder position) for a 1 N m torque step.
    pub step: Vec<[f64; 2]>,
    /// The same step through T(s) without the integrator, i.e. the velocity [per s].
    pub step_velocity: Vec<[f64; 2]>,
}

/// The Bode band [Hz].
pub const MOTOR_BAND_HZ: (f64, f64) = (1e-3, 1e4);

impl MotorData {
    /// Computes the view's data.
    pub fn new() -> Result<Self, String> {
        let tf = TransferFunction::table_iii();
        let report = MotorReport::new(&tf).map_err(|e| e.to_string())?;
        let f = log_space(MOTOR_BAND_HZ.0, MOTOR_BAND_HZ.1, 600).map_err(|e| e.to_string())?;
        let h = tf.frequency_response(&f);
        let bode = stewart_model::frf::bode_of(&h);
        let dt = 4e-4;
        let steps = 25_000;
        let ss = tf.state_space().map_err(|e| e.to_string())?;
        let y = ss
            .simulate_foh(&vec![1.0; steps], dt)
            .map_err(|e| e.to_string())?;
        // Velocity: the same numerator over the denominator without the factor s.
        let velocity_tf = TransferFunction {
            num: tf.num.clone(),
            den: tf.den[..tf.den.len() - 1].to_vec(),
        };
        let v = velocity_tf
            .state_space()
            .and_then(|s| s.simulate_foh(&vec![1.0; steps], dt))
            .map_err(|e| e.to_string())?;
        let pick = |y: &[f64]| -> Vec<[f64; 2]> {
            y.iter()
                .enumerate()
                .step_by(10)
                .map(|(k, y)| [k as f64 * dt, *y])
                .collect()
        };
        Ok(Self {
            report,
            log_f: f.iter().map(|v| v.log10()).collect(),
            magnitude: bode.magnitude,
            phase_deg: bode.phase_deg,
            step: pick(&y),
            step_velocity: pick(&v),
        })
    }
}
