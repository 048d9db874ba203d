//! The docking test's settings (vehicle, contact, facility, loop timing), their defaults, validation and `--set` names.

use serde::{Deserialize, Serialize};

use super::compensation::Compensator;
use crate::error::{ModelError, check_positive, check_range};
use crate::names::Named;

/// Most control periods (or ideal-contact steps) one docking run may take.
pub const MAX_DOCKING_STEPS: usize = 5_000_000;
/// Most whole control periods of delay (`delay_s x control_rate_hz`): the latched-loop analysis is
/// O(n^2) in this number.
pub const MAX_DELAY_SAMPLES: usize = 4096;

/// Which facility emulates the docking.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Facility {
    /// The docking itself: the vehicle against the rigid target, no facility.
    Ideal,
    /// A perfect platform following the simulated vehicle; the contact force reaches the vehicle
    /// simulation sampled (zero-order hold) and late.
    Delay,
    /// The paper's three-mass structure under a position servo; the vehicle simulation reads the
    /// force sensor k2 (x1 - x2), sampled and late.
    #[default]
    Platform,
}

impl Facility {
    /// All three, from ideal to real.
    pub const ALL: [Self; 3] = [Self::Ideal, Self::Delay, Self::Platform];

    /// The name used in JSON and on the command line.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Delay => "delay",
            Self::Platform => "platform",
        }
    }
}

impl Named for Facility {
    const KIND: &'static str = "facility";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }
}

impl std::fmt::Display for Facility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Everything that defines a docking test besides the platform's parameters (SI units).
///
/// Coordinates: the vehicle's docking coordinate `p` is 0 at t = 0 and grows towards the target;
/// the passive half is `gap_m` ahead; the penetration is `d = p - gap` (ideal, delay) or
/// `d = x_c - gap` (platform, `x_c` the position of the mass carrying the active half).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DockingSettings {
    /// The facility emulating the docking (default `platform`).
    pub facility: Facility,
    /// The relative (effective) mass of the two vehicles [kg]. Default 1000 kg: assumed.
    pub vehicle_mass_kg: f64,
    /// The closing velocity at t = 0 [m/s]. Default 0.05 m/s, the low end of the IDSS initial
    /// contact conditions (closing rate 0.05-0.10 m/s).
    pub closing_velocity_m_s: f64,
    /// The gap between the halves at t = 0 [m]. Default 2.03 mm: assumed, and short on purpose:
    /// with the uncompensated sensor the vehicle simulation also feels the coil spring k4 x3 as
    /// the platform advances, which over a 10 mm approach at 0.05 m/s stops the vehicle before it
    /// touches. The touch comes at 40.6 ms, off the 1 kHz sample grid (a touch on a sample
    /// instant is seen by that sample: see `close_touch_due`).
    pub gap_m: f64,
    /// Contact stiffness k_c [N/m]. Default 1e5 N/m: assumed (no public source gives it).
    pub contact_stiffness_n_per_m: f64,
    /// Contact damping c_c [N s/m]. Default 2000 N s/m: assumed (no public source gives it).
    pub contact_damping_n_s_per_m: f64,
    /// Penetration beyond which the capture latch closes and the contact becomes bilateral [m];
    /// 0 = no latch (default).
    pub capture_stroke_m: f64,
    /// The mass carrying the active half: 1, 2 or 3 (default 3, the crossbeam).
    pub contact_mass: u8,
    /// The facility computer's sample rate [Hz]. Default 1000 Hz: assumed.
    pub control_rate_hz: f64,
    /// The loop delay from force measurement to the vehicle simulation [s]. Default 5 ms: assumed.
    pub delay_s: f64,
    /// The position servo's closed-loop bandwidth [Hz]. Default 7 Hz, the closed-loop actuator
    /// position bandwidth reported for NASA MSFC's hydraulic docking test bed (NTRS 19930013120).
    pub servo_bandwidth_hz: f64,
    /// The position servo's damping ratio. Default 0.7: assumed.
    pub servo_damping: f64,
    /// Subtract the model's estimate of the m2/m3 inertia and the coil spring force k4 x3 from the
    /// sensor reading (default on, as facilities do: the raw reading behind a delay makes the
    /// loop unstable even without contact, through the vehicle on the sensed coil spring).
    pub sensor_compensation: bool,
    /// Simulated time [s]. Default 2 s.
    pub t_end_s: f64,
    /// The compensator in the vehicle simulation's force path (default `none`; see
    /// [`super::compensation`]).
    pub compensator: Compensator,
    /// The virtual damping's gain on `k_hat (delay_hat + T / 2)`. Default 1 (first-order theory).
    pub damping_gain: f64,
    /// The compensators' estimate of the contact stiffness [N/m]; `None`: the true value.
    pub k_hat_n_per_m: Option<f64>,
    /// The compensators' estimate of the contact damping [N s/m]; `None`: the true value.
    pub c_hat_n_s_per_m: Option<f64>,
    /// The compensators' estimate of the loop delay [s]; `None`: the true value.
    pub delay_hat_s: Option<f64>,
    /// The phase lead's ratio `a` of `(1 + a tau s) / (1 + tau s)`; `None`: tuned (see
    /// [`DockingSettings::lead_filter`]).
    pub lead_ratio: Option<f64>,
    /// The phase lead's time constant `tau` [s]; `None`: tuned.
    pub lead_time_constant_s: Option<f64>,
    /// The command (actuation) delay from the vehicle simulation to the platform's servo [s],
    /// apart from the force-measurement delay `delay_s`. Default 0. On the platform the servo
    /// tracks the vehicle's state `command_delay_s` earlier (exact, from the vehicle's own
    /// history); on the delay facility's perfect platform it adds to the loop delay.
    pub command_delay_s: f64,
    /// The standard deviation of the Gaussian noise added to each force sample [N]. Default 0.
    pub sensor_noise_n: f64,
    /// The noise's seed: the same seed gives the same noise on every path. Default 1.
    pub noise_seed: u64,
    /// The sensor filter's cut-off [Hz]: a low-pass on the force samples (exponential smoothing
    /// `y_k = b y_(k-1) + (1 - b) x_k`, `b = e^(-2 pi f_c T)`, one or two stages), below the
    /// Nyquist frequency; `None`: no filter (default).
    pub sensor_filter_hz: Option<f64>,
    /// The sensor filter's order: 1 or 2 stages (default 1).
    pub sensor_filter_order: u8,
    /// The servo's actuator force limit `|Fa| <= limit` [N], on the held command; `None`: none.
    pub actuator_force_limit_n: Option<f64>,
    /// The servo's rate limit on the held command, `|Fa_k - Fa_(k-1)| <= rate T` [N/s]; `None`:
    /// none.
    pub actuator_rate_limit_n_per_s: Option<f64>,
    /// The virtual compliance's spring `k_v` [N/m]; `None`: three times `k_hat` (see
    /// [`DockingSettings::virtual_stiffness`]).
    pub virtual_stiffness_n_per_m: Option<f64>,
}

