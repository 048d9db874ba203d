//! criterion benchmarks: simulation (1e4, 1e5, 1e6 steps), modal analysis, FRF (1e3, 1e5 frequencies),
//! a 1000-point k4 sweep, what the app recomputes on each slider move, and the identification
//! pipeline (chirp test, Welch H1, vector fit), the docking test (one platform run, a 41 x 31 map), and
//! the calibration (c1 and k4 from 2,000 samples of two channels).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use stewart_model::frf::{FrequencyGrid, FrequencyResponse};
use stewart_model::modal::ModalAnalysis;
use stewart_model::simulation::{EnergyTracking, InitialConditions, SimulationSettings, Simulator};
use stewart_model::sweep::{Spacing, Sweep};
use stewart_model::{InputSignal, ParamName, Parameters};

fn simulation(c: &mut Criterion) {
    let p = Parameters::paper();
    let input = InputSignal::Step {
        amplitude_n: 1000.0,
    };
    let mut g = c.benchmark_group("simulate_step");
    g.sample_size(10);
    for steps in [10_000usize, 100_000, 1_000_000] {
        #[allow(clippy::cast_precision_loss)]
        let settings = SimulationSettings {
            t_end_s: steps as f64 * 1e-5,
            dt_s: 1e-5,
        };
        g.bench_with_input(BenchmarkId::new("stored", steps), &settings, |b, s| {
            b.iter(|| {
                let sim = Simulator::new(
                    &p,
                    &input,
                    &InitialConditions::default(),
                    s,
                    EnergyTracking::Off,
                )
                .unwrap();
                black_box(sim.run_collect().unwrap())
            });
        });
        g.bench_with_input(
            BenchmarkId::new("stored_with_energy", steps),
            &settings,
            |b, s| {
                b.iter(|| {
                    let sim = Simulator::new(
                        &p,
                        &input,
                        &InitialConditions::default(),
                        s,
                        EnergyTracking::On,
                    )
                    .unwrap();
                    black_box(sim.run_collect().unwrap())
                });
            },
        );
    }
    g.finish();
}

fn modal(c: &mut Criterion) {
    let p = Parameters::paper();
    c.bench_function("modal_analysis", |b| {
        b.iter(|| black_box(ModalAnalysis::new(black_box(&p)).unwrap()))
    });
}

fn frf(c: &mut Criterion) {
    let p = Parameters::paper();
    let mut g = c.benchmark_group("frf");
    for points in [1_000usize, 100_000] {
        let grid = FrequencyGrid::Log {
            f_min_hz: 0.1,
            f_max_hz: 1e4,
            points,
        };
        g.bench_with_input(BenchmarkId::new("log_grid", points), &grid, |b, grid| {
            b.iter(|| black_box(FrequencyResponse::on_grid(&p, grid).unwrap()));
        });
    }
    g.finish();
}

fn sweep(c: &mut Criterion) {
    let p = Parameters::paper();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("k4_1000_points", |b| {
        b.iter(|| {
            black_box(Sweep::new(&p, ParamName::K4, 1e3, 1e7, 1000, Spacing::Logarithmic).unwrap())
        });
    });
    g.finish();
}

/// What the app recomputes on a slider move: modal analysis, FRF at 1000 frequencies, 20,000 steps.
fn slider_move(c: &mut Criterion) {
    let p = Parameters::paper();
    let input = InputSignal::Step {
        amplitude_n: 1000.0,
    };
    let settings = SimulationSettings {
        t_end_s: 2.0,
        dt_s: 1e-4,
    };
    let grid = FrequencyGrid::Log {
        f_min_hz: 0.1,
        f_max_hz: 1e4,
        points: 1000,
    };
    c.bench_function("slider_move_recompute", |b| {
        b.iter(|| {
            let m = ModalAnalysis::new(&p).unwrap();
            let r = FrequencyResponse::on_grid(&p, &grid).unwrap();
            let sim = Simulator::new(
                &p,
                &input,
                &InitialConditions::default(),
                &settings,
                EnergyTracking::On,
            )
            .unwrap();
            black_box((m, r, sim.run_collect().unwrap()))
        });
    });
}

