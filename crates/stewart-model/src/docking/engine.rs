//! The exact piecewise-linear engine: `z' = A_mode z` with held inputs as states, matrix-exponential steps, events located by safeguarded Newton on the exact solution.
//!
//! The state `z` carries the continuous states, a constant 1 (for the gap) and the held inputs
//! (the force the vehicle simulation applies, the actuator force), so that between two changes
//! of a held input or of the contact mode the motion is `z(t + h) = exp(A_mode h) z(t)` exactly.
//! Contact, release and latch are the first zero crossings, inside a step, of the linear
//! functions `min(k d, F)`, `-F` and `d - stroke` of the exact solution; the force's interior
//! extrema are the zeros of `F'`. Each is bracketed by the step's end points and located to
//! better than 1e-12 s, so nothing depends on the output step.

use std::collections::HashMap;

use nalgebra::{SMatrix, SVector};

use super::contact::ContactMode;
use crate::error::ModelError;
use crate::simulation::check_exponent_norm;

/// Width of the final bracket around every event time [s].
pub const EVENT_TOLERANCE_S: f64 = 5e-13;
/// Most events recorded per run (a chattering contact keeps counting but stops recording).
pub const MAX_RECORDED_EVENTS: usize = 1000;
/// Largest displacement [m] or velocity [m/s] before a run counts as diverged.
pub const DIVERGENCE_LIMIT: f64 = 1e3;

pub(crate) type Mat<const N: usize> = SMatrix<f64, N, N>;
pub(crate) type Vect<const N: usize> = SVector<f64, N>;

/// What happened to the contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The contact closed (first touch or a later one).
    Touch,
    /// The contact opened: the force would have pulled.
    Release,
    /// The capture latch closed: the contact is bilateral from now on.
    Latch,
}

/// One contact event.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactEvent {
    /// When [s] (located to better than 1e-12 s).
    pub t_s: f64,
    /// What.
    pub kind: EventKind,
}

/// Where the quantities live in the state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// The vehicle's position and velocity.
    pub p: usize,
    pub v: usize,
    /// The active half's position and velocity (the vehicle's, or the contact mass's).
    pub xc: usize,
    pub vc: usize,
    /// The constant 1.
    pub one: usize,
    /// The force the vehicle simulation applies (held).
    pub u: usize,
    /// The platform: x1..x3, v1..v3 and the held actuator force.
    pub platform: Option<PlatformLayout>,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct PlatformLayout {
    pub x: [usize; 3],
    pub fa: usize,
    /// `k2` for the sensor output.
    pub k2: f64,
}

/// The event functions, oriented so that the event is the crossing from `<= 0` to `> 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EventFn {
    /// Open -> closed: `min(k d, F)`, positive when the penetration and the force both are.
    /// `k d` (not `d`) so that both branches are forces: with `d` in metres the minimum took the
    /// penetration's branch as soon as the force passed a few millinewtons, and the search
    /// crept along it (a contact that closes with its penetration already positive, as it does
    /// when the force turns from pulling to pushing, hit the iteration limit).
    Close,
    /// Closed -> open: `-F`.
    Open,
    /// Closed -> latched: `d - stroke`.
    Latch,
    /// A maximum of F: `-F'`.
    ForceMax,
    /// A minimum of F: `F'`.
    ForceMin,
    /// A maximum of the penetration: `-d'`.
    PenetrationMax,
    /// The closing's force branch, `F`: where the penetration stays positive over the step, the
    /// contact closes where the force turns from pulling to pushing.
    CloseByForce,
    /// The closing's penetration branch, `k d`: where the force stays positive over the step.
    CloseByPenetration,
}

/// One recorded output sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Record {
    pub t: f64,
    pub p: f64,
    pub v: f64,
    pub x: [f64; 3],
    pub contact: f64,
    pub sensor: f64,
    pub fa: f64,
    pub vehicle_force: f64,
}

/// Output sampling state: the next time, the step and the records.
pub(crate) struct Recorder {
    pub dt: f64,
    pub next: usize,
    pub count: usize,
    pub t_end: f64,
    pub records: Vec<Record>,
    cache: HashMap<(usize, i64), Vec<f64>>,
}

impl Recorder {
    /// Samples at `j dt` up to `t_end`, plus `t_end` itself when it is not on that grid.
    pub fn new(dt: f64, t_end: f64) -> Self {
        let ratio = t_end / dt;
        let whole = (ratio + 1e-9).floor();
        // The caller bounds t_end / dt.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = whole as usize;
        let count = if ratio - whole > 1e-9 { n + 2 } else { n + 1 };
        Self {
            dt,
            next: 0,
            count,
            t_end,
            records: Vec::with_capacity(count),
            cache: HashMap::new(),
        }
    }

    fn time(&self, j: usize) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        let t = j as f64 * self.dt;
        t.min(self.t_end)
    }
}

/// The running contact bookkeeping shared by all facilities.
#[derive(Debug, Clone)]
pub(crate) struct Tally {
    pub peak_force: f64,
    pub duration: f64,
    pub closed_since: Option<f64>,
    pub first_contact: Option<f64>,
    pub latched: bool,
    pub touches: usize,
    pub last_release: Option<f64>,
    pub events: Vec<ContactEvent>,
}

impl Tally {
    fn new() -> Self {
        Self {
            peak_force: 0.0,
            duration: 0.0,
            closed_since: None,
            first_contact: None,
            latched: false,
            touches: 0,
            last_release: None,
            events: Vec::new(),
        }
    }

    fn push(&mut self, t_s: f64, kind: EventKind) {
        if self.events.len() < MAX_RECORDED_EVENTS {
            self.events.push(ContactEvent { t_s, kind });
        }
    }