impl Default for DockingSettings {
    fn default() -> Self {
        Self {
            facility: Facility::Platform,
            vehicle_mass_kg: 1000.0,
            closing_velocity_m_s: 0.05,
            gap_m: 0.00203,
            contact_stiffness_n_per_m: 1e5,
            contact_damping_n_s_per_m: 2000.0,
            capture_stroke_m: 0.0,
            contact_mass: 3,
            control_rate_hz: 1000.0,
            delay_s: 0.005,
            servo_bandwidth_hz: 7.0,
            servo_damping: 0.7,
            sensor_compensation: true,
            t_end_s: 2.0,
            compensator: Compensator::None,
            damping_gain: 1.0,
            k_hat_n_per_m: None,
            c_hat_n_s_per_m: None,
            delay_hat_s: None,
            lead_ratio: None,
            lead_time_constant_s: None,
            command_delay_s: 0.0,
            sensor_noise_n: 0.0,
            noise_seed: 1,
            sensor_filter_hz: None,
            sensor_filter_order: 1,
            actuator_force_limit_n: None,
            actuator_rate_limit_n_per_s: None,
            virtual_stiffness_n_per_m: None,
        }
    }
}

/// The compensators' settings that are tuned unless set.
pub const TUNED: [&str; 3] = [
    "lead_ratio",
    "lead_time_constant_s",
    "virtual_stiffness_n_per_m",
];

/// The virtual compliance's default spring over `k_hat`: the series contact is 3/4 as stiff
/// (its frequency 0.87 of the contact's), and the loop through the spring, of gain
/// `k / k_v = 1/3`, is stable at any delay.
pub const VIRTUAL_STIFFNESS_RATIO: f64 = 3.0;

/// The largest phase the tuned lead gives [rad] (60 degrees: one lead stage's ratio stays below 14).
pub const MAX_LEAD_PHASE_RAD: f64 = std::f64::consts::FRAC_PI_3;

