//! The compensators in the vehicle simulation's force path: virtual damping, a Smith-like prediction from a contact model, a phase lead, a passivity observer and controller, and a virtual compliance in series with the real contact.
//!
//! Each acts where the vehicle simulation takes a force sample into use (the instant the sample
//! arrives, `delay_s` after it was taken) and hold their result until the next sample arrives, so
//! the loop stays piecewise constant and is still propagated exactly between samples. They work
//! from *estimates* (`k_hat`, `c_hat`, `delay_hat`), which default to the truth and can be set
//! apart to try model error.
//!
//! - `virtual_damping`: `u = F_measured + c_v v` while its contact model (`k_hat`, `c_hat` on the
//!   vehicle's own position and velocity) is closed, penetrating with a compressive force (the
//!   facility's touch rule, [`super::contact::judged_in_contact`]), with
//!   `c_v = damping_gain k_hat (delay_hat + T / 2)`: the delayed spring
//!   `k x(t - T) ~ k x - k T x'` has a negative damping `k T` (the hold adds half a period), which
//!   this cancels to first order.
//! - `prediction`: `u = F_model(now) + F_measured - F_model(now - delay_hat)`, the model a
//!   unilateral Kelvin-Voigt contact (`k_hat`, `c_hat`, the gap, the capture latch) on the
//!   simulated vehicle's own motion. With exact estimates on the delay facility the measured
//!   force equals the model's at the instant it was taken, so the vehicle feels the contact
//!   force of *now*: the delay is gone and only the sampling is left. Out of contact both model
//!   terms vanish and the measurement passes through.
//! - `phase_lead`: a lead filter `(1 + a tau s) / (1 + tau s)` on the measured force, discretised
//!   exactly for the held samples (`a u + (1 - a) x`, `x` the first-order lag of the samples,
//!   `x <- e^(-h/tau) x + (1 - e^(-h/tau)) u` over each interval `h`), tuned by default to give back
//!   the phase the delay costs at the contact frequency.
//! - `passivity`: a time-domain passivity observer and controller (Hannaford and Ryu 2002) at the
//!   port where the force meets the vehicle's velocity. The observer is the energy the port has
//!   taken from the vehicle, `E = sum u (p_(n+1) - p_n)` over the held intervals: exact, since
//!   the vehicle moves under the held force alone (so its kinetic energy is `E0 - E` exactly).
//!   At each arrival the controller keeps the measured force unless the next interval would
//!   leave `E` negative (the loop creating energy); then it adds the damping `alpha v` that
//!   brings `E` exactly back to 0 at the next arrival, never more: `u` is the root nearest the
//!   measured force of `E + u (v h - u h^2 / 2m) = 0`, `h` the interval. So the vehicle never
//!   leaves with more energy than it came with, at any delay.
//! - None of the force-path compensators pulls the vehicle harder than the measurement does
//!   unless the contact latched (`u = max(u, min(F_measured, 0))`), and the phase lead adds
//!   nothing where no force is measured: before 2026-12-24 virtual damping pulled (about -20 N)
//!   while the vehicle was past the gap after the release, and the phase lead's lag decayed into
//!   a pull (-24 N at release), so the vehicle left slower than the restitution said.
//! - `virtual_compliance`: a virtual spring `k_v` in series with the real contact (the hybrid
//!   approach of the DLR docking simulator): the platform is commanded to the vehicle's position
//!   less the spring's deflection `F_measured / k_v`, and the vehicle feels the measured force.
//!   The docking emulated is the real contact in series with the spring, stiffness
//!   `k k_v / (k + k_v)`: a lower contact frequency for the delay to act on. The loop through the
//!   spring alone (the platform backing off by what it measured) is stable at any delay while
//!   `k < k_v`. The perfect platform of the delay facility jumps to each new command; the
//!   platform's servo takes it as its reference.

use serde::{Deserialize, Serialize};

use super::contact::judged_in_contact;
use crate::names::Named;

/// Which compensator the vehicle simulation applies to the force it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Compensator {
    /// The force as measured (sampled, delayed).
    #[default]
    None,
    /// A damping force added in the simulation against the delay's negative damping.
    VirtualDamping,
    /// The force predicted `delay_hat` ahead from a contact model and the vehicle's own state.
    Prediction,
    /// A lead filter on the measured force, giving back the phase the delay costs.
    PhaseLead,
    /// A passivity observer and controller: a variable damping that dissipates what the loop
    /// has created.
    Passivity,
    /// A virtual spring in series with the real contact: the platform backs off by the
    /// measured force over its stiffness.
    VirtualCompliance,
}

