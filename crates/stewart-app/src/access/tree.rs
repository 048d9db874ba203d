//! The accessibility tree egui builds each frame, kept as a flat list of widgets (role, name,
//! value, bounds, the actions each takes) for the browser, where eframe drops it, and the inbox
//! through which the page's mirror of it sends assistive technology's actions back to egui.

use std::sync::{Arc, Mutex};

use egui::accesskit;

/// One node of the tree: what a screen reader would announce, and where it is drawn.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Widget {
    /// The node's id (egui's widget id), the target of the actions sent back.
    pub id: u64,
    /// The AccessKit role, as its Rust name ("Button", "TextInput", "Label", ...).
    pub role: String,
    /// The accessible name (a label's text is its name).
    pub name: String,
    /// More words after the name: a field's quantity and value, a figure's description.
    pub description: Option<String>,
    /// The current text of a text field, or the number of a slider, as text.
    pub value: Option<String>,
    /// A slider's or spin button's number, range and step.
    pub numeric: Option<Numeric>,
    /// Checked or selected, for toggles.
    pub toggled: Option<bool>,
    /// Open or closed, for a collapsing header or a menu button.
    pub expanded: Option<bool>,
    pub focused: bool,
    pub disabled: bool,
    /// Takes a click (buttons, checkboxes, links).
    pub clickable: bool,
    /// Takes keyboard focus.
    pub focusable: bool,
    /// An id the app gave the node (a figure's id).
    pub author_id: Option<String>,
    /// Left, top, width, height in egui points (CSS pixels at zoom 1), or none when not placed.
    pub rect: Option<[f32; 4]>,
}

/// A number with its range and step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Numeric {
    pub value: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub step: Option<f64>,
}

/// What the page's mirror sends back: events for the next frame's input, and whether one of its
/// elements holds the keyboard focus (then egui counts as focused, and draws its focus ring).
#[derive(Debug, Default)]
pub struct InboxState {
    pub events: Vec<egui::Event>,
    pub mirror_focused: bool,
}

/// Shared between the plugin (which drains it into each frame's input) and the page's mirror.
pub type Inbox = Arc<Mutex<InboxState>>;

/// What mirrors each new tree (the browser's page elements), given the inbox for its actions.
pub type Mirror = fn(&egui::Context, &[Widget], &Inbox);

/// The egui plugin that keeps the last frame's tree (only while AccessKit output is enabled),
/// hands each new one to its mirror, and feeds the mirror's actions into the next frame.
#[derive(Default)]
pub struct AccessTree {
    widgets: Vec<Widget>,
    inbox: Inbox,
    mirror: Option<Mirror>,
    /// Frames whose tree differed from the one before.
    changed_trees: u64,
}

impl AccessTree {
    /// The plugin with a mirror of each new tree.
    pub fn mirrored_by(mirror: Mirror) -> Self {
        Self {
            mirror: Some(mirror),
            ..Self::default()
        }
    }

    /// The widgets of the last frame that produced a tree, in the tree's order.
    pub fn widgets(&self) -> &[Widget] {
        &self.widgets
    }

    /// The inbox the page's mirror posts actions to.
    pub fn inbox(&self) -> Inbox {
        Arc::clone(&self.inbox)
    }

    /// How many frames produced a tree different from the one before.
    pub fn changed_trees(&self) -> u64 {
        self.changed_trees
    }
}

/// Locks the inbox, whatever a panic elsewhere left in it.
pub fn lock(inbox: &Inbox) -> std::sync::MutexGuard<'_, InboxState> {
    inbox
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl egui::Plugin for AccessTree {
    fn debug_name(&self) -> &'static str {
        "stewart access tree"
    }

    fn input_hook(&mut self, _ctx: &egui::Context, input: &mut egui::RawInput) {
        let mut inbox = lock(&self.inbox);
        input.events.append(&mut inbox.events);
        if inbox.mirror_focused {
            input.focused = true;
        }
    }

    fn output_hook(&mut self, ctx: &egui::Context, output: &mut egui::FullOutput) {
        if let Some(update) = &output.platform_output.accesskit_update {
            let widgets = flatten(update);
            if widgets != self.widgets {
                self.changed_trees += 1;
                self.widgets = widgets;
                if let Some(mirror) = self.mirror {
                    mirror(ctx, &self.widgets, &self.inbox);
                }
            }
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
        let mut w = widget(id, node, id == update.focus);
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

fn widget(id: accesskit::NodeId, node: &accesskit::Node, focused: bool) -> Widget {
    use accesskit::Action;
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
    let numeric = node.numeric_value().map(|value| Numeric {
        value,
        min: node.min_numeric_value(),
        max: node.max_numeric_value(),
        step: node.numeric_value_step(),
    });
    Widget {
        id: id.0,
        role: format!("{role:?}"),
        name,
        description: node.description().map(str::to_owned),
        value,
        numeric,
        toggled: node.toggled().map(|t| t == accesskit::Toggled::True),
        expanded: node.is_expanded(),
        focused,
        disabled: node.is_disabled(),
        clickable: node.supports_action(Action::Click),
        focusable: node.supports_action(Action::Focus),
        author_id: node.author_id().map(str::to_owned),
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
