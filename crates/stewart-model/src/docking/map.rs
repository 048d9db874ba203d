//! Maps over two of the docking's, the loop's and the compensators' settings or the estimates' errors: restitution, its error, peak force ratio and loop stability per cell.

use serde::{Deserialize, Serialize};

use super::compensation::Compensator;
use super::ledger::{Ledger, Pieces};
use super::settings::DockingSettings;
use super::settings::Facility;
use super::stability::{Configuration, configuration_stable, free_loop_key};
use crate::error::ModelError;
use crate::input::parse_number;
use crate::names::Named;
use crate::params::Parameters;

/// Most points on one map axis.
pub const MAX_MAP_AXIS_POINTS: usize = 401;
/// Most cells in one map.
pub const MAX_MAP_CELLS: usize = 40_000;

/// The quantities a map can vary: the docking's, the loop's and the compensators' settings
/// and the estimates' errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MapVariable {
    /// `delay_s` [s]
    #[serde(rename = "delay_s")]
    Delay,
    /// `contact_stiffness_n_per_m` [N/m]
    #[serde(rename = "contact_stiffness_n_per_m")]
    ContactStiffness,
    /// `vehicle_mass_kg` [kg]
    #[serde(rename = "vehicle_mass_kg")]
    VehicleMass,
    /// `closing_velocity_m_s` [m/s]
    #[serde(rename = "closing_velocity_m_s")]
    ClosingVelocity,
    /// `servo_bandwidth_hz` [Hz]
    #[serde(rename = "servo_bandwidth_hz")]
    ServoBandwidth,
    /// `command_delay_s` [s]
    #[serde(rename = "command_delay_s")]
    CommandDelay,
    /// `sensor_filter_hz` [Hz]
    #[serde(rename = "sensor_filter_hz")]
    SensorFilter,
    /// `sensor_noise_n` [N]
    #[serde(rename = "sensor_noise_n")]
    SensorNoise,
    /// `damping_gain` [-]
    #[serde(rename = "damping_gain")]
    DampingGain,
    /// `lead_ratio` [-]
    #[serde(rename = "lead_ratio")]
    LeadRatio,
    /// `lead_time_constant_s` [s]
    #[serde(rename = "lead_time_constant_s")]
    LeadTimeConstant,
    /// `delay_hat_s` [s]
    #[serde(rename = "delay_hat_s")]
    DelayHat,
    /// `k_hat_error`: the stiffness estimate's relative error, `k_hat = (1 + e) k` [-]
    #[serde(rename = "k_hat_error")]
    KHatError,
    /// `c_hat_error`: the damping estimate's relative error, `c_hat = (1 + e) c` [-]
    #[serde(rename = "c_hat_error")]
    CHatError,
    /// `delay_hat_error_s`: the delay estimate's error, `delay_hat = delay + command delay + e`
    /// [s]
    #[serde(rename = "delay_hat_error_s")]
    DelayHatError,
}

impl MapVariable {
    /// All of them.
    pub const ALL: [Self; 15] = [
        Self::Delay,
        Self::ContactStiffness,
        Self::VehicleMass,
        Self::ClosingVelocity,
        Self::ServoBandwidth,
        Self::CommandDelay,
        Self::SensorFilter,
        Self::SensorNoise,
        Self::DampingGain,
        Self::LeadRatio,
        Self::LeadTimeConstant,
        Self::DelayHat,
        Self::KHatError,
        Self::CHatError,
        Self::DelayHatError,
    ];

