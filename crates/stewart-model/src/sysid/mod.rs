//! System identification (the paper's Section V): records or response -> H1 estimate -> vector fit.
//!
//! The pipeline as one type for the CLI, the app and the
//! web handle: records (a simulated chirp test or measured) or response data -> H1 estimate ->
//! band -> vector fit -> one serialisable report.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use web_time::Instant;

pub mod chirp;
pub mod rational;
pub mod vectfit;
pub mod welch;

use crate::error::ModelError;
use crate::modal::ComplexValue;
use crate::motor::TransferFunction;
use chirp::{ChirpTest, CsvKind, Records, csv_kind};
use rational::{RationalModel, RealStateSpace, TableLayout};
use vectfit::{
    FitData, FitResult, FitSettings, OrderPoint, OriginPole, Weighting, fit, order_scan,
};
use welch::{
    FrfEstimate, Selection, WelchSettings, coherence_weights, column_of_csv, estimate_h1,
    frequency_data_from_csv,
};

/// How the samples are weighted in the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateWeighting {
    /// The source's default: coherence weights for an estimate, `1 / |H|` for response data.
    #[default]
    Auto,
    /// `gamma / (sqrt(1 - gamma^2) |H|)`: relative, and noisy samples count less (estimates only).
    Coherence,
    /// `1 / |H|`.
    Relative,
    /// `1 / sqrt(|H|)`.
    Sqrt,
    /// Every sample alike.
    Uniform,
    /// The weights of a fourth CSV column `weight` (response data only).
    User,
}

impl EstimateWeighting {
    /// The weighting of `data` (the samples kept of the session's data); `estimate` is the
    /// estimate they were selected from, `user` the per-sample user weights aligned with `data`.
    pub fn weighting(
        self,
        data: &FitData,
        estimate: Option<&FrfEstimate>,
        user: Option<Vec<f64>>,
    ) -> Result<Weighting, ModelError> {
        Ok(match (self, estimate) {
            (Self::Auto | Self::Coherence, Some(est)) => {
                Weighting::User(coherence_weights(data, est))
            }
            (Self::Auto | Self::Relative, _) => Weighting::Relative,
            (Self::Coherence, None) => {
                return Err(ModelError::parse(
                    "weighting",
                    "coherence weights need records (t,input,output), not response data",
                ));
            }
            (Self::Sqrt, _) => Weighting::RelativeSqrt,
            (Self::Uniform, _) => Weighting::Uniform,
            (Self::User, Some(_)) => {
                return Err(ModelError::parse(
                    "weighting",
                    "user weights need response data with a fourth column `weight`, not records",
                ));
            }
            (Self::User, None) => match user {
                Some(w) => Weighting::User(w),
                None => {
                    return Err(ModelError::parse(
                        "weighting",
                        "user weights need a fourth CSV column `weight`",
                    ));
                }
            },
        })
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
    /// Band and coherence threshold; None picks the source's default (see [`Session::selection`]).
    pub selection: Option<Selection>,
    /// Weighting of the samples.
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
            weighting: EstimateWeighting::Auto,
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

/// Where a session's data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataSource {
    /// The simulated chirp test on Table III (the truth is known).
    Simulated,
    /// Measured `t,input,output` records.
    Records,
    /// Frequency response data.
    Response,
}

impl DataSource {
    /// The name in reports: `simulated`, `records`, `response`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Simulated => "simulated",
            Self::Records => "records",
            Self::Response => "response",
        }
    }
}

/// What a CSV given to the pipeline holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputKind {
    /// By its header: `t,input,output` is records, anything else (or no header) response data.
    #[default]
    Auto,
    /// `t,input,output` records.
    Records,
    /// `frequency_hz,re,im` or `frequency_hz,magnitude,phase_deg` (and an optional `weight`).
    Response,
}