/// The estimates' names, each with the true setting it defaults to (`delay_hat_s`: the whole
/// loop delay, `delay_s + command_delay_s`).
pub const ESTIMATES: [(&str, &str); 3] = [
    ("k_hat_n_per_m", "contact_stiffness_n_per_m"),
    ("c_hat_n_s_per_m", "contact_damping_n_s_per_m"),
    ("delay_hat_s", "delay_s + command_delay_s"),
];

/// The settings that are off unless set (a filter, a limit): `get` reads them as infinity.
pub const OFF_UNLESS_SET: [&str; 3] = [
    "sensor_filter_hz",
    "actuator_force_limit_n",
    "actuator_rate_limit_n_per_s",
];

/// Largest noise seed (seeds are read as numbers: whole and exact in a double).
pub const MAX_NOISE_SEED: f64 = 9_007_199_254_740_991.0;

/// The names `set` accepts, in the order of the fields.
pub const DOCKING_NAMES: [&str; 27] = [
    "vehicle_mass_kg",
    "closing_velocity_m_s",
    "gap_m",
    "contact_stiffness_n_per_m",
    "contact_damping_n_s_per_m",
    "capture_stroke_m",
    "contact_mass",
    "control_rate_hz",
    "delay_s",
    "servo_bandwidth_hz",
    "servo_damping",
    "sensor_compensation",
    "t_end_s",
    "damping_gain",
    "k_hat_n_per_m",
    "c_hat_n_s_per_m",
    "delay_hat_s",
    "lead_ratio",
    "lead_time_constant_s",
    "command_delay_s",
    "sensor_noise_n",
    "noise_seed",
    "sensor_filter_hz",
    "sensor_filter_order",
    "actuator_force_limit_n",
    "actuator_rate_limit_n_per_s",
    "virtual_stiffness_n_per_m",
];

/// Each name [`DockingSettings::set`] accepts, with its unit and range, in the order of
/// [`DOCKING_NAMES`]: what `stewart dock --help` lists.
pub const DOCKING_SETTING_HELP: [(&str, &str); 27] = [
    (
        "vehicle_mass_kg",
        "the vehicles' relative mass [kg], 1e-3 to 1e9",
    ),
    (
        "closing_velocity_m_s",
        "the closing velocity at t = 0 [m/s], above 0 up to 10",
    ),
    ("gap_m", "the gap between the halves at t = 0 [m], 0 to 10"),
    (
        "contact_stiffness_n_per_m",
        "the contact stiffness [N/m], above 0 up to 1e10",
    ),
    (
        "contact_damping_n_s_per_m",
        "the contact damping [N s/m], 0 to 1e9",
    ),
    (
        "capture_stroke_m",
        "the penetration at which the capture latch closes [m], 0 (no latch) to 1",
    ),
    (
        "contact_mass",
        "the mass carrying the active half: 1, 2 or 3",
    ),
    (
        "control_rate_hz",
        "the facility computer's sample rate [Hz], 1 to 1e6",
    ),
    (
        "delay_s",
        "the loop delay from force measurement to the vehicle simulation [s], 0 to 1",
    ),
    (
        "servo_bandwidth_hz",
        "the position servo's bandwidth [Hz], above 0 up to 1e5",
    ),
    (
        "servo_damping",
        "the position servo's damping ratio, 0 to 10",
    ),
    (
        "sensor_compensation",
        "subtract the model's m2, m3 inertia and k4 x3 from the sensor: 0 or 1",
    ),
    ("t_end_s", "the simulated time [s], above 0 up to 100"),
    (
        "damping_gain",
        "virtual_damping: the gain on k_hat (delay_hat + T/2) [-], 0 to 10",
    ),
    (
        "k_hat_n_per_m",
        "the compensator's contact stiffness estimate [N/m] (k_hat), above 0 up to 1e10",
    ),
    (
        "c_hat_n_s_per_m",
        "the compensator's contact damping estimate [N s/m] (c_hat), 0 to 1e9",
    ),
    (
        "delay_hat_s",
        "the compensator's delay estimate [s] (delay_hat), 0 to 1",
    ),
    (
        "lead_ratio",
        "phase_lead: the ratio a of (1 + a tau s)/(1 + tau s) [-], 1 to 1000",
    ),
    (
        "lead_time_constant_s",
        "phase_lead: the time constant tau [s], above 0 up to 10",
    ),
    (
        "command_delay_s",
        "the command delay from the vehicle simulation to the platform [s], 0 to 1",
    ),
    (
        "sensor_noise_n",
        "the force samples' Gaussian noise, standard deviation [N], 0 to 1e9",
    ),
    (
        "noise_seed",
        "the noise's seed, a whole number from 0 to 2^53 - 1",
    ),
    (
        "sensor_filter_hz",
        "the sensor low-pass filter's cut-off [Hz], above 0 and below control_rate_hz / 2",
    ),
    ("sensor_filter_order", "the sensor filter's stages: 1 or 2"),
    (
        "actuator_force_limit_n",
        "the servo's force limit |Fa| [N], above 0 up to 1e12",
    ),
    (
        "actuator_rate_limit_n_per_s",
        "the servo's rate limit on Fa [N/s], above 0 up to 1e15",
    ),
    (
        "virtual_stiffness_n_per_m",
        "virtual_compliance: the virtual spring k_v in series with the contact [N/m], above 0 up to 1e12",
    ),
];