    /// The settings name (for an error, the map's own name).
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Delay => "delay_s",
            Self::ContactStiffness => "contact_stiffness_n_per_m",
            Self::VehicleMass => "vehicle_mass_kg",
            Self::ClosingVelocity => "closing_velocity_m_s",
            Self::ServoBandwidth => "servo_bandwidth_hz",
            Self::CommandDelay => "command_delay_s",
            Self::SensorFilter => "sensor_filter_hz",
            Self::SensorNoise => "sensor_noise_n",
            Self::DampingGain => "damping_gain",
            Self::LeadRatio => "lead_ratio",
            Self::LeadTimeConstant => "lead_time_constant_s",
            Self::DelayHat => "delay_hat_s",
            Self::KHatError => "k_hat_error",
            Self::CHatError => "c_hat_error",
            Self::DelayHatError => "delay_hat_error_s",
        }
    }

    /// The quantity in words, for an axis label (`contact stiffness`).
    pub const fn quantity(self) -> &'static str {
        match self {
            Self::Delay => "delay",
            Self::ContactStiffness => "contact stiffness",
            Self::VehicleMass => "vehicle mass",
            Self::ClosingVelocity => "closing velocity",
            Self::ServoBandwidth => "servo bandwidth",
            Self::CommandDelay => "command delay",
            Self::SensorFilter => "sensor filter cut-off",
            Self::SensorNoise => "sensor noise",
            Self::DampingGain => "virtual damping gain",
            Self::LeadRatio => "phase lead ratio",
            Self::LeadTimeConstant => "phase lead time constant",
            Self::DelayHat => "delay estimate",
            Self::KHatError => "stiffness estimate error",
            Self::CHatError => "damping estimate error",
            Self::DelayHatError => "delay estimate error",
        }
    }

    /// Its SI unit (`N/m`; empty for a ratio).
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Delay
            | Self::CommandDelay
            | Self::LeadTimeConstant
            | Self::DelayHat
            | Self::DelayHatError => "s",
            Self::ContactStiffness => "N/m",
            Self::VehicleMass => "kg",
            Self::ClosingVelocity => "m/s",
            Self::ServoBandwidth | Self::SensorFilter => "Hz",
            Self::SensorNoise => "N",
            Self::DampingGain | Self::LeadRatio | Self::KHatError | Self::CHatError => "",
        }
    }

    /// The compensators that read this variable, in words, when only some do.
    pub fn read_by(self) -> Option<(&'static str, fn(Compensator) -> bool)> {
        match self {
            Self::DampingGain => Some(("the virtual_damping compensator", |c| {
                c == Compensator::VirtualDamping
            })),
            Self::LeadRatio | Self::LeadTimeConstant => Some(("the phase_lead compensator", |c| {
                c == Compensator::PhaseLead
            })),
            Self::DelayHat | Self::KHatError | Self::DelayHatError => Some((
                "a compensator (virtual_damping, prediction or phase_lead)",
                |c| {
                    matches!(
                        c,
                        Compensator::VirtualDamping
                            | Compensator::Prediction
                            | Compensator::PhaseLead
                    )
                },
            )),
            Self::CHatError => Some(("the prediction compensator", |c| {
                c == Compensator::Prediction
            })),
            _ => None,
        }
    }

    /// An estimate's error: set relative to the truth, so applied after the other axis.
    pub const fn is_error(self) -> bool {
        matches!(
            self,
            Self::KHatError | Self::CHatError | Self::DelayHatError
        )
    }

    /// Its value in `settings` [SI].
    pub fn value(self, settings: &DockingSettings) -> f64 {
        match self {
            Self::KHatError => settings.k_hat() / settings.contact_stiffness_n_per_m - 1.0,
            Self::CHatError => {
                if settings.contact_damping_n_s_per_m > 0.0 {
                    settings.c_hat() / settings.contact_damping_n_s_per_m - 1.0
                } else {
                    0.0
                }
            }
            Self::DelayHatError => settings.delay_hat() - settings.loop_delay_s(),
            v => settings.get(v.as_str()).unwrap_or(f64::NAN),
        }
    }

    /// Sets this variable in `settings`, range-checked (an error against the settings' truth).
    pub fn apply(self, settings: &mut DockingSettings, value: f64) -> Result<(), ModelError> {
        let error = |range: &str| ModelError::out_of_range(self.as_str(), value, range);
        match self {
            Self::KHatError | Self::CHatError => {
                if !(value.is_finite() && value > -1.0 && value <= 10.0) {
                    return Err(error("above -1 up to 10 (the estimate's relative error)"));
                }
                let (name, truth) = if self == Self::KHatError {
                    ("k_hat_n_per_m", settings.contact_stiffness_n_per_m)
                } else {
                    ("c_hat_n_s_per_m", settings.contact_damping_n_s_per_m)
                };
                settings.set(name, (1.0 + value) * truth).map(|_| ())
            }
            Self::DelayHatError => {
                let truth = settings.loop_delay_s();
                if !(value.is_finite() && truth + value >= 0.0 && value <= 1.0) {
                    return Err(error(
                        "at most 1 s, and no less than minus the loop delay (delay_hat_s >= 0)",
                    ));
                }
                settings.set("delay_hat_s", truth + value).map(|_| ())
            }
            v => settings.set(v.as_str(), value).map(|_| ()),
        }
    }
}

impl Named for MapVariable {
    const KIND: &'static str = "map variable";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        self.as_str()
    }
}

