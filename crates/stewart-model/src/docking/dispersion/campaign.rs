//! The dispersion's runs and its report: every sample's unit point (and, for Sobol indices, the
//! second set and the swapped ones), one facility run and ideal docking each, on all cores
//! ([`run_dispersion`]) or a few per frame ([`DispersionJob`]), then the statistics.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::envelope::{EnvelopeJob, envelope_axes};
use super::inputs::{DispersionSettings, Group, METRICS, Sensitivity};
use super::report::{DispersionReport, Envelope, InputReport, Worst};
use super::sample::{Outcome, evaluate};
use super::{sampling, statistics};
use crate::docking::ledger::{Ledger, Pieces};
use crate::docking::settings::DockingSettings;
use crate::error::ModelError;
use crate::params::Parameters;

/// Which set of unit coordinates a run takes.
#[derive(Debug, Clone, Copy)]
enum Run {
    /// Base sample i.
    A(usize),
    /// Sobol: the second set.
    B(usize),
    /// Sobol: A with group g's coordinates from B.
    Ab(usize, usize),
}

/// The runs a dispersion makes, in order: A, then (Sobol indices) B and each group's AB.
#[derive(Debug, Clone)]
struct Plan {
    groups: Vec<Group>,
    dims: usize,
    runs: Vec<Run>,
}

impl Plan {
    fn new(disp: &DispersionSettings) -> Self {
        let groups = disp.groups();
        let dims = disp.dimensions();
        let n = disp.samples;
        let mut runs: Vec<Run> = (0..n).map(Run::A).collect();
        if disp.sensitivity == Sensitivity::Sobol {
            runs.extend((0..n).map(Run::B));
            for g in 0..groups.len() {
                runs.extend((0..n).map(|i| Run::Ab(g, i)));
            }
        }
        Self { groups, dims, runs }
    }

    /// The inputs of run `k`.
    fn values(&self, disp: &DispersionSettings, k: usize) -> Vec<(String, f64)> {
        let unit = |i: usize, d: usize| sampling::unit(disp.sampling, disp.seed, i, d);
        let dims = self.dims;
        match self.runs[k] {
            Run::A(i) => disp.values(|d| unit(i, d)),
            Run::B(i) => disp.values(|d| unit(i, dims + d)),
            Run::Ab(g, i) => disp.values(|d| {
                if self.groups[g].dims.contains(&d) {
                    unit(i, dims + d)
                } else {
                    unit(i, d)
                }
            }),
        }
    }
}

/// One run, its error naming the inputs it was given.
fn run_one(
    params: &Parameters,
    settings: &DockingSettings,
    disp: &DispersionSettings,
    values: &[(String, f64)],
) -> Result<Outcome, ModelError> {
    evaluate(params, settings, values, disp.stability).map_err(|e| {
        // A drawn value outside a setting's range: say which input, which value and the range.
        if let ModelError::OutOfRange { field, allowed, .. } = &e
            && let Some((name, value)) = values.iter().find(|(k, _)| k == field)
        {
            return ModelError::Parse {
                what: format!("--vary {name}"),
                message: format!(
                    "the dispersion drew {name} = {value:.6e}, outside its range ({allowed}); \
                     bound its distribution (uniform:LO:HI, or truncnormal:MEAN:SD:LO:HI)"
                ),
            };
        }
        let at: Vec<String> = values.iter().map(|(k, v)| format!("{k}={v:.6e}")).collect();
        ModelError::Numerical(format!("the run at {}: {e}", at.join(", ")))
    })
}

fn check(
    params: &Parameters,
    settings: &DockingSettings,
    disp: &DispersionSettings,
) -> Result<(), ModelError> {
    params.validate()?;
    settings.validate()?;
    disp.validate()?;
    if let Some(c) = &disp.calibrated {
        c.check_model(params)?;
    }
    Ok(())
}

/// Runs `f` over `0..n` (all cores natively), in order, calling `progress(done, n)` now and then.
fn parallel_map<T: Send>(
    n: usize,
    f: impl Fn(usize) -> Result<T, ModelError> + Sync,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<T>, ModelError> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let step = (n / 100).max(1);
    let tick = |r: Result<T, ModelError>| {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if k.is_multiple_of(step) || k == n {
            progress(k, n);
        }
        r
    };
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(|i| tick(f(i))).collect()
    }
    #[cfg(target_arch = "wasm32")]
    {
        (0..n).map(|i| tick(f(i))).collect()
    }
}

/// Runs the dispersion of `settings.facility` against the ideal docking on all cores,
/// `progress(done, all)` called as runs finish (from any thread).
pub fn run_dispersion(
    params: &Parameters,
    settings: &DockingSettings,
    disp: &DispersionSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DispersionReport, ModelError> {
    check(params, settings, disp)?;
    let plan = Plan::new(disp);
    let outcomes = parallel_map(
        plan.runs.len(),
        |k| run_one(params, settings, disp, &plan.values(disp, k)),
        progress,
    )?;
    let envelope = match &disp.envelope {
        Some(spec) => {
            let (xs, ys) = envelope_axes(disp, spec);
            let job = EnvelopeJob::new(spec, xs, ys);
            let rows = parallel_map(
                job.y.len(),
                |r| job.row(params, settings, disp, r),
                progress,
            )?;
            Some(job.into_envelope(rows))
        }
        None => None,
    };
    Ok(assemble(settings, disp, &plan, &outcomes, envelope))
}

/// One unit of a dispersion's work: a run, or (after every run) a capture envelope's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DispersionUnit {
    /// A run's outcome.
    Run(Outcome),
    /// An envelope row: capture per cell and the boundary points.
    Row(Vec<bool>, Vec<[f64; 2]>),
}

