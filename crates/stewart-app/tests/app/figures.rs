//! Saved figures: the SVG parses (quick-xml), holds one path per plotted series with as many
//! points as the plot, and its axis labels carry the units; the CSV's numbers are the engine's
//! (a simulation, a receptance solved here by Cramer's rule); one plot of each kind (lines over
//! time, log-log Bode, lines with markers, markers only, a heat map). Ticks against hand values.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use quick_xml::Reader;
use quick_xml::events::Event;
use stewart_app::StewartApp;
use stewart_app::command::{AppCommand, CalibrationCommand};
use stewart_app::figure::ui::request;
use stewart_app::figure::{Axis, Figure, Scale, ticks};
use stewart_app::figure::{Export, Format};
use stewart_app::state::View;

/// What a saved SVG holds, read by an XML parser.
#[derive(Debug, Default)]
struct Svg {
    /// (data-name, points in d) of every `<path class="series">`.
    paths: Vec<(String, usize)>,
    x_label: String,
    y_label: String,
    legend: Vec<String>,
    cells: usize,
    tick_labels: usize,
}

fn points_in(d: &str) -> usize {
    // Every point is "M x y" or "L x y".
    d.split(['M', 'L']).filter(|p| !p.trim().is_empty()).count()
}

fn parse_svg(text: &str) -> Svg {
    let mut r = Reader::from_str(text);
    let mut out = Svg::default();
    let mut stack: Vec<String> = Vec::new();
    let mut text_class: Option<String> = None;
    let mut root_seen = false;
    let mut text = String::new();
    loop {
        let event = r.read_event().expect("the SVG is well-formed XML");
        let (e, opens) = match &event {
            Event::Start(e) => (Some(e.clone()), true),
            Event::Empty(e) => (Some(e.clone()), false),
            _ => (None, false),
        };
        if let Some(e) = e {
            let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
            if !root_seen {
                assert_eq!(name, "svg", "the root element");
                let ns = e.try_get_attribute("xmlns").unwrap().unwrap();
                assert_eq!(&*ns.value, b"http://www.w3.org/2000/svg");
                root_seen = true;
            }
            let attr = |k: &str| {
                e.try_get_attribute(k).unwrap().map(|a| {
                    a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .unwrap()
                        .into_owned()
                })
            };
            let class = attr("class");
            if name == "path" && class.as_deref() == Some("series") {
                out.paths
                    .push((attr("data-name").unwrap(), points_in(&attr("d").unwrap())));
            }
            if name == "rect" && class.as_deref() == Some("cell") {
                out.cells += 1;
            }
            if name == "text" {
                text.clear();
                text_class = class.clone().or_else(|| {
                    stack
                        .last()
                        .cloned()
                        .filter(|g| g == "legend" || g == "tick-labels")
                });
            }
            if name == "g" && opens {
                stack.push(class.unwrap_or_default());
            }
            continue;
        }
        match event {
            Event::Text(t) => text.push_str(&t.decode().unwrap()),
            Event::GeneralRef(r) => text.push(match &*r.decode().unwrap() {
                "lt" => '<',
                "gt" => '>',
                "amp" => '&',
                "quot" => '"',
                "apos" => '\'',
                other => panic!("unexpected entity {other}"),
            }),
            Event::End(e) => {
                if e.name().as_ref() == b"g" {
                    stack.pop();
                }
                if let Some(c) = text_class.take() {
                    let s = std::mem::take(&mut text);
                    match c.as_str() {
                        "x-label" => out.x_label = s,
                        "y-label" => out.y_label = s,
                        "legend" => out.legend.push(s),
                        "tick-labels" => out.tick_labels += 1,
                        _ => {}
                    }
                }
                text.clear();
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(root_seen, "an <svg> root");
    out
}

fn harness(view: View) -> Harness<'static, StewartApp> {
    let mut h = common::view_harness(view, 1400.0, 1600.0);
    h.state_mut().dry_run_saves = true;
    h
}

/// Saves plot `id` as a user would from its menu (through the same request path) and returns it.
fn save(h: &mut Harness<'static, StewartApp>, id: &str, format: Format) -> Export {
    h.state_mut().last_export = None;
    request(&h.ctx, id, format);
    h.run_steps(2);
    let e = h
        .state()
        .last_export
        .clone()
        .unwrap_or_else(|| panic!("plot {id} was not saved"));
    assert_eq!(e.filename, format!("stewart-{id}.{}", format.extension()));
    e
}

#[test]
fn a_time_plot_saves_one_path_per_channel_with_every_plotted_point() {
    let mut h = harness(View::Time);
    let svg = parse_svg(&save(&mut h, "time_x", Format::Svg).text);
    let channels = h.state().derived.plot.group("x").to_vec();
    assert_eq!(channels.len(), 3);
    assert_eq!(
        svg.paths,
        channels
            .iter()
            .map(|c| (c.name.to_owned(), c.points.len()))
            .collect::<Vec<_>>()
    );
    assert_eq!(svg.legend, ["x1", "x2", "x3"]);
    assert_eq!(svg.x_label, "t [s]");
    assert_eq!(svg.y_label, "displacement [µm]");
    assert!(svg.tick_labels >= 6, "ticks on both axes");
    // The CSV holds the simulation's samples in display units (µm), read back at each time.
    let (head, rows) = common::csv_rows(&save(&mut h, "time_x", Format::Csv).text);
    // Min-max decimation keeps each channel's own peaks, so each has its own t column.
    assert_eq!(
        head,
        [
            "t [s] (x1)",
            "x1 [µm]",
            "t [s] (x2)",
            "x2 [µm]",
            "t [s] (x3)",
            "x3 [µm]"
        ]
    );
    let s = h.state().scenario().clone();
    let sim =
        stewart_model::simulation::simulate(&s.parameters, &s.input, &s.initial, &s.simulation)
            .unwrap();
    assert!(sim.t_s.len() > rows.len(), "the plot is decimated");
    let dt = s.simulation.dt_s;
    assert_eq!(rows.len(), channels[0].points.len());
    for i in 0..3 {
        // Every channel's column holds every point the plot drew (none skipped for being empty).
        let filled = rows.iter().filter(|r| r[2 * i].is_finite()).count();
        assert_eq!(filled, channels[i].points.len(), "x{}'s CSV column", i + 1);
        assert!(filled > 100, "x{} has {filled} rows", i + 1);
        let scale = sim.x_m[i].iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1e6;
        for row in rows.iter().filter(|r| r[2 * i].is_finite()) {
            let t = row[2 * i];
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let k = (t / dt).round() as usize;
            assert!((sim.t_s[k] - t).abs() <= 1e-12 * (1.0 + t));
            let want = sim.x_m[i][k] * 1e6;
            assert!(
                (row[2 * i + 1] - want).abs() <= 1e-9 * scale,
                "x{} at t = {t}: {} vs {want}",
                i + 1,
                row[2 * i + 1]
            );
        }
    }
}

/// |X_i / Fa| by Cramer's rule on (K - w^2 M + j w C) X = e1, written out here.
fn receptance_magnitudes(p: &stewart_model::Parameters, f_hz: f64) -> [f64; 3] {
    use num_complex::Complex64 as C;
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let d1 = C::new(
        p.k1_n_per_m + p.k2_n_per_m - w * w * p.m1_kg,
        w * p.c1_n_s_per_m,
    );
    let d2 = C::new(p.k2_n_per_m + p.k3_n_per_m - w * w * p.m2_kg, 0.0);
    let d3 = C::new(p.k3_n_per_m + p.k4_n_per_m - w * w * p.m3_kg, 0.0);
    let (k2, k3) = (p.k2_n_per_m, p.k3_n_per_m);
    // det of [[d1, -k2, 0], [-k2, d2, -k3], [0, -k3, d3]].
    let det = d1 * (d2 * d3 - k3 * k3) - k2 * k2 * d3;
    // Column 1 of the inverse: cofactors over det.
    let x1 = (d2 * d3 - k3 * k3) / det;
    let x2 = (k2 * d3) / det;
    let x3 = (k2 * k3) / det;
    [x1.norm(), x2.norm(), x3.norm()]
}

#[test]
fn a_bode_plot_saves_log_axes_its_four_curves_and_the_receptance() {
    let mut h = harness(View::Frf);
    let svg = parse_svg(&save(&mut h, "frf_mag", Format::Svg).text);
    let n = h
        .state()
        .derived
        .analysis
        .as_ref()
        .unwrap()
        .frf
        .frequency_hz
        .len();
    assert!(n > 100);
    let names: Vec<&str> = svg.paths.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["X1/Fa", "X2/Fa", "X3/Fa", "transmissibility"]);
    assert!(svg.paths.iter().all(|(_, k)| *k == n), "{n} points each");
    assert_eq!(svg.x_label, "frequency [Hz]");
    assert_eq!(svg.y_label, "|X/Fa| [µm / N], |T| [-]");
    // The CSV is in Hz and µm/N (not their logarithms), each point the receptance.
    let (head, rows) = common::csv_rows(&save(&mut h, "frf_mag", Format::Csv).text);
    assert_eq!(
        head,
        [
            "frequency [Hz]",
            "X1/Fa [µm / N]",
            "X2/Fa [µm / N]",
            "X3/Fa [µm / N]",
            "transmissibility [-]"
        ]
    );
    assert_eq!(rows.len(), n);
    let p = h.state().scenario().parameters;
    for row in rows.iter().step_by(7) {
        let want = receptance_magnitudes(&p, row[0]);
        for i in 0..3 {
            let got = row[i + 1] * 1e-6; // µm/N -> m/N
            assert!(
                (got - want[i]).abs() <= 1e-8 * want[i],
                "X{}/Fa at {} Hz: {got} vs {}",
                i + 1,
                row[0],
                want[i]
            );
        }
    }
    // The phase plot: same grid, in degrees.
    let phase = parse_svg(&save(&mut h, "frf_phase", Format::Svg).text);
    assert_eq!(phase.paths.len(), 4);
    assert_eq!(phase.y_label, "phase [deg]");
}

#[test]
fn mode_shapes_and_the_pole_map_save_their_markers() {
    let mut h = harness(View::Modes);
    let text = save(&mut h, "mode_shapes", Format::Svg).text;
    let svg = parse_svg(&text);
    assert_eq!(svg.paths.len(), 3);
    assert!(svg.paths.iter().all(|(_, k)| *k == 3), "three masses each");
    assert!(
        text.matches("marker-mid=").count() == 3,
        "markers on each mode"
    );
    assert_eq!(svg.y_label, "relative displacement [-]");
    // Each mode's shape in the CSV is the modal analysis's, largest entry +1.
    let (head, rows) = common::csv_rows(&save(&mut h, "mode_shapes", Format::Csv).text);
    assert_eq!(head.len(), 4);
    let modal = &h.state().derived.analysis.as_ref().unwrap().modal;
    for i in 0..3 {
        for (k, row) in rows.iter().enumerate() {
            assert!((row[i + 1] - modal.mode_shapes[i][k]).abs() < 1e-12);
        }
    }
    let mut h = harness(View::Whatif);
    let svg = parse_svg(&save(&mut h, "pole_map", Format::Svg).text);
    let now = svg.paths.iter().find(|(n, _)| n == "poles now").unwrap();
    assert_eq!(now.1, 3, "one pole per mode (upper half plane)");
    assert_eq!(svg.x_label, "Re(lambda) [1/s]");
    assert_eq!(svg.y_label, "Im(lambda) / 2pi [Hz]");
    // The sweeps: log10 x (the parameter) written back as values in the CSV.
    let (head, rows) = common::csv_rows(&save(&mut h, "whatif_f", Format::Csv).text);
    assert_eq!(head[1], "f1 [Hz]");
    let sweep = h
        .state()
        .derived
        .analysis
        .as_ref()
        .unwrap()
        .sweep
        .clone()
        .unwrap();
    assert!(head[0].starts_with(sweep.parameter.as_str()));
    assert_eq!(rows.len(), sweep.values.len());
    for (row, v) in rows.iter().zip(&sweep.values) {
        assert!((row[0] - v).abs() <= 1e-12 * v.abs(), "{} vs {v}", row[0]);
    }
}

#[test]
fn the_heat_map_saves_every_cell() {
    let mut h = harness(View::Docking);
    common::compute_map(&mut h, 5, 4);
    let text = save(&mut h, "docking_map", Format::Svg).text;
    let svg = parse_svg(&text);
    assert_eq!(svg.cells, 20);
    assert!(svg.x_label.ends_with("[s]"), "{}", svg.x_label);
    assert!(svg.y_label.ends_with("[N/m]"), "{}", svg.y_label);
    let csv_text = save(&mut h, "docking_map", Format::Csv).text;
    let (head, rows) = common::csv_rows(&csv_text);
    assert_eq!(head[0], svg.x_label);
    // After the cells, the markers and the boundary: every line a record, the series' header
    // with units, each series' rows as long as its points.
    let records: Vec<csv::StringRecord> = csv::ReaderBuilder::new()
        .flexible(true)
        .has_headers(false)
        .from_reader(csv_text.as_bytes())
        .records()
        .map(Result::unwrap)
        .collect();
    let series_head = &records[22];
    assert!(
        series_head.iter().any(|f| f == "current case [N/m]"),
        "{series_head:?}"
    );
    let map = h
        .state()
        .sessions
        .docking_map
        .as_ref()
        .unwrap()
        .map()
        .clone();
    let unstable = map.stable.iter().flatten().filter(|s| !**s).count();
    let mut edges = 0;
    for r in 0..4 {
        for c in 0..5 {
            edges += usize::from(c + 1 < 5 && map.stable[r][c] != map.stable[r][c + 1]);
            edges += usize::from(r + 1 < 4 && map.stable[r][c] != map.stable[r + 1][c]);
        }
    }
    // Header, 20 cells, the separator, the series' header, then the longest series.
    assert_eq!(records.len(), 23 + unstable.max(1).max(3 * edges));
    assert_eq!(
        svg.paths
            .iter()
            .filter(|(n, _)| n == "current case")
            .count(),
        1
    );
    assert!(
        text.contains("class=\"colour-bar\""),
        "the colour scale is in the figure"
    );
    let cells: Vec<&Vec<f64>> = rows.iter().take(20).collect();
    assert!(cells.iter().all(|r| r.len() == 3));
    for (k, row) in cells.iter().enumerate() {
        let (r, c) = (k / 5, k % 5);
        assert!((row[0] - map.x[c]).abs() <= 1e-12 * map.x[c].abs().max(1e-30));
        assert!((row[1] - map.y[r]).abs() <= 1e-12 * map.y[r].abs());
        match map.restitution_error[r][c] {
            Some(v) => assert!((row[2] - v).abs() <= 1e-12 * v.abs().max(1e-12)),
            None => assert!(row[2].is_nan()),
        }
    }
    // The docking time plots.
    let svg = parse_svg(&save(&mut h, "docking_force", Format::Svg).text);
    let n = match &h.state().derived.docking {
        Some(Ok(d)) => d.run.series.as_ref().unwrap().len(),
        _ => panic!("no docking run"),
    };
    assert_eq!(svg.paths.len(), 3);
    assert!(svg.paths.iter().all(|(_, k)| *k == n));
    assert_eq!(svg.y_label, "contact force [N]");
}

/// Every view's plots, as the views are meant to draw them (the docking map and the
/// dispersion's figures only once they have run; the calibrate view with a made experiment of
/// three channels, fitted): each saves an SVG with units on both axes and data, a CSV whose
/// columns carry units and hold, per series, as many points as the SVG's path, and a PNG.
#[test]
fn every_plot_of_every_view_saves_a_parsable_figure_with_units() {
    let expected: [(View, &[&str]); 8] = [
        (View::Time, &["time_x", "time_fa"]),
        (View::Frf, &["frf_mag", "frf_phase"]),
        (View::Modes, &["mode_shapes"]),
        (
            View::Whatif,
            &[
                "whatif_f",
                "whatif_zeta",
                "whatif_static",
                "whatif_peak",
                "pole_map",
            ],
        ),
        (
            View::Motor,
            &["motor_mag", "motor_phase", "motor_step", "motor_pz"],
        ),
        (
            View::Sysid,
            &[
                "sysid_mag",
                "sysid_phase",
                "sysid_torque",
                "sysid_position",
                "sysid_coherence",
            ],
        ),
        (
            View::Docking,
            &["docking_force", "docking_velocity", "docking_motion"],
        ),
        (
            View::Calibrate,
            &[
                "calibrate_residual_autocorrelation",
                "calibrate_residual_spectrum",
                "calibrate_x1_main",
                "calibrate_x1_residual",
                "calibrate_a1_main",
                "calibrate_a1_residual",
                "calibrate_f_sensor_main",
                "calibrate_f_sensor_residual",
            ],
        ),
    ];
    for (view, want) in expected {
        let mut h = harness(view);
        if view == View::Calibrate {
            // A made experiment, fitted: measured, start and calibrated curves, residuals.
            h.state_mut().run_commands([
                AppCommand::Calibration(CalibrationCommand::MakeExperiment(42)),
                AppCommand::Calibration(CalibrationCommand::Run),
            ]);
            h.run_steps(2);
        }
        let ids = stewart_app::figure::ui::drawn(&h.ctx);
        assert_eq!(ids, want, "{view:?} draws these figures");
        for id in ids {
            let svg = parse_svg(&save(&mut h, &id, Format::Svg).text);
            assert!(
                svg.x_label.contains('[') && svg.x_label.ends_with(']'),
                "{id}: {}",
                svg.x_label
            );
            assert!(svg.y_label.contains('['), "{id}: {}", svg.y_label);
            assert!(!svg.paths.is_empty() || svg.cells > 0, "{id} has data");
            let (head, rows) = common::csv_rows(&save(&mut h, &id, Format::Csv).text);
            assert!(head.iter().all(|c| c.contains('[')), "{id}: {head:?}");
            // One x column shared by every series, or one x column per series.
            let n = svg.paths.len();
            let column = |j: usize| {
                if head.len() == n + 1 {
                    j + 1
                } else {
                    assert_eq!(head.len(), 2 * n, "{id}: {head:?}");
                    2 * j + 1
                }
            };
            for (j, (name, points)) in svg.paths.iter().enumerate() {
                let filled = rows.iter().filter(|r| r[column(j)].is_finite()).count();
                assert_eq!(
                    filled, *points,
                    "{id}: {name}'s points in the CSV and the SVG"
                );
            }
            // PNG is drawn from the same SVG (by the browser).
            let png = save(&mut h, &id, Format::Png);
            assert!(png.size[0] > 0.0 && png.size[1] > 0.0);
        }
    }
}

#[test]
fn a_series_with_a_gap_saves_two_subpaths_and_the_legend_sits_outside() {
    let mut f = Figure::new("t", "gap", Axis::new("t", "s"), Axis::new("y", "m"));
    f.line(
        "a",
        vec![
            [0.0, 1.0],
            [1.0, 2.0],
            [2.0, f64::NAN],
            [3.0, 1.0],
            [4.0, 0.0],
        ],
    );
    let text = f.to_svg(None);
    let svg = parse_svg(&text);
    assert_eq!(svg.paths, [("a".to_owned(), 4)]);
    let d = text
        .split(" d=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(d.matches('M').count(), 2, "{d}");
    // The legend's text starts right of the plot area (720 px wide).
    let legend_x: f64 = text
        .split("<g class=\"legend\">")
        .nth(1)
        .unwrap()
        .split("<text x=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(legend_x > stewart_app::figure::SVG_PLOT_WIDTH, "{legend_x}");
    // Text is escaped.
    let mut g = Figure::new("u", "a < b & c", Axis::new("t", "s"), Axis::new("y", "m"));
    g.line("\"q\" <x>", vec![[0.0, 0.0], [1.0, 1.0]]);
    assert_eq!(parse_svg(&g.to_svg(None)).paths[0].0, "\"q\" <x>");
}

#[test]
fn ticks_are_round_numbers_and_decades() {
    let at = |t: &[stewart_app::figure::Tick]| -> Vec<String> {
        t.iter().filter_map(|t| t.label.clone()).collect()
    };
    assert_eq!(
        at(&ticks([0.0, 1.0], Scale::Linear)),
        ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]
    );
    assert_eq!(
        at(&ticks([-3.0, 27.0], Scale::Linear)),
        ["0", "5", "10", "15", "20", "25"]
    );
    assert_eq!(
        at(&ticks([1.2e6, 2.1e6], Scale::Linear)).first().unwrap(),
        "1.2e6"
    );
    // Log: decades 0.1 .. 100 labelled, 2..9 between unlabelled.
    let log = ticks([-1.0, 2.0], Scale::Log10);
    assert_eq!(at(&log), ["0.1", "1", "10", "100"]);
    assert_eq!(log.len(), 3 * 9 + 1);
    assert!((log[1].at - 2f64.log10() + 1.0).abs() < 1e-12);
    // Plain numbers from 0.001 to 1000, powers of ten beyond.
    assert_eq!(
        at(&ticks([2.0, 5.0], Scale::Log10)),
        ["100", "1000", "1e4", "1e5"]
    );
    // Less than two decades: 2 and 5 labelled too.
    assert_eq!(at(&ticks([0.0, 1.0], Scale::Log10)), ["1", "2", "5", "10"]);
    assert_eq!(
        at(&ticks([-9.0, -7.0], Scale::Log10)),
        ["1e-9", "1e-8", "1e-7"]
    );
}

#[test]
fn the_export_menu_saves_the_plot_it_sits_on() {
    let mut h = harness(View::Frf);
    h.get_all_by_label("Export").next().unwrap().click();
    h.run_steps(2);
    h.snapshot("export_menu");
    h.get_by_label("Figure as SVG (vector)").click();
    h.run_steps(2);
    let e = h.state().last_export.clone().expect("saved");
    assert_eq!(e.filename, "stewart-frf_mag.svg");
    assert_eq!(parse_svg(&e.text).paths.len(), 4);
    // The second plot's menu saves the second plot.
    h.get_all_by_label("Export").nth(1).unwrap().click();
    h.run_steps(2);
    h.get_by_label("Data as CSV").click();
    h.run_steps(2);
    assert_eq!(
        h.state().last_export.as_ref().unwrap().filename,
        "stewart-frf_phase.csv"
    );
}

#[test]
fn the_hover_read_out_gives_values_with_units_on_log_axes() {
    let mut f = Figure::new(
        "b",
        "bode",
        Axis::new("frequency", "Hz").log10(),
        Axis::new("|X/Fa|", "µm / N").log10(),
    );
    f.line("X1/Fa", vec![[0.0, 0.0], [2.0, -3.0]]);
    f.line("T", vec![[0.0, 0.0]]).unit = Some("-".to_owned());
    let t = stewart_app::figure::ui::hover_text(&f, Some("X1/Fa"), [2.0, -3.0]);
    assert_eq!(t, "X1/Fa\nfrequency = 100 Hz\n0.001 µm / N");
    let t = stewart_app::figure::ui::hover_text(&f, Some("T"), [1.0, 0.0]);
    assert_eq!(t, "T\nfrequency = 10 Hz\n1");
    let t = stewart_app::figure::ui::hover_text(&f, None, [0.0, 1.0]);
    assert_eq!(t, "frequency = 1 Hz\n|X/Fa| = 10 µm / N");
}

proptest::proptest! {
    #![proptest_config(crate::proptest_config(64))]
    /// Hostile data (NaN, infinities, huge and tiny values, empty series, odd names) on either
    /// scale and any shown bounds: the SVG still parses with one path per series and the CSV
    /// still reads, never a panic.
    #[test]
    fn any_data_gives_a_parsable_figure(
        series in proptest::collection::vec(
            proptest::collection::vec(
                (proptest::num::f64::ANY, proptest::num::f64::ANY),
                0..40,
            ),
            0..4,
        ),
        log_x in proptest::bool::ANY,
        log_y in proptest::bool::ANY,
        bounds in proptest::option::of((
            proptest::num::f64::ANY,
            proptest::num::f64::ANY,
            proptest::num::f64::ANY,
            proptest::num::f64::ANY,
        )),
        name in "\\PC{0,12}",
    ) {
        let mut x = Axis::new("x", "s");
        let mut y = Axis::new(name.clone(), "m");
        if log_x { x = x.log10(); }
        if log_y { y = y.log10(); }
        let mut f = Figure::new("p", name.clone(), x, y);
        for (i, pts) in series.iter().enumerate() {
            let s = f.line(format!("{name}{i}"), pts.iter().map(|p| [p.0, p.1]).collect());
            if i == 1 {
                s.marker = Some((stewart_app::figure::Marker::Cross, 4.0));
            }
            if let Some(p) = pts.first() {
                f.mark(stewart_app::figure::Mark::VLine { x: p.0, color: egui::Color32::RED, width: 1.0 });
                f.mark(stewart_app::figure::Mark::Text {
                    x: p.0,
                    y: p.1,
                    text: name.clone(),
                    anchor: stewart_app::figure::Anchor::End,
                });
            }
        }
        let b = bounds.map(|(a, b, c, d)| stewart_app::figure::Bounds { x: [a, b], y: [c, d] });
        let text = f.to_svg(b);
        let svg = parse_svg(&text);
        proptest::prop_assert_eq!(svg.paths.len(), series.len());
        // Every coordinate written is a finite number near the figure: each number of every
        // path's `d` (after M and L alike) and of every position or size attribute.
        let mut coordinates = 0;
        for attr in ["d", "x", "y", "x1", "x2", "y1", "y2", "cx", "cy", "r", "width", "height"] {
            for value in text.split(&format!(" {attr}=\"")).skip(1) {
                let value = value.split('"').next().unwrap_or_default();
                for token in value.split(['M', 'L', ' ', ',']).filter(|t| !t.is_empty()) {
                    let v: f64 = token.parse().map_err(|_| {
                        proptest::test_runner::TestCaseError::fail(format!("{attr}=\"{value}\": {token} is not a number"))
                    })?;
                    proptest::prop_assert!(v.is_finite() && v.abs() <= 1e4 + 100.0, "{} in {}", v, attr);
                    coordinates += 1;
                }
            }
        }
        let points: usize = series.iter().flatten().filter(|p| p.0.is_finite() && p.1.is_finite()).count();
        proptest::prop_assert!(coordinates >= 2 * points, "{} numbers for {} points", coordinates, points);
        proptest::prop_assert!(!text.contains("NaN") && !text.contains("inf"));
        for ((_, n), pts) in svg.paths.iter().zip(&series) {
            let finite = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).count();
            proptest::prop_assert_eq!(*n, finite);
        }
        let csv = f.to_csv();
        let mut r = csv::ReaderBuilder::new().flexible(true).has_headers(false).from_reader(csv.as_bytes());
        for rec in r.records() {
            proptest::prop_assert!(rec.is_ok());
        }
    }
}

#[test]
fn a_click_on_a_legend_entry_hides_its_series_on_screen_and_in_the_figure() {
    let mut h = harness(View::Frf);
    // The magnitude plot's entry (the phase plot has one of the same name after it).
    h.get_all_by_label("transmissibility")
        .next()
        .unwrap()
        .click();
    h.run_steps(2);
    let svg = parse_svg(&save(&mut h, "frf_mag", Format::Svg).text);
    let names: Vec<&str> = svg.paths.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["X1/Fa", "X2/Fa", "X3/Fa"]);
    let (head, _) = common::csv_rows(&save(&mut h, "frf_mag", Format::Csv).text);
    assert_eq!(head.len(), 4);
    // The phase plot keeps its own.
    assert_eq!(
        parse_svg(&save(&mut h, "frf_phase", Format::Svg).text)
            .paths
            .len(),
        4
    );
    h.get_all_by_label("transmissibility")
        .next()
        .unwrap()
        .click();
    h.run_steps(2);
    assert_eq!(
        parse_svg(&save(&mut h, "frf_mag", Format::Svg).text)
            .paths
            .len(),
        4
    );
}