fn sysid(c: &mut Criterion) {
    use stewart_model::motor::TransferFunction;
    use stewart_model::sysid::chirp::ChirpTest;
    use stewart_model::sysid::vectfit::{FitData, FitSettings, fit};
    use stewart_model::sysid::welch::{WelchSettings, estimate_h1};
    let plant = TransferFunction::table_iii();
    let f: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-2.0 + 5.0 * f64::from(i) / 399.0))
        .collect();
    let data = FitData {
        response: plant.frequency_response(&f),
        frequency_hz: f,
    };
    let mut g = c.benchmark_group("sysid");
    g.sample_size(10);
    g.bench_function("vector_fit_table_iii_400_samples_4_poles", |b| {
        b.iter(|| fit(black_box(&data), &FitSettings::default()))
    });
    let records = ChirpTest::default().run(&plant).expect("chirp");
    g.bench_function("chirp_test_240k_samples", |b| {
        b.iter(|| ChirpTest::default().run(black_box(&plant)))
    });
    g.bench_function("welch_h1_240k_samples", |b| {
        b.iter(|| estimate_h1(black_box(&records), &WelchSettings::default()))
    });
    g.finish();
}

/// One `platform` docking run of 2 s at 1 kHz (metrics only, and with a 1 ms time series), the
/// loop's verdicts (every configuration with the delay scans; one configuration at one delay),
/// and 41 x 31 maps (delay x contact stiffness), at the defaults and at the settings the
/// defaults were before this release (gap 2 mm, uncompensated sensor), to compare with it.
fn docking(c: &mut Criterion) {
    use stewart_model::docking::{
        Compensator, DockingSettings, Facility, MapAxis, MapJob, Pieces, docking_map,
        loop_stability, loop_stable, run_facility,
    };
    let p = Parameters::paper();
    let s = DockingSettings::default();
    let before = DockingSettings {
        gap_m: 0.002,
        sensor_compensation: false,
        ..s
    };
    let mut g = c.benchmark_group("docking");
    g.sample_size(10);
    g.bench_function("platform_run_2s_1khz", |b| {
        b.iter(|| black_box(run_facility(&p, &s, Facility::Platform, None).unwrap()))
    });
    g.bench_function("platform_run_2s_1khz_series_1ms", |b| {
        b.iter(|| black_box(run_facility(&p, &s, Facility::Platform, Some(1e-3)).unwrap()))
    });
    // Each compensator on the same run.
    for compensator in Compensator::ALL {
        let sc = DockingSettings { compensator, ..s };
        g.bench_function(format!("platform_run_2s_1khz_{compensator}"), |b| {
            b.iter(|| black_box(run_facility(&p, &sc, Facility::Platform, None).unwrap()))
        });
    }
    g.bench_function("platform_run_2s_1khz_previous_defaults", |b| {
        b.iter(|| black_box(run_facility(&p, &before, Facility::Platform, None).unwrap()))
    });
    g.bench_function("loop_stability_platform", |b| {
        b.iter(|| black_box(loop_stability(&p, &s).unwrap()))
    });
    g.bench_function("loop_stable_platform_one_delay", |b| {
        b.iter(|| black_box(loop_stable(&p, &s).unwrap()))
    });
    let x = MapAxis::parse("delay_s=0:0.02:41").unwrap();
    let y = MapAxis::parse("contact_stiffness_n_per_m=1e4:1e6:31:log").unwrap();
    g.bench_function("map_41x31_platform_previous_defaults", |b| {
        b.iter(|| black_box(docking_map(&p, &before, &x, &y).unwrap()))
    });
    for facility in [Facility::Delay, Facility::Platform] {
        let sf = DockingSettings { facility, ..s };
        g.bench_function(format!("map_41x31_{facility}"), |b| {
            b.iter(|| black_box(docking_map(&p, &sf, &x, &y).unwrap()))
        });
        let predicted = DockingSettings {
            compensator: Compensator::Prediction,
            ..sf
        };
        g.bench_function(format!("map_41x31_{facility}_prediction"), |b| {
            b.iter(|| black_box(docking_map(&p, &predicted, &x, &y).unwrap()))
        });
        // The platform map with each of the other compensators (`prediction` is above).
        if facility == Facility::Platform {
            for compensator in Compensator::ALL {
                if matches!(compensator, Compensator::None | Compensator::Prediction) {
                    continue;
                }
                let sc = DockingSettings { compensator, ..sf };
                g.bench_function(format!("map_41x31_platform_{compensator}"), |b| {
                    b.iter(|| black_box(docking_map(&p, &sc, &x, &y).unwrap()))
                });
            }
        }
        g.bench_function(format!("map_41x31_{facility}_one_thread"), |b| {
            b.iter(|| {
                let mut job = MapJob::new(&p, &sf, &x, &y).unwrap();
                job.advance(usize::MAX).unwrap();
                black_box(job.into_map())
            })
        });
    }
    g.finish();
}

