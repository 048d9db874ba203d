//! The docking test: a contact event, the ideal docking it should be, and what the facility's hardware in the loop does to it.
//!
//! - [`settings`]: vehicle, contact, facility and loop timing ([`DockingSettings`]).
//! - [`compensation`]: what the vehicle simulation does to the force it reads (virtual damping,
//!   a prediction from a contact model, a phase lead, a passivity controller), from estimates
//!   that can differ from the truth.
//! - [`contact`]: the unilateral Kelvin-Voigt contact with its optional capture latch, and the
//!   ideal docking's closed forms ([`IdealImpact`]).
//! - [`engine`]: exact piecewise-linear propagation with matrix exponentials and event location.
//! - [`run`]: the `ideal`, `delay` and `platform` facilities, metrics and time series.
//! - [`stability`]: the loop's verdict in every configuration (free, contact, latched): spectral
//!   radius, limiting mode, growth, stable delay intervals; [`roots`] counts and locates the
//!   loop's eigenvalues.
//! - [`dispersion`]: Monte Carlo and quasi-Monte Carlo dispersions, capture envelopes.
//! - [`map`]: restitution, its error, peak force ratio and stability over two variables.
//! - [`ledger`]: which units of a job in pieces are out and back.
//! - [`pieces`]: a map or a dispersion cut into pieces that run elsewhere (browser workers).

pub mod compensation;
pub mod contact;
pub mod dispersion;
pub mod energy;
pub mod engine;
pub mod ledger;
pub mod map;
pub mod pieces;
pub mod roots;
pub mod run;
pub mod sensor;
pub mod settings;
pub mod stability;

use serde::{Deserialize, Serialize};

pub use compensation::Compensator;
pub use contact::{ContactMode, IdealImpact};
pub use energy::EnergyBalance;
pub use engine::{ContactEvent, EventKind};
pub use ledger::{Ledger, Pieces};
pub use map::{DockingMap, MapAxis, MapCell, MapJob, MapVariable, docking_map};
pub use pieces::{PieceReply, PieceRequest, PieceResult, PieceWorker, PiecedJob, WorkSpec};
pub use run::{
    ContactMetrics, DOCKING_CSV_COLUMNS, DockingSeries, FacilityRun, ServoModel,
    platform_energy_balance, run_facility,
};
pub use settings::{
    DOCKING_NAMES, DOCKING_SETTING_HELP, DockingSettings, Facility, docking_settings_help,
};
pub use stability::{
    Configuration, ConfigurationStability, LoopMode, LoopStability, SampledLoop, loop_stability,
    loop_stable,
};

use crate::error::ModelError;
use crate::params::Parameters;

/// A docking run: the facility's emulation, the ideal docking, the latched loop's stability.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DockingRun {
    /// The facility emulated.
    pub facility: Facility,
    /// The ideal docking's metrics.
    pub ideal: ContactMetrics,
    /// The facility's metrics.
    pub emulated: ContactMetrics,
    /// The loop's stability in every configuration.
    pub stability: LoopStability,
    /// The run ends in a configuration whose loop is unstable (or the free loop, visited by
    /// every run, is): its motion grows without bound. With the growth rate [1/s].
    pub growth_rate_per_s: Option<f64>,
    /// The facility's time series with the ideal contact force alongside, when asked for.
    pub series: Option<DockingSeries>,
    /// The ideal docking's own time series (its vehicle motion), when asked for.
    pub ideal_series: Option<DockingSeries>,
    /// With a compensator on a sampled facility: what it was and what the same facility does
    /// without it.
    pub compensation: Option<CompensationReport>,
}

