//! The facility loop's stability in every configuration a run can visit (free, in contact, latched): spectral radius, the limiting mode in words, growth, and the delays at which the loop is stable.
//!
//! With the contact's mode fixed everything is linear. Over one control period the plant state
//! `x` (vehicle and, for the platform, the structure plus the last vehicle velocity) evolves as
//! `x_(k+1) = Phi x_k + G1 u_(k-n-1) + G2 u_(k-n)`, where `u_j` is the force sample taken at the
//! start of period j and the delay is `n T + frac`: the sample `u_(k-n-1)` is held over
//! `[0, frac)` and `u_(k-n)` over `[frac, T)` (exact for fractional delays). The sample is
//! `u_k = C x_k`: the contact force (delay facility) or the tared, optionally compensated sensor
//! (platform), which without contact still reads the structure's inertia and the coil spring.
//! The closed loop's eigenvalues are the roots of a polynomial of degree `dim x + n + 1`,
//! counted and located by [`super::roots`] without forming its coefficients, so the verdict is
//! as accurate at 100 kHz with a 4096-sample delay line as at 1 kHz.
//!
//! Free flight: without contact the vehicle may coast (a double eigenvalue at `z = 1` when the
//! sensed force does not depend on its position). Eigenvalues within `FREE_FLIGHT_RAD_S x T` of
//! `z = 1` (motions slower than 1e-3 rad/s, a period above 1.7 h) are set apart as free flight:
//! not instability.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::compensation::Compensator;
use super::engine::{balance, balancing_scales, unbalance};
use super::roots::LoopPolynomial;
use super::run::{
    PlatformGains, ServoModel, compensation_row, platform_layout, platform_matrices, small_matrices,
};
use super::settings::{DockingSettings, Facility, MAX_DELAY_SAMPLES};
use crate::error::ModelError;
use crate::numfmt::format_seconds;
use crate::params::Parameters;

/// The largest delay the delay scan looks at [s] (also at most `MAX_DELAY_SAMPLES` control
/// periods).
pub const CRITICAL_DELAY_SEARCH_S: f64 = 1.0;
/// Motions slower than this [rad/s] count as free flight (see the module documentation).
pub const FREE_FLIGHT_RAD_S: f64 = 1e-3;
/// The delay scan's grid ratio up to `FINE_GRID_PERIODS` control periods of delay: windows of
/// stability or instability narrower than this relative step can be missed.
pub const DELAY_GRID_RATIO: f64 = 1.05;
/// The delay scan's grid ratio beyond `FINE_GRID_PERIODS` (each count there costs in
/// proportion to the delay line's length).
pub const COARSE_DELAY_GRID_RATIO: f64 = 1.15;
/// Where the scan's grid turns coarse, in control periods of delay.
pub const FINE_GRID_PERIODS: f64 = 64.0;

/// A configuration of the contact, each a linear loop of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Configuration {
    /// No contact: the sensor reads the structure alone.
    Free,
    /// The contact closed (pushing only; the same linear loop as latched while it lasts).
    Contact,
    /// The capture latch closed: the contact holds both ways for the rest of the run.
    Latched,
}

impl Configuration {
    /// The name used in JSON and in words.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Contact => "contact",
            Self::Latched => "latched",
        }
    }

    /// In words: "the free loop (no contact)" etc.
    pub const fn words(self) -> &'static str {
        match self {
            Self::Free => "the free loop (no contact)",
            Self::Contact => "the loop in contact",
            Self::Latched => "the latched loop",
        }
    }

    /// The same, as the start of a sentence: "The free loop (no contact)" etc.
    pub const fn heading(self) -> &'static str {
        match self {
            Self::Free => "The free loop (no contact)",
            Self::Contact => "The loop in contact",
            Self::Latched => "The latched loop",
        }
    }

    /// The engine's contact-mode index of this configuration's system matrix.
    const fn mode_index(self) -> usize {
        match self {
            Self::Free => 0,
            Self::Contact => 1,
            Self::Latched => 2,
        }
    }
}

/// The root that limits a loop, in physical terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopMode {
    /// The configuration it belongs to.
    pub configuration: Configuration,
    /// Its frequency [Hz] (0 for a real root).
    pub frequency_hz: f64,
    /// Its modulus per control period.
    pub spectral_radius: f64,
    /// `ln(radius) / T` [1/s]: positive grows, negative decays.
    pub growth_rate_per_s: f64,
    /// `ln 2 / growth` [s] when it grows.
    pub doubling_time_s: Option<f64>,
    /// What it is, in words ("the 208 Hz sensor mode (m2 against m1 across the sensors k2)").
    pub description: String,
}

/// One configuration's verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigurationStability {
    /// Which configuration.
    pub configuration: Configuration,
    /// Whether the settings allow a run to visit it (latched: only with a capture stroke).
    pub allowed: bool,
    /// Every eigenvalue inside the unit circle (free flight set apart).
    pub stable: bool,
    /// The largest eigenvalue modulus per control period, free flight set apart.
    pub spectral_radius: f64,
    /// Eigenvalues set apart as free flight (see the module documentation).
    pub free_flight_poles: usize,
    /// Whether the loop feeds back at all: `false` when the force sample does not depend on
    /// the loop's state (the delay facility without contact, the compensated sensor without
    /// contact), so no delay changes its roots: those of the plant and the delay line's zeros.
    pub has_feedback: bool,
    /// The root that sets the spectral radius (`None` when every root apart from free flight
    /// is the delay line's, at the origin).
    pub limiting: Option<LoopMode>,
    /// The delays [s] in `[0, searched_up_to_s]` at which this loop is stable, as
    /// `[from, to)` pairs (the other settings as they are).
    pub stable_delay_intervals_s: Vec<[f64; 2]>,
    /// The end of the first interval when it starts at 0 and ends before the search limit.
    pub critical_delay_s: Option<f64>,
}

