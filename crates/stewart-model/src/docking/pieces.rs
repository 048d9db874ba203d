//! A docking map or dispersion cut into pieces that run anywhere (a browser worker, another
//! thread) and come back in any order: the job as data ([`WorkSpec`]), a piece's request and
//! reply as JSON, and the worker's side that answers them ([`PieceWorker`]).

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::dispersion::{DispersionJob, DispersionSettings, DispersionUnit};
use super::ledger::Pieces as _;
use super::map::{MapAxis, MapCell, MapJob};
use super::settings::DockingSettings;
use crate::error::ModelError;
use crate::params::Parameters;

/// What a job computes, as data a worker can rebuild it from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WorkSpec {
    /// A docking map ([`MapJob`]).
    Map {
        /// The model.
        parameters: Parameters,
        /// The docking settings.
        settings: DockingSettings,
        /// The x axis.
        x: MapAxis,
        /// The y axis.
        y: MapAxis,
    },
    /// A dispersion ([`DispersionJob`]).
    Dispersion {
        /// The model.
        parameters: Parameters,
        /// The docking settings.
        settings: DockingSettings,
        /// What varies and how.
        dispersion: Box<DispersionSettings>,
    },
}

/// A job that can be cut into pieces.
#[derive(Debug, Clone)]
pub enum PiecedJob {
    /// A docking map.
    Map(MapJob),
    /// A dispersion.
    Dispersion(DispersionJob),
}

impl WorkSpec {
    /// Validates the description and builds its job.
    pub fn job(&self) -> Result<PiecedJob, ModelError> {
        Ok(match self {
            Self::Map {
                parameters,
                settings,
                x,
                y,
            } => PiecedJob::Map(MapJob::new(parameters, settings, x, y)?),
            Self::Dispersion {
                parameters,
                settings,
                dispersion,
            } => PiecedJob::Dispersion(DispersionJob::new(parameters, settings, dispersion)?),
        })
    }
}

/// A piece's results, unit by unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PieceResult {
    /// Map cells, in row-major order.
    Map(Vec<MapCell>),
    /// Dispersion runs and envelope rows.
    Dispersion(Vec<DispersionUnit>),
}

impl PiecedJob {
    /// Computes the units in `range` (a worker's part).
    pub fn compute(&mut self, range: Range<usize>) -> Result<PieceResult, ModelError> {
        Ok(match self {
            Self::Map(j) => PieceResult::Map(j.compute(range)?),
            Self::Dispersion(j) => PieceResult::Dispersion(j.compute(range)?),
        })
    }

    /// Puts a piece's results in, starting at unit `start`.
    pub fn accept(&mut self, start: usize, result: &PieceResult) -> Result<(), ModelError> {
        match (self, result) {
            (Self::Map(j), PieceResult::Map(cells)) => j.accept(start, cells),
            (Self::Dispersion(j), PieceResult::Dispersion(units)) => j.accept(start, units),
            _ => Err(ModelError::parse(
                "piece",
                "the reply is for another kind of job".to_owned(),
            )),
        }
    }
}

/// One piece to compute: units `start..end` of job `job` (the id the sender gave it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PieceRequest {
    /// The sender's id for the job (a worker keeps the job it built for the last id).
    pub job: u64,
    /// What the job computes.
    pub spec: WorkSpec,
    /// The first unit.
    pub start: usize,
    /// One past the last unit.
    pub end: usize,
}

/// A piece's answer: its results, or why it could not be computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PieceReply {
    /// The request's job id.
    pub job: u64,
    /// The request's first unit.
    pub start: usize,
    /// The request's end.
    pub end: usize,
    /// The results, or the error's sentence.
    pub result: Result<PieceResult, String>,
}

/// The worker's side: answers requests, keeping the last job it built (a map's cache of free
/// loop verdicts carries over from piece to piece).
#[derive(Debug, Default)]
pub struct PieceWorker {
    job: Option<(u64, WorkSpec, PiecedJob)>,
}

impl PieceWorker {
    /// Answers one request's JSON with its reply's JSON; never fails (a request that cannot
    /// be read gets a reply with job id `u64::MAX` and the reason).
    pub fn answer(&mut self, request: &str) -> String {
        let reply = match serde_json::from_str::<PieceRequest>(request) {
            Ok(r) => PieceReply {
                job: r.job,
                start: r.start,
                end: r.end,
                result: self.compute(&r).map_err(|e| e.to_string()),
            },
            Err(e) => PieceReply {
                job: u64::MAX,
                start: 0,
                end: 0,
                result: Err(format!("the piece's request could not be read: {e}")),
            },
        };
        // Nothing in a reply fails to serialize; an empty reply would be read as a failed piece.
        serde_json::to_string(&reply).unwrap_or_default()
    }

    fn compute(&mut self, r: &PieceRequest) -> Result<PieceResult, ModelError> {
        let reuse = matches!(&self.job, Some((id, spec, _)) if *id == r.job && *spec == r.spec);
        if !reuse {
            self.job = Some((r.job, r.spec.clone(), r.spec.job()?));
        }
        let Some((_, _, job)) = &mut self.job else {
            return Err(ModelError::Numerical("no job".to_owned()));
        };
        job.compute(r.start..r.end)
    }
}
