//! Maps over two of delay, contact stiffness, vehicle mass, closing velocity and servo bandwidth: restitution, its error, peak force ratio and latched-loop stability per cell.

use serde::{Deserialize, Serialize};

use super::compensation::Compensator;
use super::run::run_facility;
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

/// The quantities a map can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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
}

impl MapVariable {
    /// All five.
    pub const ALL: [Self; 5] = [
        Self::Delay,
        Self::ContactStiffness,
        Self::VehicleMass,
        Self::ClosingVelocity,
        Self::ServoBandwidth,
    ];

    /// The settings name.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Delay => "delay_s",
            Self::ContactStiffness => "contact_stiffness_n_per_m",
            Self::VehicleMass => "vehicle_mass_kg",
            Self::ClosingVelocity => "closing_velocity_m_s",
            Self::ServoBandwidth => "servo_bandwidth_hz",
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
        }
    }

    /// Its SI unit (`N/m`).
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Delay => "s",
            Self::ContactStiffness => "N/m",
            Self::VehicleMass => "kg",
            Self::ClosingVelocity => "m/s",
            Self::ServoBandwidth => "Hz",
        }
    }

    /// Its value in `settings` [SI].
    pub fn value(self, settings: &DockingSettings) -> f64 {
        match self {
            Self::Delay => settings.delay_s,
            Self::ContactStiffness => settings.contact_stiffness_n_per_m,
            Self::VehicleMass => settings.vehicle_mass_kg,
            Self::ClosingVelocity => settings.closing_velocity_m_s,
            Self::ServoBandwidth => settings.servo_bandwidth_hz,
        }
    }

    /// Sets this variable in `settings`, range-checked.
    pub fn apply(self, settings: &mut DockingSettings, value: f64) -> Result<(), ModelError> {
        settings.set(self.as_str(), value).map(|_| ())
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

/// A map computed a few cells at a time (the app spreads it over frames).
#[derive(Debug, Clone)]
pub struct MapJob {
    params: Parameters,
    settings: DockingSettings,
    x_axis: MapAxis,
    y_axis: MapAxis,
    map: DockingMap,
    next: usize,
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
            next: 0,
            free: std::collections::HashMap::new(),
        })
    }

    /// Cells done and in all.
    pub fn progress(&self) -> (usize, usize) {
        (self.next, self.map.x.len() * self.map.y.len())
    }

    /// Computes up to `cells` more cells; `Ok(true)` when the map is complete.
    pub fn advance(&mut self, cells: usize) -> Result<bool, ModelError> {
        let cols = self.map.x.len();
        let total = cols * self.map.y.len();
        let end = (self.next + cells).min(total);
        while self.next < end {
            let (row, col) = (self.next / cols, self.next % cols);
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
            let emulated = run_facility(&self.params, &s, s.facility, None).map_err(cell)?;
            let ideal = if s.facility == Facility::Ideal {
                emulated.clone()
            } else {
                run_facility(&self.params, &s, Facility::Ideal, None).map_err(cell)?
            };
            let (e, i) = (&emulated.metrics, &ideal.metrics);
            self.map.restitution[row][col] = e.restitution;
            self.map.restitution_error[row][col] = match (e.restitution, i.restitution) {
                (Some(a), Some(b)) => Some(a - b),
                _ => None,
            };
            self.map.peak_force_ratio[row][col] = (i.peak_contact_force_n > 0.0)
                .then(|| e.peak_contact_force_n / i.peak_contact_force_n);
            self.map.stable[row][col] = self.stable(&s).map_err(cell)?;
            self.next += 1;
        }
        Ok(self.next >= total)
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

fn corner(
    settings: &DockingSettings,
    xv: MapVariable,
    x: f64,
    yv: MapVariable,
    y: f64,
) -> Result<DockingSettings, ModelError> {
    let mut s = *settings;
    xv.apply(&mut s, x)?;
    yv.apply(&mut s, y)?;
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
    // Each worker computes whole rows r = w, w + threads, ... into its own job copy.
    let results: Vec<Result<MapJob, ModelError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let mut mine = job.clone();
                scope.spawn(move || {
                    for r in (w..rows).step_by(threads) {
                        mine.next = r * cols;
                        mine.advance(cols)?;
                    }
                    Ok(mine)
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
    let mut map = job.map;
    for (w, result) in results.into_iter().enumerate() {
        let part = result?;
        for r in (w..rows).step_by(threads) {
            map.restitution[r].clone_from(&part.map.restitution[r]);
            map.restitution_error[r].clone_from(&part.map.restitution_error[r]);
            map.peak_force_ratio[r].clone_from(&part.map.peak_force_ratio[r]);
            map.stable[r].clone_from(&part.map.stable[r]);
        }
    }
    Ok(map)
}

#[cfg(not(target_arch = "wasm32"))]
fn worker_count() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

#[cfg(target_arch = "wasm32")]
fn worker_count() -> usize {
    1
}
