//! Everything computed from the persisted state: the time response and its plot channels, every
//! analysis, the pole trail, the frozen baseline, and the on-demand motor and identification data.
//! Recomputed once per edit (by the app, after it has applied the frame's commands); views borrow it.

pub mod analysis;
pub mod calibration;
pub mod docking;
pub mod motor;
pub mod sysid;
pub mod time_plot;

use std::collections::VecDeque;

use stewart_model::modal::DampedMode;
use stewart_model::scenario::Scenario;
use stewart_model::simulation::{EnergyTracking, Simulator, TimeSeries};

use crate::state::{Persisted, PlotToggles};
use analysis::Analysis;
use motor::MotorData;
use sysid::SysidRun;
use time_plot::PlotData;

/// Most parameter sets the pole trail remembers.
pub const POLE_TRAIL_LEN: usize = 300;

/// A frozen baseline A: its scenario and analyses, overlaid on the live B.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// The scenario frozen.
    pub scenario: Scenario,
    /// Its analyses.
    pub analysis: Analysis,
    /// Every time-plot channel of A (simulated with energies), for the overlays.
    pub plot: PlotData,
}

impl Baseline {
    /// Freezes a scenario whose analysis is already computed (every plot channel is simulated
    /// once more, with energies, so every overlay is available whatever the toggles).
    pub fn freeze(scenario: &Scenario, analysis: &Analysis) -> Self {
        let all = PlotToggles {
            velocities: true,
            accelerations: true,
            forces: true,
            energies: true,
        };
        let plot = Simulator::new(
            &scenario.parameters,
            &scenario.input,
            &scenario.initial,
            &scenario.simulation,
            EnergyTracking::On,
        )
        .and_then(|sim| sim.run_collect())
        .map(|series| PlotData::new(&scenario.parameters, &series, all))
        .unwrap_or_default();
        Self {
            scenario: scenario.clone(),
            analysis: analysis.clone(),
            plot,
        }
    }
}

/// The damped poles as pole-map points: (Re [1/s], Im / 2 pi [Hz]).
pub fn pole_points(damped: &[DampedMode; 3]) -> [[f64; 2]; 3] {
    damped.map(|m| {
        [
            m.eigenvalue.re,
            m.eigenvalue.im / (2.0 * std::f64::consts::PI),
        ]
    })
}

/// Everything the views show.
#[derive(Debug, Default)]
pub struct Results {
    /// The time response.
    pub series: TimeSeries,
    /// The time view's channels, derived and decimated.
    pub plot: PlotData,
    /// Every analysis of the live scenario (modal analysis included: it runs once per edit).
    pub analysis: Option<Analysis>,
    /// Why the last recompute failed, if it did.
    pub error: Option<String>,
    /// Wall time of the last full recompute [ms].
    pub recompute_ms: f64,
    /// How many recomputes have run.
    pub count: u64,
    /// The damped poles of recent parameter sets, oldest first.
    pub pole_trail: VecDeque<[[f64; 2]; 3]>,
    /// The frozen baseline A, if any.
    pub baseline: Option<Baseline>,
    /// The motor view's data (Table III), computed when the view is first shown.
    pub motor: Option<Result<MotorData, String>>,
    /// The identification view's last run (on demand, never in the recompute).
    pub sysid: Option<Result<SysidRun, String>>,
    /// The docking view's runs, computed while that view is open (after every edit).
    pub docking: Option<Result<docking::DockingData, String>>,
    /// The docking map, computed on demand a few cells per frame.
    pub docking_map: Option<docking::MapState>,
    /// The calibrate view's measurement and last run (on demand).
    pub calibration: Option<calibration::CalibrationSession>,
}

impl Results {
    /// Recomputes the time response, its channels and every analysis of the persisted state.
    pub fn recompute(&mut self, persisted: &Persisted) {
        let start = web_time::Instant::now();
        let s = &persisted.scenario;
        self.error = None;
        // The exact energy integrals cost two quadratic forms a step: only when they are shown.
        let toggles = persisted.toggles;
        let energy = if toggles.energies {
            EnergyTracking::On
        } else {
            EnergyTracking::Off
        };
        match Simulator::new(&s.parameters, &s.input, &s.initial, &s.simulation, energy)
            .and_then(|sim| sim.run_into(&mut self.series))
        {
            Ok(()) => self.plot = PlotData::new(&s.parameters, &self.series, toggles),
            Err(e) => {
                self.error = Some(e.to_string());
                self.plot = PlotData::default();
            }
        }
        match Analysis::with_derivation(s, &self.series, &persisted.whatif, self.analysis.as_ref())
        {
            Ok(a) => {
                let poles = pole_points(&a.modal.damped);
                if self.pole_trail.back() != Some(&poles) {
                    self.pole_trail.push_back(poles);
                    if self.pole_trail.len() > POLE_TRAIL_LEN {
                        self.pole_trail.pop_front();
                    }
                }
                self.analysis = Some(a);
            }
            Err(e) => {
                self.analysis = None;
                self.error.get_or_insert(e);
            }
        }
        self.recompute_ms = start.elapsed().as_secs_f64() * 1e3;
        self.count += 1;
    }
}
