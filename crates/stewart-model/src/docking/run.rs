//! The three facilities driven through the exact engine: ideal docking, the delay-only loop and the platform loop; metrics and time series per run.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::compensation::{Compensator, ForceLaw, LawInputs, VehicleHistory};
use super::contact::ContactMode;
use super::energy::EnergyBalance;
use super::engine::{
    ContactEvent, Core, DIVERGENCE_LIMIT, Layout, Mat, PlatformLayout, Recorder, Vect,
};
use super::sensor::SensorPath;
use super::settings::{DockingSettings, Facility, MAX_DOCKING_STEPS};
use crate::error::{ModelError, check_positive};
use crate::params::Parameters;
use crate::system::state_matrices;

/// Most output samples one docking time series may hold.
pub const MAX_OUTPUT_SAMPLES: usize = 2_000_001;
/// Largest step taken without looking at the contact in between, in units of `1 / w_contact`
/// (`w_contact = sqrt(k_c / m)`, m the lighter of the vehicle and the contact mass): contact
/// blips shorter than about this are not resolved.
pub const MAX_STEP_CONTACT_RADIANS: f64 = 0.25;

/// The window after a sample instant within which a touch counts as on it, in control periods
/// (see [`Core::close_touch_due`](super::engine)): far above the rounding that decides which
/// side of the instant a touch exactly on it falls (about 1e-15 of a period), far below any
/// physical time.
pub const SAMPLE_TOUCH_WINDOW_PERIODS: f64 = 1e-9;

/// A force on the vehicle below this fraction of the peak contact force (and of 1 N) counts as
/// nothing acting (the compensated sensor's rounding, about 1e-13 N, lies far below).
pub const NOTHING_ACTS_FRACTION: f64 = 1e-9;

/// What one run of one facility gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactMetrics {
    /// The vehicle's separation velocity over its closing velocity: its departure once nothing
    /// acts on it any more, read at the end of the run (a run that stops early stops when
    /// nothing can act on it again); `None` when the contact latched, is still closed at the
    /// end, never happened, or its last force samples have not reached the vehicle simulation
    /// by the end. When something still acts at the end, `acted_on_at_end` says so.
    pub restitution: Option<f64>,
    /// The largest contact force magnitude [N] (interior maxima located exactly).
    pub peak_contact_force_n: f64,
    /// The total time the contact was closed or latched [s].
    pub contact_duration_s: f64,
    /// The vehicle's energy after the impact over its energy before (`restitution^2` when the
    /// contact released; kinetic plus contact spring energy at the end otherwise).
    pub energy_ratio: f64,
    /// The impulse [N s] of the forces the vehicle simulation applied after the contact's last
    /// force sample reached it (`m (v_then - v_end)`: positive pushes it away, negative pulls
    /// it back): what a compensator, or a sensor reading the structure, adds after the docking.
    /// `None` when the restitution is.
    pub impulse_after_release_n_s: Option<f64>,
    /// A force still acts on the vehicle at the end of the run (above 1e-9 of the peak contact
    /// force): its departure is not settled, and the restitution is the velocity at the end.
    pub acted_on_at_end: bool,
    /// Whether the capture latch closed.
    pub latched: bool,
    /// The first touch [s], `None` if the halves never touched.
    pub first_contact_s: Option<f64>,
    /// The vehicle's separation velocity [m/s] (negative: moving away), when known.
    pub separation_velocity_m_s: Option<f64>,
    /// How many times the contact closed.
    pub touches: usize,
    /// The run was stopped because the motion grew beyond 1e3 m or 1e3 m/s (an unstable loop);
    /// the metrics are those up to that moment.
    pub diverged: bool,
    /// The contact events, in order (at most 1000).
    pub events: Vec<ContactEvent>,
    /// The contact's mode at the end of the run.
    pub ends_in: ContactMode,
}

/// A docking time series, one vector per column.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DockingSeries {
    /// [s]
    pub t_s: Vec<f64>,
    /// The vehicle's docking coordinate [m].
    pub vehicle_position_m: Vec<f64>,
    /// The vehicle's velocity [m/s].
    pub vehicle_velocity_m_s: Vec<f64>,
    /// x1, x2, x3 [m] (for the ideal and delay facilities, the perfect platform's position: the vehicle's).
    pub x_m: [Vec<f64>; 3],
    /// The physical contact force [N].
    pub contact_force_n: Vec<f64>,
    /// The tared sensor reading `k2 (x1 - x2) - tare` (platform), the contact force otherwise [N].
    pub sensor_force_n: Vec<f64>,
    /// The actuator force Fa [N] (0 without a platform).
    pub actuator_force_n: Vec<f64>,
    /// The force the vehicle simulation applies to the vehicle (sampled, delayed) [N].
    pub vehicle_force_n: Vec<f64>,
    /// The ideal docking's contact force at the same times [N].
    pub ideal_contact_force_n: Vec<f64>,
}

/// The columns of a docking time series CSV, units in the names.
pub const DOCKING_CSV_COLUMNS: [&str; 11] = [
    "t_s",
    "vehicle_position_m",
    "vehicle_velocity_m_s",
    "x1_m",
    "x2_m",
    "x3_m",
    "contact_force_n",
    "sensor_force_n",
    "fa_n",
    "vehicle_force_n",
    "ideal_contact_force_n",
];