/// The loop's stability over every configuration the settings allow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopStability {
    /// The largest spectral radius over the allowed configurations (free flight set apart).
    pub spectral_radius: f64,
    /// Every allowed configuration stable at this delay.
    pub stable: bool,
    /// The end of the first stable delay interval when it starts at 0 [s]; `None` when the
    /// loop is unstable at zero delay, or stable up to `searched_up_to_s` (the verdict says which).
    pub critical_delay_s: Option<f64>,
    /// The end of the delay scan [s] (0 for the ideal facility, which has no loop).
    pub searched_up_to_s: f64,
    /// The delays at which every allowed configuration is stable, as `[from, to)` pairs [s].
    pub stable_delay_intervals_s: Vec<[f64; 2]>,
    /// The root that sets the spectral radius.
    pub limiting: Option<LoopMode>,
    /// The verdict in one or two sentences.
    pub verdict: String,
    /// Each configuration's own verdict.
    pub configurations: Vec<ConfigurationStability>,
}

impl LoopStability {
    /// The verdict of one configuration.
    pub fn configuration(&self, c: Configuration) -> Option<&ConfigurationStability> {
        self.configurations.iter().find(|v| v.configuration == c)
    }
}

/// One configuration's loop over one control period (see the module documentation).
#[derive(Debug, Clone)]
pub struct SampledLoop {
    /// `Phi - I` (balanced: positions divided by the control period), the form the root count
    /// takes ([`super::roots`]).
    pub delta: DMatrix<f64>,
    /// `G1`: the effect of the sample held over `[0, frac)`.
    pub g1: DVector<f64>,
    /// `G2`: the effect of the sample held over `[frac, T)`.
    pub g2: DVector<f64>,
    /// `C`: the force sample as a function of the state.
    pub c: DVector<f64>,
    /// Whole control periods of delay.
    pub delay_periods: usize,
    /// The control period [s].
    pub period_s: f64,
    poly: LoopPolynomial,
}

impl SampledLoop {
    /// The loop of the `delay` or `platform` facility in `configuration` (the ideal facility
    /// has no loop: its settings give the delay facility's).
    pub fn new(
        params: &Parameters,
        settings: &DockingSettings,
        configuration: Configuration,
    ) -> Result<Self, ModelError> {
        params.validate()?;
        settings.validate()?;
        // The command delay as a later arrival of the vehicle's forces (exact: see
        // DockingSettings::command_delay_folded).
        let settings = &settings.command_delay_folded();
        let pieces = match settings.facility {
            Facility::Platform => platform_loop(params, settings, configuration)?,
            Facility::Delay | Facility::Ideal => delay_loop(settings, configuration),
        };
        let (delta, g1, g2, c) =
            with_compensator(settings, pieces.compose(settings, configuration));
        let (n, _) = settings.delay_split();
        let poly = LoopPolynomial::new(&delta, &g1, &g2, &c, n)?;
        Ok(Self {
            delta,
            g1,
            g2,
            c,
            delay_periods: n,
            period_s: settings.control_period_s(),
            poly,
        })
    }

    /// The number of eigenvalues, `dim x + n + 1`.
    pub fn size(&self) -> usize {
        self.poly.degree()
    }

    fn free_flight_radius(&self) -> f64 {
        FREE_FLIGHT_RAD_S * self.period_s
    }

    /// Whether the loop has no feedback: the force sample does not depend on its state, so its
    /// roots are `Phi`'s and the delay line's `n + 1` at the origin, whatever the delay.
    pub fn has_no_feedback(&self) -> bool {
        self.poly.is_open()
    }

    /// An open loop's roots apart from the origin's, as `z - 1`, free flight set apart: the
    /// eigenvalues of `Phi - I` (`None` for a loop with feedback, or when the eigenvalue
    /// iteration does not settle).
    fn open_roots(&self) -> Option<(Vec<num_complex::Complex64>, usize)> {
        if !self.has_no_feedback() {
            return None;
        }
        let rho = self.free_flight_radius();
        let all = self.poly.phi_eigenvalues_minus_one()?;
        let set_apart = all.iter().filter(|l| l.norm() <= rho).count();
        Some((
            all.into_iter().filter(|l| l.norm() > rho).collect(),
            set_apart,
        ))
    }

    /// Whether every eigenvalue lies inside the unit circle, free flight set apart (an
    /// eigenvalue on the circle to rounding counts as unstable).
    pub fn is_stable(&self) -> bool {
        if let Some((roots, _)) = self.open_roots() {
            // |1 + l| < 1, with 1 + l formed from l.
            return roots.iter().all(|l| (2.0 * l.re + l.norm_sqr()) < 0.0);
        }
        self.poly
            .count_in_indented_unit_circle(self.free_flight_radius())
            == Some(self.size())
    }

