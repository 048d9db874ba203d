//! What differs between the browser and the desktop: downloads, the address bar's fragment,
//! dropped files, the browser's file picker and its Web Workers.

/// Saves a text file for the user: a browser download, or a file in the working directory.
#[cfg(not(target_arch = "wasm32"))]
pub fn download(filename: &str, _mime: &str, text: &str) -> Result<String, String> {
    std::fs::write(filename, text).map_err(|e| format!("{filename}: {e}"))?;
    Ok(format!("Saved {filename} in the working directory."))
}

/// Saves a text file for the user: a browser download, or a file in the working directory.
#[cfg(target_arch = "wasm32")]
pub fn download(filename: &str, mime: &str, text: &str) -> Result<String, String> {
    use wasm_bindgen::JsCast as _;
    let fail = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let parts = js_sys::Array::of1(&wasm_bindgen::JsValue::from_str(text));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &options).map_err(fail)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
    let anchor: web_sys::HtmlAnchorElement = document
        .create_element("a")
        .map_err(fail)?
        .dyn_into()
        .map_err(|_| "not an anchor".to_owned())?;
    anchor.set_href(&url);
    anchor.set_download(filename);
    anchor.click();
    let _ = web_sys::Url::revoke_object_url(&url);
    Ok(format!("Downloaded {filename}."))
}

/// Natively there is no rasteriser here: the SVG is the figure.
#[cfg(not(target_arch = "wasm32"))]
pub fn download_png(_filename: &str, _svg: &str, _size: [f64; 2]) -> Result<String, String> {
    Err("PNG figures are drawn by the browser; here, save the SVG (any browser or Inkscape turns it into a PNG).".to_owned())
}

/// Draws the SVG at twice its size on a canvas and downloads that as PNG; the browser decodes
/// the SVG asynchronously, so a failure after this returns reaches the user as a late notice.
#[cfg(target_arch = "wasm32")]
pub fn download_png(filename: &str, svg: &str, size: [f64; 2]) -> Result<String, String> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::Closure;
    let fail = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let parts = js_sys::Array::of1(&wasm_bindgen::JsValue::from_str(svg));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type("image/svg+xml");
    let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &options).map_err(fail)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
    let image = web_sys::HtmlImageElement::new().map_err(fail)?;
    let (w, h) = (size[0].max(1.0), size[1].max(1.0));
    let scale = 2.0;
    let name = filename.to_owned();
    let img = image.clone();
    let svg_url = url.clone();
    let on_load = Closure::once_into_js(move || {
        let draw = || -> Result<(), String> {
            let canvas: web_sys::HtmlCanvasElement = document
                .create_element("canvas")
                .map_err(fail)?
                .dyn_into()
                .map_err(|_| "not a canvas".to_owned())?;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            {
                canvas.set_width((w * scale).round() as u32);
                canvas.set_height((h * scale).round() as u32);
            }
            let ctx: web_sys::CanvasRenderingContext2d = canvas
                .get_context("2d")
                .map_err(fail)?
                .ok_or("no 2d context")?
                .dyn_into()
                .map_err(|_| "not a 2d context".to_owned())?;
            ctx.draw_image_with_html_image_element_and_dw_and_dh(
                &img,
                0.0,
                0.0,
                w * scale,
                h * scale,
            )
            .map_err(fail)?;
            let data_url = canvas.to_data_url_with_type("image/png").map_err(fail)?;
            let anchor: web_sys::HtmlAnchorElement = document
                .create_element("a")
                .map_err(fail)?
                .dyn_into()
                .map_err(|_| "not an anchor".to_owned())?;
            anchor.set_href(&data_url);
            anchor.set_download(&name);
            anchor.click();
            Ok(())
        };
        if let Err(e) = draw() {
            late_notice(format!("Saving {name} failed: {e}"));
        }
        let _ = web_sys::Url::revoke_object_url(&svg_url);
    });
    let error_url = url.clone();
    let on_error = Closure::once_into_js(move || {
        late_notice("The browser could not draw the figure as PNG; save it as SVG.".to_owned());
        let _ = web_sys::Url::revoke_object_url(&error_url);
    });
    // Each closure frees itself when called (the other one is left to the page's life).
    image.set_onload(Some(on_load.unchecked_ref()));
    image.set_onerror(Some(on_error.unchecked_ref()));
    image.set_src(&url);
    Ok(format!("Downloading {filename}."))
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    static LATE_NOTICES: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

