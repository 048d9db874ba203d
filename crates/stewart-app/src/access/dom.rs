//! Which page element stands for each widget of the tree (a button, a text field, a slider, a
//! figure with its description, a line of text), with the name a screen reader reads for it;
//! the browser's mirror builds exactly these, and the native tests check them.

use super::tree::{Numeric, Widget};

/// The kind of page element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Tag {
    /// `<button>`; pressed or not for a toggle, open or closed for a menu or a fold.
    Button,
    /// `<input type=checkbox>`.
    Checkbox,
    /// `<button role=radio>`.
    Radio,
    /// `<input type=text>`.
    TextInput,
    /// `<textarea>`.
    TextArea,
    /// `<input type=range>`.
    Range,
    /// `<input type=number>`.
    Number,
    /// `<button aria-haspopup=listbox>`: a drop-down choice.
    Combo,
    /// `<div role=progressbar>`.
    Progress,
    /// `<h2>`.
    Heading,
    /// `<div role=img>` with its description, followed by its data table on demand.
    Figure,
    /// `<p>`: a line of text.
    Text,
}

impl Tag {
    /// Takes part in the keyboard's Tab order.
    pub fn interactive(self) -> bool {
        !matches!(self, Self::Progress | Self::Heading | Self::Text)
    }
}

/// One element of the mirror.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Element {
    /// The widget's id.
    pub key: u64,
    pub tag: Tag,
    /// The accessible name: the widget's name, then its description for a control
    /// ("k4, coil spring stiffness, 50.8 kN/m"); a figure's title.
    pub name: String,
    /// A figure's description (what it shows, its peaks); read after its name.
    pub description: Option<String>,
    /// A text field's text.
    pub value: Option<String>,
    /// A slider's number and range.
    pub numeric: Option<Numeric>,
    /// Checked, selected or pressed.
    pub checked: Option<bool>,
    /// Open or closed.
    pub expanded: Option<bool>,
    pub disabled: bool,
    /// egui's keyboard focus is here.
    pub focused: bool,
    /// A figure's id (its data table is the figure's CSV).
    pub figure: Option<String>,
    /// Where the widget is drawn (points).
    pub rect: Option<[f32; 4]>,
}

/// The elements for a frame's widgets, in the tree's (reading) order. Containers, unnamed
/// labels and nodes with nothing to read are left out; a control always has an element, named
/// or not (the tests find the unnamed ones).
pub fn plan(widgets: &[Widget]) -> Vec<Element> {
    let mut out: Vec<Element> = Vec::with_capacity(widgets.len());
    for w in widgets {
        let Some(tag) = tag_of(w) else { continue };
        let control = tag.interactive() && tag != Tag::Figure;
        let mut name = w.name.trim().to_owned();
        let description = w
            .description
            .as_deref()
            .map(str::trim)
            .filter(|d| !d.is_empty());
        if (control || tag == Tag::Text)
            && let Some(d) = description
        {
            name = if name.is_empty() {
                d.to_owned()
            } else {
                format!("{name}, {d}")
            };
        }
        if tag == Tag::Text {
            if name.is_empty() {
                continue;
            }
            // A label repeating the control just before it (a button's own text) is read once.
            if out
                .last()
                .is_some_and(|e| e.tag != Tag::Text && e.name == name)
            {
                continue;
            }
        }
        out.push(Element {
            key: w.id,
            tag,
            name,
            description: if control || tag == Tag::Text {
                None
            } else {
                description.map(str::to_owned)
            },
            value: w.value.clone(),
            numeric: w.numeric,
            checked: w.toggled,
            expanded: w.expanded,
            disabled: w.disabled,
            focused: w.focused,
            figure: w.author_id.clone().filter(|_| tag == Tag::Figure),
            rect: w.rect,
        });
    }
    out
}

fn tag_of(w: &Widget) -> Option<Tag> {
    Some(match w.role.as_str() {
        "Button" | "DefaultButton" | "Link" | "MenuItem" | "DisclosureTriangle" | "Tab" => {
            if w.clickable || w.focusable {
                Tag::Button
            } else {
                Tag::Text
            }
        }
        "CheckBox" | "Switch" | "MenuItemCheckBox" => Tag::Checkbox,
        "RadioButton" | "MenuItemRadio" => Tag::Radio,
        "TextInput" | "SearchInput" | "EditableComboBox" => Tag::TextInput,
        "MultilineTextInput" => Tag::TextArea,
        "Slider" => Tag::Range,
        "SpinButton" | "NumberInput" => Tag::Number,
        "ComboBox" => Tag::Combo,
        "ProgressIndicator" => Tag::Progress,
        "Heading" => Tag::Heading,
        "Image" | "Figure" if w.author_id.is_some() => Tag::Figure,
        // A picture that is no figure (the stack): its name and description as a line of text.
        "Image" | "Figure" => Tag::Text,
        "Label" | "Paragraph" | "Tooltip" => Tag::Text,
        _ => return None,
    })
}

/// Names no person would call a control by: what a widget is, not what it does.
pub const GENERIC_NAMES: [&str; 10] = [
    "DragValue",
    "TextEdit",
    "Button",
    "Slider",
    "Checkbox",
    "ComboBox",
    "Widget",
    "Unknown",
    "Label",
    "?",
];

/// The controls whose name is empty or generic, as "role 'name'" (the tests list them).
pub fn unnamed(elements: &[Element]) -> Vec<String> {
    elements
        .iter()
        .filter(|e| e.tag.interactive())
        .filter(|e| {
            let n = e.name.trim();
            n.is_empty() || GENERIC_NAMES.iter().any(|g| n.eq_ignore_ascii_case(g))
        })
        .map(|e| format!("{:?} '{}'", e.tag, e.name))
        .collect()
}