/// The docking settings as help text, one per line.
pub fn docking_settings_help() -> String {
    let mut out =
        String::from("Docking settings for --set NAME=VALUE (besides m1 m2 m3 k1 k2 k3 k4 c1):\n");
    let defaults = DockingSettings::default();
    for (name, what) in DOCKING_SETTING_HELP {
        let truth = ESTIMATES.iter().find(|(e, _)| *e == name).map(|(_, t)| t);
        let default = match truth {
            Some(t) => format!(" (default: the true {t})"),
            None if name == "virtual_stiffness_n_per_m" => {
                format!(" (default: {VIRTUAL_STIFFNESS_RATIO} k_hat)")
            }
            None if TUNED.contains(&name) => {
                " (default: tuned to the phase the delay costs at the contact frequency)".to_owned()
            }
            None if OFF_UNLESS_SET.contains(&name) => " (default: none)".to_owned(),
            None => defaults
                .get(name)
                .map_or_else(String::new, |v| format!(" (default {v})")),
        };
        out.push_str(&format!("  {name:<27} {what}{default}\n"));
    }
    out
}

impl DockingSettings {
    /// The control period `1 / control_rate_hz` [s].
    pub fn control_period_s(&self) -> f64 {
        1.0 / self.control_rate_hz
    }

    /// The delay split into whole control periods and a fraction: `delay = n T + frac`, `0 <= frac < T`.
    pub fn delay_split(&self) -> (usize, f64) {
        let t = self.control_period_s();
        let ratio = self.delay_s / t;
        // Whole periods, robust to rounding (5 ms at 1 kHz is exactly 5 periods).
        let mut n = (ratio + 1e-9).floor();
        if n < 0.0 {
            n = 0.0;
        }
        let frac = (self.delay_s - n * t).max(0.0);
        let frac = if frac < 1e-9 * t || frac >= t {
            0.0
        } else {
            frac
        };
        // Validated settings keep n below MAX_DELAY_SAMPLES.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let whole = n as usize;
        (whole, frac)
    }

    /// The compensators' contact stiffness estimate [N/m] (the truth unless set apart).
    pub fn k_hat(&self) -> f64 {
        self.k_hat_n_per_m.unwrap_or(self.contact_stiffness_n_per_m)
    }

    /// The compensators' contact damping estimate [N s/m] (the truth unless set apart).
    pub fn c_hat(&self) -> f64 {
        self.c_hat_n_s_per_m
            .unwrap_or(self.contact_damping_n_s_per_m)
    }

    /// The compensators' delay estimate [s] (the truth unless set apart: the whole loop delay,
    /// measurement plus command).
    pub fn delay_hat(&self) -> f64 {
        self.delay_hat_s.unwrap_or_else(|| self.loop_delay_s())
    }

    /// The whole loop delay, force measurement plus command, `delay_s + command_delay_s` [s].
    pub fn loop_delay_s(&self) -> f64 {
        self.delay_s + self.command_delay_s
    }

    /// The settings with the command delay folded into the measurement delay
    /// (`delay_s + command_delay_s`, no command delay; an unset delay estimate stays the truth).
    ///
    /// On the delay facility's perfect platform this is the facility itself: the vehicle feels
    /// the contact at its own position `command_delay_s + delay_s` earlier either way. On the
    /// platform it is the loop the stability verdicts analyse: the vehicle is linear and
    /// time-invariant and its state reaches the loop only through the servo's reference, so a
    /// vehicle read `command_delay_s` late is a vehicle whose forces arrive that much later (the
    /// same loop, its vehicle shifted in time).
    pub fn command_delay_folded(&self) -> Self {
        let mut s = *self;
        s.delay_s = self.loop_delay_s();
        s.command_delay_s = 0.0;
        s
    }