#[cfg(target_arch = "wasm32")]
fn late_notice(text: String) {
    LATE_NOTICES.with(|n| n.borrow_mut().push(text));
    EGUI_CTX.with(|c| {
        if let Some(ctx) = c.borrow().as_ref() {
            ctx.request_repaint();
        }
    });
}

/// Notices from work that finished after its frame (a PNG drawn by the browser).
#[cfg(target_arch = "wasm32")]
pub fn late_notices() -> Vec<String> {
    LATE_NOTICES.with(|n| std::mem::take(&mut *n.borrow_mut()))
}

/// Notices from work that finished after its frame (none natively).
#[cfg(not(target_arch = "wasm32"))]
pub fn late_notices() -> Vec<String> {
    Vec::new()
}

/// The browser's media query `query` matches (`(prefers-reduced-motion: reduce)`).
#[cfg(target_arch = "wasm32")]
fn media_matches(query: &str) -> bool {
    web_sys::window()
        .and_then(|w| w.match_media(query).ok().flatten())
        .is_some_and(|m| m.matches())
}

/// The reader asked the system for less motion (the animation then starts paused).
#[cfg(target_arch = "wasm32")]
pub fn prefers_reduced_motion() -> bool {
    media_matches("(prefers-reduced-motion: reduce)")
}

/// The reader asked the system for less motion (natively: `STEWART_REDUCED_MOTION=1`).
#[cfg(not(target_arch = "wasm32"))]
pub fn prefers_reduced_motion() -> bool {
    std::env::var("STEWART_REDUCED_MOTION").is_ok_and(|v| v == "1")
}

/// The reader asked the system for more contrast (the app then starts in high contrast).
#[cfg(target_arch = "wasm32")]
pub fn prefers_more_contrast() -> bool {
    media_matches("(prefers-contrast: more)") || media_matches("(forced-colors: active)")
}

/// The reader asked for more contrast (natively: never; the top bar's choice still works).
#[cfg(not(target_arch = "wasm32"))]
pub fn prefers_more_contrast() -> bool {
    false
}

/// The page's URL fragment (`#...`), if any.
#[cfg(target_arch = "wasm32")]
pub fn location_fragment() -> Option<String> {
    web_sys::window()?
        .location()
        .hash()
        .ok()
        .filter(|h| !h.is_empty())
}

/// The page's URL fragment (`#...`), if any.
#[cfg(not(target_arch = "wasm32"))]
pub fn location_fragment() -> Option<String> {
    None
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    /// The fragment the app last saw or wrote (None until the first frame looks).
    static LAST_FRAGMENT: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Puts a fragment in the address bar without reloading.
#[cfg(target_arch = "wasm32")]
pub fn set_location_fragment(fragment: &str) {
    if let Some(history) = web_sys::window().and_then(|w| w.history().ok()) {
        let _ = history.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(fragment));
    }
    let now = location_fragment().unwrap_or_default();
    LAST_FRAGMENT.with(|l| *l.borrow_mut() = Some(now));
}

/// Puts a fragment in the address bar without reloading.
#[cfg(not(target_arch = "wasm32"))]
pub fn set_location_fragment(_fragment: &str) {}