impl Compensator {
    /// All of them, in the order they are listed.
    pub const ALL: [Self; 6] = [
        Self::None,
        Self::VirtualDamping,
        Self::Prediction,
        Self::PhaseLead,
        Self::Passivity,
        Self::VirtualCompliance,
    ];

    /// The name used in JSON and on the command line.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::VirtualDamping => "virtual_damping",
            Self::Prediction => "prediction",
            Self::PhaseLead => "phase_lead",
            Self::Passivity => "passivity",
            Self::VirtualCompliance => "virtual_compliance",
        }
    }

    /// In words, for a label ("virtual damping").
    pub const fn words(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::VirtualDamping => "virtual damping",
            Self::Prediction => "prediction",
            Self::PhaseLead => "phase lead",
            Self::Passivity => "passivity",
            Self::VirtualCompliance => "virtual compliance",
        }
    }
}

impl Named for Compensator {
    const KIND: &'static str = "compensator";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }
}

impl std::fmt::Display for Compensator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What the compensator needs of the run: the vehicle, the contact's geometry, the loop timing
/// and the estimates (all resolved: an unset estimate is the truth).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LawInputs {
    pub compensator: Compensator,
    pub vehicle_mass_kg: f64,
    pub gap_m: f64,
    pub capture_stroke_m: f64,
    pub period_s: f64,
    /// The true delay's fraction of a period: samples arrive that far into a period.
    pub delay_frac_s: f64,
    pub k_hat_n_per_m: f64,
    pub c_hat_n_s_per_m: f64,
    pub delay_hat_s: f64,
    /// The settings' `virtual_damping_n_s_per_m()` [N s/m].
    pub virtual_damping_n_s_per_m: f64,
    /// The settings' `lead_filter()`: the ratio and the time constant [s].
    pub lead: (f64, f64),
    /// The window of the touch rule ([`super::contact::judged_in_contact`]) [s].
    pub touch_window_s: f64,
}

/// The vehicle's past, exactly: its state at each period start and the force applied at each
/// arrival, as far back as the compensators' `delay_hat` or the command delay reach (it moves
/// under the held force alone: `p' = v`, `v' = -u / m`).
///
/// Arrivals are keyed by when they happen: with a fractional delay the force held from period
/// `m`'s start is arrival `m` and the one arriving `frac` into it is arrival `m + 1`; without, the
/// one arriving at period `m`'s start is arrival `m + 1`. Before the first real sample arrives
/// the measured force is the tared 0.
pub(crate) struct VehicleHistory {
    period_s: f64,
    delay_frac_s: f64,
    closing_velocity_m_s: f64,
    vehicle_mass_kg: f64,
    len: usize,
    /// `(period, p, v)` at each period start.
    states: Vec<(usize, f64, f64)>,
    /// `(arrival, u)`: the force applied at each arrival.
    applied: Vec<(usize, f64)>,
}

