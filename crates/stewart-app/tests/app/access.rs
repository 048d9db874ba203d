//! Accessibility: every control in every view and lesson step has a human name, the parameter
//! fields read their quantity, value and unit, each figure's text names the peaks its data has,
//! the stack's description is the state it draws, the live region announces a settled edit with
//! the frequency an independent eigen-solve gives, reduced motion starts paused, and the themes'
//! colours meet WCAG 2.1 AA (by a contrast formula written here).

use egui_kittest::Harness;
use stewart_app::StewartApp;
use stewart_app::access::{AccessTree, Element, Tag, Widget, plan};
use stewart_app::command::AppCommand;
use stewart_app::figure::ui::request;
use stewart_app::figure::{Format, auto_color};
use stewart_app::state::View;
use stewart_app::units::{Style, format_number};

use crate::common;

/// The last frame's widgets from the app's own accessibility plugin (the page's mirror reads
/// the same list).
fn widgets(h: &mut Harness<'static, StewartApp>) -> Vec<Widget> {
    h.ctx.enable_accesskit();
    h.run_steps(2);
    h.ctx.plugin::<AccessTree>().lock().widgets().to_vec()
}

fn elements(h: &mut Harness<'static, StewartApp>) -> Vec<Element> {
    plan(&widgets(h))
}

/// The controls with no name, or a name that says what a widget is rather than what it does.
fn unnamed(es: &[Element]) -> Vec<String> {
    // Written out here rather than taken from the code under test.
    let generic = [
        "dragvalue",
        "textedit",
        "button",
        "slider",
        "checkbox",
        "combobox",
        "widget",
        "unknown",
        "label",
        "?",
        "",
    ];
    es.iter()
        .filter(|e| {
            matches!(
                e.tag,
                Tag::Button
                    | Tag::Checkbox
                    | Tag::Radio
                    | Tag::TextInput
                    | Tag::TextArea
                    | Tag::Range
                    | Tag::Number
                    | Tag::Combo
            )
        })
        .filter(|e| generic.contains(&e.name.trim().to_lowercase().as_str()))
        .map(|e| format!("{:?} '{}' at {:?}", e.tag, e.name, e.rect))
        .collect()
}

fn controls(es: &[Element]) -> usize {
    es.iter()
        .filter(|e| {
            !matches!(
                e.tag,
                Tag::Text | Tag::Heading | Tag::Figure | Tag::Progress
            )
        })
        .count()
}

#[test]
fn every_control_in_every_view_and_lesson_step_has_a_human_name() {
    for view in View::ALL {
        for (w, hgt) in [(1400.0, 1000.0), (390.0, 844.0)] {
            let mut h = common::view_harness(view, w, hgt);
            let es = elements(&mut h);
            assert!(
                controls(&es) >= 10,
                "{view:?} at {w}: {} controls",
                controls(&es)
            );
            let bad = unnamed(&es);
            assert!(
                bad.is_empty(),
                "{view:?} at {w} px: unnamed controls {bad:?}"
            );
        }
    }
    for step in 0..stewart_app::lessons::LESSONS.len() {
        let mut h = common::app_harness(1400.0, 1000.0);
        h.state_mut().run_commands([AppCommand::Lesson(Some(step))]);
        common::pause(&mut h);
        let es = elements(&mut h);
        let bad = unnamed(&es);
        assert!(bad.is_empty(), "lesson step {}: unnamed {bad:?}", step + 1);
        // The lesson's own buttons are there, by name.
        assert!(
            es.iter()
                .any(|e| e.tag == Tag::Button && e.name.contains("Next")
                    || step + 1 == stewart_app::lessons::LESSONS.len()),
            "lesson step {}: no Next button",
            step + 1
        );
    }
    let mut h = common::first_visit_harness(1400.0, 1000.0);
    let es = elements(&mut h);
    assert!(unnamed(&es).is_empty(), "start screen: {:?}", unnamed(&es));
}