    /// The largest eigenvalue modulus (free flight set apart), its angle per period [rad] and
    /// the number of eigenvalues set apart. An open loop whose only roots are the delay
    /// line's and free flight's has radius 0.
    pub fn dominant(&self) -> (f64, f64, usize) {
        if let Some((roots, set_apart)) = self.open_roots() {
            let one = num_complex::Complex64::new(1.0, 0.0);
            let best = roots
                .iter()
                .map(|l| one + l)
                .max_by(|a, b| a.norm().total_cmp(&b.norm()));
            return best.map_or((0.0, 0.0, set_apart), |z| {
                (z.norm(), z.arg().abs(), set_apart)
            });
        }
        let d = self.poly.dominant_root(self.free_flight_radius());
        (d.radius, d.angle_rad, d.set_apart)
    }

    /// The largest eigenvalue modulus, free flight set apart.
    pub fn spectral_radius(&self) -> f64 {
        self.dominant().0
    }
}

type LoopParts = (DMatrix<f64>, DVector<f64>, DVector<f64>, DVector<f64>);

/// One control period in its two pieces, `[0, frac)` and `[frac, T)`, on the (balanced) state
/// `x` at the period's start: `x_mid = p1 x + q1 w` with `w` the vehicle force held over the
/// first piece, then `x_next = p2 x_mid + q2 u + r x` with `u` the force arriving at `frac`
/// (`r`: what the state at the period's start does over the second piece, the platform's
/// actuator law); `c` the force sample; `last_velocity`: the state's row that holds the
/// vehicle's velocity at the last sample (the platform's), set to it at each period's end.
/// `p1`, `p2` are held as `d1 = p1 - I`, `d2 = p2 - I` (see [`SampledLoop::delta`]).
struct Pieces {
    d1: DMatrix<f64>,
    q1: DVector<f64>,
    d2: DMatrix<f64>,
    q2: DVector<f64>,
    r: DMatrix<f64>,
    c: DVector<f64>,
    last_velocity: Option<usize>,
}

/// The vehicle's velocity in the balanced state (positions are divided by T; velocities not).
const VELOCITY: usize = 1;

impl Pieces {
    /// The pieces with the force held on the vehicle at the period's start, `w`, in the state
    /// (the virtual compliance reads it): `w` is the force that arrives at `frac`
    /// (`w+ = u(k - n)`); the sample gains `on_sample w`; `actuator`, the effect on the state over
    /// each piece of the actuator force `w` adds (held over the whole period, like the rest of
    /// the actuator law).
    fn with_held_force(
        self,
        on_sample: f64,
        actuator: Option<(DVector<f64>, DVector<f64>)>,
    ) -> Self {
        let n = self.d1.nrows();
        let grow = |m: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(n + 1, n + 1);
            out.view_mut((0, 0), (n, n)).copy_from(m);
            out
        };
        let grow_v = |v: &DVector<f64>, last: f64| {
            let mut out = DVector::zeros(n + 1);
            out.rows_mut(0, n).copy_from(v);
            out[n] = last;
            out
        };
        // w is held over the first piece (p1 = 1 there, d1 = 0) and replaced over the second
        // (p2 = 0, d2 = -1).
        let mut d1 = grow(&self.d1);
        let mut r = grow(&self.r);
        if let Some((a1, a2)) = actuator {
            d1.view_mut((0, n), (n, 1)).copy_from(&a1);
            r.view_mut((0, n), (n, 1)).copy_from(&a2);
        }
        let mut d2 = grow(&self.d2);
        d2[(n, n)] = -1.0;
        Self {
            d1,
            q1: grow_v(&self.q1, 0.0),
            d2,
            q2: grow_v(&self.q2, 1.0),
            r,
            c: grow_v(&self.c, on_sample),
            last_velocity: self.last_velocity,
        }
    }

    /// The loop `x+ = Phi x + G1 u(k-n-1) + G2 u(k-n)`, `u = C x`. With `virtual_damping` or
    /// `prediction` in contact the force applied at each arrival is the delayed sample plus a
    /// feedback `L x(frac)` on the state part way through the period, held into the next: the
    /// held force `w` joins the state (`w+ = u + L x_mid`), and the delayed sample enters only
    /// at `frac`.
    fn compose(self, settings: &DockingSettings, configuration: Configuration) -> LoopParts {
        let Self {
            d1,
            q1,
            d2,
            q2,
            r,
            c,
            last_velocity,
        } = self;
        let n = d1.nrows();
        // p2 p1 - I = d2 d1 + d2 + d1, and p2 q1 = d2 q1 + q1.
        let d21 = &d2 * &d1 + &d2 + &d1;
        let p2q1 = &d2 * &q1 + &q1;
        // The state feedback at each arrival (on the state at frac) and what the delayed
        // sample becomes: virtual damping adds c_v v; the prediction (its delay estimate the
        // truth) applies the model's force of now, K_hat x_mid, plus the measured sample less
        // the model's force at the instant it was taken, (C - K_hat) x delayed. Both only in
        // contact (the model's force and the damping are off out of contact).
        let feedback = if configuration == Configuration::Free || !settings.loop_analysed() {
            None
        } else {
            match settings.compensator {
                Compensator::VirtualDamping => {
                    let mut l = DVector::zeros(n);
                    l[VELOCITY] = settings.virtual_damping_n_s_per_m();
                    Some((l, c.clone()))
                }
                Compensator::Prediction => {
                    let mut l = DVector::zeros(n);
                    l[0] = settings.k_hat() * settings.control_period_s();
                    l[VELOCITY] = settings.c_hat();
                    let delayed = &c - &l;
                    Some((l, delayed))
                }
                _ => None,
            }
        };
        // The last velocity's row of Phi is e_VELOCITY: of Phi - I, e_VELOCITY - e_row.
        let last_row = |delta: &mut DMatrix<f64>, row: usize| {
            delta.row_mut(row).fill(0.0);
            delta[(row, VELOCITY)] = 1.0;
            delta[(row, row)] = -1.0;
        };
        let Some((l, c)) = feedback else {
            let mut delta = d21 + &r;
            let mut g1 = p2q1;
            let mut g2 = q2;
            if let Some(row) = last_velocity {
                last_row(&mut delta, row);
                g1[row] = 0.0;
                g2[row] = 0.0;
            }
            return (delta, g1, g2, c);
        };
        // The feedback on the state at frac: l . (p1 x + q1 w).
        let l_x = d1.transpose() * &l + &l;
        let l_w = q1.dot(&l);
        let mut delta = DMatrix::zeros(n + 1, n + 1);
        let xx = d21 + &r + &q2 * l_x.transpose();
        let xw = p2q1 + &q2 * l_w;
        delta.view_mut((0, 0), (n, n)).copy_from(&xx);
        delta.view_mut((0, n), (n, 1)).copy_from(&xw);
        for j in 0..n {
            delta[(n, j)] = l_x[j];
        }
        delta[(n, n)] = l_w - 1.0;
        let mut g2 = DVector::zeros(n + 1);
        g2.rows_mut(0, n).copy_from(&q2);
        g2[n] = 1.0;
        if let Some(row) = last_velocity {
            last_row(&mut delta, row);
            g2[row] = 0.0;
        }
        let mut c_x = DVector::zeros(n + 1);
        c_x.rows_mut(0, n).copy_from(&c);
        (delta, DVector::zeros(n + 1), g2, c_x)
    }
}

