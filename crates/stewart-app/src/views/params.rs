//! The parameter panel: m1..m3, k1..k4, c1 as log sliders and typed fields (engineering notation),
//! the paper's value marked on each slider, resets, presets and the units switch.

use stewart_model::params::{ParamKind, ParamName, Parameters};
use stewart_model::scenario::Scenario;

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::units::{Quantity, Units, format_eng};
use crate::views::field::{FieldState, NumberField, show_error};

/// The presets shipped in `assets/presets/`, compiled in so they work offline.
pub const PRESETS: [(&str, &str); 7] = [
    (
        "paper_default",
        include_str!("../../../../assets/presets/paper_default.json"),
    ),
    (
        "undamped",
        include_str!("../../../../assets/presets/undamped.json"),
    ),
    (
        "soft_coil_spring",
        include_str!("../../../../assets/presets/soft_coil_spring.json"),
    ),
    (
        "stiff_coil_spring",
        include_str!("../../../../assets/presets/stiff_coil_spring.json"),
    ),
    (
        "heavier_payload",
        include_str!("../../../../assets/presets/heavier_payload.json"),
    ),
    (
        "docking_impact",
        include_str!("../../../../assets/presets/docking_impact.json"),
    ),
    (
        "resonance_470hz",
        include_str!("../../../../assets/presets/resonance_470hz.json"),
    ),
];

/// The state of each parameter's field: its text and the message for a rejected value.
#[derive(Debug, Clone, Default)]
pub struct Fields {
    /// One per parameter in [`ParamName::ALL`] order (display units).
    pub state: [FieldState; 8],
}

impl Fields {
    /// Fields showing the given parameters.
    pub fn from_params(p: &Parameters, units: Units) -> Self {
        Self {
            state: ParamName::ALL
                .map(|n| FieldState::showing(Quantity::of(n.kind()).to_display(units, p.get(n)))),
        }
    }
}

/// The slider range of a parameter [SI].
pub fn slider_range(name: ParamName) -> (f64, f64) {
    let paper = name.paper_value();
    match name.kind() {
        ParamKind::Mass => (paper / 10.0, paper * 10.0),
        ParamKind::Stiffness => (paper / 100.0, paper * 100.0),
        ParamKind::Damping => (0.0, 1e7),
    }
}

/// Loads a preset by name; the error names what is wrong.
pub fn preset(name: &str) -> Result<Scenario, String> {
    let (_, text) = PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| format!("no preset named {name}"))?;
    Scenario::from_json(text).map_err(|e| e.to_string())
}

/// The parameter panel's own state: what is typed in each field, and what it was built from.
#[derive(Debug, Default)]
pub struct ParamsPanel {
    /// The typed text and the errors.
    pub fields: Fields,
    /// The parameters and units the fields show; when either changes elsewhere they are rebuilt.
    shown: Option<(Parameters, Units)>,
}

impl ParamsPanel {
    /// Rebuilds the fields if the parameters or units changed since they were built.
    fn sync(&mut self, p: &Parameters, units: Units) {
        if self.shown != Some((*p, units)) {
            self.fields = Fields::from_params(p, units);
            self.shown = Some((*p, units));
        }
    }