#[test]
fn a_parameter_field_reads_its_name_quantity_value_and_unit() {
    let mut h = common::view_harness(View::Time, 1400.0, 1000.0);
    let es = elements(&mut h);
    let field = |prefix: &str| {
        es.iter()
            .find(|e| e.tag == Tag::TextInput && e.name.starts_with(prefix))
            .unwrap_or_else(|| panic!("no field named {prefix}..."))
            .clone()
    };
    // The paper's k4 = 50,787 N/m and m1 = 2167.079 kg, as the panel shows them.
    assert_eq!(field("k4,").name, "k4, coil spring stiffness, 50787 N/m");
    assert_eq!(
        field("m1,").name,
        "m1, mass of actuators, platform and force sensors, 2167.079 kg"
    );
    assert_eq!(field("k4,").value.as_deref(), Some("50787"));
}

/// Each CSV column's (x, y) extremes, computed here from the saved data.
fn csv_extremes(text: &str) -> Vec<(String, [f64; 2], [f64; 2])> {
    let (head, rows) = common::csv_rows(text);
    // One x column, then a column per series; or an x column before each series, named for it
    // ("t [s] (x1)").
    let shared = !(head[0].ends_with(')') && head.len().is_multiple_of(2));
    let pairs: Vec<(usize, usize)> = if shared {
        (1..head.len()).map(|j| (0, j)).collect()
    } else {
        (0..head.len() / 2).map(|j| (2 * j, 2 * j + 1)).collect()
    };
    pairs
        .into_iter()
        .filter_map(|(xi, yi)| {
            let name = head[yi]
                .rsplit_once(" [")
                .map_or(head[yi].as_str(), |p| p.0);
            let mut lo = [f64::NAN, f64::INFINITY];
            let mut hi = [f64::NAN, f64::NEG_INFINITY];
            for row in &rows {
                let (x, y) = (row.get(xi).copied()?, row.get(yi).copied()?);
                if !(x.is_finite() && y.is_finite()) {
                    continue;
                }
                if y < lo[1] {
                    lo = [x, y];
                }
                if y > hi[1] {
                    hi = [x, y];
                }
            }
            lo[1].is_finite().then(|| (name.to_owned(), lo, hi))
        })
        .collect()
}