/// The loop with the sample filters in it: the sensor filter's stages, then the phase lead
/// where it is analysed ([`DockingSettings::loop_analysed`]). Each filters the sample
/// sequence and commutes with the delay line, so it is applied where the sample is taken: a
/// stage `y_k = d u_k + e xi_k`, `xi_(k+1) = b xi_k + (1 - b) u_k` adds its state `xi` to the
/// plant's and makes `y` the loop's output. The phase lead is `d = a`, `e = 1 - a`,
/// `b = e^(-T/tau)`; a smoothing stage `y_k = b y_(k-1) + (1 - b) u_k` is `xi_k = y_(k-1)`:
/// `d = 1 - b`, `e = b`.
fn with_compensator(settings: &DockingSettings, parts: LoopParts) -> LoopParts {
    let mut parts = parts;
    let t = settings.control_period_s();
    if let (Some((b, order)), Some(f)) = (settings.sensor_filter(), settings.sensor_filter_hz) {
        let bm1 = (-std::f64::consts::TAU * f * t).exp_m1();
        for _ in 0..order {
            parts = with_stage(parts, 1.0 - b, b, bm1);
        }
    }
    if settings.compensator == Compensator::PhaseLead {
        let (a, tau) = settings.lead_filter();
        parts = with_stage(parts, a, 1.0 - a, (-t / tau).exp_m1());
    }
    parts
}

/// One filter stage on the loop's sample (see [`with_compensator`]), its pole `b` given as
/// `b - 1`.
fn with_stage(parts: LoopParts, d: f64, e: f64, bm1: f64) -> LoopParts {
    let (delta, g1, g2, c) = parts;
    let n = delta.nrows();
    let mut phi_x = DMatrix::zeros(n + 1, n + 1);
    phi_x.view_mut((0, 0), (n, n)).copy_from(&delta);
    for j in 0..n {
        phi_x[(n, j)] = -bm1 * c[j];
    }
    phi_x[(n, n)] = bm1;
    let grow = |g: &DVector<f64>| {
        let mut out = DVector::zeros(n + 1);
        out.rows_mut(0, n).copy_from(g);
        out
    };
    let mut c_x = DVector::zeros(n + 1);
    for j in 0..n {
        c_x[j] = d * c[j];
    }
    c_x[n] = e;
    (phi_x, grow(&g1), grow(&g2), c_x)
}

/// Splits the period at the delay's fraction: the lengths of `[0, frac)` and `[frac, T)`.
fn pieces(settings: &DockingSettings) -> (f64, f64) {
    let t = settings.control_period_s();
    let (_, frac) = settings.delay_split();
    (frac, t - frac)
}

fn delay_loop(settings: &DockingSettings, configuration: Configuration) -> Pieces {
    let t = settings.control_period_s();
    let (h1, h2) = pieces(settings);
    let a = small_matrices(settings, false)[configuration.mode_index()];
    let prop = |h: f64| {
        let e = (a * h).exp();
        let de = e - nalgebra::Matrix4::<f64>::identity();
        // Balanced: position / T.
        let d = DMatrix::from_row_slice(
            2,
            2,
            &[de[(0, 0)], de[(0, 1)] / t, de[(1, 0)] * t, de[(1, 1)]],
        );
        let g = DVector::from_vec(vec![e[(0, 3)] / t, e[(1, 3)]]);
        (d, g)
    };
    let (phi1, g1) = prop(h1);
    let (phi2, g2) = prop(h2);
    let c = match configuration {
        Configuration::Free => DVector::zeros(2),
        Configuration::Contact | Configuration::Latched => DVector::from_vec(vec![
            settings.contact_stiffness_n_per_m * t,
            settings.contact_damping_n_s_per_m,
        ]),
    };
    let pieces = Pieces {
        d1: phi1,
        q1: g1,
        d2: phi2,
        q2: g2,
        r: DMatrix::zeros(2, 2),
        c,
        last_velocity: None,
    };
    if settings.compensator == Compensator::VirtualCompliance {
        // The active half at p - w / k_v: the contact force reads -k / k_v of the held force.
        let on_w = match configuration {
            Configuration::Free => 0.0,
            Configuration::Contact | Configuration::Latched => {
                -settings.contact_stiffness_n_per_m / settings.virtual_stiffness()
            }
        };
        pieces.with_held_force(on_w, None)
    } else {
        pieces
    }
}