/// A dispersion computed a few units at a time (the app spreads it over frames), or in pieces
/// that run elsewhere and come back in any order; the same report either way.
#[derive(Debug, Clone)]
pub struct DispersionJob {
    params: Parameters,
    settings: DockingSettings,
    disp: DispersionSettings,
    plan: Plan,
    envelope: Option<EnvelopeJob>,
    /// Units: the runs, then the envelope's rows.
    ledger: Ledger,
    units: Vec<Option<DispersionUnit>>,
}

impl DispersionJob {
    /// Validates everything and prepares the runs.
    pub fn new(
        params: &Parameters,
        settings: &DockingSettings,
        disp: &DispersionSettings,
    ) -> Result<Self, ModelError> {
        check(params, settings, disp)?;
        let plan = Plan::new(disp);
        let envelope = disp.envelope.as_ref().map(|spec| {
            let (xs, ys) = envelope_axes(disp, spec);
            EnvelopeJob::new(spec, xs, ys)
        });
        let total = plan.runs.len() + envelope.as_ref().map_or(0, |e| e.y.len());
        Ok(Self {
            params: *params,
            settings: *settings,
            disp: disp.clone(),
            plan,
            envelope,
            ledger: Ledger::new(total),
            units: vec![None; total],
        })
    }

    /// The report, once every unit is done.
    pub fn report(&self) -> Option<DispersionReport> {
        if !self.ledger.complete() {
            return None;
        }
        let runs = self.plan.runs.len();
        let mut outcomes = Vec::with_capacity(runs);
        let mut rows = Vec::new();
        for u in &self.units {
            match u {
                Some(DispersionUnit::Run(o)) => outcomes.push(*o),
                Some(DispersionUnit::Row(c, b)) => rows.push((c.clone(), b.clone())),
                None => return None,
            }
        }
        let envelope = self.envelope.clone().map(|e| e.into_envelope(rows));
        Some(assemble(
            &self.settings,
            &self.disp,
            &self.plan,
            &outcomes,
            envelope,
        ))
    }
}

/// Units: the runs, then the envelope's rows.
impl Pieces for DispersionJob {
    type Unit = DispersionUnit;

    fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    fn ledger_mut(&mut self) -> &mut Ledger {
        &mut self.ledger
    }

    /// Computes the units in `range` without putting them in.
    fn compute(
        &mut self,
        range: std::ops::Range<usize>,
    ) -> Result<Vec<DispersionUnit>, ModelError> {
        let runs = self.plan.runs.len();
        if range.start > range.end || range.end > self.units.len() {
            return Err(ModelError::parse(
                "piece",
                format!(
                    "units {}..{} are not in this dispersion of {}",
                    range.start,
                    range.end,
                    self.units.len()
                ),
            ));
        }
        range
            .map(|k| {
                if k < runs {
                    let values = self.plan.values(&self.disp, k);
                    run_one(&self.params, &self.settings, &self.disp, &values)
                        .map(DispersionUnit::Run)
                } else {
                    let env = self.envelope.as_ref().ok_or_else(|| {
                        ModelError::Numerical("an envelope row without an envelope".to_owned())
                    })?;
                    let (cells, boundary) =
                        env.row(&self.params, &self.settings, &self.disp, k - runs)?;
                    Ok(DispersionUnit::Row(cells, boundary))
                }
            })
            .collect()
    }

    /// Puts computed units in from index `start` (units already in are left as they are);
    /// refuses a unit of the wrong kind for its place.
    fn accept(&mut self, start: usize, units: &[DispersionUnit]) -> Result<(), ModelError> {
        let runs = self.plan.runs.len();
        let end = start + units.len();
        if end > self.units.len()
            || units
                .iter()
                .enumerate()
                .any(|(i, u)| matches!(u, DispersionUnit::Run(_)) != (start + i < runs))
        {
            return Err(ModelError::parse(
                "piece",
                format!("units {start}..{end} do not fit this dispersion"),
            ));
        }
        for k in self.ledger.mark(start..end)? {
            self.units[k] = Some(units[k - start].clone());
        }
        Ok(())
    }
}