impl DockingSeries {
    /// The series as CSV with the header [`DOCKING_CSV_COLUMNS`] (an ideal column shorter than
    /// the series leaves its cells empty). Numbers print in Rust's shortest round-trip form.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(self.len() * 160 + 200);
        out.push_str(&DOCKING_CSV_COLUMNS.join(","));
        out.push('\n');
        for i in 0..self.len() {
            let row = [
                self.t_s[i],
                self.vehicle_position_m[i],
                self.vehicle_velocity_m_s[i],
                self.x_m[0][i],
                self.x_m[1][i],
                self.x_m[2][i],
                self.contact_force_n[i],
                self.sensor_force_n[i],
                self.actuator_force_n[i],
                self.vehicle_force_n[i],
            ];
            for v in row {
                let _ = write!(out, "{v},");
            }
            if let Some(v) = self.ideal_contact_force_n.get(i) {
                let _ = write!(out, "{v}");
            }
            out.push('\n');
        }
        out
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    fn from_records(records: &[super::engine::Record]) -> Self {
        let col = |f: &dyn Fn(&super::engine::Record) -> f64| records.iter().map(f).collect();
        Self {
            t_s: col(&|r| r.t),
            vehicle_position_m: col(&|r| r.p),
            vehicle_velocity_m_s: col(&|r| r.v),
            x_m: [col(&|r| r.x[0]), col(&|r| r.x[1]), col(&|r| r.x[2])],
            contact_force_n: col(&|r| r.contact),
            sensor_force_n: col(&|r| r.sensor),
            actuator_force_n: col(&|r| r.fa),
            vehicle_force_n: col(&|r| r.vehicle_force),
            ideal_contact_force_n: Vec::new(),
        }
    }
}

/// One facility's run: its metrics and, when asked for, its time series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FacilityRun {
    /// Which facility.
    pub facility: Facility,
    /// The metrics.
    pub metrics: ContactMetrics,
    /// The time series (without the ideal column), when an output step was given.
    pub series: Option<DockingSeries>,
}

/// The position servo and feed-forward of the platform facility, and the sensor model.
///
/// `s = K^-1 e1` is the static shape (the deflection per newton of Fa); in steady tracking of a
/// constant-velocity approach every mass moves along it, so the contact mass follows the vehicle
/// when x1 follows `r1 = s1 / s_c p`. Per control period, from the samples at its start:
/// `Fa = Kp (r1 - x1) + Kd (r1' - v1) + (p + v T/2 + c1 s1 v) / s_c`, with
/// `Kp = m w^2`, `Kd = 2 zeta m w`, `m = m1 + m2 + m3`, `w = 2 pi servo_bandwidth_hz`.
/// The feed-forward is the force that holds the structure on the steady approach (its `v T/2`
/// term centres the held force on the period), so the approach is tracked without error; there
/// is no acceleration feed-forward (fed from the sensed force it destabilises the structure's
/// 208 Hz mode).
///
/// The sensor carries `k2 (x1 - x2) = m2 x2'' + m3 x3'' + k4 x3 + F` (F only when the contact
/// is on m2 or m3). Its compensation subtracts the model's estimate `m2 x2'' + m3 x3'' + k4 x3`
/// from the measured motion of m2 and m3 (accelerometers and the position of m3) at the sample
/// instant: with a perfect model that leaves the contact force. (An estimate from the commanded
/// motion instead leaves the structure's 208 Hz resonance in the force the vehicle feels, and the
/// loop through it is unstable above a few kHz or a few tens of Hz of servo bandwidth.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoModel {
    /// The static shape `K^-1 e1` [m/N].
    pub static_shape_m_per_n: [f64; 3],
    /// Proportional gain [N/m].
    pub kp_n_per_m: f64,
    /// Derivative gain [N s/m].
    pub kd_n_s_per_m: f64,
}

impl ServoModel {
    /// The servo for these parameters and settings.
    pub fn new(p: &Parameters, s: &DockingSettings) -> Result<Self, ModelError> {
        let k = crate::system::stiffness_matrix(p);
        let shape = solve3(&k, &Vector3::new(1.0, 0.0, 0.0))?;
        let m = p.m1_kg + p.m2_kg + p.m3_kg;
        let w = 2.0 * std::f64::consts::PI * s.servo_bandwidth_hz;
        Ok(Self {
            static_shape_m_per_n: [shape[0], shape[1], shape[2]],
            kp_n_per_m: m * w * w,
            kd_n_s_per_m: 2.0 * s.servo_damping * m * w,
        })
    }
}

fn solve3(k: &Matrix3<f64>, b: &Vector3<f64>) -> Result<Vector3<f64>, ModelError> {
    k.lu().solve(b).ok_or_else(|| {
        ModelError::Unsolvable("the stiffness matrix is singular: no static shape".to_owned())
    })
}

fn exp4(m: &Mat<4>) -> Mat<4> {
    m.exp()
}

fn exp11(m: &Mat<11>) -> Mat<11> {
    m.exp()
}

