//! The page's mirror of egui's accessibility tree: real buttons, fields, sliders, figures (with
//! their description and data table) and text under the canvas, kept in step with each new tree,
//! and assistive technology's actions on them (focus, click, typing, Enter) sent back to egui.
//! It also holds the live region that announces changed results.

use std::cell::RefCell;
use std::collections::HashMap;

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use web_sys::{Document, HtmlElement, HtmlInputElement, HtmlTextAreaElement};

use crate::access::tree::{Inbox, lock};
use crate::access::{Element, Tag, Widget, plan};

/// Most rows a figure's data table shows (the CSV export has them all).
pub const MAX_TABLE_ROWS: usize = 2000;

/// What keeping the mirror in step costs.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Stats {
    /// Trees mirrored.
    pub syncs: u64,
    /// Their total time [ms].
    pub total_ms: f64,
    /// The longest [ms].
    pub max_ms: f64,
    /// Elements in the mirror now.
    pub elements: usize,
}

struct Entry {
    el: HtmlElement,
    /// What the element shows; none when just made.
    shown: Option<Element>,
    /// The text last sent to egui from this field, until egui's tree shows it.
    sent: Option<String>,
}

struct Table {
    details: HtmlElement,
    /// The table's text as last drawn (rebuilt only when it changes).
    shown: Option<(Vec<String>, Vec<Vec<String>>)>,
}

struct Mirror {
    doc: Document,
    list: HtmlElement,
    live: HtmlElement,
    entries: HashMap<u64, Entry>,
    order: Vec<u64>,
    tables: HashMap<String, Table>,
    inbox: Inbox,
    ctx: egui::Context,
    stats: Stats,
    /// eframe's hidden text entry (it takes the keys typed into a field drawn on the canvas) has
    /// been named.
    agent_named: bool,
    _listeners: Vec<Closure<dyn FnMut(web_sys::Event)>>,
}

thread_local! {
    static MIRROR: RefCell<Option<Mirror>> = const { RefCell::new(None) };
}

fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}

/// Brings the mirror in step with a new tree (builds the mirror on first use).
pub fn sync(ctx: &egui::Context, widgets: &[Widget], inbox: &Inbox) {
    let t0 = now_ms();
    MIRROR.with(|m| {
        let mut m = m.borrow_mut();
        if m.is_none() {
            *m = Mirror::new(ctx, inbox);
        }
        if let Some(m) = m.as_mut() {
            m.sync(&plan(widgets), ctx.zoom_factor());
            let dt = now_ms() - t0;
            m.stats.syncs += 1;
            m.stats.total_ms += dt;
            m.stats.max_ms = m.stats.max_ms.max(dt);
            m.stats.elements = m.entries.len();
        }
    });
}

/// Says `text` in the live region (polite: after what the reader is saying).
pub fn announce(text: &str) {
    MIRROR.with(|m| {
        if let Some(m) = m.borrow().as_ref() {
            m.live.set_text_content(Some(text));
        }
    });
}

/// The mirror's cost so far.
pub fn stats() -> Stats {
    MIRROR.with(|m| m.borrow().as_ref().map(|m| m.stats).unwrap_or_default())
}

/// Fills the data table of figure `fig` when the reader has opened it (called as the figure is
/// drawn, so the table shows what is plotted).
pub fn offer_table(fig: &crate::figure::Figure) {
    MIRROR.with(|m| {
        let mut m = m.borrow_mut();
        let Some(m) = m.as_mut() else { return };
        let doc = m.doc.clone();
        let Some(t) = m.tables.get_mut(&fig.id) else {
            return;
        };
        if !t.details.has_attribute("open") {
            return;
        }
        let data = crate::figure::text::table(fig);
        if t.shown.as_ref() == Some(&data) {
            return;
        }
        fill_table(&doc, &t.details, &fig.title, &data);
        t.shown = Some(data);
    });
}

