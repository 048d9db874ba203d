//! The energy totals mode (`EnergyTracking::Totals`, what `stewart simulate --format summary` uses)
//! against the per-sample quadratic forms and against a Simpson quadrature of c1 v1^2 and Fa v1.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use stewart_model::simulation::{
    EnergyTotals, EnergyTracking, InitialConditions, SimulationSettings, Simulator,
};
use stewart_model::{InputSignal, Parameters};

fn inputs() -> Vec<InputSignal> {
    vec![
        InputSignal::Step {
            amplitude_n: 1000.0,
        },
        InputSignal::Impulse { impulse_n_s: 5.0 },
        InputSignal::Ramp {
            rate_n_per_s: 2000.0,
        },
        InputSignal::Sine {
            amplitude_n: 500.0,
            frequency_hz: 208.0,
        },
        // The switch at 12.34 ms falls inside a step: a partial step with its own operator.
        InputSignal::Pulse {
            peak_n: 3000.0,
            duration_s: 0.01234,
        },
        InputSignal::Chirp {
            amplitude_n: 100.0,
            f0_hz: 1.0,
            f1_hz: 300.0,
            duration_s: 0.3,
            sweep: Default::default(),
        },
        InputSignal::Table {
            t_s: vec![0.0, 0.1, 0.2],
            fa_n: vec![0.0, 1000.0, -500.0],
        },
    ]
}

fn run(input: &InputSignal, settings: &SimulationSettings, mode: EnergyTracking) -> EnergyTotals {
    let p = Parameters::paper();
    let ic = InitialConditions {
        x_m: [1e-5, 0.0, 0.0],
        v_m_per_s: [0.0, 0.0, 1e-3],
    };
    let sim = Simulator::new(&p, input, &ic, settings, mode).unwrap();
    let mut last = (0.0, 0.0);
    let totals = sim
        .run_with_totals(|s| last = (s.dissipated_j, s.work_j))
        .unwrap();
    if mode == EnergyTracking::On {
        // In this mode the totals are the last sample's running values.
        assert_eq!((totals.dissipated_j, totals.work_j), last);
    }
    totals
}

#[test]
fn totals_equal_the_per_sample_integrals_for_every_input() {
    // t_end not a multiple of dt: the last step is a short one with its own operator.
    let settings = SimulationSettings {
        t_end_s: 0.50005,
        dt_s: 1e-4,
    };
    for input in &inputs() {
        let on = run(input, &settings, EnergyTracking::On);
        let totals = run(input, &settings, EnergyTracking::Totals);
        for (what, a, b) in [
            ("dissipated", on.dissipated_j, totals.dissipated_j),
            ("work", on.work_j, totals.work_j),
        ] {
            assert!(
                (a - b).abs() <= 1e-10 * a.abs().max(1e-12),
                "{}: {what} {b:e} (totals) vs {a:e} (per sample)",
                input.kind_name()
            );
        }
        let off = run(input, &settings, EnergyTracking::Off);
        assert_eq!(off, EnergyTotals::default());
    }
}

#[test]
fn totals_match_a_simpson_quadrature_of_the_power() {
    // Independent of the Van Loan matrices: integrate c1 v1^2 and Fa v1 from samples 1e-6 s apart.
    let p = Parameters::paper();
    let input = InputSignal::Sine {
        amplitude_n: 500.0,
        frequency_hz: 20.0,
    };
    let ic = InitialConditions::default();
    let fine = SimulationSettings {
        t_end_s: 0.1,
        dt_s: 1e-6,
    };
    let sim = Simulator::new(&p, &input, &ic, &fine, EnergyTracking::Off).unwrap();
    let (mut diss, mut work) = (Vec::new(), Vec::new());
    sim.run(|s| {
        diss.push(p.c1_n_s_per_m * s.v_m_per_s[0] * s.v_m_per_s[0]);
        work.push(s.fa_n * s.v_m_per_s[0]);
    })
    .unwrap();
    let simpson = |y: &[f64], h: f64| {
        let n = y.len() - 1;
        assert!(n.is_multiple_of(2));
        let mut s = y[0] + y[n];
        for (k, v) in y.iter().enumerate().take(n).skip(1) {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * v;
        }
        s * h / 3.0
    };
    let (d_ref, w_ref) = (simpson(&diss, 1e-6), simpson(&work, 1e-6));
    let coarse = SimulationSettings {
        t_end_s: 0.1,
        dt_s: 1e-4,
    };
    let sim = Simulator::new(&p, &input, &ic, &coarse, EnergyTracking::Totals).unwrap();
    let t = sim.run_with_totals(|_| {}).unwrap();
    assert!(d_ref > 0.0 && w_ref.abs() > 0.0);
    assert!(
        (t.dissipated_j - d_ref).abs() <= 1e-7 * d_ref,
        "dissipated {:e} vs Simpson {d_ref:e}",
        t.dissipated_j
    );
    assert!(
        (t.work_j - w_ref).abs() <= 1e-7 * w_ref.abs(),
        "work {:e} vs Simpson {w_ref:e}",
        t.work_j
    );
}