#[test]
fn every_figure_text_names_the_peaks_of_its_data() {
    let mut checked = 0;
    for view in [
        View::Time,
        View::Frf,
        View::Modes,
        View::Whatif,
        View::Docking,
    ] {
        let mut h = common::view_harness(view, 1400.0, 1600.0);
        h.state_mut().dry_run_saves = true;
        let ws = widgets(&mut h);
        for id in stewart_app::figure::ui::drawn(&h.ctx) {
            let w = ws
                .iter()
                .find(|w| w.author_id.as_deref() == Some(id.as_str()))
                .unwrap_or_else(|| panic!("{view:?}: figure {id} has no node"));
            let text = w.description.clone().unwrap_or_default();
            assert!(!w.name.is_empty(), "{id}: no title");
            h.state_mut().last_export = None;
            request(&h.ctx, &id, Format::Csv);
            h.run_steps(2);
            let csv = h.state().last_export.clone().expect("saved").text;
            let series = csv_extremes(&csv);
            assert!(!series.is_empty(), "{id}: no data");
            for (name, lo, hi) in series.iter().take(8) {
                let part = text
                    .split(". ")
                    .skip(1)
                    .find(|p| p.starts_with(&format!("{name}:")))
                    .unwrap_or_else(|| panic!("{id}: '{name}' not described in: {text}"));
                let f = |v: f64| format_number(v, Style::Short);
                if (hi[1] - lo[1]).abs() > 0.0 {
                    assert!(
                        part.contains(&format!("highest {}", f(hi[1])))
                            && part.contains(&format!("lowest {}", f(lo[1]))),
                        "{id}: {name} spans {} to {} but the text says: {part}",
                        f(lo[1]),
                        f(hi[1])
                    );
                } else {
                    assert!(part.contains(&f(hi[1])), "{id}: {name}: {part}");
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} series checked");
}

#[test]
fn the_frequency_response_text_gives_each_resonance_with_its_damping() {
    let mut h = common::view_harness(View::Frf, 1400.0, 1600.0);
    let ws = widgets(&mut h);
    let text = ws
        .iter()
        .find(|w| w.author_id.as_deref() == Some("frf_mag"))
        .and_then(|w| w.description.clone())
        .expect("frf_mag described");
    let f = independent_frequencies_hz(&stewart_model::Parameters::paper());
    for (i, fi) in f.iter().enumerate() {
        let want = format!("mode {} at {} Hz", i + 1, format_number(*fi, Style::Short));
        assert!(text.contains(&want), "'{want}' missing from: {text}");
    }
    assert!(text.contains("damping ratio"), "{text}");
}

/// The undamped natural frequencies from det(K - w^2 M) = 0, solved here: M^-1/2 K M^-1/2 is
/// symmetric, its eigenvalues are w^2 (nalgebra's symmetric solver, not the engine's).
fn independent_frequencies_hz(p: &stewart_model::Parameters) -> [f64; 3] {
    let k = nalgebra::Matrix3::new(
        p.k1_n_per_m + p.k2_n_per_m,
        -p.k2_n_per_m,
        0.0,
        -p.k2_n_per_m,
        p.k2_n_per_m + p.k3_n_per_m,
        -p.k3_n_per_m,
        0.0,
        -p.k3_n_per_m,
        p.k3_n_per_m + p.k4_n_per_m,
    );
    let s = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        1.0 / p.m1_kg.sqrt(),
        1.0 / p.m2_kg.sqrt(),
        1.0 / p.m3_kg.sqrt(),
    ));
    let e = (s * k * s).symmetric_eigen();
    let mut w2: Vec<f64> = e.eigenvalues.iter().copied().collect();
    w2.sort_by(f64::total_cmp);
    [0, 1, 2].map(|i| w2[i].sqrt() / (2.0 * std::f64::consts::PI))
}

#[test]
fn the_stack_description_is_the_state_it_draws() {
    let mut h = common::view_harness(View::Time, 1400.0, 1000.0);
    let mut pb = *h.state().playback();
    pb.t_s = 0.02;
    h.state_mut().run_commands([AppCommand::SetPlayback(pb)]);
    let ws = widgets(&mut h);
    let w = ws
        .iter()
        .find(|w| w.name == "The stack" && w.role == "Image")
        .expect("the stack is described");
    let text = w.description.clone().unwrap();
    // The nearest sample of the series, found here.
    let s = &h.state().derived.series;
    let k = s
        .t_s
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 0.02).abs().total_cmp(&(b.1 - 0.02).abs()))
        .unwrap()
        .0;
    for i in 0..3 {
        let x = s.x_m[i][k];
        let (v, unit) = if x.abs() < 1e-3 {
            (x.abs() * 1e6, "µm")
        } else {
            (x.abs() * 1e3, "mm")
        };
        let side = if x > 0.0 { "above" } else { "below" };
        let dir = if s.v_m_per_s[i][k] > 0.0 {
            "moving up"
        } else {
            "moving down"
        };
        let want = format!(
            "m{} is {} {unit} {side} rest, {dir}",
            i + 1,
            format_number(v, Style::Short)
        );
        assert!(text.contains(&want), "'{want}' not in: {text}");
    }
}

#[test]
fn an_edit_is_announced_once_it_settles_with_the_new_first_frequency() {
    let mut h = common::view_harness(View::Time, 1400.0, 1000.0);
    // Let the first facts become the baseline (nothing is said on opening).
    h.run_steps(5);
    assert_eq!(h.state().announced, None);
    let mut p = stewart_model::Parameters::paper();
    // A drag: three values in quick succession, then it rests.
    for k4 in [6e4, 8e4, 2e5] {
        p.k4_n_per_m = k4;
        h.state_mut().run_commands([AppCommand::SetParameters(p)]);
        h.run_steps(3);
    }
    assert_eq!(
        h.state().announced,
        None,
        "announced before the edit settled"
    );
    for _ in 0..120 {
        h.run_steps(1);
        if h.state().announced.is_some() {
            break;
        }
    }
    let said = h
        .state()
        .announced
        .clone()
        .expect("announced after it settled");
    let f1 = independent_frequencies_hz(&p)[0];
    let was = independent_frequencies_hz(&stewart_model::Parameters::paper())[0];
    let want = format!(
        "first natural frequency {} Hz (was {} Hz)",
        format_number(f1, Style::Short),
        format_number(was, Style::Short)
    );
    assert!(said.contains(&want), "'{want}' not in: {said}");
    // Said once: more frames with nothing changed say nothing new.
    h.state_mut().announced = None;
    h.run_steps(60);
    assert_eq!(h.state().announced, None);
}