impl Mirror {
    fn new(ctx: &egui::Context, inbox: &Inbox) -> Option<Self> {
        let doc = web_sys::window()?.document()?;
        let body = doc.body()?;
        let root: HtmlElement = doc.create_element("main").ok()?.dyn_into().ok()?;
        root.set_id("stewart-a11y");
        let _ = root.set_attribute("aria-label", "Stewart Dock");
        let skip: HtmlElement = doc.create_element("button").ok()?.dyn_into().ok()?;
        skip.set_id("stewart-skip");
        let _ = skip.set_attribute("type", "button");
        skip.set_text_content(Some("Skip to results"));
        let list: HtmlElement = doc.create_element("div").ok()?.dyn_into().ok()?;
        list.set_id("stewart-a11y-tree");
        let live: HtmlElement = doc.create_element("div").ok()?.dyn_into().ok()?;
        live.set_id("stewart-live");
        let _ = live.set_attribute("role", "status");
        let _ = live.set_attribute("aria-live", "polite");
        let _ = root.append_child(&skip);
        let _ = root.append_child(&list);
        let _ = root.append_child(&live);
        let _ = body.append_child(&root);
        let mut mirror = Self {
            doc,
            list,
            live,
            entries: HashMap::new(),
            order: Vec::new(),
            tables: HashMap::new(),
            inbox: std::sync::Arc::clone(inbox),
            ctx: ctx.clone(),
            stats: Stats::default(),
            agent_named: false,
            _listeners: Vec::new(),
        };
        mirror.listen(&root, &skip);
        Some(mirror)
    }