    /// The sensor filter's pole per control period `b = e^(-2 pi f_c T)` and its stages, when
    /// there is a filter.
    pub fn sensor_filter(&self) -> Option<(f64, u8)> {
        self.sensor_filter_hz.map(|f| {
            (
                (-std::f64::consts::TAU * f * self.control_period_s()).exp(),
                self.sensor_filter_order,
            )
        })
    }

    /// The virtual compliance's spring `k_v` [N/m]: as set, else
    /// [`VIRTUAL_STIFFNESS_RATIO`] `k_hat`.
    pub fn virtual_stiffness(&self) -> f64 {
        self.virtual_stiffness_n_per_m
            .unwrap_or(VIRTUAL_STIFFNESS_RATIO * self.k_hat())
    }

    /// The virtual damping `damping_gain k_hat (delay_hat + T / 2)` [N s/m] (see
    /// [`super::compensation`]).
    pub fn virtual_damping_n_s_per_m(&self) -> f64 {
        self.damping_gain * self.k_hat() * (self.delay_hat() + 0.5 * self.control_period_s())
    }

    /// Whether the stability verdicts are the compensated loop's: with none, the phase lead (its
    /// filter state joins the loop), the virtual damping (the force it holds joins the loop) and
    /// the prediction while its delay estimate is the truth at every delay the scan visits (it
    /// then reads the vehicle's state at the instant the arriving sample was taken), without a
    /// sensor filter (which it does not model) and, on the platform, without a command delay
    /// (its model then reads the vehicle ahead of the platform's reference). The passivity
    /// controller is nonlinear: its runs are compensated, the verdicts are the uncompensated
    /// loop's. The sensor filter's stages and the command delay are always in the loop; the
    /// force and rate limits are not (the verdicts hold while they do not act).
    pub fn loop_analysed(&self) -> bool {
        match self.compensator {
            Compensator::None
            | Compensator::PhaseLead
            | Compensator::VirtualDamping
            | Compensator::VirtualCompliance => true,
            Compensator::Prediction => {
                self.delay_hat_s.is_none()
                    && self.sensor_filter_hz.is_none()
                    && (self.facility != Facility::Platform || self.command_delay_s == 0.0)
            }
            Compensator::Passivity => false,
        }
    }

    /// The phase lead `(1 + a tau s) / (1 + tau s)` as `(a, tau)`: each as set, else tuned to
    /// give the phase the delay costs at the contact frequency, `phi = w T_hat` with
    /// `w = sqrt(k_hat / m)`, `T_hat = delay_hat + T / 2` (at most [`MAX_LEAD_PHASE_RAD`]), at its
    /// peak: `a = (1 + sin phi) / (1 - sin phi)`, `tau = 1 / (w sqrt(a))`.
    pub fn lead_filter(&self) -> (f64, f64) {
        let w = (self.k_hat() / self.vehicle_mass_kg).sqrt();
        let phi = (w * (self.delay_hat() + 0.5 * self.control_period_s())).min(MAX_LEAD_PHASE_RAD);
        let tuned_a = (1.0 + phi.sin()) / (1.0 - phi.sin());
        let a = self.lead_ratio.unwrap_or(tuned_a);
        let tau = self
            .lead_time_constant_s
            .unwrap_or_else(|| 1.0 / (w * a.sqrt()));
        (a, tau)
    }