fn platform_loop(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
) -> Result<Pieces, ModelError> {
    let t = settings.control_period_s();
    let (h1, h2) = pieces(settings);
    let matrices = platform_matrices(params, settings);
    let a = matrices[configuration.mode_index()];
    let layout = platform_layout(params, settings.contact_mass);
    let d = balancing_scales(&matrices, &layout);
    let a_balanced = balance(&a, &d);
    let servo = ServoModel::new(params, settings)?;
    let gains = PlatformGains::new(params, settings, &servo, layout.xc - 2);
    // Scale: positions (p, x1, x2, x3) divided by T.
    let scale = [t, 1.0, t, t, t, 1.0, 1.0, 1.0, 1.0];
    let prop = |h: f64| -> Result<(DMatrix<f64>, DVector<f64>, DVector<f64>), ModelError> {
        let ah = a_balanced * h;
        crate::simulation::check_exponent_norm(ah.norm(), h)?;
        let e = unbalance(&ah.exp(), &d);
        let de = e - nalgebra::SMatrix::<f64, 11, 11>::identity();
        // Row and column 8 (the last velocity) are set at the period's end: Phi's 0 there.
        let mut delta = DMatrix::zeros(9, 9);
        delta[(8, 8)] = -1.0;
        let mut gu = DVector::zeros(9);
        let mut ga = DVector::zeros(9);
        for i in 0..8 {
            for j in 0..8 {
                delta[(i, j)] = de[(i, j)] * scale[j] / scale[i];
            }
            gu[i] = e[(i, 9)] / scale[i];
            ga[i] = e[(i, 10)] / scale[i];
        }
        Ok((delta, gu, ga))
    };
    let (phi1, gu1, ga1) = prop(h1)?;
    let (phi2, gu2, ga2) = prop(h2)?;
    // The actuator law on the scaled state (x_0..x_7, v_prev).
    let mut kf = DVector::zeros(9);
    kf[0] = gains.fa_p * t;
    kf[1] = gains.fa_v + gains.fa_a / t;
    kf[2] = gains.fa_x1 * t;
    kf[5] = gains.fa_v1;
    kf[8] = -gains.fa_a / t;
    // The actuator force, set from the state at the period's start, acts over both pieces
    // (p1 - I = (Phi1 - I) + ga1 kf').
    let p1 = &phi1 + &ga1 * kf.transpose();
    let r = &ga2 * kf.transpose();
    // The tared, optionally compensated sensor: k2 (x1 - x2) - (m2 x2'' + m3 x3'' + k4 x3).
    let mut c = DVector::zeros(9);
    c[2] = params.k2_n_per_m * t;
    c[3] = -params.k2_n_per_m * t;
    if settings.sensor_compensation {
        let row = compensation_row(params, &a);
        for j in 0..8 {
            // The terms that cancel: what the sensor reads and the model's m2, m3 and k4 parts.
            let size = c[j].abs()
                + (params.m2_kg * a[(6, j)]).abs() * scale[j]
                + (params.m3_kg * a[(7, j)]).abs() * scale[j]
                + if j == 4 {
                    params.k4_n_per_m * scale[j]
                } else {
                    0.0
                };
            c[j] -= row[j] * scale[j];
            // Zero to rounding is zero: without contact the compensated sensor reads nothing
            // (m2 x2'' + m3 x3'' + k4 x3 = k2 (x1 - x2) exactly), and a rounding residue
            // behind a long delay line would place spurious roots near the unit circle.
            if c[j].abs() <= 16.0 * f64::EPSILON * size {
                c[j] = 0.0;
            }
        }
    }
    let pieces = Pieces {
        d1: p1,
        q1: gu1,
        d2: phi2,
        q2: gu2,
        r,
        c,
        // The last velocity: row 8 <- v.
        last_velocity: Some(8),
    };
    Ok(if settings.compensator == Compensator::VirtualCompliance {
        // The servo's reference p - w / k_v: Fa gains -fa_p / k_v of the held force.
        let per_n = -gains.fa_p / settings.virtual_stiffness();
        pieces.with_held_force(0.0, Some((ga1 * per_n, ga2 * per_n)))
    } else {
        pieces
    })
}

/// The ideal facility's latched contact sampled at the control period: `exp(max Re(s) T)`
/// and the contact's damped frequency [Hz].
fn ideal_root(settings: &DockingSettings) -> (f64, f64) {
    let m = settings.vehicle_mass_kg;
    let (k, c) = (
        settings.contact_stiffness_n_per_m,
        settings.contact_damping_n_s_per_m,
    );
    let b = c / m;
    let disc = b * b - 4.0 * k / m;
    let (re, im) = if disc < 0.0 {
        (-0.5 * b, 0.5 * (-disc).sqrt())
    } else {
        (0.5 * (-b + disc.sqrt()), 0.0)
    };
    (
        (re * settings.control_period_s()).exp(),
        im / std::f64::consts::TAU,
    )
}

