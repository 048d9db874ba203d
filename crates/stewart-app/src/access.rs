//! The accessibility tree egui builds each frame, kept as a flat list of widgets (role, name, value,
//! bounds) for the browser, where eframe drops it: the browser tests find a control by its name
//! there and press it with real pointer and key events at its place on the canvas.

use egui::accesskit;

/// One node of the tree: what a screen reader would announce, and where it is drawn.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Widget {
    /// The AccessKit role, as its Rust name ("Button", "TextInput", "Label", ...).
    pub role: String,
    /// The accessible name (a label's text is its name).
    pub name: String,
    /// The current text of a text field, or the number of a slider, as text.
    pub value: Option<String>,
    /// Checked or selected, for toggles.
    pub toggled: Option<bool>,
    pub focused: bool,
    pub disabled: bool,
    /// Left, top, width, height in egui points (CSS pixels at zoom 1), or none when not placed.
    pub rect: Option<[f32; 4]>,
}

/// The egui plugin that keeps the last frame's tree (only while AccessKit output is enabled).
#[derive(Default)]
pub struct AccessTree {
    widgets: Vec<Widget>,
}

impl AccessTree {
    /// The widgets of the last frame that produced a tree, in the tree's order.
    pub fn widgets(&self) -> &[Widget] {
        &self.widgets
    }
}

impl egui::Plugin for AccessTree {
    fn debug_name(&self) -> &'static str {
        "stewart access tree"
    }

    fn output_hook(&mut self, _ctx: &egui::Context, output: &mut egui::FullOutput) {
        if let Some(update) = &output.platform_output.accesskit_update {
            self.widgets = flatten(update);
        }
    }
}

/// The update's nodes in depth-first order from its root (nodes no parent names come last).
fn flatten(update: &accesskit::TreeUpdate) -> Vec<Widget> {
    use std::collections::HashMap;
    let by_id: HashMap<accesskit::NodeId, &accesskit::Node> =
        update.nodes.iter().map(|(id, n)| (*id, n)).collect();
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::with_capacity(update.nodes.len());
    let mut stack: Vec<accesskit::NodeId> = update
        .tree
        .as_ref()
        .map(|t| vec![t.root])
        .unwrap_or_default();
    // Roots first, then anything unreachable (kept, so no widget is lost).
    let mut rest: Vec<accesskit::NodeId> = update.nodes.iter().map(|(id, _)| *id).collect();
    rest.reverse();
    while let Some(id) = stack.pop().or_else(|| rest.pop()) {
        if !seen.insert(id) {
            continue;
        }
        let Some(node) = by_id.get(&id) else {
            continue;
        };
        let mut w = widget(node, id == update.focus);
        if w.name.is_empty() {
            // Named by its label (a text field beside "m1"), as a screen reader names it.
            w.name = node
                .labelled_by()
                .iter()
                .filter_map(|l| by_id.get(l))
                .map(|l| l.value().or(l.label()).unwrap_or_default())
                .collect::<Vec<_>>()
                .join(" ");
        }
        out.push(w);
        for child in node.children().iter().rev() {
            stack.push(*child);
        }
    }
    out
}

fn widget(node: &accesskit::Node, focused: bool) -> Widget {
    let role = node.role();
    let (name, value) = if role == accesskit::Role::Label {
        (node.value().unwrap_or_default().to_owned(), None)
    } else {
        let value = node
            .value()
            .map(str::to_owned)
            .or_else(|| node.numeric_value().map(|v| v.to_string()));
        (node.label().unwrap_or_default().to_owned(), value)
    };
    Widget {
        role: format!("{role:?}"),
        name,
        value,
        toggled: node.toggled().map(|t| t == accesskit::Toggled::True),
        focused,
        disabled: node.is_disabled(),
        #[allow(clippy::cast_possible_truncation)]
        rect: node.bounds().map(|b| {
            [
                b.x0 as f32,
                b.y0 as f32,
                (b.x1 - b.x0) as f32,
                (b.y1 - b.y0) as f32,
            ]
        }),
    }
}
