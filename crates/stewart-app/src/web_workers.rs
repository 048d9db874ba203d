//! The browser's Web Workers for maps and dispersions: one per core, each with its own instance
//! of this wasm (`worker.js` loads the module the page compiled), requests and replies as JSON
//! text in messages. Nothing but messages is shared, so no special server headers are needed.

use std::cell::RefCell;
use std::rc::Rc;

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::sessions::pieces::Workers;

/// The most workers started, whatever the browser reports.
const MAX_WORKERS: usize = 8;

/// What the workers' messages left for the next frame.
#[derive(Default)]
struct Inbox {
    ready: Vec<bool>,
    failed: Vec<bool>,
    messages: Vec<(usize, Result<String, String>)>,
    /// Wall time each worker spent computing pieces [ms] (what `worker.js` measures).
    busy_ms: Vec<f64>,
}

impl Inbox {
    fn fail(&mut self, w: usize, why: String) {
        if !self.failed[w] {
            self.failed[w] = true;
            self.messages.push((
                w,
                Err(format!("worker {} of {}: {why}", w + 1, self.ready.len())),
            ));
        }
    }
}

thread_local! {
    /// What a worker's message runs after it is in the inbox (the app puts replies in and hands
    /// out more pieces at once, not at its next frame): set by the web entry point.
    static ON_MESSAGE: RefCell<Option<Box<dyn Fn()>>> = RefCell::new(None);
}

/// Sets what runs when a worker's message arrives.
pub fn set_message_hook(hook: Box<dyn Fn()>) {
    ON_MESSAGE.with_borrow_mut(|h| *h = Some(hook));
}

fn run_message_hook() {
    ON_MESSAGE.with_borrow(|h| {
        if let Some(h) = h {
            h();
        }
    });
}

type MessageHandler = Closure<dyn FnMut(web_sys::MessageEvent)>;
type ErrorHandler = Closure<dyn FnMut(web_sys::ErrorEvent)>;

/// The workers, their messages, and the handlers that keep them.
pub struct WebWorkers {
    workers: Vec<web_sys::Worker>,
    inbox: Rc<RefCell<Inbox>>,
    _handlers: Vec<(MessageHandler, ErrorHandler)>,
}

/// The absolute address of this wasm's JavaScript loader (the page's module preload).
fn loader_url(window: &web_sys::Window) -> Option<String> {
    let href = window
        .document()?
        .query_selector("link[rel=modulepreload]")
        .ok()??
        .get_attribute("href")?;
    let base = window.location().href().ok()?;
    Some(web_sys::Url::new_with_base(&href, &base).ok()?.href())
}

fn field(data: &JsValue, name: &str) -> Option<JsValue> {
    js_sys::Reflect::get(data, &JsValue::from_str(name))
        .ok()
        .filter(|v| !v.is_undefined())
}

impl WebWorkers {
    /// Starts `wanted` workers (None: `navigator.hardwareConcurrency`, at most 8); None when
    /// there are to be none or the page cannot start them (the page then computes itself).
    pub fn spawn(wanted: Option<usize>, ctx: &egui::Context) -> Option<Self> {
        let window = web_sys::window()?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let cores = window.navigator().hardware_concurrency().max(1.0) as usize;
        let n = wanted.unwrap_or(cores).min(MAX_WORKERS);
        if n == 0 {
            return None;
        }
        let loader = loader_url(&window)?;
        let inbox = Rc::new(RefCell::new(Inbox {
            ready: vec![false; n],
            failed: vec![false; n],
            messages: Vec::new(),
            busy_ms: vec![0.0; n],
        }));
        let options = web_sys::WorkerOptions::new();
        options.set_type(web_sys::WorkerType::Module);
        let mut workers = Vec::with_capacity(n);
        let mut handlers = Vec::with_capacity(n);
        for w in 0..n {
            let worker = match web_sys::Worker::new_with_options("worker.js", &options) {
                Ok(worker) => worker,
                Err(e) => {
                    log::warn!(
                        "no Web Worker could be started ({e:?}): the page computes maps itself"
                    );
                    break;
                }
            };
            let to = inbox.clone();
            let on_message = Closure::<dyn FnMut(web_sys::MessageEvent)>::new(
                move |e: web_sys::MessageEvent| {
                    let data = e.data();
                    {
                        let mut inbox = to.borrow_mut();
                        if field(&data, "ready").is_some() {
                            inbox.ready[w] = true;
                        } else if let Some(reply) =
                            field(&data, "reply").and_then(|v| v.as_string())
                        {
                            inbox.messages.push((w, Ok(reply)));
                            inbox.busy_ms[w] +=
                                field(&data, "ms").and_then(|v| v.as_f64()).unwrap_or(0.0);
                        } else {
                            let why = field(&data, "failed")
                                .and_then(|v| v.as_string())
                                .unwrap_or_else(|| {
                                    "it sent a message that is not a reply".to_owned()
                                });
                            inbox.fail(w, why);
                        }
                    }
                    run_message_hook();
                },
            );
            let (to, repaint) = (inbox.clone(), ctx.clone());
            let on_error =
                Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |e: web_sys::ErrorEvent| {
                    e.prevent_default();
                    to.borrow_mut()
                        .fail(w, format!("it stopped: {}", e.message()));
                    run_message_hook();
                    repaint.request_repaint();
                });
            worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
            worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
            let init = js_sys::Object::new();
            let set = |k: &str, v: &JsValue| js_sys::Reflect::set(&init, &JsValue::from_str(k), v);
            if set("init", &JsValue::TRUE).is_err()
                || set("loader", &JsValue::from_str(&loader)).is_err()
                || set("module", &wasm_bindgen::module()).is_err()
                || worker.post_message(&init).is_err()
            {
                worker.terminate();
                break;
            }
            workers.push(worker);
            handlers.push((on_message, on_error));
        }
        if workers.is_empty() {
            return None;
        }
        {
            let mut i = inbox.borrow_mut();
            i.ready.truncate(workers.len());
            i.failed.truncate(workers.len());
        }
        Some(Self {
            workers,
            inbox,
            _handlers: handlers,
        })
    }
}

impl Workers for WebWorkers {
    fn count(&self) -> usize {
        self.workers.len()
    }

    fn ready(&self, w: usize) -> bool {
        let i = self.inbox.borrow();
        i.ready.get(w).copied().unwrap_or(false) && !i.failed.get(w).copied().unwrap_or(true)
    }

    fn send(&mut self, w: usize, request: String) {
        if let Some(worker) = self.workers.get(w)
            && let Err(e) = worker.post_message(&JsValue::from_str(&request))
        {
            self.inbox
                .borrow_mut()
                .fail(w, format!("a message could not be sent: {e:?}"));
        }
    }

    fn busy_ms(&self) -> Vec<f64> {
        self.inbox.borrow().busy_ms.clone()
    }

    fn receive(&mut self) -> Vec<(usize, Result<String, String>)> {
        std::mem::take(&mut self.inbox.borrow_mut().messages)
    }
}

impl Drop for WebWorkers {
    fn drop(&mut self) {
        for w in &self.workers {
            w.terminate();
        }
    }
}