/// The configurations the settings allow a run to visit.
fn allowed(settings: &DockingSettings, c: Configuration) -> bool {
    match c {
        Configuration::Free | Configuration::Contact => true,
        Configuration::Latched => settings.capture_stroke_m > 0.0,
    }
}

/// Whether the loop is stable in every configuration the settings allow, at their delay (what
/// a map cell needs: one root count per configuration, no delay scan).
pub fn loop_stable(params: &Parameters, settings: &DockingSettings) -> Result<bool, ModelError> {
    settings.validate()?;
    if settings.facility == Facility::Ideal {
        return Ok(ideal_root(settings).0 < 1.0);
    }
    Ok(configuration_stable(params, settings, Configuration::Free)?
        && configuration_stable(params, settings, Configuration::Contact)?)
}

/// The settings the free loop depends on (not the contact's, the approach's or the run's
/// length), as bits: equal keys, equal free loops (for the same parameters). The phase lead,
/// tuned from the contact's estimates, is in the free loop too.
pub fn free_loop_key(s: &DockingSettings) -> [u64; 13] {
    let (lead_a, lead_tau) = if s.compensator == Compensator::PhaseLead {
        s.lead_filter()
    } else {
        (0.0, 0.0)
    };
    [
        s.facility as u64,
        s.vehicle_mass_kg.to_bits(),
        u64::from(s.contact_mass),
        s.control_rate_hz.to_bits(),
        s.delay_s.to_bits(),
        s.servo_bandwidth_hz.to_bits(),
        s.servo_damping.to_bits(),
        u64::from(s.sensor_compensation),
        s.command_delay_s.to_bits(),
        s.sensor_filter_hz.unwrap_or(0.0).to_bits(),
        u64::from(s.sensor_filter_order),
        lead_a.to_bits(),
        lead_tau.to_bits(),
    ]
}

/// Whether one configuration's loop is stable at the settings' delay.
pub fn configuration_stable(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
) -> Result<bool, ModelError> {
    // Latched and in contact are the same linear loop.
    let configuration = match configuration {
        Configuration::Latched => Configuration::Contact,
        c => c,
    };
    Ok(SampledLoop::new(params, settings, configuration)?.is_stable())
}

/// The loop's stability in every configuration, with the delay scan (see [`LoopStability`]).
///
/// The delay scan: the loop is checked at 0, at the settings' own delay and on a geometric grid
/// (ratio [`DELAY_GRID_RATIO`], [`COARSE_DELAY_GRID_RATIO`] beyond [`FINE_GRID_PERIODS`]
/// periods) from a quarter control period up to
/// `min(1 s, MAX_DELAY_SAMPLES periods)`; each change between neighbours is bisected to 1e-12 s
/// (or 1e-10 relative). A window narrower than the grid's spacing can be missed.
pub fn loop_stability(
    params: &Parameters,
    settings: &DockingSettings,
) -> Result<LoopStability, ModelError> {
    params.validate()?;
    settings.validate()?;
    if settings.facility == Facility::Ideal {
        return Ok(ideal_stability(settings));
    }
    let period = settings.control_period_s();
    #[allow(clippy::cast_precision_loss)]
    let limit = CRITICAL_DELAY_SEARCH_S.min(MAX_DELAY_SAMPLES as f64 * period * (1.0 - 1e-9))
        - settings.command_delay_s;
    let limit = limit.max(0.0);
    let (free, contact) = both(
        || configuration_verdict(params, settings, Configuration::Free, limit),
        || configuration_verdict(params, settings, Configuration::Contact, limit),
    );
    let (free, contact) = (free?, contact?);
    let latched = ConfigurationStability {
        configuration: Configuration::Latched,
        allowed: allowed(settings, Configuration::Latched),
        limiting: contact.limiting.clone().map(|m| LoopMode {
            configuration: Configuration::Latched,
            ..m
        }),
        ..contact.clone()
    };
    let configurations = vec![free, contact, latched];
    Ok(combine(settings, configurations, limit))
}

type Verdict = Result<ConfigurationStability, ModelError>;

/// Runs two configurations' verdicts, on two threads natively.
#[cfg(not(target_arch = "wasm32"))]
fn both(
    a: impl FnOnce() -> Verdict + Send,
    b: impl FnOnce() -> Verdict + Send,
) -> (Verdict, Verdict) {
    std::thread::scope(|scope| {
        let handle = scope.spawn(b);
        let ra = a();
        let rb = handle.join().unwrap_or_else(|_| {
            Err(ModelError::Numerical(
                "a stability worker stopped".to_owned(),
            ))
        });
        (ra, rb)
    })
}

#[cfg(target_arch = "wasm32")]
fn both(a: impl FnOnce() -> Verdict, b: impl FnOnce() -> Verdict) -> (Verdict, Verdict) {
    (a(), b())
}