/// A compensated run's compensator, its estimates and the uncompensated run beside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompensationReport {
    /// The compensator.
    pub compensator: Compensator,
    /// The estimates in use (the truth unless set apart).
    pub k_hat_n_per_m: f64,
    /// [N s/m]
    pub c_hat_n_s_per_m: f64,
    /// [s]
    pub delay_hat_s: f64,
    /// The virtual damping `damping_gain k_hat (delay_hat + T / 2)` [N s/m], for
    /// `virtual_damping`.
    pub virtual_damping_n_s_per_m: Option<f64>,
    /// The phase lead's ratio `a` and time constant `tau` [s], for `phase_lead`.
    pub lead_ratio: Option<f64>,
    /// [s]
    pub lead_time_constant_s: Option<f64>,
    /// The virtual compliance's spring `k_v` [N/m], for `virtual_compliance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub virtual_stiffness_n_per_m: Option<f64>,
    /// The docking the virtual compliance emulates: the contact in series with `k_v`,
    /// `k_hat k_v / (k_hat + k_v)` [N/m] (what its restitution is to be judged against).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series_stiffness_n_per_m: Option<f64>,
    /// The same facility without the compensator: restitution, peak force, energy ratio.
    pub uncompensated: EmulatedSummary,
    /// Whether the stability verdicts are the compensated loop's
    /// ([`DockingSettings::loop_analysed`]). Otherwise they are the uncompensated loop's, and a compensated run's
    /// growth is not inferred from them.
    pub loop_analysed: bool,
}

/// Runs `settings.facility` and the ideal docking and analyses the latched loop.
/// `output_dt_s`: the time series' output step, or `None` for the metrics only.
pub fn simulate_docking(
    params: &Parameters,
    settings: &DockingSettings,
    output_dt_s: Option<f64>,
) -> Result<DockingRun, ModelError> {
    let emulated = run_facility(params, settings, settings.facility, output_dt_s)?;
    let ideal = run_facility(params, settings, Facility::Ideal, output_dt_s)?;
    // The compensated loop's verdicts where the compensator is analysed, the plain loop's else.
    let stability = loop_stability(params, settings)?;
    let compensated =
        settings.compensator != Compensator::None && settings.facility != Facility::Ideal;
    let analysed = settings.loop_analysed();
    let compensation = if compensated {
        let lead = (settings.compensator == Compensator::PhaseLead).then(|| settings.lead_filter());
        let compliance = settings.compensator == Compensator::VirtualCompliance;
        let plain = DockingSettings {
            compensator: Compensator::None,
            ..*settings
        };
        let without = run_facility(params, &plain, settings.facility, None)?;
        let growth = if analysed {
            unbounded_growth(&loop_stability(params, &plain)?, without.metrics.ends_in)
        } else {
            unbounded_growth(&stability, without.metrics.ends_in)
        };
        Some(CompensationReport {
            compensator: settings.compensator,
            k_hat_n_per_m: settings.k_hat(),
            c_hat_n_s_per_m: settings.c_hat(),
            delay_hat_s: settings.delay_hat(),
            virtual_damping_n_s_per_m: (settings.compensator == Compensator::VirtualDamping)
                .then(|| settings.virtual_damping_n_s_per_m()),
            lead_ratio: lead.map(|(a, _)| a),
            lead_time_constant_s: lead.map(|(_, tau)| tau),
            virtual_stiffness_n_per_m: compliance.then(|| settings.virtual_stiffness()),
            series_stiffness_n_per_m: compliance.then(|| {
                let (k, kv) = (settings.k_hat(), settings.virtual_stiffness());
                k * kv / (k + kv)
            }),
            uncompensated: emulated_summary(&without.metrics, growth),
            loop_analysed: analysed,
        })
    } else {
        None
    };
    // Where the verdicts are the uncompensated loop's, a compensated run's growth is not read
    // from them.
    let growth_rate_per_s = if compensated && !analysed {
        None
    } else {
        unbounded_growth(&stability, emulated.metrics.ends_in)
    };
    let series = emulated.series.map(|mut s| {
        s.ideal_contact_force_n = ideal
            .series
            .as_ref()
            .map(|i| i.contact_force_n.clone())
            .unwrap_or_default();
        s
    });
    Ok(DockingRun {
        facility: settings.facility,
        ideal: ideal.metrics,
        emulated: emulated.metrics,
        stability,
        growth_rate_per_s,
        series,
        ideal_series: ideal.series,
        compensation,
    })
}