impl VehicleHistory {
    /// A history reaching `reach_s` back.
    pub fn new(
        period_s: f64,
        delay_frac_s: f64,
        closing_velocity_m_s: f64,
        vehicle_mass_kg: f64,
        reach_s: f64,
    ) -> Self {
        let reach = (reach_s / period_s).ceil();
        // Validated: the delays x control_rate_hz are bounded.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let reach = if reach.is_finite() && reach > 0.0 {
            reach as usize
        } else {
            0
        };
        let len = reach + 8;
        Self {
            period_s,
            delay_frac_s,
            closing_velocity_m_s,
            vehicle_mass_kg,
            len,
            states: vec![(usize::MAX, 0.0, 0.0); len],
            applied: vec![(usize::MAX, 0.0); len],
        }
    }

    /// The vehicle's state at the start of period `k`.
    pub fn period_start(&mut self, k: usize, p: f64, v: f64) {
        let len = self.len;
        self.states[k % len] = (k, p, v);
    }

    /// The force applied from arrival `j` on.
    pub fn record(&mut self, j: usize, u: f64) {
        let len = self.len;
        self.applied[j % len] = (j, u);
    }

    /// The force held on the vehicle at `t_s` (0 before the run or beyond the reach).
    pub fn force_at(&self, t_s: f64) -> f64 {
        if t_s < 0.0 {
            return 0.0;
        }
        let ratio = (t_s / self.period_s).floor();
        // Non-negative and finite here.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let m = ratio as usize;
        #[allow(clippy::cast_precision_loss)]
        let into = t_s - m as f64 * self.period_s;
        let j = if self.delay_frac_s > 0.0 {
            m + usize::from(into >= self.delay_frac_s)
        } else {
            m + 1
        };
        self.applied(j).unwrap_or(0.0)
    }

    /// The force applied at arrival `j`, when it is (still) known.
    pub fn applied(&self, j: usize) -> Option<f64> {
        let (stored, u) = self.applied[j % self.len];
        (stored == j).then_some(u)
    }

    /// The vehicle's state at `t_s` (at most the reach back): from the state at the start of
    /// that period, under the forces held in it; before the run, the steady approach.
    pub fn state_at(&self, t_s: f64) -> (f64, f64) {
        let v0 = self.closing_velocity_m_s;
        if t_s <= 0.0 {
            return (v0 * t_s, v0);
        }
        let ratio = (t_s / self.period_s).floor();
        // Non-negative and finite here.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let mut m = ratio as usize;
        // The newest period start recorded (rounding can put t_s a hair into the next period).
        while self.states[m % self.len].0 != m && m > 0 {
            m -= 1;
        }
        let (stored, mut p, mut v) = self.states[m % self.len];
        if stored != m {
            return (v0 * t_s, v0);
        }
        #[allow(clippy::cast_precision_loss)]
        let t_m = m as f64 * self.period_s;
        let frac = self.delay_frac_s;
        let pieces: [(f64, f64, usize); 2] = if frac > 0.0 {
            [(t_m, t_m + frac, m), (t_m + frac, f64::INFINITY, m + 1)]
        } else {
            [
                (t_m, f64::INFINITY, m + 1),
                (f64::INFINITY, f64::INFINITY, 0),
            ]
        };
        for (from, to, j) in pieces {
            let end = to.min(t_s);
            if end <= from {
                break;
            }
            let h = end - from;
            let a = -self.applied(j).unwrap_or(0.0) / self.vehicle_mass_kg;
            p += v * h + 0.5 * a * h * h;
            v += a * h;
        }
        (p, v)
    }
}

/// The running compensator: what it holds between arrivals (the latch of its contact model,
/// the passivity observer, the phase lead's lag); the vehicle's past is in the
/// [`VehicleHistory`] the run keeps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ForceLaw {
    i: LawInputs,
    /// When the model's own contact latched (its penetration reached the stroke).
    latched_at_s: Option<f64>,
    /// The passivity observer: the energy the port has taken from the vehicle [J].
    port_energy_j: f64,
    /// The vehicle's position and the force applied at the last arrival.
    last: Option<(f64, f64)>,
    /// The phase lead's lag state (its value at the next arrival) [N].
    lag_n: f64,
}

impl ForceLaw {
    /// `None` for [`Compensator::None`] and [`Compensator::VirtualCompliance`]: the measured
    /// force is used as it is.
    pub fn new(i: LawInputs) -> Option<Self> {
        if matches!(
            i.compensator,
            Compensator::None | Compensator::VirtualCompliance
        ) {
            return None;
        }
        Some(Self {
            i,
            latched_at_s: None,
            port_energy_j: 0.0,
            last: None,
            lag_n: 0.0,
        })
    }

    /// How far back the compensator reads the vehicle's past [s].
    pub fn reach_s(&self) -> f64 {
        self.i.delay_hat_s
    }

    /// The force applied from arrival `j` on, `measured` being the measured force arriving,
    /// computed the first time (at `t_s`, the vehicle at `p`, `v`) and held after (in
    /// `history`).
    pub fn held(
        &mut self,
        j: usize,
        measured: f64,
        (t_s, p, v): (f64, f64, f64),
        history: &mut VehicleHistory,
    ) -> f64 {
        if let Some(u) = history.applied(j) {
            return u;
        }
        let u = self.fresh(j, measured, (t_s, p, v), history);
        history.record(j, u);
        u
    }

