//! The unilateral Kelvin-Voigt contact's modes, and the ideal docking's closed forms (duration, peak force, restitution).

use serde::{Deserialize, Serialize};

/// The state of the contact between the active and the passive half.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactMode {
    /// No force: the halves are apart, or overlapping but the force `k d + c d'` would pull.
    Open,
    /// Compressive Kelvin-Voigt force `k d + c d'` (never negative: the contact opens when it would be).
    Closed,
    /// Captured: the force `k d + c d'` of either sign, for the rest of the run.
    Latched,
}

impl ContactMode {
    pub(crate) const fn index(self) -> usize {
        match self {
            Self::Open => 0,
            Self::Closed => 1,
            Self::Latched => 2,
        }
    }
}

/// The one rule by which a contact is judged closed at an instant, wherever it is judged (the
/// facility at each sample, the compensators' contact models at each arrival): penetrating
/// with a compressive Kelvin-Voigt force (`d > 0`, `force > 0`), or about to (penetration
/// `d <= 0` closing at `rate` so that it reaches 0 within `window_s`, the force already
/// compressive), so that a touch exactly on the instant counts as before it, whichever side
/// rounding puts it.
pub(crate) fn judged_in_contact(d: f64, rate: f64, force: f64, window_s: f64) -> bool {
    (d > 0.0 && force > 0.0) || closes_within(d, rate, force, window_s)
}

/// An open contact that the rule of [`judged_in_contact`] closes now: not yet penetrating, but
/// reaching it within `window_s` with a compressive force.
pub(crate) fn closes_within(d: f64, rate: f64, force: f64, window_s: f64) -> bool {
    d <= 0.0 && rate > 0.0 && d + rate * window_s >= 0.0 && force > 0.0
}

/// The ideal docking's single impact in closed form: a mass `m` arriving at `v0` on the contact
/// `k d + c d'` against a rigid target, released when the force would pull (no latch).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IdealImpact {
    /// Time from touch to release [s].
    pub contact_duration_s: f64,
    /// The largest contact force [N].
    pub peak_contact_force_n: f64,
    /// Separation velocity over closing velocity.
    pub restitution: f64,
    /// The largest penetration [m].
    pub max_penetration_m: f64,
}

impl IdealImpact {
    /// The closed forms, with `w = sqrt(k/m)`, `zeta = c / (2 sqrt(k m))`.
    ///
    /// Underdamped (`zeta < 1`), `d = v0/wd e^(-sigma t) sin(wd t)`, `sigma = zeta w`,
    /// `wd = w sqrt(1 - zeta^2)`, `beta = acos(zeta)`: the force `-m d''` is
    /// `m v0 w^2/wd e^(-sigma t) sin(2 beta - wd t)`, so the contact releases at
    /// `t_r = 2 beta / wd` with restitution `e^(-sigma t_r)`; the force peaks at
    /// `t = (3 beta - pi)/wd` (value `m v0 w e^(-sigma t)`) when `zeta < 1/2`, else at touch (`c v0`).
    /// Critically and over-damped contacts use the real roots `r1 > r2` of `s^2 + 2 sigma s + w^2`:
    /// release at `t_r = 2 ln(r2/r1) / (r1 - r2)` (`2/w` when critical), peak `c v0` at touch.
    pub fn closed_form(
        mass_kg: f64,
        stiffness_n_per_m: f64,
        damping_n_s_per_m: f64,
        closing_velocity_m_s: f64,
    ) -> Self {
        let (m, k, c, v0) = (
            mass_kg,
            stiffness_n_per_m,
            damping_n_s_per_m,
            closing_velocity_m_s,
        );
        let w = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let sigma = zeta * w;
        if zeta < 1.0 {
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let beta = zeta.acos();
            let t_release = 2.0 * beta / wd;
            let peak = if zeta < 0.5 {
                let t_peak = (3.0 * beta - std::f64::consts::PI) / wd;
                m * v0 * w * (-sigma * t_peak).exp()
            } else {
                c * v0
            };
            // d' = 0 at wd t = atan2(wd, sigma) = beta.
            let t_max = beta / wd;
            Self {
                contact_duration_s: t_release,
                peak_contact_force_n: peak,
                restitution: (-sigma * t_release).exp(),
                max_penetration_m: v0 / wd * (-sigma * t_max).exp() * (wd * t_max).sin(),
            }
        } else {
            let root = (sigma * sigma - w * w).max(0.0).sqrt();
            let critical = root <= 1e-12 * sigma;
            let (r1, r2) = (-sigma + root, -sigma - root);
            // Penetration and its rate at t.
            let motion = |t: f64| -> (f64, f64) {
                if critical {
                    let e = (-w * t).exp();
                    (v0 * t * e, v0 * (1.0 - w * t) * e)
                } else {
                    let scale = v0 / (r1 - r2);
                    let (e1, e2) = ((r1 * t).exp(), (r2 * t).exp());
                    (scale * (e1 - e2), scale * (r1 * e1 - r2 * e2))
                }
            };
            let (t_release, t_max) = if critical {
                (2.0 / w, 1.0 / w)
            } else {
                let ratio = (r2 / r1).ln() / (r1 - r2);
                (2.0 * ratio, ratio)
            };
            Self {
                contact_duration_s: t_release,
                peak_contact_force_n: c * v0,
                restitution: -motion(t_release).1 / v0,
                max_penetration_m: motion(t_max).0,
            }
        }
    }
}