/// The ideal and delay facilities' state: p, v, 1, u.
pub(crate) const SMALL_LAYOUT: Layout = Layout {
    p: 0,
    v: 1,
    xc: 0,
    vc: 1,
    one: 2,
    u: 3,
    platform: None,
};

/// The platform facility's state: p, v, x1..x3, v1..v3, 1, u, Fa.
pub(crate) fn platform_layout(p: &Parameters, contact_mass: u8) -> Layout {
    let c = usize::from(contact_mass.clamp(1, 3)) - 1;
    Layout {
        p: 0,
        v: 1,
        xc: 2 + c,
        vc: 5 + c,
        one: 8,
        u: 9,
        platform: Some(PlatformLayout {
            x: [2, 3, 4],
            fa: 10,
            k2: p.k2_n_per_m,
        }),
    }
}

/// The system matrix of the ideal (`vehicle_on_contact`) or the delay facility, per contact mode.
pub(crate) fn small_matrices(s: &DockingSettings, vehicle_on_contact: bool) -> [Mat<4>; 3] {
    let m = s.vehicle_mass_kg;
    let (k, c, g) = (
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        s.gap_m,
    );
    let mut open = Mat::<4>::zeros();
    open[(0, 1)] = 1.0;
    if vehicle_on_contact {
        let mut closed = open;
        closed[(1, 0)] = -k / m;
        closed[(1, 1)] = -c / m;
        closed[(1, 2)] = k * g / m;
        [open, closed, closed]
    } else {
        open[(1, 3)] = -1.0 / m;
        [open, open, open]
    }
}

/// The platform facility's system matrix per contact mode.
pub(crate) fn platform_matrices(p: &Parameters, s: &DockingSettings) -> [Mat<11>; 3] {
    let l = platform_layout(p, s.contact_mass);
    let (a6, b6) = state_matrices(p);
    let mut open = Mat::<11>::zeros();
    open[(0, 1)] = 1.0;
    open[(1, l.u)] = -1.0 / s.vehicle_mass_kg;
    for i in 0..6 {
        for j in 0..6 {
            open[(2 + i, 2 + j)] = a6[(i, j)];
        }
        open[(2 + i, 10)] = b6[i];
    }
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let mc = m[l.xc - 2];
    let (k, c, g) = (
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        s.gap_m,
    );
    let mut closed = open;
    closed[(l.vc, l.xc)] -= k / mc;
    closed[(l.vc, l.vc)] -= c / mc;
    closed[(l.vc, l.one)] += k * g / mc;
    [open, closed, closed]
}

/// Splits `len` into equal steps no longer than `h_max`.
fn split(len: f64, h_max: f64) -> Result<(usize, f64), ModelError> {
    if len <= 0.0 {
        return Ok((0, 0.0));
    }
    let n = (len / h_max).ceil().max(1.0);
    #[allow(clippy::cast_precision_loss)]
    if !n.is_finite() || n > MAX_DOCKING_STEPS as f64 {
        return Err(ModelError::TooLarge {
            what: "steps per control period (stiff contact on a light mass)".to_owned(),
            requested: format!("{n:.3e}"),
            limit: format!("{MAX_DOCKING_STEPS}"),
        });
    }
    // Bounded above.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let count = n as usize;
    Ok((count, len / n))
}

/// The contact's angular frequency on the lighter of the two bodies it joins [rad/s].
fn contact_omega(s: &DockingSettings, mass: f64) -> f64 {
    (s.contact_stiffness_n_per_m / mass.min(s.vehicle_mass_kg)).sqrt()
}

/// The result bookkeeping common to the facilities.
struct Outcome {
    /// The sample index whose arrival at the vehicle marks the end of the impact.
    pending: Option<usize>,
    /// The vehicle's velocity at the end of the impact.
    recorded: Option<f64>,
    /// The motion blew up.
    diverged: bool,
}

fn diverged<const N: usize>(core: &Core<N>) -> bool {
    !core
        .z
        .iter()
        .take(core.layout.one)
        .all(|v| v.is_finite() && v.abs() <= DIVERGENCE_LIMIT)
}

fn finish<const N: usize>(
    core: &mut Core<N>,
    s: &DockingSettings,
    out: &Outcome,
) -> ContactMetrics {
    let t = core.t;
    core.tally.finish(t);
    let v0 = s.closing_velocity_m_s;
    let e0 = 0.5 * s.vehicle_mass_kg * v0 * v0;
    let v = core.z[core.layout.v];
    let d = core.penetration(&core.z);
    let tally = &core.tally;
    let mut impulse = None;
    let (restitution, separation, energy) = match (core.mode, out.recorded) {
        _ if out.diverged => (
            None,
            None,
            (0.5 * s.vehicle_mass_kg * v * v + 0.5 * s.contact_stiffness_n_per_m * d * d) / e0,
        ),
        (ContactMode::Open, Some(vr)) => {
            // The departure at the end; what acted after the last contact sample arrived.
            impulse = Some(s.vehicle_mass_kg * (vr - v));
            (Some(-v / v0), Some(v), (v / v0) * (v / v0))
        }
        (ContactMode::Open, None) => (None, None, (v / v0) * (v / v0)),
        (mode, _) => {
            let spring = if mode == ContactMode::Latched || d > 0.0 {
                0.5 * s.contact_stiffness_n_per_m * d * d
            } else {
                0.0
            };
            (None, None, (0.5 * s.vehicle_mass_kg * v * v + spring) / e0)
        }
    };
    let held = core.z[core.layout.u];
    ContactMetrics {
        restitution,
        peak_contact_force_n: tally.peak_force,
        contact_duration_s: tally.duration,
        energy_ratio: energy,
        impulse_after_release_n_s: impulse,
        acted_on_at_end: held.abs() > NOTHING_ACTS_FRACTION * tally.peak_force.max(1.0),
        latched: tally.latched,
        first_contact_s: tally.first_contact,
        separation_velocity_m_s: separation,
        touches: tally.touches,
        diverged: out.diverged,
        events: tally.events.clone(),
        ends_in: core.mode,
    }
}

