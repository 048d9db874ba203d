//! The frozen baseline A: a scenario and its analyses and plot channels, kept while the live
//! model B changes, for the overlays.

use stewart_model::scenario::Scenario;
use stewart_model::simulation::{EnergyTracking, Simulator};

use crate::derived::analysis::Analysis;
use crate::derived::time_plot::PlotData;
use crate::state::PlotToggles;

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