/// One map axis: `points` values from `lo` to `hi`, evenly spaced or logarithmically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapAxis {
    /// What varies.
    pub variable: MapVariable,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values (1 to `MAX_MAP_AXIS_POINTS`).
    pub points: usize,
    /// Logarithmic spacing (both ends must be positive).
    pub log: bool,
}

impl MapAxis {
    /// Parses `NAME=LO:HI:N[:log]`.
    pub fn parse(spec: &str) -> Result<Self, ModelError> {
        let bad = |m: &str| {
            ModelError::parse(
                "map axis",
                format!("{m}: expected NAME=LO:HI:N[:log], e.g. delay_s=0:0.02:41"),
            )
        };
        let (name, rest) = spec.split_once('=').ok_or_else(|| bad("no '='"))?;
        let variable = MapVariable::parse(name)?;
        let parts: Vec<&str> = rest.split(':').collect();
        if parts.len() < 3 || parts.len() > 4 {
            return Err(bad("wrong number of ':' fields"));
        }
        let lo = parse_number(parts[0]).ok_or_else(|| bad("LO is not a number"))?;
        let hi = parse_number(parts[1]).ok_or_else(|| bad("HI is not a number"))?;
        let points: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        let log = match parts.get(3).map(|s| s.trim().to_ascii_lowercase()) {
            None => false,
            Some(s) if s == "log" => true,
            Some(s) if s == "lin" => false,
            Some(_) => return Err(bad("the 4th field must be log or lin")),
        };
        let axis = Self {
            variable,
            lo,
            hi,
            points,
            log,
        };
        axis.validate()?;
        Ok(axis)
    }

    /// Checks the count, the ends against the variable's range and positivity for log spacing.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.points == 0 || self.points > MAX_MAP_AXIS_POINTS {
            #[allow(clippy::cast_precision_loss)]
            return Err(ModelError::out_of_range(
                format!("{} points", self.variable.as_str()),
                self.points as f64,
                format!("a whole number from 1 to {MAX_MAP_AXIS_POINTS}"),
            ));
        }
        let mut probe = DockingSettings::default();
        self.variable.apply(&mut probe, self.lo)?;
        self.variable.apply(&mut probe, self.hi)?;
        if self.log && !(self.lo > 0.0 && self.hi > 0.0) {
            return Err(ModelError::out_of_range(
                self.variable.as_str(),
                self.lo.min(self.hi),
                "a positive value at both ends of a logarithmic axis",
            ));
        }
        Ok(())
    }

    /// The axis values.
    pub fn values(&self) -> Vec<f64> {
        let n = self.points;
        (0..n)
            .map(|i| {
                if n == 1 {
                    return self.lo;
                }
                #[allow(clippy::cast_precision_loss)]
                let f = i as f64 / (n - 1) as f64;
                if i + 1 == n {
                    self.hi
                } else if self.log {
                    (self.lo.ln() + f * (self.hi.ln() - self.lo.ln())).exp()
                } else {
                    self.lo + f * (self.hi - self.lo)
                }
            })
            .collect()
    }
}

/// Writes an axis as its variable's name (the JSON's `x_name`, `y_name`).
fn axis_name<S: serde::Serializer>(axis: &MapAxis, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(axis.variable.as_str())
}

/// A map: rows over y, columns over x.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DockingMap {
    /// The facility mapped.
    pub facility: Facility,
    /// The x axis: its variable (name, quantity, unit), range and spacing (written as `x_name`).
    #[serde(rename = "x_name", serialize_with = "axis_name")]
    pub x_axis: MapAxis,
    /// The x values.
    pub x: Vec<f64>,
    /// The y axis (written as `y_name`).
    #[serde(rename = "y_name", serialize_with = "axis_name")]
    pub y_axis: MapAxis,
    /// The y values.
    pub y: Vec<f64>,
    /// The emulated restitution per cell (`None`: latched, or not released by the end).
    pub restitution: Vec<Vec<Option<f64>>>,
    /// Emulated minus ideal restitution.
    pub restitution_error: Vec<Vec<Option<f64>>>,
    /// Emulated over ideal peak contact force.
    pub peak_force_ratio: Vec<Vec<Option<f64>>>,
    /// Whether the loop is stable in that cell in every configuration the settings allow
    /// (free and in contact; latched is the same loop as in contact). When `loop_analysed` is
    /// false, the uncompensated loop's.
    pub stable: Vec<Vec<bool>>,
    /// The compensator of the runs (written only when there is one).
    #[serde(default, skip_serializing_if = "no_compensator")]
    pub compensator: Compensator,
    /// Whether `stable` is the compensated loop's ([`DockingSettings::loop_analysed`]; written
    /// only when it is not).
    #[serde(skip_serializing_if = "is_yes")]
    pub loop_analysed: bool,
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_yes(b: &bool) -> bool {
    *b
}