    /// The force of a new arrival `j` (what [`Self::held`] computes the first time), updating
    /// the compensator's own state but not `history`: a caller that tries it on a copy of the
    /// law keeps the copy, and records the force, only if it goes on with it.
    pub fn fresh(
        &mut self,
        j: usize,
        measured: f64,
        (t_s, p, v): (f64, f64, f64),
        history: &VehicleHistory,
    ) -> f64 {
        let i = self.i;
        if i.capture_stroke_m > 0.0
            && self.latched_at_s.is_none()
            && p - i.gap_m >= i.capture_stroke_m
        {
            self.latched_at_s = Some(t_s);
        }
        let compensated = match i.compensator {
            // The compliance acts on the platform's command, not on the force.
            Compensator::None | Compensator::VirtualCompliance => measured,
            Compensator::VirtualDamping => {
                let d = p - i.gap_m;
                let force = i.k_hat_n_per_m * d + i.c_hat_n_s_per_m * v;
                let in_contact =
                    judged_in_contact(d, v, force, i.touch_window_s) || self.latched_at_s.is_some();
                if in_contact {
                    measured + i.virtual_damping_n_s_per_m * v
                } else {
                    measured
                }
            }
            Compensator::Prediction => {
                let then = t_s - i.delay_hat_s;
                let (p0, v0) = history.state_at(then);
                self.model_force(p, v, t_s) + measured - self.model_force(p0, v0, then)
            }
            Compensator::PhaseLead => {
                let (a, tau) = i.lead;
                let y = a * measured + (1.0 - a) * self.lag_n;
                let beta = (-Self::interval(&i, j, t_s) / tau).exp();
                self.lag_n = beta * self.lag_n + (1.0 - beta) * measured;
                // A filter of the measured force: where none is measured it adds none (its lag
                // state goes on decaying, unseen).
                if measured == 0.0 { 0.0 } else { y }
            }
            Compensator::Passivity => {
                if let Some((p_last, u_last)) = self.last {
                    self.port_energy_j += u_last * (p - p_last);
                }
                let h = Self::interval(&i, j, t_s);
                passive_force(measured, self.port_energy_j, v, h, i.vehicle_mass_kg)
            }
        };
        let u = self.never_pulling(compensated, measured);
        self.last = Some((p, u));
        u
    }

    /// What a compensator may apply: unless the contact latched, a compensator never pulls the
    /// vehicle harder than the measurement does (a unilateral contact pushes; no hardware pulls
    /// a separating vehicle, so a pull that the correction alone makes is an artefact):
    /// `max(u, min(measured, 0))`. The passivity controller is left as it is (the damping it
    /// adds is what bounds the energy; it acts only while the port would create energy).
    fn never_pulling(&self, u: f64, measured: f64) -> f64 {
        match self.i.compensator {
            Compensator::VirtualDamping | Compensator::Prediction | Compensator::PhaseLead
                if self.latched_at_s.is_none() =>
            {
                u.max(measured.min(0.0))
            }
            _ => u,
        }
    }

    /// The time from arrival `j` (at `t_s`) to the next: arrival `j + 1` comes at `j T + frac`
    /// (arrival 0 at 0, see [`VehicleHistory`]) [s].
    fn interval(i: &LawInputs, j: usize, t_s: f64) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        let next = j as f64 * i.period_s + i.delay_frac_s;
        next - t_s
    }

    /// The model's contact force on the vehicle at `p`, `v` at time `t_s`.
    fn model_force(&self, p: f64, v: f64, t_s: f64) -> f64 {
        let i = &self.i;
        let d = p - i.gap_m;
        let f = i.k_hat_n_per_m * d + i.c_hat_n_s_per_m * v;
        if self.latched_at_s.is_some_and(|t0| t_s >= t0) {
            f
        } else if judged_in_contact(d, v, f, i.touch_window_s) {
            f.max(0.0)
        } else {
            0.0
        }
    }
}

/// The passivity controller's force for the next interval `h`: the measured force `u_meas`
/// unless it would leave the port energy `energy_j` negative at the interval's end, else the
/// force nearest it that leaves exactly 0 (the work over the interval of a held force `u` on the
/// vehicle at velocity `v` is `u (v h - u h^2 / 2m)`, exactly).
pub(crate) fn passive_force(u_meas: f64, energy_j: f64, v: f64, h: f64, m: f64) -> f64 {
    let work = |u: f64| u * (v * h - u * h * h / (2.0 * m));
    if h.is_nan() || h <= 0.0 || energy_j + work(u_meas) >= 0.0 {
        return u_meas;
    }
    // energy + work(u) = 0:  a u^2 + b u + c = 0 with a = h^2 / 2m, b = -v h, c = -energy.
    let (a, b, c) = (h * h / (2.0 * m), -v * h, -energy_j);
    // The vehicle's kinetic energy is its initial one minus energy_j, so b^2 - 4ac >= 0 up to
    // rounding.
    let root = (b * b - 4.0 * a * c).max(0.0).sqrt();
    let q = -0.5 * (b + b.signum() * root);
    if q == 0.0 {
        return u_meas;
    }
    let (u1, u2) = (q / a, c / q);
    if (u1 - u_meas).abs() <= (u2 - u_meas).abs() {
        u1
    } else {
        u2
    }
}