    /// One listener per kind of event on the whole mirror; each finds its widget by `data-node`.
    fn listen(&mut self, root: &HtmlElement, skip: &HtmlElement) {
        for kind in ["focusin", "focusout", "click", "input", "keydown", "toggle"] {
            let inbox = std::sync::Arc::clone(&self.inbox);
            let ctx = self.ctx.clone();
            let root_c = root.clone();
            let closure = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
                on_event(kind, &e, &inbox, &ctx, &root_c);
            });
            // `toggle` (a data table opened) does not bubble: listen in the capture phase.
            let _ = root.add_event_listener_with_callback_and_bool(
                kind,
                closure.as_ref().unchecked_ref(),
                kind == "toggle",
            );
            self._listeners.push(closure);
        }
        // Tab on the canvas (egui's own focus moving) goes into the mirror instead, after the
        // widget egui has focused: from there the page's Tab order and a screen reader agree.
        let root_c = root.clone();
        let closure = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
            let Some(k) = e.dyn_ref::<web_sys::KeyboardEvent>() else {
                return;
            };
            let inside = e
                .target()
                .and_then(|t| t.dyn_into::<web_sys::Node>().ok())
                .is_some_and(|n| root_c.contains(Some(&n)));
            if k.key() != "Tab" || inside || k.ctrl_key() || k.alt_key() || k.meta_key() {
                return;
            }
            e.prevent_default();
            e.stop_immediate_propagation();
            tab_into_mirror(k.shift_key());
        });
        let _ = self.doc.add_event_listener_with_callback_and_bool(
            "keydown",
            closure.as_ref().unchecked_ref(),
            true,
        );
        self._listeners.push(closure);
        let list = self.list.clone();
        let closure = Closure::<dyn FnMut(web_sys::Event)>::new(move |_e: web_sys::Event| {
            skip_to_results(&list);
        });
        let _ = skip.add_event_listener_with_callback("click", closure.as_ref().unchecked_ref());
        self._listeners.push(closure);
    }

    fn sync(&mut self, elements: &[Element], zoom: f32) {
        if !self.agent_named {
            self.name_text_agent();
        }
        let mut order = Vec::with_capacity(elements.len());
        for e in elements {
            order.push(e.key);
            let rebuild = self
                .entries
                .get(&e.key)
                .is_none_or(|x| x.shown.as_ref().is_some_and(|s| s.tag != e.tag));
            if rebuild {
                if let Some(old) = self.entries.remove(&e.key) {
                    old.el.remove();
                }
                let Some(el) = self.create(e) else { continue };
                self.entries.insert(
                    e.key,
                    Entry {
                        el,
                        shown: None,
                        sent: None,
                    },
                );
            }
            if let Some(entry) = self.entries.get_mut(&e.key) {
                update(&self.doc, entry, e, zoom);
            }
        }
        // Widgets gone from the tree leave the page.
        let live: std::collections::HashSet<u64> = order.iter().copied().collect();
        self.entries.retain(|k, v| {
            let keep = live.contains(k);
            if !keep {
                v.el.remove();
            }
            keep
        });
        let figures: std::collections::HashSet<&str> = elements
            .iter()
            .filter_map(|e| e.figure.as_deref())
            .collect();
        self.tables.retain(|k, _| figures.contains(k.as_str()));
        for e in elements {
            // A figure's table is the one in its element now (a figure drawn anew gets a new one).
            if let (Some(id), Some(entry)) = (&e.figure, self.entries.get(&e.key))
                && !self
                    .tables
                    .get(id)
                    .is_some_and(|t| entry.el.contains(Some(&t.details)))
                && let Some(details) = entry
                    .el
                    .query_selector("details")
                    .ok()
                    .flatten()
                    .and_then(|d| d.dyn_into::<HtmlElement>().ok())
            {
                self.tables.insert(
                    id.clone(),
                    Table {
                        details,
                        shown: None,
                    },
                );
            }
        }
        if order != self.order {
            // Reading order is the tree's: put the elements in it, keeping the reader's focus.
            let active = self.doc.active_element();
            for k in &order {
                if let Some(entry) = self.entries.get(k) {
                    let _ = self.list.append_child(&entry.el);
                }
            }
            if let Some(a) = active
                && self.doc.active_element().as_ref() != Some(&a)
                && let Ok(a) = a.dyn_into::<HtmlElement>()
            {
                let _ = a.focus();
            }
            self.order = order;
        }
    }

    /// Names eframe's text entry, an unlabelled `<input>` beside the canvas.
    fn name_text_agent(&mut self) {
        let Ok(inputs) = self.doc.query_selector_all("body > input") else {
            return;
        };
        for i in 0..inputs.length() {
            if let Some(el) = inputs
                .item(i)
                .and_then(|n| n.dyn_into::<web_sys::Element>().ok())
                && !el.has_attribute("aria-label")
            {
                let _ = el.set_attribute(
                    "aria-label",
                    "Text entry of the field being edited on the canvas",
                );
                self.agent_named = true;
            }
        }
    }

    fn create(&self, e: &Element) -> Option<HtmlElement> {
        let d = &self.doc;
        let el: web_sys::Element = match e.tag {
            Tag::Button | Tag::Radio | Tag::Combo => {
                let b = d.create_element("button").ok()?;
                let _ = b.set_attribute("type", "button");
                match e.tag {
                    Tag::Radio => {
                        let _ = b.set_attribute("role", "radio");
                    }
                    Tag::Combo => {
                        let _ = b.set_attribute("aria-haspopup", "listbox");
                    }
                    _ => {}
                }
                b
            }
            Tag::Checkbox | Tag::TextInput | Tag::Range | Tag::Number => {
                let i = d.create_element("input").ok()?;
                let kind = match e.tag {
                    Tag::Checkbox => "checkbox",
                    Tag::Range => "range",
                    Tag::Number => "number",
                    _ => "text",
                };
                let _ = i.set_attribute("type", kind);
                if e.tag == Tag::Number {
                    let _ = i.set_attribute("step", "any");
                }
                i
            }
            Tag::TextArea => d.create_element("textarea").ok()?,
            Tag::Progress => {
                let p = d.create_element("div").ok()?;
                let _ = p.set_attribute("role", "progressbar");
                let _ = p.set_attribute("aria-valuemin", "0");
                let _ = p.set_attribute("aria-valuemax", "1");
                p
            }
            Tag::Heading => d.create_element("h2").ok()?,
            Tag::Figure => {
                let f = d.create_element("figure").ok()?;
                let _ = f.set_attribute("tabindex", "-1");
                let cap = d.create_element("figcaption").ok()?;
                let p = d.create_element("p").ok()?;
                let details = d.create_element("details").ok()?;
                let summary = d.create_element("summary").ok()?;
                let _ = details.append_child(&summary);
                let _ = f.append_child(&cap);
                let _ = f.append_child(&p);
                let _ = f.append_child(&details);
                f
            }
            Tag::Text => d.create_element("p").ok()?,
        };
        let _ = el.set_attribute("data-node", &e.key.to_string());
        el.dyn_into().ok()
    }
}