/// The growth rate [1/s] of the unstable configuration a run keeps visiting: the free loop
/// (every run starts free and returns to it after each release) or the one it ends in.
pub fn unbounded_growth(stability: &LoopStability, ends_in: ContactMode) -> Option<f64> {
    let grows = |c: Configuration| {
        stability
            .configuration(c)
            .filter(|v| v.allowed && !v.stable)
            .map(|v| v.limiting.as_ref().map_or(0.0, |m| m.growth_rate_per_s))
    };
    let end = match ends_in {
        ContactMode::Open => Configuration::Free,
        ContactMode::Closed => Configuration::Contact,
        ContactMode::Latched => Configuration::Latched,
    };
    let free = grows(Configuration::Free);
    let last = grows(end);
    match (free, last) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// The ideal docking's figures in a [`DockingReport`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IdealSummary {
    /// Separation over closing velocity (`None` when the contact latched or did not release).
    pub restitution: Option<f64>,
    /// The largest contact force [N].
    pub peak_contact_force_n: f64,
    /// How long the contact was closed [s].
    pub contact_duration_s: f64,
}

/// The facility's figures in a [`DockingReport`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmulatedSummary {
    /// Separation over closing velocity (`None` when the contact latched or did not release).
    pub restitution: Option<f64>,
    /// The largest contact force [N].
    pub peak_contact_force_n: f64,
    /// How long the contact was closed or latched [s].
    pub contact_duration_s: f64,
    /// The vehicle's energy after the impact over its energy before.
    pub energy_ratio: f64,
    /// The impulse of the forces applied to the vehicle after the contact's last force sample
    /// reached it [N s] (see [`ContactMetrics::impulse_after_release_n_s`]).
    pub impulse_after_release_n_s: Option<f64>,
    /// A force still acts on the vehicle at the end of the run.
    pub acted_on_at_end: bool,
    /// Whether the capture latch closed.
    pub latched: bool,
    /// The first touch [s].
    pub first_contact_s: Option<f64>,
    /// How many times the contact closed.
    pub touches: usize,
    /// The run was stopped because the motion passed 1e3 m or 1e3 m/s (an unstable loop).
    pub diverged: bool,
    /// The run keeps visiting a configuration whose loop is unstable, so its motion grows
    /// without bound (whether or not it passed the limits by the end).
    pub grows: bool,
    /// That growth [1/s], when it grows.
    pub growth_rate_per_s: Option<f64>,
}

/// One docking run as `stewart dock --json` prints it and the app's web handle returns it:
/// the same figures, from the same run, in the same shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DockingReport {
    /// The facility emulated.
    pub facility: Facility,
    /// The ideal docking.
    pub ideal: IdealSummary,
    /// The facility's emulation.
    pub emulated: EmulatedSummary,
    /// The loop's stability in every configuration.
    pub stability: LoopStability,
    /// With a compensator: what it was and the uncompensated run beside it (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compensation: Option<CompensationReport>,
}

/// A facility run's figures as a report gives them.
fn emulated_summary(e: &ContactMetrics, growth_rate_per_s: Option<f64>) -> EmulatedSummary {
    EmulatedSummary {
        restitution: e.restitution,
        peak_contact_force_n: e.peak_contact_force_n,
        contact_duration_s: e.contact_duration_s,
        energy_ratio: e.energy_ratio,
        impulse_after_release_n_s: e.impulse_after_release_n_s,
        acted_on_at_end: e.acted_on_at_end,
        latched: e.latched,
        first_contact_s: e.first_contact_s,
        touches: e.touches,
        diverged: e.diverged,
        grows: growth_rate_per_s.is_some(),
        growth_rate_per_s,
    }
}

impl DockingRun {
    /// The run's figures (see [`DockingReport`]).
    pub fn report(&self) -> DockingReport {
        let (i, e) = (&self.ideal, &self.emulated);
        DockingReport {
            facility: self.facility,
            ideal: IdealSummary {
                restitution: i.restitution,
                peak_contact_force_n: i.peak_contact_force_n,
                contact_duration_s: i.contact_duration_s,
            },
            emulated: emulated_summary(e, self.growth_rate_per_s),
            stability: self.stability.clone(),
            compensation: self.compensation.clone(),
        }
    }
}