fn no_compensator(c: &Compensator) -> bool {
    *c == Compensator::None
}

/// One map cell's results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapCell {
    /// The emulated restitution.
    pub restitution: Option<f64>,
    /// Emulated minus ideal restitution.
    pub restitution_error: Option<f64>,
    /// Emulated over ideal peak contact force.
    pub peak_force_ratio: Option<f64>,
    /// The loop's verdict in the cell.
    pub stable: bool,
}

/// A map computed a few cells at a time (the app spreads it over frames), or in pieces that
/// run elsewhere and come back in any order.
#[derive(Debug, Clone)]
pub struct MapJob {
    params: Parameters,
    settings: DockingSettings,
    x_axis: MapAxis,
    y_axis: MapAxis,
    map: DockingMap,
    /// Which cells are handed out and back (row-major index).
    ledger: Ledger,
    /// The free loop's verdict per setting it depends on (most axes leave it alone).
    free: std::collections::HashMap<[u64; 13], bool>,
}

impl MapJob {
    /// Validates the axes and the corner cells' settings and prepares an empty map.
    pub fn new(
        params: &Parameters,
        settings: &DockingSettings,
        x: &MapAxis,
        y: &MapAxis,
    ) -> Result<Self, ModelError> {
        params.validate()?;
        settings.validate()?;
        x.validate()?;
        y.validate()?;
        if x.variable == y.variable {
            return Err(ModelError::parse(
                "map axes",
                format!(
                    "x and y both vary {}: choose two different ones",
                    x.variable.as_str()
                ),
            ));
        }
        for v in [x.variable, y.variable] {
            if let Some((who, reads)) = v.read_by()
                && !reads(settings.compensator)
            {
                return Err(ModelError::parse(
                    "map axes",
                    format!(
                        "{} is read only by {who}, and the compensator is {}: choose one that reads it",
                        v.as_str(),
                        settings.compensator.as_str()
                    ),
                ));
            }
        }
        let cells = x.points * y.points;
        if cells > MAX_MAP_CELLS {
            return Err(ModelError::TooLarge {
                what: "map cells".to_owned(),
                requested: format!("{cells}"),
                limit: format!("{MAX_MAP_CELLS}"),
            });
        }
        let (xs, ys) = (x.values(), y.values());
        // Every corner must be a valid run (delay x rate, steps).
        for &xv in &[x.lo, x.hi] {
            for &yv in &[y.lo, y.hi] {
                corner(settings, x.variable, xv, y.variable, yv)?.validate()?;
            }
        }
        let rows = ys.len();
        let cols = xs.len();
        Ok(Self {
            params: *params,
            settings: *settings,
            x_axis: *x,
            y_axis: *y,
            map: DockingMap {
                facility: settings.facility,
                x_axis: *x,
                x: xs,
                y_axis: *y,
                y: ys,
                restitution: vec![vec![None; cols]; rows],
                restitution_error: vec![vec![None; cols]; rows],
                peak_force_ratio: vec![vec![None; cols]; rows],
                stable: vec![vec![false; cols]; rows],
                compensator: if settings.facility == Facility::Ideal {
                    Compensator::None
                } else {
                    settings.compensator
                },
                loop_analysed: settings.facility == Facility::Ideal || settings.loop_analysed(),
            },
            ledger: Ledger::new(rows * cols),
            free: std::collections::HashMap::new(),
        })
    }

    /// The cell's loop verdict: free (cached) and in contact.
    fn stable(&mut self, s: &DockingSettings) -> Result<bool, ModelError> {
        if s.facility == Facility::Ideal {
            return super::stability::loop_stable(&self.params, s);
        }
        let key = free_loop_key(s);
        let free = match self.free.get(&key) {
            Some(&v) => v,
            None => {
                let v = configuration_stable(&self.params, s, Configuration::Free)?;
                self.free.insert(key, v);
                v
            }
        };
        Ok(free && configuration_stable(&self.params, s, Configuration::Contact)?)
    }

    /// The map (complete once `advance` returned `Ok(true)`).
    pub fn map(&self) -> &DockingMap {
        &self.map
    }

