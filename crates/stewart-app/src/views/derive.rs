//! The derivation view: the paper's Sections III-IV as a worked calculation with editable inputs,
//! each formula, the recomputed value beside the printed one, the discrepancies flagged, the
//! alternative actuator projection, and "apply to model" (undoable).

use stewart_model::derivation::{Agreement, DerivationInputs, Projection};

use crate::command::AppCommand;
use crate::context::ViewCtx;
use crate::units::format_eng;

/// The input field of the derivation behind a step key, if the step is an editable input (the
/// engine's table of inputs, [`DerivationInputs::FIELDS`]).
pub fn input_mut<'a>(inputs: &'a mut DerivationInputs, key: &str) -> Option<&'a mut f64> {
    DerivationInputs::FIELDS
        .iter()
        .find(|f| f.key == key)
        .and_then(|f| (f.get_mut)(inputs))
}

/// The derivation view (no state of its own).
#[derive(Debug, Default)]
pub struct DeriveView;

impl DeriveView {
    /// Draws the derivation view.
    pub fn ui(&mut self, ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
        derive_view_ui(ctx, ui);
    }
}

fn derive_view_ui(ctx: &mut ViewCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("Derivation of the stiffnesses and masses (Sections III-IV)");
    let Some(analysis) = ctx.derived.analysis.as_ref() else {
        ui.label("The derivation cannot run on these inputs.");
        return;
    };
    let derivation = match &analysis.derivation {
        Ok(d) => d,
        Err(e) => {
            ui.colored_label(crate::theme::error(ui.visuals()), e);
            return;
        }
    };
    let mut inputs = ctx.scenario().derivation;
    ui.horizontal_wrapped(|ui| {
        ui.label("Actuator projection:");
        ui.selectable_value(
            &mut inputs.projection,
            Projection::Paper,
            "the paper's (k sin, k cos, in series)",
        );
        ui.selectable_value(
            &mut inputs.projection,
            Projection::InclinedStrut,
            "inclined strut (k sin^2 + k cos^2, parallel)",
        );
        let mut extra = inputs.extra_bending_stiffness_n_per_m.is_some();
        if ui
            .checkbox(&mut extra, "inferred third bending element")
            .on_hover_text("reproduces the printed k_eq,bend; not printed by the paper")
            .changed()
        {
            inputs.extra_bending_stiffness_n_per_m =
                extra.then(stewart_model::derivation::inferred_extra_bending_n_per_m);
        }
        if ui.button("Reset inputs to the paper's").clicked() {
            inputs = DerivationInputs::paper();
        }
    });
    let p = derivation.parameters;
    ui.horizontal_wrapped(|ui| {
        ui.label(format!(
            "Result: k1 {} k2 {} k3 {} k4 {} N/m, m1 {} m2 {} m3 {} kg",
            format_eng(p.k1_n_per_m),
            format_eng(p.k2_n_per_m),
            format_eng(p.k3_n_per_m),
            format_eng(p.k4_n_per_m),
            format_eng(p.m1_kg),
            format_eng(p.m2_kg),
            format_eng(p.m3_kg)
        ));
        if ui
            .button("Apply to model")
            .on_hover_text("push k1..k4 and m1..m3 into the parameters (c1 is kept)")
            .clicked()
        {
            ctx.send(AppCommand::ApplyDerivation);
        }
        if ui
            .add_enabled(ctx.can_undo, egui::Button::new("Undo apply"))
            .clicked()
        {
            ctx.send(AppCommand::UndoApply);
        }
    });
    for d in &derivation.discrepancies {
        ui.colored_label(crate::theme::notice(ui.visuals()), format!("! {d}"));
    }
    crate::theme::page_scroll(ui, egui::ScrollArea::both()).show(ui, |ui| {
        egui::Grid::new("derivation")
            .striped(true)
            .num_columns(5)
            .show(ui, |ui| {
                for h in [
                    "symbol (and its formula)",
                    "value",
                    "unit",
                    "paper prints",
                    "verdict",
                ] {
                    ui.strong(h);
                }
                ui.end_row();
                for step in &derivation.steps {
                    // The formula sits under its symbol, wrapped, so that the table fits beside
                    // the stack at 1024 points and up (it scrolls sideways below that).
                    let label = ui
                        .vertical(|ui| {
                            ui.set_max_width(FORMULA_WIDTH);
                            let label = ui.label(&step.symbol);
                            if step.formula != "input" {
                                ui.add(
                                    egui::Label::new(egui::RichText::new(&step.formula).small())
                                        .wrap(),
                                );
                            }
                            label
                        })
                        .inner;
                    let label_id = label.id;
                    if let Some(n) = &step.note {
                        label.on_hover_text(n);
                    }
                    let mut edited = inputs;
                    if let Some(v) = input_mut(&mut edited, &step.key) {
                        let speed = v.abs() * 0.001 + 1e-12;
                        let r = ui
                            .add(
                                egui::DragValue::new(v)
                                    .speed(speed)
                                    .custom_formatter(|x, _| format_eng(x)),
                            )
                            .labelled_by(label_id);
                        if r.changed() {
                            inputs = edited;
                        }
                    } else {
                        ui.label(format_eng(step.value));
                    }
                    ui.label(&step.unit);
                    ui.label(step.printed.as_deref().unwrap_or_default());
                    let v = ui.visuals();
                    let (text, color) = match step.agreement {
                        Agreement::Agrees => ("agrees".to_owned(), crate::theme::good(v)),
                        Agreement::LastDigit => {
                            ("last digit off".to_owned(), crate::theme::notice(v))
                        }
                        Agreement::Disagrees => (
                            format!(
                                "DOES NOT FOLLOW ({:+.3} %)",
                                100.0 * step.line_relative_error.unwrap_or(0.0)
                            ),
                            crate::theme::error(v),
                        ),
                        Agreement::Input => ("input".to_owned(), v.weak_text_color()),
                        Agreement::NotPrinted => (String::new(), v.weak_text_color()),
                    };
                    ui.colored_label(color, text);
                    ui.end_row();
                }
            });
    });
    if inputs != ctx.scenario().derivation {
        ctx.send(AppCommand::SetDerivationInputs(inputs));
    }
}

/// The width a formula wraps at under its symbol [points].
const FORMULA_WIDTH: f32 = 230.0;