#[test]
fn reduced_motion_starts_the_animation_paused() {
    let mut app = StewartApp::default();
    assert!(app.playback().playing, "the animation plays by default");
    app.apply_preferences(true, false);
    assert!(!app.playback().playing);
    assert!(!app.high_contrast);
    app.apply_preferences(false, true);
    assert!(app.high_contrast);
}

/// WCAG 2.1 relative luminance, written here from the definition.
fn lum(c: egui::Color32) -> f64 {
    let f = |u: u8| {
        let s = f64::from(u) / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * f(c.r()) + 0.7152 * f(c.g()) + 0.0722 * f(c.b())
}

fn ratio(a: egui::Color32, b: egui::Color32) -> f64 {
    let (x, y) = (lum(a), lum(b));
    (x.max(y) + 0.05) / (x.min(y) + 0.05)
}

#[test]
fn every_theme_meets_wcag_aa_contrast_for_text_controls_and_curves() {
    use stewart_app::theme;
    for (name, v) in [
        ("dark", theme::dark()),
        ("light", theme::light()),
        ("high contrast", theme::high_contrast()),
    ] {
        let backgrounds = [
            ("panel", v.panel_fill),
            ("window", v.window_fill),
            ("text field", v.text_edit_bg_color()),
            ("plot", v.extreme_bg_color),
        ];
        let texts = [
            ("text", v.text_color()),
            ("weak text", v.weak_text_color()),
            ("error", theme::error(&v)),
            ("notice", theme::notice(&v)),
            ("agrees", theme::good(&v)),
            ("link", v.hyperlink_color),
            ("strong", v.strong_text_color()),
        ];
        for (bn, bg) in backgrounds {
            for (tn, fg) in texts {
                let r = ratio(fg, bg);
                assert!(r >= 4.5, "{name}: {tn} on {bn} is {r:.2}:1");
            }
        }
        // A button's text on the button, in every state.
        for (wn, w) in [
            ("inactive", v.widgets.inactive),
            ("hovered", v.widgets.hovered),
            ("active", v.widgets.active),
        ] {
            let fg = v.override_text_color.unwrap_or(w.fg_stroke.color);
            let r = ratio(fg, w.weak_bg_fill);
            assert!(r >= 4.5, "{name}: {wn} button text is {r:.2}:1");
        }
        // Graphics: the marker and every automatic curve colour as drawn, 3:1 on the plot.
        let plot = v.extreme_bg_color;
        assert!(ratio(theme::marker(&v), plot) >= 3.0, "{name}: marker");
        for i in 0..24 {
            let c = stewart_app::figure::ui::screen_color(&v, auto_color(i));
            assert!(ratio(c, plot) >= 3.0, "{name}: curve colour {i} {c:?}");
        }
    }
}

#[test]
fn the_high_contrast_choice_draws_black_and_white() {
    let mut h = common::view_harness(View::Time, 1400.0, 1000.0);
    h.state_mut().run_commands([AppCommand::HighContrast(true)]);
    h.run_steps(2);
    let v = h.ctx.global_style().visuals.clone();
    assert_eq!(v.panel_fill, egui::Color32::BLACK);
    assert_eq!(v.text_color(), egui::Color32::WHITE);
    h.state_mut()
        .run_commands([AppCommand::HighContrast(false)]);
    h.run_steps(2);
    assert_ne!(
        h.ctx.global_style().visuals.panel_fill,
        egui::Color32::BLACK
    );
}