proptest::proptest! {
    #![proptest_config(crate::proptest_config(400))]
    /// Ticks over any range: at least two labels, no label twice, every tick inside the range,
    /// and each label reads back as the value at its position (linear: within a thousandth of
    /// a step; log: within 1e-6 of the value).
    #[test]
    fn tick_labels_read_back_as_their_positions(
        lo in -1e7f64..1e7,
        span_exp in -6f64..8.0,
        log in proptest::bool::ANY,
    ) {
        let (lo, span) = if log { (lo / 1e7 * 280.0, 10f64.powf(span_exp / 4.0)) } else { (lo, 10f64.powf(span_exp)) };
        let hi = lo + span;
        proptest::prop_assume!(span > lo.abs() * 1e-9);
        let scale = if log { Scale::Log10 } else { Scale::Linear };
        let t = ticks([lo, hi], scale);
        let labelled: Vec<(f64, String)> = t.iter().filter_map(|t| t.label.clone().map(|l| (t.at, l))).collect();
        proptest::prop_assert!(labelled.len() >= 2, "{:?} over [{}, {}]", labelled, lo, hi);
        let mut seen = std::collections::HashSet::new();
        for (at, label) in &labelled {
            proptest::prop_assert!(seen.insert(label.clone()), "{} twice over [{}, {}]", label, lo, hi);
            proptest::prop_assert!(*at >= lo - 1e-9 * span && *at <= hi + 1e-9 * span);
            let v: f64 = label.parse().map_err(|_| proptest::test_runner::TestCaseError::fail(format!("label {label}")))?;
            if log {
                let want = 10f64.powf(*at);
                proptest::prop_assert!((v - want).abs() <= 1e-6 * want, "{} at 10^{}", label, at);
            } else {
                let step = labelled[1].0 - labelled[0].0;
                proptest::prop_assert!((v - at).abs() <= 1e-3 * step, "{} at {} (step {})", label, at, step);
            }
        }
    }
}

