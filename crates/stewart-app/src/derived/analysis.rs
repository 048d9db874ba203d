//! The analyses of one scenario, computed by the engine in one pass (for the live scenario B on
//! every edit, and once for a frozen baseline A): modes, FRF, resonance peaks, the what-if sweep,
//! the time response's peaks and the derivation.

use num_complex::Complex64;
use stewart_model::ParamName;
use stewart_model::derivation::Derivation;
use stewart_model::frf::{Bode, FrequencyGrid, FrequencyResponse, resonance_peaks};
use stewart_model::modal::ModalAnalysis;
use stewart_model::peaks::ResponsePeaks;
use stewart_model::scenario::Scenario;
use stewart_model::simulation::TimeSeries;
use stewart_model::sweep::{Spacing, Sweep};

use crate::state::WhatIf;

/// The frequency band of the FRF view [Hz].
pub const FRF_BAND_HZ: (f64, f64) = (0.5, 2000.0);

/// The analyses of one scenario.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Modes, damping, static deflection, sensitivities.
    pub modal: ModalAnalysis,
    /// X1, X2, X3 per Fa and the transmissibility on a grid refined around the resonances.
    pub frf: FrequencyResponse,
    /// Bode data of X1, X2, X3 and the transmissibility.
    pub bode: [Bode; 4],
    /// `peaks[mode][i]` = (frequency [Hz], |X_i| [m/N]) at each resonance.
    pub peaks: [[(f64, f64); 3]; 3],
    /// The what-if sweep.
    pub sweep: Option<Sweep>,
    /// Why the sweep failed, if it did.
    pub sweep_error: Option<String>,
    /// Peaks of the time response.
    pub time_peaks: ResponsePeaks,
    /// The paper's derivation from the scenario's inputs.
    pub derivation: Result<Derivation, String>,
}

impl Analysis {
    /// Runs every analysis the views need (not the time simulation, which the caller owns).
    pub fn new(s: &Scenario, series: &TimeSeries, whatif: &WhatIf) -> Result<Self, String> {
        Self::with_derivation(s, series, whatif, None)
    }

    /// The same, reusing a derivation already computed for these derivation inputs and c1
    /// (it depends on nothing else, so a slider move on k1..m3 need not redo it).
    pub fn with_derivation(
        s: &Scenario,
        series: &TimeSeries,
        whatif: &WhatIf,
        previous: Option<&Self>,
    ) -> Result<Self, String> {
        let p = &s.parameters;
        let modal = ModalAnalysis::new(p).map_err(|e| e.to_string())?;
        let grid = FrequencyGrid::Refined {
            f_min_hz: FRF_BAND_HZ.0,
            f_max_hz: FRF_BAND_HZ.1,
            points: 600,
            per_mode: 41,
        };
        let frf = FrequencyResponse::on_grid(p, &grid).map_err(|e| e.to_string())?;
        let bode = [
            frf.bode(0),
            frf.bode(1),
            frf.bode(2),
            frf.bode_transmissibility(),
        ];
        let peaks = resonance_peaks(p, &modal);
        let (sweep, sweep_error) = match Sweep::new(
            p,
            whatif.parameter,
            whatif.from,
            whatif.to,
            whatif.points,
            Spacing::Logarithmic,
        ) {
            Ok(sw) => (Some(sw), None),
            Err(e) => (None, Some(e.to_string())),
        };
        Ok(Self {
            modal,
            frf,
            bode,
            peaks,
            sweep,
            sweep_error,
            time_peaks: ResponsePeaks::of_series(p, series),
            derivation: match previous.map(|a| &a.derivation) {
                Some(Ok(d))
                    if d.inputs == s.derivation && d.parameters.c1_n_s_per_m == p.c1_n_s_per_m =>
                {
                    Ok(d.clone())
                }
                _ => Derivation::new(&s.derivation, p.c1_n_s_per_m).map_err(|e| e.to_string()),
            },
        })
    }

    /// The operating deflection shape at f: receptances normalised so the largest is 1 + 0j.
    pub fn ods(p: &stewart_model::Parameters, f_hz: f64) -> [Complex64; 3] {
        let x = stewart_model::frf::receptance(p, 2.0 * std::f64::consts::PI * f_hz);
        let pivot = x.iter().copied().fold(Complex64::new(0.0, 0.0), |a, b| {
            if b.norm() > a.norm() { b } else { a }
        });
        if pivot.norm() > 0.0 {
            x.map(|v| v / pivot)
        } else {
            x
        }
    }
}

/// The default sweep range of a parameter around its current value.
pub fn default_range(name: ParamName, value: f64) -> (f64, f64) {
    match name.kind() {
        stewart_model::params::ParamKind::Mass => (value / 10.0, value * 10.0),
        _ if value > 0.0 => (value / 100.0, value * 100.0),
        _ => (1.0, 1e6),
    }
}