/// The data of one identification: records and their estimate, or response data.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// Where the data came from.
    pub source: DataSource,
    /// The records, when there are any.
    pub records: Option<Records>,
    /// Their H1 estimate (every bin).
    pub estimate: Option<FrfEstimate>,
    /// Response data, as read (when there are no records).
    pub response: Option<FitData>,
    /// A fourth column `weight` of the response data, one per row, when the file has one.
    pub user_weights: Option<Vec<f64>>,
    /// The truth (Table III) when the data were simulated.
    pub truth: Option<TransferFunction>,
    /// Wall time of the simulated test [ms] (0 for loaded data).
    pub simulate_ms: f64,
    /// Wall time of the estimate [ms].
    pub estimate_ms: f64,
}

/// One fit of a session's data.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionFit {
    /// The samples fitted (inside the band, thinned).
    pub data: FitData,
    /// Their weighting.
    pub weighting: Weighting,
    /// The settings used (with that weighting).
    pub settings: FitSettings,
    /// The fit.
    pub result: FitResult,
    /// Per fitted pole: the nearest true pole and its relative distance, when the truth is known.
    pub pole_matches: Vec<(Complex64, Option<(Complex64, f64)>)>,
    /// The largest relative distance of a true pole from its nearest fitted one.
    pub worst_pole_error: Option<f64>,
    /// Wall time of the fit [ms].
    pub fit_ms: f64,
}

impl Session {
    /// Runs the simulated chirp test on Table III and estimates its frequency response.
    pub fn simulate(settings: &SysidSettings) -> Result<Self, ModelError> {
        let plant = TransferFunction::table_iii();
        let start = Instant::now();
        let records = settings.chirp.run(&plant)?;
        let simulate_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut s = Self::from_records(records, &settings.welch)?;
        s.source = DataSource::Simulated;
        s.truth = Some(plant);
        s.simulate_ms = simulate_ms;
        Ok(s)
    }