fn check_output(dt: f64, t_end: f64) -> Result<(), ModelError> {
    check_positive("output_dt_s", dt, 1e3, "s")?;
    let n = t_end / dt;
    #[allow(clippy::cast_precision_loss)]
    if n + 2.0 > MAX_OUTPUT_SAMPLES as f64 {
        return Err(ModelError::TooLarge {
            what: "output samples (t_end_s / output_dt_s)".to_owned(),
            requested: format!("{n:.3e}"),
            limit: format!("{}", MAX_OUTPUT_SAMPLES - 1),
        });
    }
    Ok(())
}

/// Runs one facility. `output_dt_s`: the output step of the time series, or `None` for the
/// metrics only (then the ideal and delay runs stop as soon as the outcome is settled).
pub fn run_facility(
    params: &Parameters,
    settings: &DockingSettings,
    facility: Facility,
    output_dt_s: Option<f64>,
) -> Result<FacilityRun, ModelError> {
    params.validate()?;
    settings.validate()?;
    if let Some(dt) = output_dt_s {
        check_output(dt, settings.t_end_s)?;
    }
    let mut rec = output_dt_s.map(|dt| Recorder::new(dt, settings.t_end_s));
    let metrics = match facility {
        Facility::Ideal => run_ideal(settings, rec.as_mut())?,
        // A perfect platform: the command delay adds to the loop delay (see
        // `DockingSettings::command_delay_folded`).
        Facility::Delay => run_delay(&settings.command_delay_folded(), rec.as_mut())?,
        Facility::Platform => run_platform(params, settings, rec.as_mut(), false)?.0,
    };
    Ok(FacilityRun {
        facility,
        metrics,
        series: rec.map(|r| DockingSeries::from_records(&r.records)),
    })
}

/// The vehicle-and-contact engine of the ideal (`rigid`) and delay facilities, closing at
/// `closing_velocity_m_s` from position 0.
fn small_core(s: &DockingSettings, rigid: bool, lengths: [f64; 2]) -> Core<4> {
    let mut z0 = Vect::<4>::zeros();
    z0[1] = s.closing_velocity_m_s;
    z0[2] = 1.0;
    Core::new(
        small_matrices(s, rigid),
        exp4,
        lengths,
        SMALL_LAYOUT,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        s.gap_m,
        s.capture_stroke_m,
        z0,
    )
}

fn run_ideal(
    s: &DockingSettings,
    mut rec: Option<&mut Recorder>,
) -> Result<ContactMetrics, ModelError> {
    // No loop: the step only has to resolve the contact.
    let w = contact_omega(s, s.vehicle_mass_kg);
    let (steps, h) = split(s.t_end_s, MAX_STEP_CONTACT_RADIANS / w)?;
    let mut core = small_core(s, true, [h, h]);
    let mut out = Outcome {
        pending: None,
        recorded: None,
        diverged: false,
    };
    let metrics_only = rec.is_none();
    for i in 0..steps {
        #[allow(clippy::cast_precision_loss)]
        let t0 = i as f64 * h;
        #[allow(clippy::cast_precision_loss)]
        let t1 = if i + 1 == steps {
            s.t_end_s
        } else {
            (i + 1) as f64 * h
        };
        core.step(0, t0, t1, rec.as_deref_mut(), i + 1 == steps)?;
        if core.touched_in_step {
            out.recorded = None;
        }
        if core.mode == ContactMode::Open && core.released_in_step {
            out.recorded = Some(core.release_v);
        }
        if metrics_only
            && core.mode == ContactMode::Open
            && out.recorded.is_some()
            && core.z[1] < 0.0
        {
            break;
        }
        if diverged(&core) {
            out.diverged = true;
            break;
        }
    }
    Ok(finish(&mut core, s, &out))
}

/// Per control period: the steps of the piece before the delay's fraction and after it.
struct PeriodPlan {
    /// Steps of piece 0 (`[0, frac)`, or the whole period when frac = 0) and of piece 1.
    counts: [usize; 2],
    lengths: [f64; 2],
    frac: f64,
    delay_periods: usize,
    periods: usize,
    period: f64,
}