    /// The value of a [`DOCKING_NAMES`] field (`sensor_compensation` as 0 or 1, an estimate as
    /// the value in use: the truth unless set apart), `None` for another name.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match canonical(name).as_str() {
            "vehicle_mass_kg" => self.vehicle_mass_kg,
            "closing_velocity_m_s" => self.closing_velocity_m_s,
            "gap_m" => self.gap_m,
            "contact_stiffness_n_per_m" => self.contact_stiffness_n_per_m,
            "contact_damping_n_s_per_m" => self.contact_damping_n_s_per_m,
            "capture_stroke_m" => self.capture_stroke_m,
            "contact_mass" => f64::from(self.contact_mass),
            "control_rate_hz" => self.control_rate_hz,
            "delay_s" => self.delay_s,
            "servo_bandwidth_hz" => self.servo_bandwidth_hz,
            "servo_damping" => self.servo_damping,
            "sensor_compensation" => f64::from(u8::from(self.sensor_compensation)),
            "t_end_s" => self.t_end_s,
            "damping_gain" => self.damping_gain,
            "k_hat_n_per_m" => self.k_hat(),
            "c_hat_n_s_per_m" => self.c_hat(),
            "delay_hat_s" => self.delay_hat(),
            "lead_ratio" => self.lead_filter().0,
            "lead_time_constant_s" => self.lead_filter().1,
            "command_delay_s" => self.command_delay_s,
            "sensor_noise_n" => self.sensor_noise_n,
            // Whole and at most 2^53 - 1: exact.
            #[allow(clippy::cast_precision_loss)]
            "noise_seed" => self.noise_seed as f64,
            "sensor_filter_hz" => self.sensor_filter_hz.unwrap_or(f64::INFINITY),
            "sensor_filter_order" => f64::from(self.sensor_filter_order),
            "actuator_force_limit_n" => self.actuator_force_limit_n.unwrap_or(f64::INFINITY),
            "actuator_rate_limit_n_per_s" => {
                self.actuator_rate_limit_n_per_s.unwrap_or(f64::INFINITY)
            }
            "virtual_stiffness_n_per_m" => self.virtual_stiffness(),
            _ => return None,
        })
    }

    /// Checks every field's range and the bounded amount of work; the error names the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check_fields()?;
        let steps = self.t_end_s * self.control_rate_hz;
        #[allow(clippy::cast_precision_loss)]
        if steps > MAX_DOCKING_STEPS as f64 {
            return Err(ModelError::TooLarge {
                what: "control periods (t_end_s x control_rate_hz)".to_owned(),
                requested: format!("{steps:.3e}"),
                limit: format!("{MAX_DOCKING_STEPS}"),
            });
        }
        if let Some(f) = self.sensor_filter_hz
            && f >= 0.5 * self.control_rate_hz
        {
            return Err(ModelError::out_of_range(
                "sensor_filter_hz",
                f,
                format!(
                    "above 0 and below the Nyquist frequency control_rate_hz / 2 = {} Hz",
                    0.5 * self.control_rate_hz
                ),
            ));
        }
        for (name, delay) in [
            ("delay_s + command_delay_s", self.loop_delay_s()),
            ("delay_hat_s", self.delay_hat()),
        ] {
            let delay_samples = delay * self.control_rate_hz;
            #[allow(clippy::cast_precision_loss)]
            if delay_samples > MAX_DELAY_SAMPLES as f64 {
                return Err(ModelError::TooLarge {
                    what: format!("delay samples ({name} x control_rate_hz)"),
                    requested: format!("{delay_samples:.3e}"),
                    limit: format!("{MAX_DELAY_SAMPLES}"),
                });
            }
        }
        Ok(())
    }

    /// Checks each field's own range.
    fn check_fields(&self) -> Result<(), ModelError> {
        check_range("vehicle_mass_kg", self.vehicle_mass_kg, 1e-3, 1e9, "kg")?;
        check_positive(
            "closing_velocity_m_s",
            self.closing_velocity_m_s,
            10.0,
            "m/s",
        )?;
        check_range("gap_m", self.gap_m, 0.0, 10.0, "m")?;
        check_positive(
            "contact_stiffness_n_per_m",
            self.contact_stiffness_n_per_m,
            1e10,
            "N/m",
        )?;
        check_range(
            "contact_damping_n_s_per_m",
            self.contact_damping_n_s_per_m,
            0.0,
            1e9,
            "N s/m",
        )?;
        check_range("capture_stroke_m", self.capture_stroke_m, 0.0, 1.0, "m")?;
        if !(1..=3).contains(&self.contact_mass) {
            return Err(ModelError::out_of_range(
                "contact_mass",
                f64::from(self.contact_mass),
                "1, 2 or 3 (the mass carrying the active half)",
            ));
        }
        check_range("control_rate_hz", self.control_rate_hz, 1.0, 1e6, "Hz")?;
        check_range("delay_s", self.delay_s, 0.0, 1.0, "s")?;
        check_positive("servo_bandwidth_hz", self.servo_bandwidth_hz, 1e5, "Hz")?;
        check_range("servo_damping", self.servo_damping, 0.0, 10.0, "")?;
        check_positive("t_end_s", self.t_end_s, 100.0, "s")?;
        check_range("damping_gain", self.damping_gain, 0.0, 10.0, "")?;
        if let Some(k) = self.k_hat_n_per_m {
            check_positive("k_hat_n_per_m", k, 1e10, "N/m")?;
        }
        if let Some(c) = self.c_hat_n_s_per_m {
            check_range("c_hat_n_s_per_m", c, 0.0, 1e9, "N s/m")?;
        }
        if let Some(d) = self.delay_hat_s {
            check_range("delay_hat_s", d, 0.0, 1.0, "s")?;
        }
        if let Some(a) = self.lead_ratio {
            check_range("lead_ratio", a, 1.0, 1000.0, "")?;
        }
        if let Some(t) = self.lead_time_constant_s {
            check_positive("lead_time_constant_s", t, 10.0, "s")?;
        }
        check_range("command_delay_s", self.command_delay_s, 0.0, 1.0, "s")?;
        check_range("sensor_noise_n", self.sensor_noise_n, 0.0, 1e9, "N")?;
        #[allow(clippy::cast_precision_loss)]
        if self.noise_seed as f64 > MAX_NOISE_SEED {
            return Err(ModelError::out_of_range(
                "noise_seed",
                self.noise_seed as f64,
                "a whole number from 0 to 2^53 - 1",
            ));
        }
        if let Some(f) = self.sensor_filter_hz {
            check_positive("sensor_filter_hz", f, 5e5, "Hz")?;
        }
        if !(1..=2).contains(&self.sensor_filter_order) {
            return Err(ModelError::out_of_range(
                "sensor_filter_order",
                f64::from(self.sensor_filter_order),
                "1 or 2 (the filter's stages)",
            ));
        }
        if let Some(f) = self.actuator_force_limit_n {
            check_positive("actuator_force_limit_n", f, 1e12, "N")?;
        }
        if let Some(r) = self.actuator_rate_limit_n_per_s {
            check_positive("actuator_rate_limit_n_per_s", r, 1e15, "N/s")?;
        }
        if let Some(k) = self.virtual_stiffness_n_per_m {
            check_positive("virtual_stiffness_n_per_m", k, 1e12, "N/m")?;
        }
        Ok(())
    }

    /// Sets one field by its name (`DOCKING_NAMES`; `sensor_compensation` takes 0 or 1,
    /// `contact_mass` 1, 2 or 3); returns `Ok(false)` when the name is not a docking name, so
    /// the caller can try the platform parameters. The value is range-checked; the other
    /// fields' consistency is checked by [`DockingSettings::validate`].
    pub fn set(&mut self, name: &str, value: f64) -> Result<bool, ModelError> {
        let key = canonical(name);
        let mut next = *self;
        match key.as_str() {
            "vehicle_mass_kg" => next.vehicle_mass_kg = value,
            "closing_velocity_m_s" => next.closing_velocity_m_s = value,
            "gap_m" => next.gap_m = value,
            "contact_stiffness_n_per_m" => next.contact_stiffness_n_per_m = value,
            "contact_damping_n_s_per_m" => next.contact_damping_n_s_per_m = value,
            "capture_stroke_m" => next.capture_stroke_m = value,
            "contact_mass" => {
                if value == 1.0 || value == 2.0 || value == 3.0 {
                    // Exactly 1, 2 or 3.
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let m = value as u8;
                    next.contact_mass = m;
                } else {
                    return Err(ModelError::out_of_range(
                        "contact_mass",
                        value,
                        "1, 2 or 3 (the mass carrying the active half)",
                    ));
                }
            }
            "control_rate_hz" => next.control_rate_hz = value,
            "delay_s" => next.delay_s = value,
            "servo_bandwidth_hz" => next.servo_bandwidth_hz = value,
            "servo_damping" => next.servo_damping = value,
            "sensor_compensation" => {
                if value == 0.0 || value == 1.0 {
                    next.sensor_compensation = value == 1.0;
                } else {
                    return Err(ModelError::out_of_range(
                        "sensor_compensation",
                        value,
                        "0 (off) or 1 (on)",
                    ));
                }
            }
            "t_end_s" => next.t_end_s = value,
            "damping_gain" => next.damping_gain = value,
            "k_hat_n_per_m" => next.k_hat_n_per_m = Some(value),
            "c_hat_n_s_per_m" => next.c_hat_n_s_per_m = Some(value),
            "delay_hat_s" => next.delay_hat_s = Some(value),
            "lead_ratio" => next.lead_ratio = Some(value),
            "lead_time_constant_s" => next.lead_time_constant_s = Some(value),
            "command_delay_s" => next.command_delay_s = value,
            "sensor_noise_n" => next.sensor_noise_n = value,
            "noise_seed" => {
                if value.fract() == 0.0 && (0.0..=MAX_NOISE_SEED).contains(&value) {
                    // Whole, non-negative and below 2^53.
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let seed = value as u64;
                    next.noise_seed = seed;
                } else {
                    return Err(ModelError::out_of_range(
                        "noise_seed",
                        value,
                        "a whole number from 0 to 2^53 - 1",
                    ));
                }
            }
            "sensor_filter_hz" => next.sensor_filter_hz = Some(value),
            "sensor_filter_order" => {
                if value == 1.0 || value == 2.0 {
                    next.sensor_filter_order = if value == 1.0 { 1 } else { 2 };
                } else {
                    return Err(ModelError::out_of_range(
                        "sensor_filter_order",
                        value,
                        "1 or 2 (the filter's stages)",
                    ));
                }
            }
            "actuator_force_limit_n" => next.actuator_force_limit_n = Some(value),
            "actuator_rate_limit_n_per_s" => next.actuator_rate_limit_n_per_s = Some(value),
            "virtual_stiffness_n_per_m" => next.virtual_stiffness_n_per_m = Some(value),
            _ => return Ok(false),
        }
        let mut probe = Self::default();
        probe.copy_field(&next, &key);
        probe.check_fields()?;
        *self = next;
        Ok(true)
    }

    fn copy_field(&mut self, from: &Self, name: &str) -> bool {
        match name {
            "vehicle_mass_kg" => self.vehicle_mass_kg = from.vehicle_mass_kg,
            "closing_velocity_m_s" => self.closing_velocity_m_s = from.closing_velocity_m_s,
            "gap_m" => self.gap_m = from.gap_m,
            "contact_stiffness_n_per_m" => {
                self.contact_stiffness_n_per_m = from.contact_stiffness_n_per_m;
            }
            "contact_damping_n_s_per_m" => {
                self.contact_damping_n_s_per_m = from.contact_damping_n_s_per_m;
            }
            "capture_stroke_m" => self.capture_stroke_m = from.capture_stroke_m,
            "contact_mass" => self.contact_mass = from.contact_mass,
            "control_rate_hz" => self.control_rate_hz = from.control_rate_hz,
            "delay_s" => self.delay_s = from.delay_s,
            "servo_bandwidth_hz" => self.servo_bandwidth_hz = from.servo_bandwidth_hz,
            "servo_damping" => self.servo_damping = from.servo_damping,
            "sensor_compensation" => self.sensor_compensation = from.sensor_compensation,
            "t_end_s" => self.t_end_s = from.t_end_s,
            "damping_gain" => self.damping_gain = from.damping_gain,
            "k_hat_n_per_m" => self.k_hat_n_per_m = from.k_hat_n_per_m,
            "c_hat_n_s_per_m" => self.c_hat_n_s_per_m = from.c_hat_n_s_per_m,
            "delay_hat_s" => self.delay_hat_s = from.delay_hat_s,
            "lead_ratio" => self.lead_ratio = from.lead_ratio,
            "lead_time_constant_s" => self.lead_time_constant_s = from.lead_time_constant_s,
            "command_delay_s" => self.command_delay_s = from.command_delay_s,
            "sensor_noise_n" => self.sensor_noise_n = from.sensor_noise_n,
            "noise_seed" => self.noise_seed = from.noise_seed,
            "sensor_filter_hz" => self.sensor_filter_hz = from.sensor_filter_hz,
            "sensor_filter_order" => self.sensor_filter_order = from.sensor_filter_order,
            "actuator_force_limit_n" => self.actuator_force_limit_n = from.actuator_force_limit_n,
            "actuator_rate_limit_n_per_s" => {
                self.actuator_rate_limit_n_per_s = from.actuator_rate_limit_n_per_s;
            }
            "virtual_stiffness_n_per_m" => {
                self.virtual_stiffness_n_per_m = from.virtual_stiffness_n_per_m;
            }
            _ => return false,
        }
        true
    }
}

/// A setting's name lower-cased and trimmed, the estimates' short names (`k_hat`, `c_hat`,
/// `delay_hat`) spelled out.
fn canonical(name: &str) -> String {
    let key = name.trim().to_ascii_lowercase();
    match key.as_str() {
        "k_hat" => "k_hat_n_per_m".to_owned(),
        "k_v" => "virtual_stiffness_n_per_m".to_owned(),
        "c_hat" => "c_hat_n_s_per_m".to_owned(),
        "delay_hat" => "delay_hat_s".to_owned(),
        _ => key,
    }
}