    /// Draws the panel.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        self.sync(&ctx.scenario().parameters, ctx.units());
        ui.heading("Parameters");
        ui.horizontal(|ui| {
            ui.label("Units:");
            let mut units = ctx.units();
            ui.selectable_value(&mut units, Units::Si, "SI");
            ui.selectable_value(&mut units, Units::Us, "US customary");
            if units != ctx.units() {
                ctx.send(AppCommand::SetUnits(units));
            }
        });
        ui.horizontal(|ui| {
            if ui
                .button("Reset to paper")
                .on_hover_text("k1..k4, m1..m3 from the paper; c1 = 1e4 N s/m (assumed)")
                .clicked()
            {
                ctx.send(AppCommand::SetParameters(Parameters::paper()));
            }
            ui.menu_button("Presets", |ui| {
                for (name, text) in PRESETS {
                    let title = Scenario::from_json(text)
                        .map(|s| s.name)
                        .unwrap_or_else(|_| name.to_owned());
                    if ui.button(title).clicked() {
                        match preset(name) {
                            Ok(s) => ctx.send(AppCommand::SetScenario(Box::new(s))),
                            Err(e) => ctx.notice(format!("Preset {name} could not be loaded: {e}")),
                        }
                        ui.close();
                    }
                }
            });
        });
        ui.separator();
        for (index, name) in ParamName::ALL.into_iter().enumerate() {
            self.parameter_ui(ctx, ui, index, name);
            ui.add_space(4.0);
        }
        ui.separator();
        match ctx.scenario().source_of(ParamName::C1) {
            Some(src) => {
                ui.label(format!("c1 is not given by the paper; this one was {src}."));
            }
            None => {
                ui.label("c1 is not given by the paper: it must be found by experiment (the Calibrate view does that). The default 1e4 N s/m is an assumption.");
            }
        }
    }

    fn parameter_ui(
        &mut self,
        ctx: &mut ViewCtx<'_>,
        ui: &mut egui::Ui,
        index: usize,
        name: ParamName,
    ) {
        let units = ctx.units();
        let q = Quantity::of(name.kind());
        let p = ctx.scenario().parameters;
        let value = p.get(name);
        let paper = name.paper_value();
        let mut label_id = None;
        let highlighted = ctx.highlight() == Some(name);
        let row = ui.horizontal(|ui| {
            let source = ctx.scenario().source_of(name);
            let label = match (source, name) {
                (Some(_), _) => format!("{name} (calibrated)"),
                (None, ParamName::C1) => "c1 (assumed)".to_owned(),
                (None, _) => name.as_str().to_owned(),
            };
            let hover = match source {
                Some(src) => format!("{}\n\nThis value: {src}.", name.description()),
                None => name.description().to_owned(),
            };
            let label = ui
                .label(egui::RichText::new(label).strong())
                .on_hover_text(hover);
            label_id = Some(label.id);
            // While it has focus a field shows the model's value in full (221.42487, not
            // 221.4249); moving focus through it changes nothing.
            let display = q.to_display(units, value);
            let out = NumberField::new(("field", index), name.as_str(), q.unit(units))
                .width(96.0)
                .labelled_by(label.id)
                .spoken(name.noun())
                .hover(format!("{} Accepts 5.08e4 or 50.8k.", name.description()))
                .show(ui, &mut self.fields.state[index], display, |v| {
                    p.with(name, q.to_si(units, v))
                        .map(|_| ())
                        .map_err(|e| e.to_string())
                });
            if let Some(v) = out.committed
                && let Ok(next) = p.with(name, q.to_si(units, v))
            {
                ctx.send(AppCommand::SetParameters(next));
            }
            ui.label(q.unit(units));
            let at_paper = (value - paper).abs() <= 1e-12 * paper.abs();
            if ui
                .add_enabled(
                    !at_paper,
                    crate::theme::small_button(ui, egui::Button::new("reset")),
                )
                .on_hover_text(format!(
                    "reset to the paper's {} {}",
                    format_eng(q.to_display(units, paper)),
                    q.unit(units)
                ))
                .clicked()
            {
                ctx.send(AppCommand::SetParameter(name, paper));
            }
        });
        if highlighted {
            // The open lesson points at this parameter.
            ui.painter().rect_stroke(
                row.response.rect.expand(3.0),
                4.0,
                egui::Stroke::new(2.0, crate::theme::marker(ui.visuals())),
                egui::StrokeKind::Outside,
            );
        }
        show_error(ui, self.fields.state[index].error.as_deref());
        let (lo, hi) = slider_range(name);
        let mut display = q.to_display(units, value);
        let (dlo, dhi) = (q.to_display(units, lo), q.to_display(units, hi));
        let slider = egui::Slider::new(&mut display, dlo..=dhi)
            .logarithmic(true)
            .smallest_positive(q.to_display(
                units,
                if name.kind() == ParamKind::Damping {
                    10.0
                } else {
                    lo
                },
            ))
            .show_value(false)
            .clamping(egui::SliderClamping::Never);
        // The slider, and what the parameter is in a few words beside it (the hover says more).
        let mut response = ui
            .horizontal(|ui| {
                let r = ui.add_sized([ui.available_width().min(170.0), 18.0], slider);
                ui.weak(short_words(name));
                r
            })
            .inner;
        if let Some(id) = label_id {
            response = response.labelled_by(id);
        }
        paper_marker(ui, &response, name, lo, hi);
        if response.changed() {
            match p.with(name, q.to_si(units, display)) {
                Ok(next) => {
                    self.fields.state[index].error = None;
                    ctx.send(AppCommand::SetParameters(next));
                }
                Err(e) => self.fields.state[index].error = Some(e.to_string()),
            }
        }
    }
}

/// What a parameter is, in a few words (its description says it in full).
fn short_words(name: ParamName) -> &'static str {
    match name {
        ParamName::M1 => "actuators, platform, sensors",
        ParamName::M2 => "load ring, I-beams",
        ParamName::M3 => "crossbeam, 1/3 coil spring",
        ParamName::K1 => "actuators",
        ParamName::K2 => "force sensors",
        ParamName::K3 => "crossbeam",
        ParamName::K4 => "coil spring",
        ParamName::C1 => "actuator damping",
    }
}

/// A yellow tick on the slider rail at the paper's value.
fn paper_marker(ui: &egui::Ui, response: &egui::Response, name: ParamName, lo: f64, hi: f64) {
    let paper = name.paper_value();
    let (lo, paper) = if lo <= 0.0 {
        (10.0, paper.max(10.0))
    } else {
        (lo, paper)
    };
    let frac = ((paper / lo).ln() / (hi / lo).ln()).clamp(0.0, 1.0);
    let rect = response.rect;
    let inset = rect.height() / 2.0;
    #[allow(clippy::cast_possible_truncation)]
    let x = rect.left() + inset + (rect.width() - 2.0 * inset) * frac as f32;
    let color = crate::theme::marker(ui.visuals());
    ui.painter().line_segment(
        [egui::pos2(x, rect.top()), egui::pos2(x, rect.top() + 5.0)],
        egui::Stroke::new(2.0, color),
    );
}