fn period_plan(s: &DockingSettings, h_max: f64) -> Result<PeriodPlan, ModelError> {
    let period = s.control_period_s();
    let (n, frac) = s.delay_split();
    let (counts, lengths) = if frac > 0.0 {
        let (c0, l0) = split(frac, h_max)?;
        let (c1, l1) = split(period - frac, h_max)?;
        ([c0, c1], [l0, l1])
    } else {
        let (c0, l0) = split(period, h_max)?;
        ([c0, 0], [l0, l0])
    };
    let ratio = s.t_end_s / period;
    let whole = (ratio - 1e-9).ceil().max(1.0);
    // Bounded by validate().
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let periods = whole as usize;
    let total = periods.saturating_mul(counts[0] + counts[1]);
    if total > MAX_DOCKING_STEPS.saturating_mul(4) {
        return Err(ModelError::TooLarge {
            what: "steps (control periods x steps per period)".to_owned(),
            requested: format!("{total}"),
            limit: format!("{}", MAX_DOCKING_STEPS * 4),
        });
    }
    Ok(PeriodPlan {
        counts,
        lengths,
        frac,
        delay_periods: n,
        periods,
        period,
    })
}

/// The delay line: sample j taken at the start of period j, read back by index.
struct DelayLine {
    buffer: Vec<f64>,
    /// The last sample pushed that was not 0.
    last_nonzero: Option<usize>,
}

impl DelayLine {
    fn new(delay_periods: usize) -> Self {
        Self {
            buffer: vec![0.0; delay_periods + 2],
            last_nonzero: None,
        }
    }

    fn push(&mut self, j: usize, value: f64) {
        let len = self.buffer.len();
        self.buffer[j % len] = value;
        if value != 0.0 {
            self.last_nonzero = Some(j);
        }
    }

    /// Every sample from `j` on is 0 so far.
    fn zero_from(&self, j: usize) -> bool {
        self.last_nonzero.is_none_or(|last| last < j)
    }

    /// Sample `j` (the tared steady state, 0, before the run).
    fn get(&self, j: Option<usize>) -> f64 {
        j.map_or(0.0, |j| self.buffer[j % self.buffer.len()])
    }
}

/// The compensator of a run's settings, `None` when it is `none`.
fn force_law(s: &DockingSettings, plan: &PeriodPlan) -> Option<ForceLaw> {
    ForceLaw::new(LawInputs {
        compensator: s.compensator,
        vehicle_mass_kg: s.vehicle_mass_kg,
        gap_m: s.gap_m,
        capture_stroke_m: s.capture_stroke_m,
        period_s: plan.period,
        delay_frac_s: plan.frac,
        k_hat_n_per_m: s.k_hat(),
        c_hat_n_s_per_m: s.c_hat(),
        delay_hat_s: s.delay_hat(),
        virtual_damping_n_s_per_m: s.virtual_damping_n_s_per_m(),
        lead: s.lead_filter(),
        touch_window_s: SAMPLE_TOUCH_WINDOW_PERIODS * plan.period,
    })
}

/// What a sampled facility's run takes besides the engine: the period plan, the compensator,
/// the sensor path and the command delay [s].
struct Loop {
    law: Option<ForceLaw>,
    sensor: SensorPath,
    command_delay_s: f64,
    vehicle_mass_kg: f64,
    /// The virtual compliance on the platform: the command's offset per newton of held force,
    /// `-1 / k_v` (0 without).
    command_offset_per_n: f64,
    /// The virtual compliance on the delay facility: the active half jumps with each new held
    /// force.
    jumps: bool,
    early_stop: bool,
}

impl Loop {
    fn new(s: &DockingSettings, plan: &PeriodPlan, early_stop: bool) -> Self {
        let compliance = s.compensator == Compensator::VirtualCompliance;
        Self {
            law: force_law(s, plan),
            sensor: SensorPath::new(s),
            command_delay_s: s.command_delay_s,
            vehicle_mass_kg: s.vehicle_mass_kg,
            command_offset_per_n: if compliance && s.facility == Facility::Platform {
                -1.0 / s.virtual_stiffness()
            } else {
                0.0
            },
            jumps: compliance && s.facility != Facility::Platform,
            early_stop,
        }
    }
}

