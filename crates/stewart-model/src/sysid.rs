//! The identification pipeline of the paper's Section V: chirp test (or measured records) ->
//! H1 frequency response estimate -> sample selection -> vector fit, with the truth alongside.

use serde::{Deserialize, Serialize};

use crate::chirp::{ChirpTest, Records};
use crate::error::ModelError;
use crate::motor::TransferFunction;
use crate::vectfit::{FitData, FitResult, FitSettings, OriginPole, Weighting, fit};
use crate::welch::{FrfEstimate, Selection, WelchSettings, coherence_weights, estimate_h1};

/// How the estimate's samples are weighted in the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateWeighting {
    /// `gamma / (sqrt(1 - gamma^2) |H|)`: relative, and noisy samples count less (the default).
    #[default]
    Coherence,
    /// `1 / |H|`.
    Relative,
    /// Every sample alike.
    Uniform,
}

impl EstimateWeighting {
    /// The fit's weighting for these samples; without an estimate (response data loaded as
    /// they are) there is no coherence, and `Coherence` falls back to `1 / |H|`.
    pub fn weighting(self, data: &FitData, estimate: Option<&FrfEstimate>) -> Weighting {
        match (self, estimate) {
            (Self::Coherence, Some(est)) => Weighting::User(coherence_weights(data, est)),
            (Self::Coherence | Self::Relative, _) => Weighting::Relative,
            (Self::Uniform, _) => Weighting::Uniform,
        }
    }
}

/// Everything the pipeline needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SysidSettings {
    /// The simulated test.
    pub chirp: ChirpTest,
    /// Welch averaging.
    pub welch: WelchSettings,
    /// Band and coherence threshold; the band defaults to [5 f0, 0.75 f1] of the chirp.
    pub selection: Option<Selection>,
    /// Weighting of the estimate's samples.
    pub weighting: EstimateWeighting,
    /// The fit (its own weighting field is replaced by `weighting`).
    pub fit: FitSettings,
}

impl Default for SysidSettings {
    fn default() -> Self {
        Self {
            chirp: ChirpTest::default(),
            welch: WelchSettings::default(),
            selection: None,
            weighting: EstimateWeighting::Coherence,
            fit: FitSettings {
                poles: 4,
                origin: OriginPole::Prescribed,
                ..FitSettings::default()
            },
        }
    }
}

/// The default selection for a chirp: from 5 f0 (below it the estimate is biased by the
/// segments' resolution) to 0.75 f1 (the chirp's last seconds fall on the last segment's taper).
pub fn default_selection(chirp: &ChirpTest) -> Selection {
    Selection {
        f_min_hz: 5.0 * chirp.f0_hz,
        f_max_hz: 0.75 * chirp.f1_hz,
        ..Selection::default()
    }
}

/// The outcome of the pipeline's estimate-and-fit part.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The H1 estimate over all bins.
    pub estimate: FrfEstimate,
    /// The samples fitted.
    pub data: FitData,
    /// Their weighting.
    pub weighting: Weighting,
    /// The fit.
    pub fit: FitResult,
}

/// Runs the simulated chirp test on a plant.
pub fn run_chirp(
    settings: &SysidSettings,
    plant: &TransferFunction,
) -> Result<Records, ModelError> {
    settings.chirp.run(plant)
}

/// Estimates, selects and fits.
pub fn identify(records: &Records, settings: &SysidSettings) -> Result<Identification, ModelError> {
    let estimate = estimate_h1(records, &settings.welch)?;
    let selection = settings
        .selection
        .unwrap_or_else(|| default_selection(&settings.chirp));
    let data = estimate.select(&selection)?;
    let weighting = settings.weighting.weighting(&data, Some(&estimate));
    let fit_settings = FitSettings {
        weighting: weighting.clone(),
        ..settings.fit.clone()
    };
    let fit = fit(&data, &fit_settings)?;
    Ok(Identification {
        estimate,
        data,
        weighting,
        fit,
    })
}