fn combine(
    settings: &DockingSettings,
    configurations: Vec<ConfigurationStability>,
    limit: f64,
) -> LoopStability {
    let allowed_ones: Vec<&ConfigurationStability> =
        configurations.iter().filter(|c| c.allowed).collect();
    let stable = allowed_ones.iter().all(|c| c.stable);
    let worst = allowed_ones
        .iter()
        .max_by(|a, b| a.spectral_radius.total_cmp(&b.spectral_radius));
    let spectral_radius = worst.map_or(0.0, |c| c.spectral_radius);
    let limiting = worst.and_then(|c| c.limiting.clone());
    let mut intervals = vec![[0.0, f64::INFINITY]];
    for c in &allowed_ones {
        intervals = intersect(&intervals, &c.stable_delay_intervals_s);
    }
    let critical_delay_s = first_interval_end(&intervals, limit);
    let verdict = verdict_words(settings, stable, &allowed_ones, &intervals, limit);
    LoopStability {
        spectral_radius,
        stable,
        critical_delay_s,
        searched_up_to_s: limit,
        stable_delay_intervals_s: intervals,
        limiting,
        verdict,
        configurations,
    }
}

fn first_interval_end(intervals: &[[f64; 2]], limit: f64) -> Option<f64> {
    intervals
        .first()
        .filter(|i| i[0] == 0.0 && i[1] < limit)
        .map(|i| i[1])
}