    /// Closes the duration bookkeeping at the end of the run.
    pub fn finish(&mut self, t_end: f64) {
        if let Some(t0) = self.closed_since.take() {
            self.duration += t_end - t0;
        }
    }
}

/// The exact engine for one facility: per-mode system matrices, cached step propagators, the
/// event rows and the running state.
pub(crate) struct Core<const N: usize> {
    a: [Mat<N>; 3],
    /// `D^-1 A D` per mode (positions times a structural frequency, inputs times their mass),
    /// so that the exponential needs few squarings; `exp(A h) = D exp(D^-1 A D h) D^-1`.
    a_balanced: [Mat<N>; 3],
    /// The balanced matrices' infinity norms.
    norms: [f64; 3],
    /// `A_mode' f_row`: the contact force's rate is `f_rate_row . z`.
    f_rate_row: [Vect<N>; 3],
    scales: Vect<N>,
    expm: fn(&Mat<N>) -> Mat<N>,
    /// The standard step lengths (a control period split at the delay's fraction, sub-divided).
    lengths: [f64; 2],
    phi: [[Option<Mat<N>>; 2]; 3],
    /// Per mode, the whole period `Phi_1 Phi_0` and `Phi_1`'s column of the held vehicle force
    /// (see [`Core::whole_period`]).
    whole: [Option<(Mat<N>, Vect<N>)>; 3],
    /// Penetration `d` as a row.
    d_row: Vect<N>,
    /// The contact stiffness `k` [N/m] (positive).
    stiffness: f64,
    /// `k d + c d'` as a row.
    f_row: Vect<N>,
    /// `d - stroke` as a row (only used when the stroke is positive).
    latch_row: Vect<N>,
    /// The penetration's rate with the contact open, `A_open' d_row`, as a row.
    d_rate_row: Vect<N>,
    latch_enabled: bool,
    pub layout: Layout,
    pub z: Vect<N>,
    pub mode: ContactMode,
    pub t: f64,
    pub tally: Tally,
    /// Set at the first contact event of the last step taken (for the drivers).
    pub touched_in_step: bool,
    pub released_in_step: bool,
    /// The tare subtracted from the sensor output (platform).
    pub sensor_tare: f64,
    /// The vehicle's velocity at the last release [m/s].
    pub release_v: f64,
    /// The dissipation integrated exactly, when an energy balance is asked for, with the
    /// contact stiffness (a release with the spring compressed loses its energy).
    pub audit: Option<(super::energy::Audit<N>, f64)>,
}

