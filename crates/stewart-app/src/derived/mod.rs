//! Everything derived from the persisted state (and the open lesson): the time response and its
//! plot channels, every analysis, the pole trail, the motor data, the docking runs and the
//! lesson's text. Each part is cached on exactly the inputs it reads and brought up to date by
//! [`Derived::update`], so nothing is ever marked dirty; views borrow it.

pub mod analysis;
pub mod docking;
pub mod motor;
pub mod time_plot;

use std::collections::VecDeque;

use stewart_model::Parameters;
use stewart_model::derivation::DerivationInputs;
use stewart_model::docking::DockingSettings;
use stewart_model::input::InputSignal;
use stewart_model::modal::DampedMode;
use stewart_model::scenario::Scenario;
use stewart_model::simulation::{
    EnergyTracking, InitialConditions, SimulationSettings, Simulator, TimeSeries,
};

use crate::state::{Persisted, PlotToggles, View, WhatIf};
use analysis::Analysis;
use docking::DockingData;
use motor::MotorData;
use time_plot::PlotData;

/// Most parameter sets the pole trail remembers.
pub const POLE_TRAIL_LEN: usize = 300;

/// The damped poles as pole-map points: (Re [1/s], Im / 2 pi [Hz]).
pub fn pole_points(damped: &[DampedMode; 3]) -> [[f64; 2]; 3] {
    damped.map(|m| {
        [
            m.eigenvalue.re,
            m.eigenvalue.im / (2.0 * std::f64::consts::PI),
        ]
    })
}

/// Everything the time response and the analyses read: a change in any of these (and only these)
/// recomputes them.
#[derive(Debug, Clone, PartialEq)]
struct TimeInputs {
    parameters: Parameters,
    derivation: DerivationInputs,
    input: InputSignal,
    initial: InitialConditions,
    simulation: SimulationSettings,
    toggles: PlotToggles,
    whatif: WhatIf,
}

impl TimeInputs {
    fn of(p: &Persisted) -> Self {
        let s = &p.scenario;
        Self {
            parameters: s.parameters,
            derivation: s.derivation,
            input: s.input.clone(),
            initial: s.initial,
            simulation: s.simulation,
            toggles: p.toggles,
            whatif: p.whatif,
        }
    }

    /// Whether `p` holds these inputs (compared in place: the input signal, possibly a long
    /// loaded history, is cloned only when it changed).
    fn hold_for(&self, p: &Persisted) -> bool {
        let s = &p.scenario;
        self.parameters == s.parameters
            && self.derivation == s.derivation
            && self.input == s.input
            && self.initial == s.initial
            && self.simulation == s.simulation
            && self.toggles == p.toggles
            && self.whatif == p.whatif
    }
}

/// Everything the views show that follows from the persisted state.
#[derive(Debug, Default)]
pub struct Derived {
    /// The time response.
    pub series: TimeSeries,
    /// The time view's channels, derived and decimated.
    pub plot: PlotData,
    /// Every analysis of the live scenario (modal analysis included).
    pub analysis: Option<Analysis>,
    /// Why the last time response or analysis failed, if it did.
    pub error: Option<String>,
    /// Wall time of the last time response and analyses [ms].
    pub recompute_ms: f64,
    /// How many times they have been computed.
    pub count: u64,
    /// The damped poles of recent parameter sets, oldest first.
    pub pole_trail: VecDeque<[[f64; 2]; 3]>,
    /// The motor view's data (Table III: no input), computed when the view is first shown.
    pub motor: Option<Result<MotorData, String>>,
    /// The docking view's runs, computed while that view is open.
    pub docking: Option<Result<DockingData, String>>,
    /// The open lesson step's text for the scenario on screen.
    pub lesson_text: String,
    time_inputs: Option<TimeInputs>,
    docking_inputs: Option<(Parameters, DockingSettings)>,
    lesson_inputs: Option<(usize, Scenario)>,
}

impl Derived {
    /// The results a listener follows, as shown: the first natural frequency, its damping
    /// ratio and, while the docking view has run, the emulated restitution (the live region
    /// announces those that change).
    pub fn headline_facts(&self) -> Vec<crate::access::announce::Fact> {
        use crate::access::announce::Fact;
        use crate::units::{Style, format_number};
        let mut facts = Vec::new();
        if let Some(a) = &self.analysis {
            facts.push(Fact {
                name: "first natural frequency",
                shown: format!(
                    "{} Hz",
                    format_number(a.modal.natural_frequencies_hz[0], Style::Short)
                ),
            });
            facts.push(Fact {
                name: "its damping ratio",
                shown: format!(
                    "{} %",
                    format_number(a.modal.damping_ratios[0] * 100.0, Style::Short)
                ),
            });
        }
        if let Some(Ok(d)) = &self.docking {
            facts.push(Fact {
                name: "emulated restitution",
                shown: d.run.emulated.restitution.map_or_else(
                    || "none (the contact did not release)".to_owned(),
                    |e| format_number(e, Style::Short),
                ),
            });
        }
        facts
    }

    /// Brings every part up to date with `persisted` and the open lesson step: each part is
    /// computed again only if the inputs it reads changed (the motor data and the docking runs
    /// only while their view is open). Returns the notices for the user (a docking run that
    /// failed while an older one stays on screen).
    pub fn update(&mut self, persisted: &Persisted, lesson: Option<usize>) -> Vec<String> {
        let mut notices = Vec::new();
        if !self
            .time_inputs
            .as_ref()
            .is_some_and(|t| t.hold_for(persisted))
        {
            self.compute_time(persisted);
            self.time_inputs = Some(TimeInputs::of(persisted));
        }
        match persisted.view {
            View::Motor if self.motor.is_none() => {
                self.motor = Some(MotorData::new());
            }
            View::Docking => {
                let s = &persisted.scenario;
                let inputs = (s.parameters, s.docking);
                if self.docking_inputs.as_ref() != Some(&inputs) || self.docking.is_none() {
                    match (
                        DockingData::compute(&s.parameters, &s.docking),
                        &self.docking,
                    ) {
                        (Ok(d), _) => self.docking = Some(Ok(d)),
                        // Keep the last good run on screen; the error is shown above it.
                        (Err(e), Some(Ok(_))) => {
                            notices.push(format!("The docking did not run: {e}"))
                        }
                        (Err(e), _) => self.docking = Some(Err(e)),
                    }
                    self.docking_inputs = Some(inputs);
                }
            }
            _ => {}
        }
        match lesson {
            Some(i) => {
                if self
                    .lesson_inputs
                    .as_ref()
                    .is_none_or(|(j, s)| *j != i || *s != persisted.scenario)
                {
                    self.lesson_text = crate::lessons::text(i, &persisted.scenario);
                    self.lesson_inputs = Some((i, persisted.scenario.clone()));
                }
            }
            None => self.lesson_inputs = None,
        }
        notices
    }

    /// Computes the time response, its channels and every analysis of the persisted state.
    fn compute_time(&mut self, persisted: &Persisted) {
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