    /// Measured records: estimates their frequency response.
    pub fn from_records(records: Records, welch: &WelchSettings) -> Result<Self, ModelError> {
        let start = Instant::now();
        let estimate = estimate_h1(&records, welch)?;
        Ok(Self {
            source: DataSource::Records,
            records: Some(records),
            estimate: Some(estimate),
            response: None,
            user_weights: None,
            truth: None,
            simulate_ms: 0.0,
            estimate_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// Response data (and optional per-row user weights, checked against the row count).
    pub fn from_response(
        data: FitData,
        user_weights: Option<Vec<f64>>,
    ) -> Result<Self, ModelError> {
        if let Some(w) = &user_weights
            && w.len() != data.frequency_hz.len()
        {
            return Err(ModelError::parse(
                "weight column",
                format!(
                    "{} weights for {} data rows",
                    w.len(),
                    data.frequency_hz.len()
                ),
            ));
        }
        Ok(Self {
            source: DataSource::Response,
            records: None,
            estimate: None,
            response: Some(data),
            user_weights,
            truth: None,
            simulate_ms: 0.0,
            estimate_ms: 0.0,
        })
    }

    /// Reads a CSV of records or response data (`kind`); a response file's fourth column is read
    /// as user weights when `user_weights` asks for it (and is then required).
    pub fn from_csv(
        text: &str,
        kind: InputKind,
        welch: &WelchSettings,
        user_weights: bool,
    ) -> Result<Self, ModelError> {
        let records = match kind {
            InputKind::Records => true,
            InputKind::Response => false,
            InputKind::Auto => csv_kind(text) == CsvKind::Records,
        };
        if records {
            if user_weights {
                return Err(ModelError::parse(
                    "weighting",
                    "user weights need response data with a fourth column `weight`, not records",
                ));
            }
            return Self::from_records(Records::from_csv(text)?, welch);
        }
        let (data, _) = frequency_data_from_csv(text)?;
        let weights = if user_weights {
            Some(column_of_csv(text, 3, "frequency_hz,re,im,weight")?)
        } else {
            None
        };
        Self::from_response(data, weights)
    }

    /// Estimates again with other Welch settings (records only; response data stay as they are).
    pub fn reestimate(&mut self, welch: &WelchSettings) -> Result<(), ModelError> {
        if let Some(records) = &self.records {
            let start = Instant::now();
            self.estimate = Some(estimate_h1(records, welch)?);
            self.estimate_ms = start.elapsed().as_secs_f64() * 1e3;
        }
        Ok(())
    }

    /// The samples' selection: the one given, its lower edge raised to the estimate's lowest
    /// resolved bin; without one, the chirp's default band for a simulated test, and for
    /// measured records everything from the lowest resolved bin up.
    pub fn selection(&self, given: Option<&Selection>, chirp: &ChirpTest) -> Selection {
        let lowest = self
            .estimate
            .as_ref()
            .map_or(0.0, FrfEstimate::lowest_resolved_hz);
        let mut s = match (given, self.source) {
            (Some(s), _) => *s,
            (None, DataSource::Simulated) => default_selection(chirp),
            (None, _) => Selection::default(),
        };
        s.f_min_hz = s.f_min_hz.max(lowest);
        s
    }

    /// The samples to fit and the user weights that go with them.
    fn fit_samples(
        &self,
        given: Option<&Selection>,
        chirp: &ChirpTest,
    ) -> Result<(FitData, Option<Vec<f64>>), ModelError> {
        match (&self.estimate, &self.response) {
            (Some(est), _) => Ok((est.select(&self.selection(given, chirp))?, None)),
            (None, Some(d)) => {
                let mut data = d.clone();
                let (lo, hi) = given.map_or((0.0, f64::INFINITY), |s| (s.f_min_hz, s.f_max_hz));
                let keep = data.retain_band(lo, hi);
                let user = self.user_weights.as_ref().map(|w| {
                    w.iter()
                        .zip(&keep)
                        .filter(|(_, k)| **k)
                        .map(|(w, _)| *w)
                        .collect()
                });
                Ok((data, user))
            }
            (None, None) => Err(ModelError::parse(
                "identification",
                "there are no data to fit",
            )),
        }
    }

    /// Selects, weights and fits.
    pub fn fit(&self, settings: &SysidSettings) -> Result<SessionFit, ModelError> {
        let (data, user) = self.fit_samples(settings.selection.as_ref(), &settings.chirp)?;
        let weighting = settings
            .weighting
            .weighting(&data, self.estimate.as_ref(), user)?;
        let fit_settings = FitSettings {
            weighting: weighting.clone(),
            ..settings.fit.clone()
        };
        let start = Instant::now();
        let result = fit(&data, &fit_settings)?;
        let fit_ms = start.elapsed().as_secs_f64() * 1e3;
        let fitted: Vec<Complex64> = result.model.poles.iter().map(|p| (*p).into()).collect();
        let truth_poles = self.truth.as_ref().and_then(|t| t.poles().ok());
        let pole_matches = fitted
            .iter()
            .map(|p| {
                let near = truth_poles.as_ref().and_then(|tp| {
                    tp.iter()
                        .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
                        .map(|t| (*t, (t - p).norm() / t.norm().max(1.0)))
                });
                (*p, near)
            })
            .collect();
        let worst_pole_error = truth_poles.map(|tp| {
            tp.iter()
                .map(|t| {
                    fitted
                        .iter()
                        .map(|p| (p - t).norm())
                        .fold(f64::INFINITY, f64::min)
                        / t.norm().max(1.0)
                })
                .fold(0.0, f64::max)
        });
        Ok(SessionFit {
            data,
            weighting,
            settings: fit_settings,
            result,
            pole_matches,
            worst_pole_error,
            fit_ms,
        })
    }

    /// The model-order aid on a fit's samples and weighting: error against 1..=`max_poles` poles.
    pub fn order_scan(fit: &SessionFit, max_poles: usize) -> Vec<OrderPoint> {
        order_scan(&fit.data, &fit.settings, max_poles)
    }

    /// The frequency band the data span [Hz] (positive frequencies), for drawing.
    pub fn band_hz(&self) -> (f64, f64) {
        let f: &[f64] = match (&self.estimate, &self.response) {
            (_, Some(d)) => &d.frequency_hz,
            (Some(e), None) => &e.frequency_hz,
            _ => &[1.0, 10.0],
        };
        let lo = f
            .iter()
            .copied()
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let hi = f.iter().copied().fold(0.0, f64::max);
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (0.1, 100.0)
        }
    }
}

/// The report of one fit: the one JSON shape the CLI prints and the app exports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// Poles [rad/s], conjugates included.
    pub poles: Vec<ComplexValue>,
    /// One residue per pole.
    pub residues: Vec<ComplexValue>,
    /// Constant term.
    pub d: f64,
    /// Proportional term.
    pub e: f64,
    /// `sqrt(mean(|fit - data|^2 / |data|^2))`.
    pub rms_error: f64,
    /// The weighted RMS error the least squares minimised.
    pub weighted_rms_error: f64,
    /// Pole-relocation iterations.
    pub iterations: usize,
    /// Whether the poles stopped moving.
    pub converged: bool,
    /// The relative RMS error after each iteration.
    pub error_history: Vec<f64>,
    /// Wall time of the fit [ms].
    pub elapsed_ms: f64,
    /// Samples fitted.
    pub samples: usize,
    /// `records` (an estimate, simulated or measured) or `response`.
    pub input: &'static str,
    /// `uniform`, `relative`, `sqrt` or `user` (per-sample weights, coherence ones included).
    pub weight: &'static str,
    /// `fitted` or `prescribed`.
    pub origin_pole: &'static str,
    /// A real block-diagonal state space of the model.
    pub state_space: RealStateSpace,
    /// The model as a polynomial ratio.
    pub transfer_function: TransferFunction,
    /// The polynomial ratio in the layout of Table III.
    pub table_iii_layout: TableLayout,
    /// The model-order aid, when it was run.
    pub order_scan: Option<Vec<OrderPoint>>,
    /// The worst relative pole error against Table III, when the data were simulated from it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_pole_error_vs_table_iii: Option<f64>,
}

impl FitReport {
    /// The report of a session's fit, with the order scan if one was run.
    pub fn new(session: &Session, fit: &SessionFit, scan: Option<&[OrderPoint]>) -> Self {
        let m: &RationalModel = &fit.result.model;
        Self {
            poles: m.poles.clone(),
            residues: m.residues.clone(),
            d: m.d,
            e: m.e,
            rms_error: fit.result.rms_error,
            weighted_rms_error: fit.result.weighted_rms_error,
            iterations: fit.result.iterations,
            converged: fit.result.converged,
            error_history: fit.result.error_history.clone(),
            elapsed_ms: fit.fit_ms,
            samples: fit.data.frequency_hz.len(),
            input: match session.source {
                DataSource::Simulated | DataSource::Records => "records",
                DataSource::Response => "response",
            },
            weight: match &fit.weighting {
                Weighting::Uniform => "uniform",
                Weighting::Relative => "relative",
                Weighting::RelativeSqrt => "sqrt",
                Weighting::User(_) => "user",
            },
            origin_pole: match fit.settings.origin {
                OriginPole::Fitted => "fitted",
                OriginPole::Prescribed => "prescribed",
            },
            state_space: m.state_space(),
            transfer_function: m.transfer_function(),
            table_iii_layout: m.table_layout(),
            order_scan: scan.map(<[OrderPoint]>::to_vec),
            worst_pole_error_vs_table_iii: fit.worst_pole_error,
        }
    }

    /// Pretty JSON with the keys in alphabetical order (the layout `stewart fit --json` prints).
    pub fn to_json(&self) -> String {
        serde_json::to_value(self)
            .and_then(|v| serde_json::to_string_pretty(&v))
            .unwrap_or_default()
    }
}