/// Drives a sampled facility: `sample` reads the vehicle's force sample and sets the held
/// actuator force at the start of each period, given the vehicle's state the platform's
/// command is computed from (`command_delay_s` before the period's start); the sample then
/// passes the sensor path (noise, filter) and the delay line, and the compensator turns it
/// into the force the vehicle simulation applies when it arrives.
fn run_sampled<const N: usize>(
    core: &mut Core<N>,
    plan: &PeriodPlan,
    mut rec: Option<&mut Recorder>,
    mut sample: impl FnMut(&mut Core<N>, usize, (f64, f64)) -> f64,
    lp: Loop,
) -> Result<Outcome, ModelError> {
    let Loop {
        mut law,
        mut sensor,
        command_delay_s,
        vehicle_mass_kg,
        command_offset_per_n,
        jumps,
        early_stop,
    } = lp;
    let mut line = DelayLine::new(plan.delay_periods);
    let mut out = Outcome {
        pending: None,
        recorded: None,
        diverged: false,
    };
    let n = plan.delay_periods;
    let u = core.layout.u;
    let v = core.layout.v;
    let p = core.layout.p;
    let v0 = core.z[v];
    let mut history = (law.is_some() || command_delay_s > 0.0).then(|| {
        let reach = law
            .as_ref()
            .map_or(0.0, ForceLaw::reach_s)
            .max(command_delay_s);
        VehicleHistory::new(plan.period, plan.frac, v0, vehicle_mass_kg, reach)
    });
    for k in 0..plan.periods {
        #[allow(clippy::cast_precision_loss)]
        let t_k = k as f64 * plan.period;
        core.t = t_k;
        if core.close_touch_due(SAMPLE_TOUCH_WINDOW_PERIODS * plan.period) {
            out.recorded = None;
            out.pending = None;
        }
        if let Some(h) = history.as_mut() {
            h.period_start(k, core.z[p], core.z[v]);
        }
        let (mut reference, held) = match history.as_ref() {
            Some(h) if command_delay_s > 0.0 => (
                h.state_at(t_k - command_delay_s),
                h.force_at(t_k - command_delay_s),
            ),
            _ => ((core.z[p], core.z[v]), core.z[u]),
        };
        reference.0 += command_offset_per_n * held;
        let value = sensor.pass(sample(core, k, reference));
        line.push(k, value);
        let pieces: [(usize, Option<usize>); 2] = if plan.frac > 0.0 {
            [(0, k.checked_sub(n + 1)), (1, k.checked_sub(n))]
        } else {
            [(0, k.checked_sub(n)), (1, None)]
        };
        if law.is_none()
            && let Some(h) = history.as_mut()
        {
            // The arrival's key (see VehicleHistory): the pieces of period k are arrivals k and
            // k + 1 with a fractional delay, arrival k + 1 without.
            for (piece, index) in pieces {
                if plan.counts[piece] > 0 {
                    h.record(k + piece + usize::from(plan.frac == 0.0), line.get(index));
                }
            }
        }
        // Without outputs, a period of two one-step pieces where nothing happens goes in one
        // product (the pending release velocity is read at a piece's start: not while pending;
        // not when the active half jumps at the arrival).
        let may_be_whole = rec.is_none()
            && !jumps
            && core.audit.is_none()
            && plan.frac > 0.0
            && plan.counts == [1, 1]
            && out.pending.is_none()
            && k + 1 < plan.periods;
        #[allow(clippy::cast_precision_loss)]
        let t_next = (k + 1) as f64 * plan.period;
        let whole = may_be_whole
            && match (law.as_mut(), history.as_mut()) {
                (None, _) => {
                    core.whole_period(line.get(pieces[0].1), line.get(pieces[1].1), t_next)?
                }
                (Some(l), Some(h)) => {
                    // The compensator's two arrivals: the first on the period's start (as the
                    // piece would take it), the second on the vehicle's state at mid-period,
                    // tried on a copy of the law that is kept only if the period goes whole.
                    let ua = l.held(k, line.get(pieces[0].1), (t_k, core.z[p], core.z[v]), h);
                    let (p_mid, v_mid) = core.mid_period_vehicle(ua)?;
                    let (measured, t_mid) = (line.get(pieces[1].1), t_k + plan.frac);
                    match h.applied(k + 1) {
                        Some(ub) => core.whole_period(ua, ub, t_next)?,
                        None => {
                            let mut trial = *l;
                            let ub = trial.fresh(k + 1, measured, (t_mid, p_mid, v_mid), h);
                            let taken = core.whole_period(ua, ub, t_next)?;
                            if taken {
                                *l = trial;
                                h.record(k + 1, ub);
                            }
                            taken
                        }
                    }
                }
                (Some(_), None) => false,
            };
        for (piece, index) in pieces {
            if whole {
                break;
            }
            let count = plan.counts[piece];
            if count == 0 {
                continue;
            }
            let t_piece = if piece == 0 { t_k } else { t_k + plan.frac };
            core.z[u] = match (law.as_mut(), history.as_mut()) {
                (Some(l), Some(h)) => {
                    let arrival = k + piece + usize::from(plan.frac == 0.0);
                    l.held(arrival, line.get(index), (t_piece, core.z[p], core.z[v]), h)
                }
                _ => line.get(index),
            };
            if jumps {
                let before = core.mode;
                core.settle_jump();
                match core.mode {
                    m if m == before => {}
                    ContactMode::Open => out.pending = Some(k + 1),
                    _ => {
                        out.recorded = None;
                        out.pending = None;
                    }
                }
            }
            if let (Some(j), Some(jr)) = (index, out.pending)
                && j == jr
            {
                out.recorded = Some(core.z[v]);
                out.pending = None;
            }
            #[allow(clippy::cast_precision_loss)]
            let t_next_period = (k + 1) as f64 * plan.period;
            let piece_end = if piece == 0 && plan.frac > 0.0 {
                t_k + plan.frac
            } else {
                t_next_period
            };
            for i in 0..count {
                #[allow(clippy::cast_precision_loss)]
                let t0 = t_piece + i as f64 * plan.lengths[piece];
                #[allow(clippy::cast_precision_loss)]
                let t1 = if i + 1 == count {
                    piece_end
                } else {
                    t_piece + (i + 1) as f64 * plan.lengths[piece]
                };
                let last =
                    k + 1 == plan.periods && i + 1 == count && (piece == 1 || plan.counts[1] == 0);
                core.step(piece, t0, t1, rec.as_deref_mut(), last)?;
                if core.touched_in_step {
                    out.recorded = None;
                    out.pending = None;
                }
                if core.mode == ContactMode::Open && core.released_in_step {
                    out.pending = Some(k + 1);
                }
            }
        }
        if diverged(core) {
            out.diverged = true;
            break;
        }
        // Settled: moving away in the open with nothing held on the vehicle and only zeros
        // still to arrive (the periods after this one read samples from `k + 1 - n` on, one
        // earlier with a fractional delay), so nothing can act on it again.
        let first_future = (k + 1).saturating_sub(n + usize::from(plan.frac > 0.0));
        if early_stop
            && core.mode == ContactMode::Open
            && out.recorded.is_some()
            && core.z[v] < 0.0
            && core.z[u] == 0.0
            && line.zero_from(first_future)
        {
            break;
        }
    }
    Ok(out)
}