/// The address bar's fragment if the user changed it since the app last looked (a link pasted
/// into the open page); the first look only remembers it (the page opened with it).
#[cfg(target_arch = "wasm32")]
pub fn fragment_changed() -> Option<String> {
    let now = location_fragment().unwrap_or_default();
    LAST_FRAGMENT.with(|l| {
        let mut last = l.borrow_mut();
        let changed = last.as_ref().is_some_and(|f| *f != now);
        *last = Some(now.clone());
        changed.then_some(now)
    })
}

/// The address bar's fragment if the user changed it (never natively: there is none).
#[cfg(not(target_arch = "wasm32"))]
pub fn fragment_changed() -> Option<String> {
    None
}

/// The page's URL without its fragment (empty natively).
#[cfg(target_arch = "wasm32")]
pub fn page_url_without_fragment() -> String {
    web_sys::window()
        .and_then(|w| w.location().href().ok())
        .map(|h| h.split('#').next().unwrap_or("").to_owned())
        .unwrap_or_default()
}

/// The page's URL without its fragment (empty natively).
#[cfg(not(target_arch = "wasm32"))]
pub fn page_url_without_fragment() -> String {
    String::new()
}

fn file_name(file: &dyn egui::DroppedFile) -> String {
    file.path().file_name().map_or_else(
        || "the dropped file".to_owned(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Texts of the files dropped on the window: `(name, text or error)`.
#[cfg(not(target_arch = "wasm32"))]
pub fn dropped_texts(ctx: &egui::Context) -> Vec<(String, Result<String, String>)> {
    let dropped = ctx.input(|i| i.raw.dropped_files.clone());
    dropped
        .iter()
        .map(|f| {
            let text = f
                .bytes()
                .and_then(|b| String::from_utf8(b).map_err(|_| "not UTF-8 text".to_owned()));
            (file_name(f.as_ref()), text)
        })
        .collect()
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    static DROPPED: std::cell::RefCell<Vec<(String, Result<String, String>)>> = const { std::cell::RefCell::new(Vec::new()) };
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    static EGUI_CTX: std::cell::RefCell<Option<egui::Context>> = const { std::cell::RefCell::new(None) };
}

/// The id of the page's hidden file input (the browser tests set files on it).
pub const FILE_INPUT_ID: &str = "stewart_file_input";

/// The page's hidden `<input type=file>`, made on first use: a chosen file is read as text and
/// arrives like a dropped one.
#[cfg(target_arch = "wasm32")]
fn file_input() -> Result<web_sys::HtmlInputElement, String> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::Closure;
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    if let Some(el) = document.get_element_by_id(FILE_INPUT_ID) {
        return el
            .dyn_into()
            .map_err(|_| "the file input is not an input".to_owned());
    }
    let input: web_sys::HtmlInputElement = document
        .create_element("input")
        .map_err(|e| format!("{e:?}"))?
        .dyn_into()
        .map_err(|_| "not an input".to_owned())?;
    input.set_type("file");
    input.set_id(FILE_INPUT_ID);
    input.set_accept(".csv,.txt,.json,text/csv,text/plain,application/json");
    let _ = input.set_attribute("style", "display:none");
    let reader_input = input.clone();
    let on_change = Closure::<dyn FnMut()>::new(move || {
        let Some(files) = reader_input.files() else {
            return;
        };
        for i in 0..files.length() {
            let Some(file) = files.get(i) else { continue };
            wasm_bindgen_futures::spawn_local(async move {
                let name = file.name();
                let text = wasm_bindgen_futures::JsFuture::from(file.text())
                    .await
                    .map_err(|e| format!("{e:?}"))
                    .and_then(|v| v.as_string().ok_or_else(|| "not text".to_owned()));
                DROPPED.with(|d| d.borrow_mut().push((name, text)));
                EGUI_CTX.with(|c| {
                    if let Some(ctx) = c.borrow().as_ref() {
                        ctx.request_repaint();
                    }
                });
            });
        }
        // Choosing the same file again must fire again.
        reader_input.set_value("");
    });
    input.set_onchange(Some(on_change.as_ref().unchecked_ref()));
    on_change.forget();
    document
        .body()
        .ok_or("no body")?
        .append_child(&input)
        .map_err(|e| format!("{e:?}"))?;
    Ok(input)
}

/// Opens the browser's file dialog; the chosen file arrives with the dropped ones.
#[cfg(target_arch = "wasm32")]
pub fn open_file_picker() -> Result<(), String> {
    file_input()?.click();
    Ok(())
}

/// Natively there is no dialog here: drop the file on the window, or paste its text.
#[cfg(not(target_arch = "wasm32"))]
pub fn open_file_picker() -> Result<(), String> {
    Err(
        "Drop the file on the window, or paste its text (the desktop build has no file dialog)."
            .to_owned(),
    )
}

/// Texts of the files dropped on the window or chosen in the file dialog: `(name, text or
/// error)`; read asynchronously in the browser, so a file shows up a frame or two later.
#[cfg(target_arch = "wasm32")]
pub fn dropped_texts(ctx: &egui::Context) -> Vec<(String, Result<String, String>)> {
    EGUI_CTX.with(|c| {
        let mut c = c.borrow_mut();
        if c.is_none() {
            *c = Some(ctx.clone());
            // Made at start, so the page always has the input (the browser tests use it).
            let _ = file_input();
        }
    });
    let dropped = ctx.input(|i| i.raw.dropped_files.clone());
    for f in dropped {
        let ctx = ctx.clone();
        wasm_bindgen_futures::spawn_local(async move {
            let name = file_name(f.as_ref());
            let text = f
                .bytes_async()
                .await
                .and_then(|b| String::from_utf8(b).map_err(|_| "not UTF-8 text".to_owned()));
            DROPPED.with(|d| d.borrow_mut().push((name, text)));
            ctx.request_repaint();
        });
    }
    DROPPED.with(|d| std::mem::take(&mut *d.borrow_mut()))
}

/// Starts `wanted` workers (None: one per core; 0: none) for maps and dispersions; None where
/// there are none (the desktop computes them over frames, natively fast enough).
#[cfg(target_arch = "wasm32")]
pub fn spawn_workers(
    wanted: Option<usize>,
    ctx: &egui::Context,
) -> Option<Box<dyn crate::sessions::pieces::Workers>> {
    crate::web_workers::WebWorkers::spawn(wanted, ctx)
        .map(|w| Box::new(w) as Box<dyn crate::sessions::pieces::Workers>)
}

/// Holds the page's animation frames to one per `interval` (any input lets the next one
/// through at once), or lets them go (`None`): `window.stewartHoldFrames` of `frames.js`.
#[cfg(target_arch = "wasm32")]
pub fn hold_frames(interval: Option<std::time::Duration>) {
    use wasm_bindgen::JsCast as _;
    let Some(window) = web_sys::window() else {
        return;
    };
    let ms = interval.map_or(0.0, |d| d.as_secs_f64() * 1e3);
    if let Ok(f) = js_sys::Reflect::get(
        &window,
        &wasm_bindgen::JsValue::from_str("stewartHoldFrames"),
    ) && let Ok(f) = f.dyn_into::<js_sys::Function>()
    {
        let _ = f.call1(
            &wasm_bindgen::JsValue::NULL,
            &wasm_bindgen::JsValue::from_f64(ms),
        );
    }
}

/// The desktop draws its frames as egui asks.
#[cfg(not(target_arch = "wasm32"))]
pub fn hold_frames(_interval: Option<std::time::Duration>) {}

/// Starts workers for maps and dispersions: none on the desktop.
#[cfg(not(target_arch = "wasm32"))]
pub fn spawn_workers(
    _wanted: Option<usize>,
    _ctx: &egui::Context,
) -> Option<Box<dyn crate::sessions::pieces::Workers>> {
    None
}