/// Writes what changed from the element last shown.
fn update(doc: &Document, entry: &mut Entry, e: &Element, zoom: f32) {
    let el = entry.el.clone();
    let old = entry.shown.take();
    // Everything differs from an element just made.
    let differs = |f: &dyn Fn(&Element) -> bool| old.as_ref().is_none_or(|o| !f(o));
    if differs(&|o| o.rect == e.rect) {
        let [x, y, w, h] = e.rect.unwrap_or([0.0, 0.0, 1.0, 1.0]);
        let style = el.style();
        let _ = style.set_property("left", &format!("{}px", x * zoom));
        let _ = style.set_property("top", &format!("{}px", y * zoom));
        let _ = style.set_property("width", &format!("{}px", (w * zoom).max(1.0)));
        let _ = style.set_property("height", &format!("{}px", (h * zoom).max(1.0)));
    }
    if differs(&|o| o.name == e.name && o.description == e.description) {
        match e.tag {
            Tag::Button | Tag::Radio | Tag::Combo | Tag::Heading | Tag::Text => {
                el.set_text_content(Some(&e.name));
            }
            Tag::Figure => {
                if let Some(cap) = el.query_selector("figcaption").ok().flatten() {
                    cap.set_text_content(Some(&e.name));
                }
                if let Some(p) = el.query_selector("p").ok().flatten() {
                    p.set_text_content(e.description.as_deref());
                }
                if let Some(s) = el.query_selector("summary").ok().flatten() {
                    s.set_text_content(Some(&format!("Data table: {}", e.name)));
                }
            }
            _ => {
                let _ = el.set_attribute("aria-label", &e.name);
            }
        }
    }
    if differs(&|o| o.checked == e.checked) {
        match (e.tag, e.checked) {
            (Tag::Checkbox, c) => {
                if let Some(i) = el.dyn_ref::<HtmlInputElement>() {
                    i.set_checked(c == Some(true));
                }
            }
            (Tag::Radio, c) => {
                let _ = el.set_attribute(
                    "aria-checked",
                    if c == Some(true) { "true" } else { "false" },
                );
            }
            (_, Some(c)) => {
                let _ = el.set_attribute("aria-pressed", if c { "true" } else { "false" });
            }
            (_, None) => {
                let _ = el.remove_attribute("aria-pressed");
            }
        }
    }
    if differs(&|o| o.expanded == e.expanded) {
        match e.expanded {
            Some(x) => {
                let _ = el.set_attribute("aria-expanded", if x { "true" } else { "false" });
            }
            None => {
                let _ = el.remove_attribute("aria-expanded");
            }
        }
    }
    if differs(&|o| o.disabled == e.disabled) {
        if e.disabled {
            let _ = el.set_attribute("aria-disabled", "true");
        } else {
            let _ = el.remove_attribute("aria-disabled");
        }
    }
    if differs(&|o| o.value == e.value && o.numeric == e.numeric) {
        write_value(doc, entry, e);
    }
    entry.shown = Some(e.clone());
}

fn write_value(doc: &Document, entry: &mut Entry, e: &Element) {
    let el = &entry.el;
    let focused = doc.active_element().as_ref() == Some(el.unchecked_ref::<web_sys::Element>());
    let text = e.value.clone().unwrap_or_default();
    match e.tag {
        Tag::TextInput | Tag::TextArea => {
            // While the reader types, egui's text trails the field's by a frame: write egui's
            // only once it has caught up with what was sent, or when it changed on its own.
            if focused && let Some(sent) = &entry.sent {
                if *sent == text {
                    entry.sent = None;
                }
                return;
            }
            if let Some(i) = el.dyn_ref::<HtmlInputElement>() {
                if i.value() != text {
                    i.set_value(&text);
                }
            } else if let Some(t) = el.dyn_ref::<HtmlTextAreaElement>()
                && t.value() != text
            {
                t.set_value(&text);
            }
        }
        Tag::Range | Tag::Number => {
            if let (Some(i), Some(n)) = (el.dyn_ref::<HtmlInputElement>(), e.numeric) {
                if let Some(min) = n.min {
                    let _ = i.set_attribute("min", &min.to_string());
                }
                if let Some(max) = n.max {
                    let _ = i.set_attribute("max", &max.to_string());
                }
                if let Some(step) = n.step.filter(|s| *s > 0.0) {
                    let _ = i.set_attribute("step", &step.to_string());
                }
                if !focused || entry.sent.is_none() {
                    i.set_value(&n.value.to_string());
                }
                entry.sent = None;
            }
        }
        Tag::Combo => {
            let _ = el.set_attribute(
                "aria-label",
                &if text.is_empty() {
                    e.name.clone()
                } else {
                    format!("{}: {text}", e.name)
                },
            );
        }
        Tag::Progress => {
            if let Some(n) = e.numeric {
                let _ = el.set_attribute("aria-valuenow", &n.value.to_string());
            }
        }
        _ => {}
    }
}