#[test]
fn a_zoomed_plot_saves_what_it_shows_and_a_long_legend_fits() {
    let mut f = Figure::new(
        "z",
        "zoomed",
        Axis::new("frequency", "Hz").log10(),
        Axis::new("y", "m"),
    );
    for i in 0..30 {
        f.line(format!("s{i}"), vec![[0.0, 0.0], [3.0, 1.0]]);
    }
    // 61 to 99 Hz: under a decade, no 1-2-5 decade tick inside, so 1-2-5 steps of the values.
    let b = stewart_app::figure::Bounds {
        x: [61f64.log10(), 99f64.log10()],
        y: [0.0, 1.0],
    };
    let text = f.to_svg(Some(b));
    let labels: Vec<&str> = text
        .split("<g class=\"tick-labels\" fill=\"black\">")
        .nth(1)
        .unwrap()
        .split("</g>")
        .next()
        .unwrap()
        .split("text-anchor=\"middle\">")
        .skip(1)
        .map(|t| t.split('<').next().unwrap())
        .collect();
    assert_eq!(labels, ["70", "80", "90"]);
    // The 30th legend entry is inside the figure.
    let height: f64 = text
        .split("height=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let last_y: f64 = text
        .split("<g class=\"legend\">")
        .nth(1)
        .unwrap()
        .rsplit("<text x=\"")
        .next()
        .unwrap()
        .split("y=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(last_y < height, "{last_y} in {height}");
}

/// The wheel over a plot scrolls the page and leaves the plot's view as it was (the saved SVG,
/// drawn at the plot's bounds, is the same to the byte); Ctrl + wheel zooms it, the header then
/// offers "Reset view", and a click on it brings back the first view.
#[test]
fn the_wheel_scrolls_past_a_plot_and_ctrl_wheel_zooms_it_with_a_reset() {
    let mut h = harness(View::Frf);
    let before = save(&mut h, "frf_mag", Format::Svg).text;
    // A point inside the magnitude plot: below its header's Export button.
    let export = h.get_all_by_label("Export").next().unwrap().rect();
    let inside = export.left_bottom() + egui::vec2(300.0, 120.0);
    let wheel = |h: &mut Harness<'static, StewartApp>, modifiers: egui::Modifiers| {
        h.event(egui::Event::PointerMoved(inside));
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, -3.0),
            modifiers,
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Wheel,
        });
        h.run_steps(3);
    };
    wheel(&mut h, egui::Modifiers::NONE);
    assert!(
        h.query_by_label("Reset view").is_none(),
        "a plain wheel does not zoom"
    );
    assert_eq!(save(&mut h, "frf_mag", Format::Svg).text, before);
    wheel(&mut h, egui::Modifiers::CTRL);
    let zoomed = save(&mut h, "frf_mag", Format::Svg).text;
    assert_ne!(zoomed, before, "Ctrl + wheel zooms");
    // The phase plot shares the frequency axis: both offer a reset; each click resets one.
    for _ in 0..2 {
        let found = h.query_all_by_label("Reset view").next().map(|b| b.click());
        if found.is_some() {
            h.run_steps(3);
        }
    }
    assert!(h.query_by_label("Reset view").is_none());
    assert_eq!(save(&mut h, "frf_mag", Format::Svg).text, before);
}

/// The committed regressions are where the property tests' configuration reads them (this
/// file's `.proptest-regressions`, resolved as the runner resolves `file!()`): red when the file
/// is moved or the configuration looks elsewhere, so the saved cases (tick labels near 9.6e6) run
/// in every CI run.
#[test]
fn the_committed_proptest_regressions_are_read() {
    let config = crate::proptest_config(1);
    let persistence = config.failure_persistence.as_ref().unwrap();
    let seeds = persistence.load_persisted_failures2(Some(file!()));
    assert!(!seeds.is_empty(), "no regression read for {}", file!());
}