    /// Takes the map.
    pub fn into_map(self) -> DockingMap {
        self.map
    }
}

impl Pieces for MapJob {
    type Unit = MapCell;

    fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    fn ledger_mut(&mut self) -> &mut Ledger {
        &mut self.ledger
    }

    /// Computes the cells in `range` (row-major indices) without putting them in the map.
    fn compute(&mut self, range: std::ops::Range<usize>) -> Result<Vec<MapCell>, ModelError> {
        let cols = self.map.x.len();
        let total = cols * self.map.y.len();
        if range.start > range.end || range.end > total {
            return Err(ModelError::parse(
                "piece",
                format!(
                    "cells {}..{} are not in this map of {total}",
                    range.start, range.end
                ),
            ));
        }
        let mut out = Vec::with_capacity(range.len());
        for k in range {
            let (row, col) = (k / cols, k % cols);
            let s = corner(
                &self.settings,
                self.x_axis.variable,
                self.map.x[col],
                self.y_axis.variable,
                self.map.y[row],
            )?;
            let label = format!(
                "map cell {}={}, {}={}",
                self.map.x_axis.variable.as_str(),
                self.map.x[col],
                self.map.y_axis.variable.as_str(),
                self.map.y[row]
            );
            let cell = |e: ModelError| ModelError::Numerical(format!("{label}: {e}"));
            let o = super::dispersion::against_ideal(&self.params, &s).map_err(cell)?;
            out.push(MapCell {
                restitution: o.restitution,
                restitution_error: o.restitution_error,
                peak_force_ratio: o.peak_force_ratio,
                stable: self.stable(&s).map_err(cell)?,
            });
        }
        Ok(out)
    }

    /// Puts computed cells in from index `start` (cells already in are left as they are).
    fn accept(&mut self, start: usize, cells: &[MapCell]) -> Result<(), ModelError> {
        let cols = self.map.x.len();
        for k in self.ledger.mark(start..start + cells.len())? {
            let c = &cells[k - start];
            let (row, col) = (k / cols, k % cols);
            self.map.restitution[row][col] = c.restitution;
            self.map.restitution_error[row][col] = c.restitution_error;
            self.map.peak_force_ratio[row][col] = c.peak_force_ratio;
            self.map.stable[row][col] = c.stable;
        }
        Ok(())
    }
}

fn corner(
    settings: &DockingSettings,
    xv: MapVariable,
    x: f64,
    yv: MapVariable,
    y: f64,
) -> Result<DockingSettings, ModelError> {
    let mut s = *settings;
    // An estimate's error is relative to the truth the other axis may set.
    if xv.is_error() && !yv.is_error() {
        yv.apply(&mut s, y)?;
        xv.apply(&mut s, x)?;
    } else {
        xv.apply(&mut s, x)?;
        yv.apply(&mut s, y)?;
    }
    Ok(s)
}

/// Computes a whole map: `settings.facility` against the ideal docking in every cell. Natively
/// the rows are shared among the available cores (each cell is independent); in the browser it
/// runs on one thread (use [`MapJob`] to spread it over frames).
pub fn docking_map(
    params: &Parameters,
    settings: &DockingSettings,
    x: &MapAxis,
    y: &MapAxis,
) -> Result<DockingMap, ModelError> {
    let job = MapJob::new(params, settings, x, y)?;
    let threads = worker_count().min(job.map.y.len()).max(1);
    if threads <= 1 {
        let mut job = job;
        job.advance(usize::MAX)?;
        return Ok(job.into_map());
    }
    let rows = job.map.y.len();
    let cols = job.map.x.len();
    // Each thread computes whole rows r = w, w + threads, ... on its own copy of the job.
    let results: Vec<Result<Vec<(usize, Vec<MapCell>)>, ModelError>> =
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|w| {
                    let mut mine = job.clone();
                    scope.spawn(move || {
                        (w..rows)
                            .step_by(threads)
                            .map(|r| Ok((r * cols, mine.compute(r * cols..(r + 1) * cols)?)))
                            .collect()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(ModelError::Numerical("a map worker stopped".to_owned()))
                    })
                })
                .collect()
        });
    let mut job = job;
    for result in results {
        for (start, cells) in result? {
            job.accept(start, &cells)?;
        }
    }
    Ok(job.into_map())
}

#[cfg(not(target_arch = "wasm32"))]
fn worker_count() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

#[cfg(target_arch = "wasm32")]
fn worker_count() -> usize {
    1
}