fn verdict_words(
    settings: &DockingSettings,
    stable: bool,
    allowed_ones: &[&ConfigurationStability],
    intervals: &[[f64; 2]],
    limit: f64,
) -> String {
    let names: Vec<&str> = allowed_ones
        .iter()
        .map(|c| c.configuration.as_str())
        .collect();
    let ms = |s: f64| format!("{:.4} ms", s * 1e3);
    let delays = match intervals.first() {
        None => "it is unstable at every delay up to the search limit".to_owned(),
        Some(i) if i[0] > 0.0 => format!(
            "it is unstable at zero delay (no critical delay); stable from {}",
            ms(i[0])
        ),
        Some(i) if i[1] >= limit => format!("it tolerates every delay up to {}", ms(limit)),
        Some(i) => format!("it tolerates delays up to {}", ms(i[1])),
    };
    let more = if intervals.len() > 1 {
        format!(" and again in {} more delay window(s)", intervals.len() - 1)
    } else {
        String::new()
    };
    if stable {
        format!(
            "Stable in every configuration the settings allow ({}); {delays}{more}.",
            names.join(", ")
        )
    } else {
        let first = allowed_ones
            .iter()
            .filter(|c| !c.stable)
            .max_by(|a, b| a.spectral_radius.total_cmp(&b.spectral_radius));
        let why = first.map_or_else(String::new, |c| {
            let mode = c.limiting.as_ref().map_or_else(String::new, |m| {
                let growth = m.doubling_time_s.map_or_else(
                    || "without bound".to_owned(),
                    |d| format!("doubling every {}", format_seconds(d)),
                );
                format!(" through {}, {growth}", m.description)
            });
            format!("{} grows{mode}", c.configuration.words())
        });
        format!(
            "Unstable at delay {}: {why}. {}{more}.",
            ms(settings.delay_s),
            capitalise(&delays)
        )
    }
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// `a` and `b` as sorted `[from, to)` lists: their intersection.
fn intersect(a: &[[f64; 2]], b: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for x in a {
        for y in b {
            let lo = x[0].max(y[0]);
            let hi = x[1].min(y[1]);
            if hi > lo {
                out.push([lo, hi]);
            }
        }
    }
    out
}

fn ideal_stability(settings: &DockingSettings) -> LoopStability {
    let (rho, f) = ideal_root(settings);
    let t = settings.control_period_s();
    let growth = rho.ln() / t;
    let mode = LoopMode {
        configuration: Configuration::Contact,
        frequency_hz: f,
        spectral_radius: rho,
        growth_rate_per_s: growth,
        doubling_time_s: (growth > 0.0).then(|| std::f64::consts::LN_2 / growth),
        description: "the vehicle on the contact spring".to_owned(),
    };
    let contact = ConfigurationStability {
        configuration: Configuration::Contact,
        allowed: true,
        stable: rho < 1.0,
        spectral_radius: rho,
        free_flight_poles: 0,
        has_feedback: true,
        limiting: Some(mode.clone()),
        stable_delay_intervals_s: Vec::new(),
        critical_delay_s: None,
    };
    let free = ConfigurationStability {
        configuration: Configuration::Free,
        allowed: true,
        stable: true,
        spectral_radius: 0.0,
        free_flight_poles: 2,
        has_feedback: false,
        limiting: None,
        stable_delay_intervals_s: Vec::new(),
        critical_delay_s: None,
    };
    let latched = ConfigurationStability {
        configuration: Configuration::Latched,
        allowed: allowed(settings, Configuration::Latched),
        limiting: Some(LoopMode {
            configuration: Configuration::Latched,
            ..mode.clone()
        }),
        ..contact.clone()
    };
    LoopStability {
        spectral_radius: rho,
        stable: rho < 1.0,
        critical_delay_s: None,
        searched_up_to_s: 0.0,
        stable_delay_intervals_s: Vec::new(),
        limiting: Some(mode),
        verdict: if rho < 1.0 {
            "The ideal docking has no loop: the contact itself is stable.".to_owned()
        } else {
            "The ideal docking has no loop; its contact has negative damping.".to_owned()
        },
        configurations: vec![free, contact, latched],
    }
}

fn configuration_verdict(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
    limit: f64,
) -> Result<ConfigurationStability, ModelError> {
    let lp = SampledLoop::new(params, settings, configuration)?;
    let (radius, angle, set_apart) = lp.dominant();
    let stable = lp.is_stable();
    let t = settings.control_period_s();
    let growth = radius.ln() / t;
    let frequency_hz = angle / (std::f64::consts::TAU * t);
    let limiting = (radius > 0.0).then(|| LoopMode {
        configuration,
        frequency_hz,
        spectral_radius: radius,
        growth_rate_per_s: growth,
        doubling_time_s: (growth > 0.0).then(|| std::f64::consts::LN_2 / growth),
        description: describe_mode(params, settings, configuration, frequency_hz),
    });
    let intervals = if lp.has_no_feedback() {
        // The sample does not depend on the state: the delay changes nothing.
        if stable {
            vec![[0.0, limit]]
        } else {
            Vec::new()
        }
    } else {
        stable_intervals(params, settings, configuration, limit, stable)?
    };
    let critical_delay_s = first_interval_end(&intervals, limit);
    Ok(ConfigurationStability {
        configuration,
        allowed: allowed(settings, configuration),
        stable,
        spectral_radius: radius,
        free_flight_poles: set_apart,
        has_feedback: !lp.has_no_feedback(),
        limiting,
        stable_delay_intervals_s: intervals,
        critical_delay_s,
    })
}

fn stable_at(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
    delay: f64,
) -> Result<bool, ModelError> {
    let s = DockingSettings {
        delay_s: delay,
        ..*settings
    };
    Ok(SampledLoop::new(params, &s, configuration)?.is_stable())
}

/// The delays in `[0, limit]` at which the loop is stable, as `[from, to)` pairs.
fn stable_intervals(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
    limit: f64,
    stable_here: bool,
) -> Result<Vec<[f64; 2]>, ModelError> {
    let period = settings.control_period_s();
    let mut grid = vec![0.0];
    let mut d = 0.25 * period;
    while d < limit {
        grid.push(d);
        d *= if d < FINE_GRID_PERIODS * period {
            DELAY_GRID_RATIO
        } else {
            COARSE_DELAY_GRID_RATIO
        };
    }
    grid.push(limit);
    let here = settings.delay_s;
    if here <= limit {
        grid.push(here);
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let mut states = Vec::with_capacity(grid.len());
    for &g in &grid {
        states.push(if g == here {
            stable_here
        } else {
            stable_at(params, settings, configuration, g)?
        });
    }
    let mut intervals = Vec::new();
    let mut open: Option<f64> = states[0].then_some(0.0);
    for i in 1..grid.len() {
        if states[i] == states[i - 1] {
            continue;
        }
        // The first delay of the new state, bisected.
        let (mut lo, mut hi) = (grid[i - 1], grid[i]);
        for _ in 0..80 {
            if hi - lo <= 1e-12_f64.max(1e-10 * hi) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            if stable_at(params, settings, configuration, mid)? == states[i - 1] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if states[i] {
            open = Some(hi);
        } else if let Some(from) = open.take() {
            intervals.push([from, hi]);
        }
    }
    if let Some(from) = open {
        intervals.push([from, limit]);
    }
    Ok(intervals)
}

/// The limiting root in words: the nearest (within a factor 1.5) of the frequencies the loop
/// is made of, else its frequency alone.
fn describe_mode(
    params: &Parameters,
    settings: &DockingSettings,
    configuration: Configuration,
    frequency_hz: f64,
) -> String {
    let tau = std::f64::consts::TAU;
    let m = settings.vehicle_mass_kg;
    let mut candidates: Vec<(f64, String)> = Vec::new();
    let contact = configuration != Configuration::Free;
    let kc = settings.contact_stiffness_n_per_m;
    let platform = settings.facility == Facility::Platform;
    if contact {
        candidates.push((
            (kc / m).sqrt() / tau,
            "the vehicle on the contact spring".to_owned(),
        ));
    }
    if platform {
        if !settings.sensor_compensation {
            let k = params.k4_n_per_m + if contact { kc } else { 0.0 };
            candidates.push((
                (k / m).sqrt() / tau,
                if contact {
                    "the vehicle on the contact spring and the sensed coil spring k4".to_owned()
                } else {
                    "the vehicle on the sensed coil spring k4".to_owned()
                },
            ));
        }
        candidates.push((
            settings.servo_bandwidth_hz,
            "the platform's position servo".to_owned(),
        ));
        if let Ok(modal) = crate::modal::ModalAnalysis::new(params) {
            let names = [
                "the structure's stack mode (the whole stack on k1)",
                "sensor mode (m2 against m1 across the sensors k2)",
                "crossbeam mode (m3 against m2 across k3)",
            ];
            for (i, f) in modal.natural_frequencies_hz.iter().enumerate() {
                let words = if i == 0 {
                    names[0].to_owned()
                } else {
                    format!("the {f:.0} Hz {}", names[i])
                };
                candidates.push((*f, words));
            }
        }
    }
    let nyquist = 0.5 * settings.control_rate_hz;
    if frequency_hz <= 0.0 {
        return "a non-oscillating drift".to_owned();
    }
    let best = candidates
        .into_iter()
        .filter(|(f, _)| *f > 0.0)
        .map(|(f, w)| ((frequency_hz / f).ln().abs(), w))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((d, w)) if d < 1.5_f64.ln() => format!("{w}, at {frequency_hz:.3} Hz"),
        _ if frequency_hz > 0.9 * nyquist => format!(
            "a {frequency_hz:.1} Hz mode near the Nyquist frequency ({nyquist:.0} Hz): the delay line"
        ),
        _ => format!("a {frequency_hz:.3} Hz loop mode"),
    }
}