impl<const N: usize> Core<N> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a: [Mat<N>; 3],
        expm: fn(&Mat<N>) -> Mat<N>,
        lengths: [f64; 2],
        layout: Layout,
        stiffness: f64,
        damping: f64,
        gap: f64,
        stroke: f64,
        z0: Vect<N>,
    ) -> Self {
        let mut d_row = Vect::<N>::zeros();
        d_row[layout.xc] = 1.0;
        d_row[layout.one] = -gap;
        let mut f_row = d_row * stiffness;
        f_row[layout.vc] += damping;
        let mut latch_row = d_row;
        latch_row[layout.one] -= stroke;
        let f_rate_row = a.map(|m| m.tr_mul(&f_row));
        let d_rate_row = a[ContactMode::Open.index()].tr_mul(&d_row);
        let scales = balancing_scales(&a, &layout);
        let a_balanced = a.map(|m| balance(&m, &scales));
        let norms = a_balanced.map(|m| {
            m.row_iter()
                .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        });
        Self {
            a,
            a_balanced,
            norms,
            f_rate_row,
            scales,
            expm,
            lengths,
            phi: [[None; 2]; 3],
            whole: [None, None, None],
            d_row,
            stiffness,
            f_row,
            latch_row,
            d_rate_row,
            latch_enabled: stroke > 0.0,
            layout,
            z: z0,
            mode: ContactMode::Open,
            t: 0.0,
            tally: Tally::new(),
            touched_in_step: false,
            released_in_step: false,
            sensor_tare: 0.0,
            release_v: 0.0,
            audit: None,
        }
    }

    /// The engine's balancing scales (`z = D y`).
    pub fn scales(&self) -> Vect<N> {
        self.scales
    }

    /// Moves the contact's active half by `per_newton` times the held vehicle force (the
    /// virtual compliance's platform command, `p - u / k_v`): the penetration, the force and
    /// their rates are rebuilt on it. The held force changes only at sample arrivals, where the
    /// driver calls [`Core::settle_jump`].
    pub fn set_reference_offset(
        &mut self,
        per_newton: f64,
        stiffness: f64,
        damping: f64,
        stroke: f64,
    ) {
        let l = self.layout;
        self.d_row[l.u] = per_newton;
        self.stiffness = stiffness;
        let mut f_row = self.d_row * stiffness;
        f_row[l.vc] += damping;
        self.f_row = f_row;
        let mut latch_row = self.d_row;
        latch_row[l.one] -= stroke;
        self.latch_row = latch_row;
        self.f_rate_row = self.a.map(|m| m.tr_mul(&self.f_row));
        self.d_rate_row = self.a[ContactMode::Open.index()].tr_mul(&self.d_row);
    }

    /// After the active half jumped (a new held force under the virtual compliance): an open
    /// contact now pressed closes, a closed one now pulling or apart opens, one past the stroke
    /// latches, at once.
    pub fn settle_jump(&mut self) {
        let z = self.z;
        let (d, f) = (self.d_row.dot(&z), self.f_row.dot(&z));
        match self.mode {
            ContactMode::Open if d > 0.0 && f > 0.0 => self.apply_event(EventFn::Close, self.t),
            ContactMode::Closed if f < 0.0 || d < 0.0 => self.apply_event(EventFn::Open, self.t),
            _ => {}
        }
        if self.mode == ContactMode::Closed && self.latch_enabled && self.latch_row.dot(&z) > 0.0 {
            self.apply_event(EventFn::Latch, self.t);
        }
        self.note_force(&z);
    }

    /// `exp(A_mode h)`, checked.
    fn propagator(&self, mode: ContactMode, h: f64) -> Result<Mat<N>, ModelError> {
        let ah = self.a_balanced[mode.index()] * h;
        check_exponent_norm(ah.norm(), h)?;
        let phi = unbalance(&(self.expm)(&ah), &self.scales);
        if phi.iter().all(|v| v.is_finite()) {
            Ok(phi)
        } else {
            Err(ModelError::Numerical(format!(
                "the docking step propagator over {h:e} s is not finite"
            )))
        }
    }

    /// `exp(A_mode tau) z0` from matrix-vector products only (tau may be negative): the Taylor
    /// series of the balanced system, in pieces of norm at most 1, summed until a term is below
    /// 1e-17 of the sum. Exact to rounding like the Pade propagator, and much cheaper when only
    /// one state is needed, above all for the short hops of an event search.
    fn propagate(&self, mode: ContactMode, z0: &Vect<N>, tau: f64) -> Result<Vect<N>, ModelError> {
        if tau == 0.0 {
            return Ok(*z0);
        }
        let a = &self.a_balanced[mode.index()];
        let nu = self.norms[mode.index()] * tau.abs();
        check_exponent_norm(nu, tau)?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let pieces = nu.ceil().max(1.0) as usize;
        #[allow(clippy::cast_precision_loss)]
        let h = tau / pieces as f64;
        let mut w = z0.component_div(&self.scales);
        for _ in 0..pieces {
            let mut term = w;
            let mut sum = w;
            for k in 1..=40 {
                #[allow(clippy::cast_precision_loss)]
                let scale = h / k as f64;
                term = (a * term) * scale;
                sum += term;
                if term.amax() <= 1e-17 * sum.amax() {
                    break;
                }
            }
            w = sum;
        }
        let z = w.component_mul(&self.scales);
        if z.iter().all(|v| v.is_finite()) {
            Ok(z)
        } else {
            Err(ModelError::Numerical(format!(
                "the docking state propagated over {tau:e} s is not finite"
            )))
        }
    }

    /// Makes sure the standard propagator of `piece` in `mode` is cached.
    fn standard(&mut self, mode: ContactMode, piece: usize) -> Result<(), ModelError> {
        if self.phi[mode.index()][piece].is_none() {
            let phi = self.propagator(mode, self.lengths[piece])?;
            self.phi[mode.index()][piece] = Some(phi);
        }
        Ok(())
    }

    /// The rule for a touch on a sample instant: an open contact that would close within
    /// `window` seconds from now (its penetration rate brings it to zero by then and its
    /// Kelvin-Voigt force is already compressive) closes now, so the sample taken at this
    /// instant sees it, whichever side of the instant rounding put the touch. Returns whether it
    /// closed.
    pub fn close_touch_due(&mut self, window: f64) -> bool {
        if self.mode != ContactMode::Open {
            return false;
        }
        let z = self.z;
        let d = self.d_row.dot(&z);
        // Far from touching (no rate below the divergence limit closes it in time): one dot
        // product a sample.
        if d > 0.0 || d < -DIVERGENCE_LIMIT * window {
            return false;
        }
        let rate = self.d_rate_row.dot(&z);
        let force = self.f_row.dot(&z);
        if super::contact::closes_within(d, rate, force, window) {
            self.touched_in_step = true;
            self.apply_event(EventFn::Close, self.t);
            self.note_force(&z);
            true
        } else {
            false
        }
    }

    /// The contact force in the current mode at state z.
    pub fn contact_force(&self, mode: ContactMode, z: &Vect<N>) -> f64 {
        match mode {
            ContactMode::Open => 0.0,
            ContactMode::Closed => self.f_row.dot(z).max(0.0),
            ContactMode::Latched => self.f_row.dot(z),
        }
    }

    /// The penetration at state z.
    pub fn penetration(&self, z: &Vect<N>) -> f64 {
        self.d_row.dot(z)
    }

    /// The tared sensor reading `k2 (x1 - x2) - tare` (platform), else the contact force.
    pub fn sensor(&self, z: &Vect<N>) -> f64 {
        match self.layout.platform {
            Some(pl) => pl.k2 * (z[pl.x[0]] - z[pl.x[1]]) - self.sensor_tare,
            None => self.contact_force(self.mode, z),
        }
    }

    fn event_value(&self, f: EventFn, mode: ContactMode, z: &Vect<N>) -> f64 {
        match f {
            EventFn::Close => (self.stiffness * self.d_row.dot(z)).min(self.f_row.dot(z)),
            EventFn::Open => -self.f_row.dot(z),
            EventFn::Latch => self.latch_row.dot(z),
            EventFn::ForceMax => -self.f_rate_row[mode.index()].dot(z),
            EventFn::ForceMin => self.f_rate_row[mode.index()].dot(z),
            EventFn::PenetrationMax => -self.d_row.dot(&(self.a[mode.index()] * z)),
            EventFn::CloseByForce => self.f_row.dot(z),
            EventFn::CloseByPenetration => self.stiffness * self.d_row.dot(z),
        }
    }

    /// The event function and its time derivative at z.
    fn event_with_rate(&self, f: EventFn, mode: ContactMode, z: &Vect<N>) -> (f64, f64) {
        let a = &self.a[mode.index()];
        let az = a * z;
        match f {
            EventFn::Close => {
                let k = self.stiffness;
                let (kd, fl) = (k * self.d_row.dot(z), self.f_row.dot(z));
                if kd <= fl {
                    (kd, k * self.d_row.dot(&az))
                } else {
                    (fl, self.f_row.dot(&az))
                }
            }
            EventFn::Open => (-self.f_row.dot(z), -self.f_row.dot(&az)),
            EventFn::CloseByForce => (self.f_row.dot(z), self.f_row.dot(&az)),
            EventFn::CloseByPenetration => (
                self.stiffness * self.d_row.dot(z),
                self.stiffness * self.d_row.dot(&az),
            ),
            EventFn::Latch => (self.latch_row.dot(z), self.latch_row.dot(&az)),
            EventFn::ForceMax | EventFn::ForceMin => {
                let aaz = a * az;
                let sign = if f == EventFn::ForceMax { -1.0 } else { 1.0 };
                (sign * self.f_row.dot(&az), sign * self.f_row.dot(&aaz))
            }
            EventFn::PenetrationMax => {
                let aaz = a * az;
                (-self.d_row.dot(&az), -self.d_row.dot(&aaz))
            }
        }
    }

    /// Locates the crossing of `f` from `<= 0` to `> 0` in `(0, h]` from `z0` (the caller has
    /// checked `f(z0) <= 0 < f(z(h))`). Returns the first time known to be past the crossing
    /// (within [`EVENT_TOLERANCE_S`] of it) and the state there.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        f: EventFn,
        mode: ContactMode,
        z0: &Vect<N>,
        h: f64,
        f0: f64,
        z1: &Vect<N>,
        f1: f64,
    ) -> Result<(f64, Vect<N>), ModelError> {
        if f == EventFn::Close {
            // One branch of min(k d, F) crosses while the other stays positive at both ends: the
            // search follows that branch (its value and rate are smooth, the minimum's are not),
            // and takes the minimum again should it not be positive where the branch crossed.
            let at = |g: EventFn| (self.event_value(g, mode, z0), self.event_value(g, mode, z1));
            let (d0, d1) = at(EventFn::CloseByPenetration);
            let (g0, g1) = at(EventFn::CloseByForce);
            let branch = if d0 > 0.0 && d1 > 0.0 {
                Some((EventFn::CloseByForce, g0, g1))
            } else if g0 > 0.0 && g1 > 0.0 {
                Some((EventFn::CloseByPenetration, d0, d1))
            } else {
                None
            };
            if let Some((branch, b0, b1)) = branch
                && b0 <= 0.0
                && b1 > 0.0
            {
                let (t, z) = self.bracket(branch, mode, z0, h, b0, z1, b1)?;
                if self.event_value(EventFn::Close, mode, &z) > 0.0 {
                    return Ok((t, z));
                }
            }
        }
        self.bracket(f, mode, z0, h, f0, z1, f1)
    }

    /// The safeguarded Newton search of [`Self::locate`] on one event function.
    #[allow(clippy::too_many_arguments)]
    fn bracket(
        &self,
        f: EventFn,
        mode: ContactMode,
        z0: &Vect<N>,
        h: f64,
        f0: f64,
        z1: &Vect<N>,
        f1: f64,
    ) -> Result<(f64, Vect<N>), ModelError> {
        let (mut a, mut fa) = (0.0_f64, f0);
        let (mut b, mut fb, mut zb) = (h, f1, *z1);
        // Start at the root of the cubic Hermite interpolant of f (values and rates at both ends).
        let (_, d0) = self.event_with_rate(f, mode, z0);
        let (_, d1) = self.event_with_rate(f, mode, z1);
        let cubic = |s: f64| {
            let (s2, s3) = (s * s, s * s * s);
            (2.0 * s3 - 3.0 * s2 + 1.0) * f0
                + (s3 - 2.0 * s2 + s) * h * d0
                + (-2.0 * s3 + 3.0 * s2) * f1
                + (s3 - s2) * h * d1
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if cubic(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let mut x = 0.5 * (lo + hi) * h;
        if !(x > a && x < b) {
            x = 0.5 * (a + b);
        }
        // Each state is propagated from the nearest one known (the ends, then the last iterate).
        let (mut base_t, mut base_z) = if x <= 0.5 * h { (0.0, *z0) } else { (h, *z1) };
        // The bracket's widths two and one iterations back: when two iterations have not halved
        // it (a search creeping from one side), the next point is the bracket's middle.
        let mut widths = [f64::INFINITY; 2];
        for _ in 0..200 {
            if b - a <= EVENT_TOLERANCE_S {
                break;
            }
            if b - a > 0.5 * widths[0] {
                x = 0.5 * (a + b);
            }
            widths = [widths[1], b - a];
            let zx = self.propagate(mode, &base_z, x - base_t)?;
            (base_t, base_z) = (x, zx);
            let (fx, dfx) = self.event_with_rate(f, mode, &zx);
            if fx > 0.0 {
                b = x;
                fb = fx;
                zb = zx;
            } else {
                a = x;
                fa = fx;
            }
            if b - a <= EVENT_TOLERANCE_S {
                break;
            }
            let newton = x - fx / dfx;
            let next = if newton.is_finite() && newton > a && newton < b {
                // Converged from one side: close the bracket just beyond.
                if (newton - x).abs() < 0.25 * EVENT_TOLERANCE_S {
                    let side = if fx > 0.0 { -1.0 } else { 1.0 };
                    (newton + side * 0.4 * EVENT_TOLERANCE_S).clamp(a, b)
                } else {
                    newton
                }
            } else {
                // Illinois-style secant on the bracket, then bisection as a fallback.
                let s = a - fa * (b - a) / (fb - fa);
                if s.is_finite() && s > a && s < b && (fb - fa).abs() > 0.0 {
                    s
                } else {
                    0.5 * (a + b)
                }
            };
            // Guard against stagnation at an end point.
            x = if next <= a || next >= b {
                0.5 * (a + b)
            } else {
                next
            };
        }
        Ok((b, zb))
    }

    fn possible_events(&self, mode: ContactMode) -> ([EventFn; 2], usize) {
        match mode {
            ContactMode::Open => ([EventFn::Close, EventFn::Close], 1),
            ContactMode::Closed => {
                if self.latch_enabled {
                    ([EventFn::Open, EventFn::Latch], 2)
                } else {
                    ([EventFn::Open, EventFn::Open], 1)
                }
            }
            ContactMode::Latched => ([EventFn::Open, EventFn::Open], 0),
        }
    }

    fn apply_event(&mut self, f: EventFn, t: f64) {
        match f {
            EventFn::Close | EventFn::CloseByForce | EventFn::CloseByPenetration => {
                self.mode = ContactMode::Closed;
                self.tally.touches += 1;
                self.tally.first_contact.get_or_insert(t);
                self.tally.closed_since = Some(t);
                self.tally.push(t, EventKind::Touch);
                self.touched_in_step = true;
            }
            EventFn::Open => {
                if let Some((audit, k)) = self.audit.as_mut() {
                    let d = self.d_row.dot(&self.z);
                    audit.dissipated_j += 0.5 * *k * d * d;
                }
                self.mode = ContactMode::Open;
                if let Some(t0) = self.tally.closed_since.take() {
                    self.tally.duration += t - t0;
                }
                self.tally.last_release = Some(t);
                self.tally.push(t, EventKind::Release);
                self.released_in_step = true;
                self.release_v = self.z[self.layout.v];
            }
            EventFn::Latch => {
                self.mode = ContactMode::Latched;
                self.tally.latched = true;
                self.tally.push(t, EventKind::Latch);
            }
            EventFn::ForceMax | EventFn::ForceMin | EventFn::PenetrationMax => {}
        }
    }

    /// Whether a closed contact's penetration may peak above the stroke inside the segment
    /// z0 .. z1 (length h) with both ends below it: its rate turns from rising to falling and a
    /// generous bound (the larger end plus the end rates times the length) reaches the stroke.
    fn latch_peak_candidate(&self, z0: &Vect<N>, z1: &Vect<N>, h: f64) -> bool {
        if self.mode != ContactMode::Closed || !self.latch_enabled || h <= 0.0 {
            return false;
        }
        let a = &self.a[self.mode.index()];
        let (r0, r1) = (self.d_row.dot(&(a * z0)), self.d_row.dot(&(a * z1)));
        let (g0, g1) = (self.latch_row.dot(z0), self.latch_row.dot(z1));
        r0 > 0.0 && r1 <= 0.0 && g0 <= 0.0 && g1 <= 0.0 && g0.max(g1) + (r0 - r1) * h > 0.0
    }

    /// The latch inside a segment whose ends are both below the stroke: the penetration's
    /// interior maximum located exactly, and if it passes the stroke, the crossing before it.
    fn latch_at_peak(
        &self,
        z0: &Vect<N>,
        z1: &Vect<N>,
        h: f64,
    ) -> Result<Option<(f64, Vect<N>)>, ModelError> {
        if !self.latch_peak_candidate(z0, z1, h) {
            return Ok(None);
        }
        let mode = self.mode;
        let (p0, p1) = (
            self.event_value(EventFn::PenetrationMax, mode, z0),
            self.event_value(EventFn::PenetrationMax, mode, z1),
        );
        let (t_max, z_max) = if p1 > 0.0 {
            self.locate(EventFn::PenetrationMax, mode, z0, h, p0, z1, p1)?
        } else {
            (h, *z1)
        };
        let (g0, gm) = (self.latch_row.dot(z0), self.latch_row.dot(&z_max));
        if gm <= 0.0 {
            return Ok(None);
        }
        self.locate(EventFn::Latch, mode, z0, t_max, g0, &z_max, gm)
            .map(Some)
    }

    /// A closing inside a step of the open contact whose ends both read open (for the closed
    /// contact, [`Self::open_inside`])
    /// (`min(k d, F) <= 0` at both): a contact that closes and opens again inside the step,
    /// which the ends' signs cannot see. The contact is closed where both branches are
    /// positive, so either one branch rises above 0 and falls back inside the step (its rate
    /// turns from positive to negative: its maximum is located, a zero of its rate, and the
    /// closing before it if `min(k d, F)` is positive there), or one rises through 0 while the
    /// other is positive (the rising one's crossing is the closing). Before 2026-12-24 such touches were found late or not at all (190 of
    /// about 14,000 in the 41 x 31 virtual-compliance map).
    fn close_inside(
        &self,
        z0: &Vect<N>,
        z1: &Vect<N>,
        h: f64,
    ) -> Result<Option<(f64, Vect<N>)>, ModelError> {
        if self.mode == ContactMode::Closed && h > 0.0 {
            return self.open_inside(z0, z1, h);
        }
        if self.mode != ContactMode::Open || h <= 0.0 {
            return Ok(None);
        }
        let open = ContactMode::Open;
        let k = self.stiffness;
        let (a0, a1) = (k * self.d_row.dot(z0), k * self.d_row.dot(z1));
        let (b0, b1) = (self.f_row.dot(z0), self.f_row.dot(z1));
        if a0.min(b0) > 0.0 || a1.min(b1) > 0.0 {
            return Ok(None);
        }
        let rates = &self.f_rate_row[open.index()];
        let (ra0, ra1) = (self.d_rate_row.dot(z0), self.d_rate_row.dot(z1));
        let (rb0, rb1) = (rates.dot(z0), rates.dot(z1));
        let g0 = self.event_value(EventFn::Close, open, z0);
        let mut best: Option<(f64, Vect<N>)> = None;
        let mut keep = |found: (f64, Vect<N>)| {
            if best.as_ref().is_none_or(|b| found.0 < b.0) {
                best = Some(found);
            }
        };
        for (peak, (v0, v1), (r0, r1)) in [
            (EventFn::PenetrationMax, (a0, a1), (ra0, ra1)),
            (EventFn::ForceMax, (b0, b1), (rb0, rb1)),
        ] {
            if !(v0 <= 0.0 && v1 <= 0.0 && r0 > 0.0 && r1 < 0.0) {
                continue;
            }
            let (p0, p1) = (
                self.event_value(peak, open, z0),
                self.event_value(peak, open, z1),
            );
            if !(p0 <= 0.0 && p1 > 0.0) {
                continue;
            }
            let (t_max, z_max) = self.locate(peak, open, z0, h, p0, z1, p1)?;
            let gm = self.event_value(EventFn::Close, open, &z_max);
            if gm > 0.0 {
                keep(self.locate(EventFn::Close, open, z0, t_max, g0, &z_max, gm)?);
            }
        }
        // A branch rising through 0 while the other is positive there.
        for (rising, v0, v1) in [
            (EventFn::CloseByPenetration, a0, a1),
            (EventFn::CloseByForce, b0, b1),
        ] {
            if v0 <= 0.0 && v1 > 0.0 {
                let (t, z) = self.locate(rising, open, z0, h, v0, z1, v1)?;
                if self.event_value(EventFn::Close, open, &z) > 0.0 {
                    keep((t, z));
                }
            }
        }
        Ok(best)
    }

    /// A release inside a step of the closed contact whose ends both push (`F >= 0` at both):
    /// the force dips below 0 and comes back inside the step (its rate turns from negative to
    /// positive), which the ends' signs cannot see; a unilateral contact never pulls, so it
    /// opens where the force first reaches 0 (located before the force's minimum).
    fn open_inside(
        &self,
        z0: &Vect<N>,
        z1: &Vect<N>,
        h: f64,
    ) -> Result<Option<(f64, Vect<N>)>, ModelError> {
        let closed = ContactMode::Closed;
        let (g0, g1) = (
            self.event_value(EventFn::Open, closed, z0),
            self.event_value(EventFn::Open, closed, z1),
        );
        let (p0, p1) = (
            self.event_value(EventFn::ForceMin, closed, z0),
            self.event_value(EventFn::ForceMin, closed, z1),
        );
        if !(g0 <= 0.0 && g1 <= 0.0 && p0 < 0.0 && p1 > 0.0) {
            return Ok(None);
        }
        let (t_min, z_min) = self.locate(EventFn::ForceMin, closed, z0, h, p0, z1, p1)?;
        let gm = self.event_value(EventFn::Open, closed, &z_min);
        if gm <= 0.0 {
            return Ok(None);
        }
        self.locate(EventFn::Open, closed, z0, t_min, g0, &z_min, gm)
            .map(Some)
    }

    fn note_force(&mut self, z: &Vect<N>) {
        let f = self.contact_force(self.mode, z).abs();
        if f > self.tally.peak_force {
            self.tally.peak_force = f;
        }
    }

    /// Interior extrema of the force over a segment of one mode, from z0 (time 0) to z1 (time h).
    fn check_extremum(&mut self, z0: &Vect<N>, z1: &Vect<N>, h: f64) -> Result<(), ModelError> {
        if self.mode == ContactMode::Open || h <= 0.0 {
            return Ok(());
        }
        // A closed contact only pushes, so only its maxima can set the peak |F|; a latched one
        // may pull, so its minima count too.
        let r = &self.f_rate_row[self.mode.index()];
        let (r0, r1) = (r.dot(z0), r.dot(z1));
        let kinds: &[EventFn] = if self.mode == ContactMode::Latched {
            &[EventFn::ForceMax, EventFn::ForceMin]
        } else {
            &[EventFn::ForceMax]
        };
        for &f in kinds {
            let (g0, g1) = if f == EventFn::ForceMax {
                (-r0, -r1)
            } else {
                (r0, r1)
            };
            if g0 <= 0.0 && g1 > 0.0 {
                // Skip the search when even a generous bound cannot beat the current peak.
                if !self.may_beat_peak(z0, z1, (r0, r1), h) {
                    continue;
                }
                let (_, z) = self.locate(f, self.mode, z0, h, g0, z1, g1)?;
                self.note_force(&z);
            }
        }
        Ok(())
    }

    /// Records the outputs due in `[t0, t0 + h)` of a segment starting at `z0` in the current mode.
    fn record(
        &self,
        rec: &mut Recorder,
        z0: &Vect<N>,
        t0: f64,
        t_stop: f64,
        last: bool,
    ) -> Result<(), ModelError> {
        loop {
            let t = rec.time(rec.next);
            let due = if last { t <= t_stop } else { t < t_stop };
            if rec.next >= rec.count || !due {
                return Ok(());
            }
            let tau = (t - t0).max(0.0);
            #[allow(clippy::cast_possible_truncation)]
            let key = (self.mode.index(), (tau * 1e13).round() as i64);
            let z = if tau == 0.0 {
                *z0
            } else if let Some(phi) = rec.cache.get(&key) {
                Mat::<N>::from_column_slice(phi) * z0
            } else {
                let phi = self.propagator(self.mode, tau)?;
                if rec.cache.len() > 4096 {
                    rec.cache.clear();
                }
                rec.cache.insert(key, phi.as_slice().to_vec());
                phi * z0
            };
            rec.records.push(self.record_of(t, &z));
            rec.next += 1;
        }
    }

    fn record_of(&self, t: f64, z: &Vect<N>) -> Record {
        let l = &self.layout;
        let (x, fa) = match l.platform {
            Some(pl) => ([z[pl.x[0]], z[pl.x[1]], z[pl.x[2]]], z[pl.fa]),
            None => ([z[l.p]; 3], 0.0),
        };
        Record {
            t,
            p: z[l.p],
            v: z[l.v],
            x,
            contact: self.contact_force(self.mode, z),
            sensor: self.sensor(z),
            fa,
            vehicle_force: z[l.u],
        }
    }

    /// One whole control period in one product, when the delay's fraction splits the period in
    /// two pieces of one step each: the vehicle force `ua` is held over piece 0 and `ub` over
    /// piece 1, so the state at the period's end is `Phi_1 Phi_0 z0 + Phi_1 e_u (ub - ua)`, one
    /// matrix-vector product in place of two. Taken only when nothing can happen in the period:
    /// no event function changes sign between its ends (as a step checks its own) and, with the
    /// contact closed, no interior force maximum could beat the peak so far (the bound a step
    /// uses, over the whole period); otherwise nothing changes and `Ok(false)` asks the caller
    /// for the two pieces with their searches.
    pub fn whole_period(&mut self, ua: f64, ub: f64, t_stop: f64) -> Result<bool, ModelError> {
        let mode = self.mode;
        let i = mode.index();
        if self.whole[i].is_none() {
            self.standard(mode, 0)?;
            self.standard(mode, 1)?;
            if let (Some(p0), Some(p1)) = (&self.phi[i][0], &self.phi[i][1]) {
                self.whole[i] = Some((p1 * p0, p1.column(self.layout.u).into_owned()));
            }
        }
        let Some((m, col)) = &self.whole[i] else {
            return Ok(false);
        };
        let mut z0 = self.z;
        z0[self.layout.u] = ua;
        let mut z1 = m * z0 + col * (ub - ua);
        z1[self.layout.u] = ub;
        match mode {
            ContactMode::Open => {
                let g0 = self.event_value(EventFn::Close, mode, &z0);
                let g1 = self.event_value(EventFn::Close, mode, &z1);
                if g0 > 0.0 || g1 > 0.0 {
                    return Ok(false);
                }
            }
            ContactMode::Closed | ContactMode::Latched => {
                let (fns, count) = self.possible_events(mode);
                for &f in fns.iter().take(count) {
                    if self.event_value(f, mode, &z0) > 0.0 || self.event_value(f, mode, &z1) > 0.0
                    {
                        return Ok(false);
                    }
                }
                if mode == ContactMode::Closed && self.f_row.dot(&z0) < 0.0 {
                    return Ok(false);
                }
                if self.extremum_candidate(&z0, &z1, t_stop - self.t)
                    || self.latch_peak_candidate(&z0, &z1, t_stop - self.t)
                {
                    return Ok(false);
                }
            }
        }
        self.touched_in_step = false;
        self.released_in_step = false;
        self.z = z1;
        self.note_force(&z1);
        self.t = t_stop;
        Ok(true)
    }

    /// The vehicle's position and velocity at the end of piece 0 of a period whose first held
    /// force is `ua`, with no event in it: what a step over piece 0 would leave there, to the
    /// last bit (each a row of its propagator summed in the order of the step's product), so
    /// that a compensator can take the arrival at mid-period before the period is taken in one
    /// product ([`Self::whole_period`]).
    pub fn mid_period_vehicle(&mut self, ua: f64) -> Result<(f64, f64), ModelError> {
        let mode = self.mode;
        self.standard(mode, 0)?;
        let Some(phi) = &self.phi[mode.index()][0] else {
            return Err(ModelError::Numerical(
                "internal: no propagator for the period's first piece".to_owned(),
            ));
        };
        let mut z0 = self.z;
        z0[self.layout.u] = ua;
        let row = |r: usize| {
            let mut acc = phi[(r, 0)] * z0[0];
            for j in 1..N {
                acc += phi[(r, j)] * z0[j];
            }
            acc
        };
        Ok((row(self.layout.p), row(self.layout.v)))
    }

    /// Whether the segment z0 .. z1 (length h) may hold an interior force extremum that beats
    /// the peak so far (what [`Self::check_extremum`] would search for).
    fn extremum_candidate(&self, z0: &Vect<N>, z1: &Vect<N>, h: f64) -> bool {
        if self.mode == ContactMode::Open || h <= 0.0 {
            return false;
        }
        let r = &self.f_rate_row[self.mode.index()];
        let (r0, r1) = (r.dot(z0), r.dot(z1));
        let max = -r0 <= 0.0 && -r1 > 0.0;
        let min = self.mode == ContactMode::Latched && r0 <= 0.0 && r1 > 0.0;
        (max || min) && self.may_beat_peak(z0, z1, (r0, r1), h)
    }

    /// The generous bound on an interior extremum of |F| over a segment (the larger end value
    /// plus the end rates times the length) against the peak so far.
    fn may_beat_peak(&self, z0: &Vect<N>, z1: &Vect<N>, (r0, r1): (f64, f64), h: f64) -> bool {
        let f0 = self.f_row.dot(z0).abs();
        let f1 = self.f_row.dot(z1).abs();
        f0.max(f1) + (r0.abs() + r1.abs()) * h >= self.tally.peak_force
    }

    /// Advances by one standard step (`piece` 0 or 1 of `lengths`) from time `t_start` to
    /// `t_stop` (the next step's exact start), with events, extrema and outputs.
    pub fn step(
        &mut self,
        piece: usize,
        t_start: f64,
        t_stop: f64,
        mut rec: Option<&mut Recorder>,
        last: bool,
    ) -> Result<(), ModelError> {
        self.touched_in_step = false;
        self.released_in_step = false;
        let h = self.lengths[piece];
        self.t = t_start;
        let mut rem = h;
        let mut standard = true;
        let mut guard = 0;
        loop {
            guard += 1;
            if guard > 64 {
                return Err(ModelError::Numerical(
                    "the contact switches more than 64 times in one step".to_owned(),
                ));
            }
            let z0 = self.z;
            // A closed contact whose force already pulls opens at once.
            if self.mode == ContactMode::Closed && self.f_row.dot(&z0) < 0.0 {
                self.apply_event(EventFn::Open, self.t);
                continue;
            }
            let z1 = if standard {
                self.standard(self.mode, piece)?;
                match &self.phi[self.mode.index()][piece] {
                    Some(phi) => phi * z0,
                    None => self.propagator(self.mode, rem)? * z0,
                }
            } else {
                self.propagate(self.mode, &z0, rem)?
            };
            let (fns, count) = self.possible_events(self.mode);
            let mut best: Option<(f64, EventFn, Vect<N>)> = None;
            for &f in fns.iter().take(count) {
                let g0 = self.event_value(f, self.mode, &z0);
                let g1 = self.event_value(f, self.mode, &z1);
                if g0 <= 0.0 && g1 > 0.0 {
                    let (tau, z) = self.locate(f, self.mode, &z0, rem, g0, &z1, g1)?;
                    if best.as_ref().is_none_or(|b| tau < b.0) {
                        best = Some((tau, f, z));
                    }
                }
            }
            // A closing (or release) inside a step whose ends both read open (closed): a
            // grazing touch (release).
            if best.is_none()
                && let Some((tau, z)) = self.close_inside(&z0, &z1, rem)?
            {
                let f = if self.mode == ContactMode::Open {
                    EventFn::Close
                } else {
                    EventFn::Open
                };
                best = Some((tau, f, z));
            }
            // A penetration that passes the stroke and falls back inside the step.
            if let Some((tau, z)) = self.latch_at_peak(&z0, &z1, rem)?
                && best.as_ref().is_none_or(|b| tau < b.0)
            {
                best = Some((tau, EventFn::Latch, z));
            }
            let is_last = last && best.is_none();
            if let Some((audit, _)) = self.audit.as_mut() {
                let m = self.mode.index();
                let (len, whole) = match &best {
                    None => (rem, standard.then_some(piece)),
                    Some((tau, _, _)) => (*tau, None),
                };
                audit.step(m, &self.a[m], &z0, len, whole);
            }
            match best {
                None => {
                    self.check_extremum(&z0, &z1, rem)?;
                    if let Some(r) = rec.as_deref_mut() {
                        self.record(r, &z0, self.t, t_stop, is_last)?;
                    }
                    self.z = z1;
                    self.note_force(&z1);
                    self.t = t_stop;
                    return Ok(());
                }
                Some((tau, f, z)) => {
                    self.check_extremum(&z0, &z, tau)?;
                    if let Some(r) = rec.as_deref_mut() {
                        self.record(r, &z0, self.t, self.t + tau, false)?;
                    }
                    self.z = z;
                    self.note_force(&z);
                    self.t += tau;
                    self.apply_event(f, self.t);
                    self.note_force(&z);
                    rem -= tau;
                    standard = false;
                    if rem <= 0.0 {
                        self.t = t_stop;
                        if last && let Some(r) = rec.as_deref_mut() {
                            let z = self.z;
                            self.record(r, &z, self.t, self.t, true)?;
                        }
                        return Ok(());
                    }
                }
            }
        }
    }
}

/// The diagonal `D` that balances the system matrices: positions scaled by `1 / w` (w the
/// largest `sqrt(stiffness / mass)` on the diagonal), held inputs by the mass they act on.
pub(crate) fn balancing_scales<const N: usize>(a: &[Mat<N>; 3], layout: &Layout) -> Vect<N> {
    let mut d = Vect::<N>::repeat(1.0);
    let mut positions: Vec<(usize, usize)> = vec![(layout.p, layout.v)];
    if let Some(pl) = layout.platform {
        positions.extend([
            (pl.x[0], pl.x[0] + 3),
            (pl.x[1], pl.x[1] + 3),
            (pl.x[2], pl.x[2] + 3),
        ]);
    }
    let mut w2 = 0.0f64;
    for m in a {
        for &(x, v) in &positions {
            w2 = w2.max(m[(v, x)].abs());
        }
    }
    let w = if w2 > 0.0 && w2.is_finite() {
        w2.sqrt()
    } else {
        1.0
    };
    for &(x, _) in &positions {
        d[x] = 1.0 / w;
    }
    let mut input_scale = |col: usize| {
        let g = a
            .iter()
            .flat_map(|m| m.column(col).iter().map(|v| v.abs()).collect::<Vec<_>>())
            .fold(0.0f64, f64::max);
        if g > 0.0 && g.is_finite() {
            d[col] = 1.0 / g;
        }
    };
    input_scale(layout.u);
    if let Some(pl) = layout.platform {
        input_scale(pl.fa);
    }
    d
}

/// `D^-1 A D`.
pub(crate) fn balance<const N: usize>(a: &Mat<N>, d: &Vect<N>) -> Mat<N> {
    Mat::<N>::from_fn(|i, j| a[(i, j)] * d[j] / d[i])
}

/// `D E D^-1`.
pub(crate) fn unbalance<const N: usize>(e: &Mat<N>, d: &Vect<N>) -> Mat<N> {
    Mat::<N>::from_fn(|i, j| e[(i, j)] * d[i] / d[j])
}