/// Calibrating c1 and k4 from 2,000 samples of two channels (x1, a1; a chirp, 2 % noise), with
/// one model run (outputs and sensitivities) as the baseline of the ratio.
fn calibration(c: &mut Criterion) {
    use stewart_model::calibrate::synth::{Experiment, TestForce, synthesize_time};
    use stewart_model::calibrate::{CalibrationSettings, Measurement, calibrate, model};
    let mut truth = Parameters::paper();
    truth.c1_n_s_per_m = 2.2e4;
    truth.k4_n_per_m = 6.1e4;
    let exp = Experiment {
        force: TestForce::Signal {
            signal: InputSignal::Chirp {
                amplitude_n: 1000.0,
                f0_hz: 1.0,
                f1_hz: 30.0,
                duration_s: 1.6,
                sweep: Default::default(),
            },
        },
        t_end_s: 1.999,
        noise_fraction: 0.02,
        ..Experiment::default()
    };
    let (record, _) = synthesize_time(&truth, &exp).unwrap();
    let data = Measurement::Time(record.clone());
    let start = Parameters::paper();
    let free = vec![ParamName::C1, ParamName::K4];
    let settings = CalibrationSettings {
        free: free.clone(),
        ..CalibrationSettings::default()
    };
    let mut g = c.benchmark_group("calibration");
    g.bench_function("model_run_with_sensitivities_2000x2", |b| {
        b.iter(|| black_box(model::predict_time(&start, &record, &free, true).unwrap()))
    });
    g.bench_function("least_squares_c1_k4_2000x2", |b| {
        b.iter(|| black_box(calibrate(&start, &data, &settings).unwrap()))
    });
    // The same with a 50 Hz hum in a1 (ten times the noise): the model check rejects and names
    // the peak, and the fit is redone with a mode there (`calibrate/missing_mode.rs`).
    let mut hummed = record.clone();
    let a1 = &mut hummed.channels[1].1;
    let spread = a1.iter().map(|v| v * v).sum::<f64>().sqrt() / (a1.len() as f64).sqrt();
    for (t, v) in hummed.t_s.iter().zip(a1.iter_mut()) {
        *v += 0.2 * spread * (std::f64::consts::TAU * 50.0 * t).sin();
    }
    let hummed = Measurement::Time(hummed);
    let report = calibrate(&start, &hummed, &settings).unwrap();
    assert!(
        report.missing_mode.is_some(),
        "the hum must start the refit"
    );
    g.bench_function("least_squares_c1_k4_2000x2_hum_refit", |b| {
        b.iter(|| black_box(calibrate(&start, &hummed, &settings).unwrap()))
    });
    g.finish();
}

/// A dispersion of the platform facility: 10,000 samples of the IDSS closing rate and the
/// contact's stiffness and damping +-30 % (each a platform run and the ideal docking), against
/// one such run in the same session (the ratio's baseline).
fn dispersion(c: &mut Criterion) {
    use stewart_model::docking::DockingSettings;
    use stewart_model::docking::dispersion::{
        DispersionSettings, Sampling, evaluate, presets, run_dispersion,
    };
    let p = Parameters::paper();
    let s = DockingSettings::default();
    let disp = DispersionSettings {
        inputs: presets(&s),
        samples: 10_000,
        sampling: Sampling::Sobol,
        ..DispersionSettings::default()
    };
    let one = disp.sample(0);
    let mut g = c.benchmark_group("dispersion");
    g.sample_size(10);
    g.bench_function("one_platform_sample", |b| {
        b.iter(|| black_box(evaluate(&p, &s, &one, false).unwrap()))
    });
    g.bench_function("platform_10000_samples", |b| {
        b.iter(|| black_box(run_dispersion(&p, &s, &disp, &|_, _| {}).unwrap()))
    });
    g.finish();
}

criterion_group!(
    benches,
    dispersion,
    simulation,
    modal,
    frf,
    sweep,
    slider_move,
    sysid,
    docking,
    calibration
);
criterion_main!(benches);
