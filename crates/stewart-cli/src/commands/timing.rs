//! `stewart timing` (hidden): the simulator timed in-process, for the benchmark comparison script.

use clap::Args;
use serde_json::json;
use stewart_model::InputSignal;
use stewart_model::scenario::Scenario;
use stewart_model::simulation::{EnergyTracking, SimulationSettings, Simulator, TimeSeries};

use crate::error::CliError;
use crate::output;

/// Arguments of `stewart timing`.
#[derive(Debug, Args)]
pub struct TimingArgs {
    /// Number of steps.
    #[arg(long)]
    steps: usize,
    /// Repetitions; the median is reported.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
}

/// Times stored, reused and streamed runs of a 1 kN step at dt = 1e-5 s.
pub fn run(a: &TimingArgs) -> Result<(), CliError> {
    let (steps, repeats) = (a.steps, a.repeats);
    if steps == 0 || steps > 10_000_000 || repeats == 0 || repeats > 1000 {
        return Err(CliError::Usage(
            "--steps must be 1..=1e7 and --repeats 1..=1000".to_owned(),
        ));
    }
    let scenario = Scenario::default();
    #[allow(clippy::cast_precision_loss)]
    let settings = SimulationSettings {
        t_end_s: steps as f64 * 1e-5,
        dt_s: 1e-5,
    };
    let input = InputSignal::Step {
        amplitude_n: 1000.0,
    };
    let mut stored = Vec::with_capacity(repeats);
    let mut reused = Vec::with_capacity(repeats);
    let mut streamed = Vec::with_capacity(repeats);
    let mut buffers = TimeSeries::default();
    let mut checksum = 0.0;
    let p = &scenario.parameters;
    for _ in 0..repeats {
        // Stored: every state at every sample kept in memory, as lsim returns it.
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        let series = sim.run_collect()?;
        stored.push(start.elapsed().as_secs_f64());
        checksum += series.x_m[2].last().copied().unwrap_or(0.0);
        drop(series);
        // Stored into buffers kept from the previous run (what the app does on every edit).
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        sim.run_into(&mut buffers)?;
        reused.push(start.elapsed().as_secs_f64());
        checksum += buffers.x_m[1].last().copied().unwrap_or(0.0);
        // Streamed: each sample handed to a consumer (as the CLI writes CSV), nothing stored.
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        let mut peak = 0.0_f64;
        sim.run(|s| peak = peak.max(s.x_m[2].abs()))?;
        streamed.push(start.elapsed().as_secs_f64());
        checksum += peak;
    }
    stored.sort_by(f64::total_cmp);
    reused.sort_by(f64::total_cmp);
    streamed.sort_by(f64::total_cmp);
    output::print_json(&json!({
        "steps": steps,
        "median_s": stored[stored.len() / 2],
        "median_reused_s": reused[reused.len() / 2],
        "median_streamed_s": streamed[streamed.len() / 2],
        "checksum": checksum,
    }))
}