fn run_delay(
    s: &DockingSettings,
    rec: Option<&mut Recorder>,
) -> Result<ContactMetrics, ModelError> {
    let w = contact_omega(s, s.vehicle_mass_kg);
    let plan = period_plan(s, MAX_STEP_CONTACT_RADIANS / w)?;
    let mut core = small_core(s, false, plan.lengths);
    if s.compensator == Compensator::VirtualCompliance {
        core.set_reference_offset(
            -1.0 / s.virtual_stiffness(),
            s.contact_stiffness_n_per_m,
            s.contact_damping_n_s_per_m,
            s.capture_stroke_m,
        );
    }
    let lp = Loop::new(s, &plan, rec.is_none());
    let out = run_sampled(
        &mut core,
        &plan,
        rec,
        |core, _, _| core.contact_force(core.mode, &core.z),
        lp,
    )?;
    Ok(finish(&mut core, s, &out))
}

/// The platform facility's run and its energy balance: the actuator's work on m1 against the
/// structure's and the contact spring's energy and what the dampings dissipated, each
/// integrated exactly (see [`super::energy`]); `work = change + dissipated` up to rounding,
/// with the servo's limits acting or not.
pub fn platform_energy_balance(
    params: &Parameters,
    settings: &DockingSettings,
) -> Result<(ContactMetrics, EnergyBalance), ModelError> {
    params.validate()?;
    settings.validate()?;
    let (metrics, balance) = run_platform(params, settings, None, true)?;
    balance
        .map(|b| (metrics, b))
        .ok_or_else(|| ModelError::Numerical("internal: no energy balance".to_owned()))
}

/// The structure's and the contact spring's energy in the platform state `z` [J].
fn platform_energy(p: &Parameters, s: &DockingSettings, core: &Core<11>) -> f64 {
    let z = &core.z;
    let (x, v) = ([z[2], z[3], z[4]], [z[5], z[6], z[7]]);
    let kinetic = 0.5 * (p.m1_kg * v[0] * v[0] + p.m2_kg * v[1] * v[1] + p.m3_kg * v[2] * v[2]);
    let springs = 0.5
        * (p.k1_n_per_m * x[0] * x[0]
            + p.k2_n_per_m * (x[0] - x[1]).powi(2)
            + p.k3_n_per_m * (x[1] - x[2]).powi(2)
            + p.k4_n_per_m * x[2] * x[2]);
    let contact = if core.mode == ContactMode::Open {
        0.0
    } else {
        let d = core.penetration(z);
        0.5 * s.contact_stiffness_n_per_m * d * d
    };
    kinetic + springs + contact
}