fn node_of(target: &web_sys::EventTarget) -> Option<(web_sys::Element, u64)> {
    let el = target.dyn_ref::<web_sys::Element>()?;
    let node = el.closest("[data-node]").ok()??;
    let id = node.get_attribute("data-node")?.parse().ok()?;
    Some((node, id))
}

fn request(
    id: u64,
    action: egui::accesskit::Action,
    data: Option<egui::accesskit::ActionData>,
) -> egui::Event {
    egui::Event::AccessKitActionRequest(egui::accesskit::ActionRequest {
        action,
        target_tree: egui::accesskit::TreeId::ROOT,
        target_node: egui::accesskit::NodeId(id),
        data,
    })
}

fn key(key: egui::Key, pressed: bool) -> egui::Event {
    egui::Event::Key {
        key,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: egui::Modifiers::NONE,
    }
}

fn on_event(
    kind: &str,
    e: &web_sys::Event,
    inbox: &Inbox,
    ctx: &egui::Context,
    root: &HtmlElement,
) {
    use egui::accesskit::{Action, ActionData};
    let mut events = Vec::new();
    let target = e.target();
    let node = target.as_ref().and_then(node_of);
    match kind {
        "focusin" => {
            lock(inbox).mirror_focused = true;
            if let Some((_, id)) = node {
                events.push(request(id, Action::Focus, None));
                events.push(request(id, Action::ScrollIntoView, None));
            }
        }
        "focusout" => {
            let next = e
                .dyn_ref::<web_sys::FocusEvent>()
                .and_then(web_sys::FocusEvent::related_target)
                .and_then(|t| t.dyn_into::<web_sys::Node>().ok());
            if !next.is_some_and(|n| root.contains(Some(&n))) {
                lock(inbox).mirror_focused = false;
            }
        }
        "click" => {
            if let Some((el, id)) = node {
                let tag = el.tag_name();
                let is_checkbox = el
                    .dyn_ref::<HtmlInputElement>()
                    .is_some_and(|i| i.type_() == "checkbox");
                if tag == "BUTTON" || is_checkbox {
                    events.push(request(id, Action::Click, None));
                }
            }
        }
        "input" => {
            if let Some((el, id)) = node {
                if let Some(i) = el.dyn_ref::<HtmlInputElement>() {
                    match i.type_().as_str() {
                        "range" | "number" => {
                            if let Ok(v) = i.value().parse::<f64>() {
                                events.push(request(
                                    id,
                                    Action::SetValue,
                                    Some(ActionData::NumericValue(v)),
                                ));
                            }
                        }
                        "text" => {
                            let v = i.value();
                            set_sent(id, Some(&v));
                            events.push(request(
                                id,
                                Action::SetValue,
                                Some(ActionData::Value(v.into())),
                            ));
                        }
                        _ => {}
                    }
                } else if let Some(t) = el.dyn_ref::<HtmlTextAreaElement>() {
                    let v = t.value();
                    set_sent(id, Some(&v));
                    events.push(request(
                        id,
                        Action::SetValue,
                        Some(ActionData::Value(v.into())),
                    ));
                }
            }
        }
        "keydown" => {
            let Some(k) = e.dyn_ref::<web_sys::KeyboardEvent>() else {
                return;
            };
            let is_field = node.as_ref().is_some_and(|(el, _)| {
                el.dyn_ref::<HtmlInputElement>()
                    .is_some_and(|i| i.type_() == "text")
                    || el.dyn_ref::<HtmlTextAreaElement>().is_some()
            });
            if is_field {
                let egui_key = match k.key().as_str() {
                    "Enter" => Some(egui::Key::Enter),
                    "Escape" => Some(egui::Key::Escape),
                    _ => None,
                };
                if let Some(ek) = egui_key {
                    if let Some((_, id)) = &node {
                        // What egui shows after Enter is written back even while focused.
                        set_sent(*id, None);
                    }
                    events.push(key(ek, true));
                    events.push(key(ek, false));
                }
            }
        }
        "toggle" => {
            // A data table opened: the next frame fills it.
        }
        _ => {}
    }
    lock(inbox).events.append(&mut events);
    ctx.request_repaint();
}

