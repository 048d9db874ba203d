//! The shared pieces the CLI and the app both use: the identification session's band rules, the
//! one time-series CSV layout (and the layouts earlier versions wrote), saved settings that lack
//! newer fields.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use stewart_model::input::InputSignal;
use stewart_model::motor::TransferFunction;
use stewart_model::scenario::Scenario;
use stewart_model::series_csv::{self, SeriesTable};
use stewart_model::simulation::simulate;
use stewart_model::sysid::chirp::{ChirpTest, CsvKind, csv_kind};
use stewart_model::sysid::vectfit::FitSettings;
use stewart_model::sysid::welch::{Selection, WelchSettings};
use stewart_model::sysid::{DataSource, Session, SysidSettings};

fn short_chirp() -> ChirpTest {
    ChirpTest {
        duration_s: 20.0,
        f0_hz: 0.2,
        f1_hz: 100.0,
        sample_rate_hz: 500.0,
        ..ChirpTest::default()
    }
}

#[test]
fn measured_records_are_not_cut_to_the_simulated_chirps_default_band() {
    // Regression: `sysid::identify` applied [5 f0, 0.75 f1] of the settings' chirp to any records.
    let chirp = short_chirp();
    let records = chirp.run(&TransferFunction::table_iii()).unwrap();
    let measured = Session::from_records(records, &WelchSettings::default()).unwrap();
    assert_eq!(measured.source, DataSource::Records);
    let lowest = measured.estimate.as_ref().unwrap().frequency_hz[4];
    let s = measured.selection(None, &chirp);
    assert_eq!(s.f_min_hz, lowest);
    assert_eq!(s.f_max_hz, f64::INFINITY);
    // The simulated test keeps its default band, as before.
    let settings = SysidSettings {
        chirp: chirp.clone(),
        ..SysidSettings::default()
    };
    let simulated = Session::simulate(&settings).unwrap();
    let s = simulated.selection(None, &chirp);
    assert_eq!(
        (s.f_min_hz, s.f_max_hz),
        (5.0 * chirp.f0_hz, 0.75 * chirp.f1_hz)
    );
    // A given band is kept, its lower edge raised to the lowest resolved bin.
    let given = Selection {
        f_min_hz: 0.0,
        f_max_hz: 50.0,
        ..Selection::default()
    };
    let s = measured.selection(Some(&given), &chirp);
    assert_eq!((s.f_min_hz, s.f_max_hz), (lowest, 50.0));
}

#[test]
fn the_time_series_csv_reads_back_and_old_layouts_still_load() {
    let s = Scenario::default();
    let series = simulate(&s.parameters, &s.input, &s.initial, &s.simulation).unwrap();
    let text = series_csv::to_csv(&s.parameters, &series);
    assert_eq!(csv_kind(&text), CsvKind::TimeSeries);
    let table = SeriesTable::from_csv(&text).unwrap();
    assert_eq!(table.names, series_csv::COLUMNS.to_vec());
    // Shortest round-trip formatting: every value comes back exactly.
    assert_eq!(table.column("x3_m").unwrap(), series.x_m[2].as_slice());
    assert_eq!(table.column("fa_n").unwrap(), series.fa_n.as_slice());
    let InputSignal::Table { t_s, fa_n } = table.force_history().unwrap() else {
        panic!("not a table");
    };
    assert_eq!((t_s, fa_n), (series.t_s.clone(), series.fa_n.clone()));
    // The CLI's old layout (`t,x1,...,fa,...`) was taken for `t,input,output` records before.
    let old_cli = "t,x1,x2,x3,v1,v2,v3,fa,a1,a2,a3,base_reaction,kinetic,potential,dissipated,work\n\
                   0,0,0,0,0,0,0,1000,0,0,0,0,0,0,0,0\n\
                   0.001,1e-7,1e-7,1e-7,0,0,0,1000,0,0,0,0,0,0,0,0\n";
    assert_eq!(csv_kind(old_cli), CsvKind::TimeSeries);
    let t = SeriesTable::from_csv(old_cli).unwrap();
    assert_eq!(t.column("fa_n").unwrap(), &[1000.0, 1000.0]);
    assert_eq!(t.column("x1_m").unwrap(), &[0.0, 1e-7]);
    // The app's old export: a subset of today's columns.
    let old_app = "t_s,x1_m,x2_m,x3_m,v1_m_per_s,v2_m_per_s,v3_m_per_s,fa_n,base_reaction_n,dissipated_j,work_j\n\
                   0,0,0,0,0,0,0,5,0,0,0\n0.5,0,0,0,0,0,0,6,0,0,0\n";
    let t = SeriesTable::from_csv(old_app).unwrap();
    assert_eq!(t.column("fa_n").unwrap(), &[5.0, 6.0]);
    assert!(t.column("kinetic_j").is_none());
    // Records and a two-column force history are still what they were.
    assert_eq!(csv_kind("t,input,output\n0,1,2\n"), CsvKind::Records);
    assert_eq!(csv_kind("t,Fa\n0,1\n"), CsvKind::Other);
    // A broken row names its line.
    let broken = "t_s,x1_m,fa_n\n0,0,1\n0.1,zz,2\n";
    let e = SeriesTable::from_csv(broken).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("x1_m"), "{e}");
    let short = "t_s,x1_m,fa_n\n0,0,1\n0.1,2\n";
    let e = SeriesTable::from_csv(short).unwrap_err().to_string();
    assert!(e.contains("line 3"), "{e}");
}

#[test]
fn saved_settings_without_newer_fields_still_load() {
    // Regression: FitSettings had no #[serde(default)], so a saved state from before a new field
    // failed to load and reset every setting.
    let f: FitSettings = serde_json::from_str(r#"{"poles": 6}"#).unwrap();
    assert_eq!(f.poles, 6);
    assert_eq!(f.max_iterations, FitSettings::default().max_iterations);
    let s: SysidSettings =
        serde_json::from_str(r#"{"fit": {"poles": 5}, "chirp": {"amplitude_nm": 3.0}}"#).unwrap();
    assert_eq!(s.fit.poles, 5);
    // The chirp amplitude read as nanometres; it is `amplitude_n_m` now, the old name still read.
    assert_eq!(s.chirp.amplitude_n_m, 3.0);
    let back: SysidSettings = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
}