fn run_platform(
    p: &Parameters,
    s: &DockingSettings,
    rec: Option<&mut Recorder>,
    audit: bool,
) -> Result<(ContactMetrics, Option<EnergyBalance>), ModelError> {
    let servo = ServoModel::new(p, s)?;
    let layout = platform_layout(p, s.contact_mass);
    let masses = [p.m1_kg, p.m2_kg, p.m3_kg];
    let w = contact_omega(s, masses[layout.xc - 2]);
    let plan = period_plan(s, MAX_STEP_CONTACT_RADIANS / w)?;
    let sh = servo.static_shape_m_per_n;
    let sc = sh[layout.xc - 2];
    let v0 = s.closing_velocity_m_s;
    let mut z0 = Vect::<11>::zeros();
    z0[1] = v0;
    // The structure tracks the steady approach along the static shape: with a command delay,
    // the reference of `command_delay_s` ago, `p = -v0 command_delay_s`.
    for i in 0..3 {
        z0[2 + i] = -sh[i] * v0 * s.command_delay_s / sc;
        z0[5 + i] = sh[i] * v0 / sc;
    }
    z0[8] = 1.0;
    let matrices = platform_matrices(p, s);
    let comp_rows = matrices.map(|a| compensation_row(p, &a));
    let mut core = Core::new(
        matrices,
        exp11,
        plan.lengths,
        layout,
        s.contact_stiffness_n_per_m,
        s.contact_damping_n_s_per_m,
        s.gap_m,
        s.capture_stroke_m,
        z0,
    );
    if audit {
        // The power dissipated: c1 v1^2, and c_c v_c^2 while the contact is on.
        let mut open = Mat::<11>::zeros();
        open[(5, 5)] = p.c1_n_s_per_m;
        let mut on = open;
        on[(layout.vc, layout.vc)] += s.contact_damping_n_s_per_m;
        core.audit = Some((
            super::energy::Audit::new([open, on, on], core.scales()),
            s.contact_stiffness_n_per_m,
        ));
    }
    let energy_start = platform_energy(p, s, &core);
    // The actuator's work: the force held over each period times m1's travel in it.
    let mut work = 0.0;
    let mut peak_fa: f64 = 0.0;
    let mut period_start_x1: Option<(f64, f64)> = None;
    let gains = PlatformGains::new(p, s, &servo, layout.xc - 2);
    let mut v_prev = v0;
    let mut tare = 0.0;
    let compensate = s.sensor_compensation;
    let limits = ActuatorLimits::new(s);
    let mut fa_prev = None;
    let lp = Loop::new(s, &plan, false);
    let out = run_sampled(
        &mut core,
        &plan,
        rec,
        |core, k, reference| {
            let z = core.z;
            let a = (reference.1 - v_prev) / plan.period;
            v_prev = reference.1;
            let raw = p.k2_n_per_m * (z[2] - z[3]);
            let estimate = if compensate {
                comp_rows[core.mode.index()].dot(&z)
            } else {
                0.0
            };
            if k == 0 {
                tare = raw - estimate;
                core.sensor_tare = tare;
            }
            let fa = limits.apply(gains.actuator(&z, reference, a), fa_prev);
            if let Some((x1, held)) = period_start_x1 {
                work += held * (z[2] - x1);
            }
            period_start_x1 = Some((z[2], fa));
            peak_fa = peak_fa.max(fa.abs());
            fa_prev = Some(fa);
            core.z[10] = fa;
            raw - estimate - tare
        },
        lp,
    )?;
    if let Some((x1, held)) = period_start_x1 {
        work += held * (core.z[2] - x1);
    }
    let balance = core.audit.as_ref().map(|(a, _)| EnergyBalance {
        actuator_work_j: work,
        energy_start_j: energy_start,
        energy_end_j: platform_energy(p, s, &core),
        dissipated_j: a.dissipated_j,
        peak_actuator_force_n: peak_fa,
    });
    Ok((finish(&mut core, s, &out), balance))
}

/// The platform loop's linear laws as coefficients (shared with the stability analysis).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlatformGains {
    /// Fa = fa_p p + fa_v v + fa_x1 x1 + fa_v1 v1 + fa_a a
    pub fa_p: f64,
    pub fa_v: f64,
    pub fa_x1: f64,
    pub fa_v1: f64,
    pub fa_a: f64,
}

impl PlatformGains {
    pub fn new(p: &Parameters, s: &DockingSettings, servo: &ServoModel, c: usize) -> Self {
        let sh = servo.static_shape_m_per_n;
        let sc = sh[c];
        let t = s.control_period_s();
        Self {
            fa_p: servo.kp_n_per_m * sh[0] / sc + 1.0 / sc,
            fa_v: servo.kd_n_s_per_m * sh[0] / sc + (0.5 * t + p.c1_n_s_per_m * sh[0]) / sc,
            fa_x1: -servo.kp_n_per_m,
            fa_v1: -servo.kd_n_s_per_m,
            // No acceleration feed-forward: the vehicle's acceleration comes from the sensor,
            // and feeding it to Fa closes a second loop through the structure's 208 Hz mode that
            // is unstable at the default settings (spectral radius 1.08 at 1 kHz).
            fa_a: 0.0,
        }
    }

    /// The actuator command from the structure's state `z` and the vehicle's state the
    /// command is computed from (`(p, v)`, `command_delay_s` old) and acceleration `a`.
    fn actuator(&self, z: &Vect<11>, (p, v): (f64, f64), a: f64) -> f64 {
        self.fa_p * p + self.fa_v * v + self.fa_x1 * z[2] + self.fa_v1 * z[5] + self.fa_a * a
    }
}

/// The servo's limits on the held actuator command, applied at each sample instant: the rate
/// limit against the last held command (none on the first), then the force limit.
#[derive(Debug, Clone, Copy)]
struct ActuatorLimits {
    force_n: Option<f64>,
    step_n: Option<f64>,
}

impl ActuatorLimits {
    fn new(s: &DockingSettings) -> Self {
        Self {
            force_n: s.actuator_force_limit_n,
            step_n: s
                .actuator_rate_limit_n_per_s
                .map(|r| r * s.control_period_s()),
        }
    }

    fn apply(self, command: f64, last: Option<f64>) -> f64 {
        let mut fa = command;
        if let (Some(step), Some(last)) = (self.step_n, last) {
            fa = fa.clamp(last - step, last + step);
        }
        if let Some(limit) = self.force_n {
            fa = fa.clamp(-limit, limit);
        }
        fa
    }
}

/// The sensor compensation estimate `m2 x2'' + m3 x3'' + k4 x3` as a row on the platform state,
/// for the system matrix `a` of one contact mode.
pub(crate) fn compensation_row(p: &Parameters, a: &Mat<11>) -> Vect<11> {
    let mut row = Vect::<11>::zeros();
    for j in 0..11 {
        row[j] = p.m2_kg * a[(6, j)] + p.m3_kg * a[(7, j)];
    }
    row[4] += p.k4_n_per_m;
    row
}