/// The report from every run's outcome.
fn assemble(
    settings: &DockingSettings,
    disp: &DispersionSettings,
    plan: &Plan,
    outcomes: &[Outcome],
    envelope: Option<Envelope>,
) -> DispersionReport {
    let n = disp.samples;
    let groups = &plan.groups;
    let base = &outcomes[..n];
    let base_values: Vec<Vec<(String, f64)>> = (0..n).map(|i| plan.values(disp, i)).collect();
    // Inputs.
    let mut inputs = BTreeMap::new();
    if let Some(first) = base_values.first() {
        for (k, (name, _)) in first.iter().enumerate() {
            let xs: Vec<f64> = base_values.iter().map(|v| v[k].1).collect();
            let s = statistics::summarize(&xs);
            let distribution = disp
                .inputs
                .iter()
                .find(|i| i.name == *name)
                .map_or_else(|| "calibrated".to_owned(), |i| i.distribution.spec());
            inputs.insert(
                name.clone(),
                InputReport {
                    distribution,
                    sample_mean: s.as_ref().map_or(f64::NAN, |s| s.mean),
                    sample_sd: s.as_ref().map_or(f64::NAN, |s| s.sd),
                },
            );
        }
    }
    // Metrics.
    let mut metrics = BTreeMap::new();
    for m in METRICS {
        let vals: Vec<f64> = base.iter().filter_map(|o| o.metric(m)).collect();
        if let Some(s) = statistics::summarize(&vals) {
            metrics.insert(m.to_owned(), s);
        }
    }
    let firsts: Vec<f64> = base.iter().filter_map(|o| o.first_contact_s).collect();
    let captured = base.iter().filter(|o| o.captured).count();
    let stable_probability = disp
        .stability
        .then(|| statistics::wilson(base.iter().filter(|o| o.stable == Some(true)).count(), n));
    // Sensitivities.
    let mut sensitivity = BTreeMap::new();
    let sensitivity_method = match disp.sensitivity {
        Sensitivity::RankCorrelation => {
            let names: Vec<&String> = base_values
                .first()
                .map(|v| v.iter().map(|(k, _)| k).collect())
                .unwrap_or_default();
            for m in METRICS {
                let mut per = BTreeMap::new();
                for (k, name) in names.iter().enumerate() {
                    let (xs, ys): (Vec<f64>, Vec<f64>) = base
                        .iter()
                        .zip(&base_values)
                        .filter_map(|(o, v)| o.metric(m).map(|y| (v[k].1, y)))
                        .unzip();
                    per.insert((*name).clone(), statistics::spearman_estimate(&xs, &ys));
                }
                sensitivity.insert(m.to_owned(), per);
            }
            "spearman rank correlation of each input with each metric, from the samples, with \
             Fisher's 95 % interval"
                .to_owned()
        }
        Sensitivity::Sobol => {
            for (mi, m) in METRICS.iter().enumerate() {
                // The rows where the metric is defined in A, B and every group's AB.
                let (mut fa, mut fb) = (Vec::new(), Vec::new());
                let mut fab: Vec<Vec<f64>> = vec![Vec::new(); groups.len()];
                for i in 0..n {
                    let ab: Option<Vec<f64>> = (0..groups.len())
                        .map(|g| outcomes[(2 + g) * n + i].metric(m))
                        .collect();
                    if let (Some(a), Some(b), Some(ab)) =
                        (outcomes[i].metric(m), outcomes[n + i].metric(m), ab)
                    {
                        fa.push(a);
                        fb.push(b);
                        for (g, v) in ab.into_iter().enumerate() {
                            fab[g].push(v);
                        }
                    }
                }
                #[allow(clippy::cast_possible_truncation)]
                let seed = disp.seed ^ (0x9e37_79b9_u64.wrapping_mul(mi as u64 + 1));
                let indices = statistics::sobol_indices(&fa, &fb, &fab, seed);
                let per: BTreeMap<String, statistics::InputSensitivity> = groups
                    .iter()
                    .zip(indices)
                    .map(|(group, s)| (group.name.clone(), s))
                    .collect();
                sensitivity.insert((*m).to_owned(), per);
            }
            format!(
                "first-order (centred, Saltelli et al. 2010) and total (Jansen 1999) Sobol indices by pick-freeze with bootstrap 95 % intervals, {} runs: {} samples times {} groups + 2",
                plan.runs.len(),
                n,
                groups.len()
            )
        }
    };
    // The worst case.
    let key = |v: f64| {
        if disp.worst_metric == "restitution_error" {
            v.abs()
        } else {
            v
        }
    };
    let worst = base
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.metric(&disp.worst_metric).map(|v| (i, v)))
        .max_by(|a, b| key(a.1).total_cmp(&key(b.1)))
        .map(|(i, value)| {
            let inputs: BTreeMap<String, f64> = base_values[i].iter().cloned().collect();
            Worst {
                metric: disp.worst_metric.clone(),
                value,
                index: i,
                set: inputs.iter().map(|(k, v)| format!("{k}={v:e}")).collect(),
                inputs,
            }
        });
    DispersionReport {
        samples: n,
        sampling: disp.sampling,
        seed: disp.seed,
        facility: settings.facility,
        runs: plan.runs.len() + envelope.as_ref().map_or(0, |e| e.x.len() * e.y.len()),
        inputs,
        metrics,
        first_contact_s: statistics::summarize(&firsts),
        capture_probability: statistics::wilson(captured, n),
        stable_probability,
        sensitivity,
        sensitivity_method,
        worst,
        envelope,
        settings: disp.clone(),
    }
}
