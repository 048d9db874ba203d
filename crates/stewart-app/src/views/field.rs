//! The one number field of the app: engineering notation when idle and the value in full while it
//! has focus; plain or engineering notation typed, with or without the unit; applied on Enter or
//! when focus leaves it, never half typed; a refused entry explained under it, in its label's words.

use stewart_model::error::ModelError;

use crate::units::{format_eng, format_full};

/// What a field shows and what it last refused. Kept by the field's owner (the parameter panel)
/// or in egui's memory ([`NumberField::show_remembered`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FieldState {
    /// The text in the box.
    pub text: String,
    /// Why the last entry was refused, in the label's words; shown under the field.
    pub error: Option<String>,
    /// The bits of the value the text was made from (a change elsewhere rebuilds the text).
    shown_for: Option<u64>,
}

impl FieldState {
    /// A field showing `value` (display units), with no message.
    pub fn showing(value: f64) -> Self {
        Self {
            text: format_eng(value),
            error: None,
            shown_for: Some(value.to_bits()),
        }
    }
}

/// A number field: its id, the words of its label (for messages), its unit and width.
pub struct NumberField<'a> {
    id_salt: egui::IdSalt,
    words: &'a str,
    unit: &'a str,
    width: f32,
    label: Option<egui::Id>,
    hover: Option<String>,
    spoken: Option<&'a str>,
}

/// What the field did this frame.
pub struct FieldOutput {
    /// The text box's response.
    pub response: egui::Response,
    /// The number the user entered, accepted by the check (display units), this frame only.
    pub committed: Option<f64>,
    /// Why the last entry was refused, for the caller to show under the field.
    pub error: Option<String>,
}

impl<'a> NumberField<'a> {
    /// A field named `words` (as its label reads, e.g. "control rate") in `unit`.
    pub fn new(id_salt: impl egui::AsIdSalt, words: &'a str, unit: &'a str) -> Self {
        Self {
            id_salt: egui::IdSalt::new(id_salt),
            words,
            unit,
            width: 80.0,
            label: None,
            hover: None,
            spoken: None,
        }
    }

    /// What the quantity is, in words a screen reader says after the label ("coil spring
    /// stiffness"); the value and unit follow it.
    #[must_use]
    pub fn spoken(mut self, noun: &'a str) -> Self {
        self.spoken = Some(noun);
        self
    }

    /// The box's width [points].
    #[must_use]
    pub fn width(mut self, width: f32) -> Self {
        self.width = width;
        self
    }

    /// The label that names the field for a screen reader.
    #[must_use]
    pub fn labelled_by(mut self, label: egui::Id) -> Self {
        self.label = Some(label);
        self
    }

    /// The text shown on hover.
    #[must_use]
    pub fn hover(mut self, text: impl Into<String>) -> Self {
        self.hover = Some(text.into());
        self
    }

    /// Draws the field for `value` (display units) with its state kept in egui's memory; the
    /// caller shows `error` under it.
    pub fn show_remembered(
        self,
        ui: &mut egui::Ui,
        value: f64,
        check: impl FnOnce(f64) -> Result<(), String>,
    ) -> FieldOutput {
        let key = ui.make_persistent_id(self.id_salt).with("state");
        let mut state: FieldState = ui
            .data(|d| d.get_temp(key))
            .unwrap_or_else(|| FieldState::showing(value));
        let out = self.show(ui, &mut state, value, check);
        ui.data_mut(|d| d.insert_temp(key, state));
        out
    }