/// Records (or, with none, forgets) the text last sent to egui from field `id`.
fn set_sent(id: u64, text: Option<&str>) {
    MIRROR.with(|m| {
        if let Ok(mut m) = m.try_borrow_mut()
            && let Some(m) = m.as_mut()
            && let Some(e) = m.entries.get_mut(&id)
        {
            e.sent = text.map(str::to_owned);
        }
    });
}

/// Focuses the mirror's control after (or, going back, before) the one egui has focused; the
/// first (the skip link) or the last when egui has none.
fn tab_into_mirror(back: bool) {
    let target = MIRROR.with(|m| {
        let m = m.borrow();
        let m = m.as_ref()?;
        let controls: Vec<&Entry> = m
            .order
            .iter()
            .filter_map(|k| m.entries.get(k))
            .filter(|e| {
                e.shown
                    .as_ref()
                    .is_some_and(|s| s.tag.interactive() && s.tag != Tag::Figure)
            })
            .collect();
        let at = controls
            .iter()
            .position(|e| e.shown.as_ref().is_some_and(|s| s.focused));
        let next = match (at, back) {
            (Some(i), false) => controls.get(i + 1),
            (Some(i), true) => i.checked_sub(1).and_then(|j| controls.get(j)),
            (None, true) => controls.last(),
            (None, false) => None,
        };
        match next {
            Some(e) => Some(e.el.clone()),
            None => m
                .doc
                .get_element_by_id("stewart-skip")
                .and_then(|e| e.dyn_into::<HtmlElement>().ok()),
        }
    });
    if let Some(el) = target {
        let _ = el.focus();
    }
}

/// Moves the reader's focus to the first figure (past the parameters and the menus).
fn skip_to_results(list: &HtmlElement) {
    if let Some(f) = list
        .query_selector("figure")
        .ok()
        .flatten()
        .and_then(|f| f.dyn_into::<HtmlElement>().ok())
    {
        let _ = f.focus();
    }
}

fn fill_table(
    doc: &Document,
    details: &HtmlElement,
    title: &str,
    (head, rows): &(Vec<String>, Vec<Vec<String>>),
) {
    if let Some(old) = details.query_selector("table").ok().flatten() {
        old.remove();
    }
    if let Some(old) = details.query_selector("p").ok().flatten() {
        old.remove();
    }
    let Ok(table) = doc.create_element("table") else {
        return;
    };
    if let Ok(cap) = doc.create_element("caption") {
        cap.set_text_content(Some(&format!("{title}: the plotted data")));
        let _ = table.append_child(&cap);
    }
    if let (Ok(thead), Ok(tr)) = (doc.create_element("thead"), doc.create_element("tr")) {
        for h in head {
            if let Ok(th) = doc.create_element("th") {
                let _ = th.set_attribute("scope", "col");
                th.set_text_content(Some(h));
                let _ = tr.append_child(&th);
            }
        }
        let _ = thead.append_child(&tr);
        let _ = table.append_child(&thead);
    }
    if let Ok(tbody) = doc.create_element("tbody") {
        for row in rows.iter().take(MAX_TABLE_ROWS) {
            if let Ok(tr) = doc.create_element("tr") {
                for c in row {
                    if let Ok(td) = doc.create_element("td") {
                        td.set_text_content(Some(c));
                        let _ = tr.append_child(&td);
                    }
                }
                let _ = tbody.append_child(&tr);
            }
        }
        let _ = table.append_child(&tbody);
    }
    let _ = details.append_child(&table);
    if rows.len() > MAX_TABLE_ROWS
        && let Ok(p) = doc.create_element("p")
    {
        p.set_text_content(Some(&format!(
            "The first {MAX_TABLE_ROWS} of {} rows; Export, CSV saves them all.",
            rows.len()
        )));
        let _ = details.append_child(&p);
    }
}