    /// Draws the field for `value` (display units). An entry is parsed, then `check`ed (its
    /// message, in the label's words, is kept in `state.error`); the caller draws the message
    /// ([`show_error`]) where it belongs.
    pub fn show(
        self,
        ui: &mut egui::Ui,
        state: &mut FieldState,
        value: f64,
        check: impl FnOnce(f64) -> Result<(), String>,
    ) -> FieldOutput {
        let id = ui.make_persistent_id(self.id_salt);
        let focused = ui.memory(|m| m.has_focus(id));
        if !focused {
            if state.shown_for != Some(value.to_bits()) {
                // Changed elsewhere (a preset, a slider, undo): show the new value.
                *state = FieldState::showing(value);
            } else if state.text == format_full(value) {
                state.text = format_eng(value);
            }
        }
        // Enter applies and keeps the focus here, so Tab goes on to the next field.
        let mut response = ui.add(
            egui::TextEdit::singleline(&mut state.text)
                .id(id)
                .desired_width(self.width)
                // Its width even where the layout offers less (a grid column sized last frame).
                .min_size(egui::vec2(self.width, 0.0))
                .return_key(None),
        );
        if let Some(label) = self.label {
            response = response.labelled_by(label);
        }
        if let Some(hover) = &self.hover {
            response = response.on_hover_text(hover);
        }
        // Read after the name: "coil spring stiffness, 50787 N/m".
        ui.ctx().accesskit_node_builder(id, |b| {
            let shown = if self.unit.is_empty() {
                format_eng(value)
            } else {
                format!("{} {}", format_eng(value), self.unit)
            };
            b.set_description(match self.spoken {
                Some(noun) => format!("{noun}, {shown}"),
                None => shown,
            });
        });
        if response.gained_focus() && state.text == format_eng(value) {
            state.text = format_full(value);
        }
        let enter = response.has_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let escape = response.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Escape));
        let mut committed = None;
        if escape {
            *state = FieldState::showing(value);
        } else if enter || response.lost_focus() {
            committed = self.commit(state, value, response.has_focus(), check);
        }
        FieldOutput {
            response,
            committed,
            error: state.error.clone(),
        }
    }

    /// Applies the typed text: unedited, nothing; not a number, or refused by `check`, a
    /// message and the old value kept; otherwise the new value.
    fn commit(
        &self,
        state: &mut FieldState,
        value: f64,
        focused: bool,
        check: impl FnOnce(f64) -> Result<(), String>,
    ) -> Option<f64> {
        let text = state.text.trim().to_owned();
        if text == format_full(value) || text == format_eng(value) {
            state.error = None;
            return None;
        }
        let Some(v) = parse_with_unit(&text, self.unit) else {
            let unit = if self.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", self.unit)
            };
            state.error = Some(format!(
                "{}: '{text}' is not a number; type e.g. 1500, 1.5e3 or 1.5k{unit}.",
                capitalized(self.words)
            ));
            return None;
        };
        match check(v) {
            Ok(()) => {
                state.error = None;
                state.text = if focused {
                    format_full(v)
                } else {
                    format_eng(v)
                };
                state.shown_for = Some(v.to_bits());
                Some(v)
            }
            Err(message) => {
                state.error = Some(message);
                None
            }
        }
    }
}

/// A field's message, in the error colour, if it has one.
pub fn show_error(ui: &mut egui::Ui, error: Option<&str>) {
    if let Some(e) = error {
        ui.colored_label(crate::theme::error(ui.visuals()), e);
    }
}

/// An engine error about one field, told in the words of its label ("Control rate must be from
/// 1 to 1e6 Hz; 5e6 is not.") instead of the engine's field name.
pub fn in_words(words: &str, e: &ModelError) -> String {
    let words = capitalized(words);
    match e {
        ModelError::OutOfRange { value, allowed, .. } => {
            format!("{words} must be {allowed}; {value} is not.")
        }
        ModelError::TooLarge {
            what,
            requested,
            limit,
        } => format!("{words}: that needs {requested} {what}, more than the {limit} allowed."),
        other => format!("{words}: {other}"),
    }
}

/// The words with their first letter in capitals, unless they start with a symbol ("m1", "x2").
pub fn capitalized(words: &str) -> String {
    let first = words.split_whitespace().next().unwrap_or("");
    if first.chars().count() < 3 || !first.chars().all(char::is_alphabetic) {
        return words.to_owned();
    }
    let mut chars = words.chars();
    chars.next().map_or_else(String::new, |c| {
        c.to_uppercase().chain(chars).collect::<String>()
    })
}

/// A typed value in plain or engineering notation, with or without the field's unit
/// (`5ms` or `5 ms` in seconds is 0.005, `50.8k N/m` is 50,800); anything else is refused
/// (`None`: the field keeps its value).
pub fn parse_with_unit(text: &str, unit: &str) -> Option<f64> {
    let t = text.trim();
    let t = if unit.is_empty() {
        t
    } else {
        t.strip_suffix(unit).map_or(t, str::trim_end)
    };
    stewart_model::input::parse_number(t)
}
