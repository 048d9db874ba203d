// Browser tests that act as a person: real wheel, key, click and touch events at the places the
// controls are drawn on the canvas. The page's accessibility tree (window.stewartApp.widgets())
// says where a control is, as a screen reader would; the events themselves are the browser's.
// Issue 26's first-use checks: the wheel over a plot, a lesson closing, typing into a field,
// Tab, a notice, a phone swipe, the start screen, and a real high-density screen.
import { chromium } from "playwright-core";
import { writeFileSync } from "node:fs";
import { join } from "node:path";

const APP_URL = process.env.APP_URL;
const OUT_DIR = process.env.OUT_DIR || ".";
const STORAGE_KEY = "stewart_dock_state_v1";
const results = [];

function check(name, ok, detail = "") {
  results.push({ name, ok, detail });
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? ": " + detail : ""}`);
}

const ARGS = [
  "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
];
const launch = (extra = []) => chromium.launch({ executablePath: process.env.CHROMIUM || "/usr/bin/chromium", args: [...ARGS, ...extra] });

async function open(page, url) {
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  await page.goto(url);
  await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000, polling: 100 });
  await page.waitForTimeout(600);
  return problems;
}

const app = (page, fn, arg) => page.evaluate(fn, arg);
const scenario = async (page) => JSON.parse(await app(page, () => window.stewartApp.scenario()));

// The widgets on the canvas (the first call turns the tree on; the next frame fills it).
async function widgets(page) {
  await app(page, () => window.stewartApp.widgets());
  for (let i = 0; i < 20; i++) {
    await page.waitForTimeout(150);
    const ws = JSON.parse(await app(page, () => window.stewartApp.widgets()));
    if (ws.length > 0) return ws;
  }
  return [];
}
const named = (ws, name, role) => ws.filter((w) => w.rect && w.name === name && (!role || w.role === role));
const one = (ws, name, role) => named(ws, name, role)[0];
const centre = (w) => [w.rect[0] + w.rect[2] / 2, w.rect[1] + w.rect[3] / 2];
async function clickOn(page, w) {
  const [x, y] = centre(w);
  await page.mouse.click(x, y);
  await page.waitForTimeout(250);
}
// The field a person types into next to a label: the nearest text box (or number box) to the
// right of the label on its row.
function fieldBeside(ws, labelName) {
  const label = ws.find((w) => w.rect && w.role === "Label" && w.name === labelName);
  if (!label) return null;
  const [, ly] = centre(label);
  const right = label.rect[0] + label.rect[2];
  return ws
    .filter((w) => w.rect && (w.role === "TextInput" || w.role === "SpinButton") && Math.abs(centre(w)[1] - ly) < 14 && w.rect[0] >= right - 2)
    .sort((a, b) => a.rect[0] - b.rect[0])[0] || null;
}
const placed = async (page, id) => JSON.parse((await app(page, (i) => window.stewartApp.plot_placed(i), id)) || "null");
// Ctrl + wheel (one zoom step in) at the middle of a placed plot's rectangle.
async function ctrlZoom(page, plot, settle = 200) {
  await page.mouse.move(plot.rect[0] + plot.rect[2] / 2, plot.rect[1] + plot.rect[3] / 2);
  await page.waitForTimeout(settle);
  await page.keyboard.down("Control");
  await page.mouse.wheel(0, -240);
  await page.waitForTimeout(300);
  await page.keyboard.up("Control");
  await page.waitForTimeout(500);
}
// Whether any of a plot's bounds moved (relative 1e-6).
const boundsMoved = (a, b) => b.bounds.some((v, i) => Math.abs(v - a.bounds[i]) > 1e-6 * Math.max(1, Math.abs(v)));
const shot = (page, name) => page.screenshot({ path: join(OUT_DIR, `person-${name}.png`) });

const browser = await launch();
try {
  // 1. Ctrl + wheel over a plot zooms it, and "Reset view" puts it back; the plain wheel over a
  // plot scrolls the page and leaves the plot's bounds as they were.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=time");
    let ws = await widgets(page);
    // More plots than fit, so the view has somewhere to scroll.
    for (const name of ["velocities", "accelerations", "element forces"]) {
      const box = one(ws, name, "CheckBox");
      if (box) await clickOn(page, box);
    }
    await page.waitForTimeout(400);
    // Ctrl + wheel over the plot is the deliberate zoom; the header then offers "Reset view".
    await page.waitForTimeout(800);
    const p2 = await placed(page, "time_x");
    await ctrlZoom(page, p2);
    const zoomed = await placed(page, "time_x");
    ws = await widgets(page);
    const reset = one(ws, "Reset view", "Button");
    const zoomWorked = boundsMoved(p2, zoomed);
    await shot(page, "zoomed");
    if (reset) await clickOn(page, reset);
    await page.waitForTimeout(500);
    const back = await placed(page, "time_x");
    const restored = back.bounds.every((v, i) => Math.abs(v - p2.bounds[i]) <= 1e-6 * Math.max(1, Math.abs(p2.bounds[i])));
    check("Ctrl + wheel zooms the plot and 'Reset view' puts it back", zoomWorked && reset != null && restored,
      `bounds ${JSON.stringify(p2.bounds.map((v) => +v.toPrecision(4)))} -> zoomed ${JSON.stringify(zoomed.bounds.map((v) => +v.toPrecision(4)))}; reset button ${reset != null}; restored ${restored}`);
    const before = await placed(page, "time_x");
    const [x, y] = [before.rect[0] + before.rect[2] / 2, before.rect[1] + before.rect[3] / 2];
    await page.mouse.move(x, y);
    for (let i = 0; i < 4; i++) {
      await page.mouse.wheel(0, 120);
      await page.waitForTimeout(80);
    }
    await page.waitForTimeout(500);
    const after = await placed(page, "time_x");
    const same = before.bounds.every((v, i) => Math.abs(v - after.bounds[i]) <= 1e-9 * Math.max(1, Math.abs(v)));
    const moved = before.rect[1] - after.rect[1];
    check("wheel over a plot: the page scrolls and the plot's bounds stay", same && moved > 40,
      `plot moved up ${moved.toFixed(0)} px; bounds ${JSON.stringify(before.bounds.map((v) => +v.toPrecision(4)))} -> ${JSON.stringify(after.bounds.map((v) => +v.toPrecision(4)))}`);
    await shot(page, "wheel-scrolled");
    // The wheel on to the end of the page, then Ctrl + wheel over a plot still on screen (below
    // the settings, which stay; the displacement plot has gone under them) zooms it.
    for (let i = 0; i < 20; i++) {
      await page.mouse.wheel(0, 120);
      await page.waitForTimeout(60);
    }
    await page.waitForTimeout(800);
    const fold = one(await widgets(page), "Load path: peak forces, ranked");
    const v = await placed(page, "time_v");
    const shown = fold && v && v.rect[1] > fold.rect[1] + fold.rect[3] && v.rect[1] + v.rect[3] < 800;
    if (shown) await ctrlZoom(page, v, 300);
    const vz = shown ? await placed(page, "time_v") : null;
    const zoomedAtEnd = vz != null && boundsMoved(v, vz);
    check("after a wheel scroll to the end of the page, Ctrl + wheel still zooms a plot on screen", zoomedAtEnd,
      shown ? `velocities ${JSON.stringify(v.bounds.map((b) => +b.toPrecision(4)))} -> ${JSON.stringify(vz.bounds.map((b) => +b.toPrecision(4)))}` : "the velocity plot is not on screen below the settings");
    await shot(page, "zoomed-at-end");
    await ctx.close();
  }

  // 2. Closing lesson 6 (opened from the Lessons menu) puts back the docking settings the user
  // had, saves none of the lesson's, and a later visit opens in the user's state.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=docking");
    // The user's own setting first: a 2500 kg vehicle, typed into its field.
    let ws = await widgets(page);
    const mass = fieldBeside(ws, "vehicle mass [kg] *");
    if (mass) {
      await clickOn(page, mass);
      await page.keyboard.press("Control+A");
      await page.keyboard.type("2500");
      await page.keyboard.press("Enter");
      await page.waitForTimeout(1000);
    }
    ws = await widgets(page);
    const before = (await scenario(page)).docking;
    const storedBefore = await app(page, (k) => localStorage.getItem(k), STORAGE_KEY);
    await clickOn(page, one(ws, "Lessons", "Button"));
    ws = await widgets(page);
    const item = ws.find((w) => w.rect && w.role === "Button" && w.name.startsWith("6. "));
    if (item) await clickOn(page, item);
    await page.waitForTimeout(500);
    const during = (await scenario(page)).docking;
    await shot(page, "lesson-6-open");
    ws = await widgets(page);
    const close = one(ws, "Close the lesson", "Button");
    if (close) await clickOn(page, close);
    await page.waitForTimeout(600);
    const after = (await scenario(page)).docking;
    const storedAfter = await app(page, (k) => localStorage.getItem(k), STORAGE_KEY);
    const restored = JSON.stringify(after) === JSON.stringify(before);
    const notSaved = storedAfter === storedBefore || (storedAfter != null && JSON.stringify(JSON.parse(storedAfter).scenario?.docking ?? {}) !== JSON.stringify(during));
    await shot(page, "lesson-6-closed");
    await page.goto(APP_URL + "#view=docking");
    await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000 });
    const revisit = (await scenario(page)).docking;
    check("closing lesson 6 restores the docking settings, saves none of the lesson's, and a revisit opens in them",
      before.vehicle_mass_kg === 2500 && item != null && close != null && during.delay_s !== before.delay_s && restored && notSaved && JSON.stringify(revisit) === JSON.stringify(before),
      `delay ${before.delay_s} -> lesson ${during.delay_s} -> closed ${after.delay_s} -> revisit ${revisit.delay_s}; latch ${after.capture_stroke_m}, facility ${after.facility}`);
    await ctx.close();
  }

  // 3. Typing "500" into the docking control rate never runs 5 Hz or 50 Hz; Enter applies 500,
  // and the stack's "auto" exaggeration stays on.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=docking");
    let ws = await widgets(page);
    const field = fieldBeside(ws, "control rate [Hz] *");
    const seen = [];
    if (field) {
      await clickOn(page, field);
      await page.keyboard.press("Control+A");
      for (const key of ["5", "0", "0"]) {
        await page.keyboard.type(key);
        await page.waitForTimeout(350);
        seen.push((await scenario(page)).docking.control_rate_hz);
      }
      await page.keyboard.press("Enter");
      await page.waitForTimeout(500);
    }
    const applied = (await scenario(page)).docking.control_rate_hz;
    ws = await widgets(page);
    const auto = one(ws, "auto", "CheckBox");
    await shot(page, "typed-500");
    check("typing 500 into the control rate never runs 5 or 50 Hz; Enter applies 500; auto exaggeration stays on",
      field != null && seen.every((v) => v !== 5 && v !== 50) && applied === 500 && auto != null && auto.toggled === true,
      `rates while typing ${JSON.stringify(seen)}, after Enter ${applied}, auto ${auto && auto.toggled}`);
    // A unit typed with the number, and a message in the label's words for a bad one.
    const delay = fieldBeside(ws, "loop delay [s] *");
    if (delay) {
      await clickOn(page, delay);
      await page.keyboard.press("Control+A");
      await page.keyboard.type("5ms");
      await page.keyboard.press("Enter");
      await page.waitForTimeout(400);
    }
    const delayS = (await scenario(page)).docking.delay_s;
    if (delay) {
      await page.keyboard.press("Control+A");
      await page.keyboard.type("-1");
      await page.keyboard.press("Enter");
      await page.waitForTimeout(400);
    }
    ws = await widgets(page);
    const message = ws.find((w) => w.role === "Label" && /^Loop delay must be/.test(w.name));
    const kept = (await scenario(page)).docking.delay_s;
    await shot(page, "field-message");
    check("'5ms' in the loop delay applies 0.005 s; '-1' is refused under the field in the label's words",
      delayS === 0.005 && kept === 0.005 && message != null,
      `after 5ms: ${delayS}; after -1: ${kept}; message: ${message ? message.name : "none"}`);
    await ctx.close();
  }

  // 4. Tab through the whole parameter panel leaves every parameter bit for bit as it was (the
  // paper's m2 = 221.42487, m3 = 9.023637933), lights no reset button, and after Enter in a
  // field the next Tab goes on from there, not back to the top bar.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=time");
    const before = (await scenario(page)).parameters;
    let ws = await widgets(page);
    const m1 = one(ws, "m1", "TextInput");
    if (m1) await clickOn(page, m1);
    for (let i = 0; i < 30; i++) {
      await page.keyboard.press("Tab");
      await page.waitForTimeout(60);
    }
    await page.keyboard.press("Escape");
    await page.waitForTimeout(400);
    const after = (await scenario(page)).parameters;
    ws = await widgets(page);
    const lit = named(ws, "reset", "Button").filter((w) => !w.disabled).length;
    const changed = Object.keys(before).filter((k) => before[k] !== after[k]);
    check("Tab through the parameter panel leaves every parameter bit-identical and no reset lit",
      m1 != null && changed.length === 0 && after.m2 === 221.42487 && after.m3 === 9.023637933 && lit === 0,
      changed.length ? changed.map((k) => `${k} ${before[k]} -> ${after[k]}`).join(", ") : `m2 ${after.m2}, m3 ${after.m3}, ${lit} reset buttons lit`);
    const k4 = one(ws, "k4", "TextInput");
    if (k4) {
      await clickOn(page, k4);
      await page.keyboard.press("Control+A");
      await page.keyboard.type("60k");
      await page.keyboard.press("Enter");
      await page.waitForTimeout(300);
      await page.keyboard.press("Tab");
      await page.waitForTimeout(300);
    }
    ws = await widgets(page);
    const focused = ws.find((w) => w.focused && w.rect);
    const k4After = (await scenario(page)).parameters.k4;
    check("after Enter in k4, Tab goes on below it in the panel (not back to the top bar)",
      k4 != null && k4After === 60000 && focused != null && focused.rect[1] > k4.rect[1],
      `k4 ${k4After}; focus on ${focused ? `${focused.role} '${focused.name}' at y ${focused.rect[1].toFixed(0)}` : "nothing"} (k4 at y ${k4 ? k4.rect[1].toFixed(0) : "?"})`);
    await ctx.close();
  }

  // 5. A notice does not move the control under the pointer, and it fades by itself.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=frf");
    let ws = await widgets(page);
    const db0 = one(ws, "magnitude in dB", "CheckBox");
    const exportButton = one(ws, "Export", "Button");
    if (exportButton) await clickOn(page, exportButton);
    ws = await widgets(page);
    const png = ws.find((w) => w.rect && w.role === "Button" && w.name.includes("PNG"));
    if (png) {
      const dl = page.waitForEvent("download", { timeout: 20000 }).catch(() => null);
      await clickOn(page, png);
      await dl;
    }
    await page.waitForTimeout(500);
    const shown = await app(page, () => window.stewartApp.notices());
    ws = await widgets(page);
    const db1 = one(ws, "magnitude in dB", "CheckBox");
    await shot(page, "notice");
    const still = db0 && db1 && db0.rect.every((v, i) => Math.abs(v - db1.rect[i]) <= 0.5);
    check("a notice does not move the control under the pointer", shown.length > 0 && still,
      `notice '${shown}'; 'magnitude in dB' at ${db0 && db0.rect.map((v) => v.toFixed(0))} then ${db1 && db1.rect.map((v) => v.toFixed(0))}`);
    await page.waitForTimeout(11000);
    const later = await app(page, () => window.stewartApp.notices());
    check("the notice fades by itself within 11 s", later.length === 0, later);
    await ctx.close();
  }

  // 6. On a phone, a swipe as the visit's first touch, over a paragraph, scrolls the page (it does not
  // select the text), in the docking view and in the parameter panel; every button is
  // finger-sized.
  {
    const ctx = await browser.newContext({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true });
    const page = await ctx.newPage();
    await open(page, APP_URL + "#view=docking");
    const cdp = await ctx.newCDPSession(page);
    const swipe = async (w) => {
      const [x, y] = centre(w);
      await cdp.send("Input.dispatchTouchEvent", { type: "touchStart", touchPoints: [{ x, y }] });
      for (let i = 1; i <= 12; i++) {
        await cdp.send("Input.dispatchTouchEvent", { type: "touchMove", touchPoints: [{ x, y: y - 25 * i }] });
        await page.waitForTimeout(20);
      }
      await cdp.send("Input.dispatchTouchEvent", { type: "touchEnd", touchPoints: [] });
      await page.waitForTimeout(800);
    };
    const isIntro = (w) => w.role === "Label" && w.name.startsWith("A vehicle closes");
    // The very first touch of the visit is the swipe (no tap before it).
    let ws = await widgets(page);
    const intro = ws.find((w) => w.rect && isIntro(w));
    if (intro) await swipe(intro);
    const introAfter = (await widgets(page)).find((w) => w.rect && isIntro(w));
    const movedIntro = intro ? (introAfter ? intro.rect[1] - introAfter.rect[1] : Infinity) : 0;
    await shot(page, "phone-swiped-docking");
    const pane = one(await widgets(page), "Parameters", "Button");
    if (pane) {
      const [x, y] = centre(pane);
      await page.touchscreen.tap(x, y);
      await page.waitForTimeout(500);
    }
    ws = await widgets(page);
    const label = one(ws, "m3", "Label");
    if (label) await swipe(label);
    const label2 = one(await widgets(page), "m3", "Label");
    const moved = label ? (label2 ? label.rect[1] - label2.rect[1] : Infinity) : 0;
    await shot(page, "phone-swiped");
    check("phone: a swipe over a paragraph (docking view) and over the parameter panel scrolls it", movedIntro > 100 && moved > 100,
      `the docking intro moved up ${movedIntro} px, m3's label ${moved} px`);
    // Every button in the bars and the panel is at least 44 px tall (a finger's target).
    const small = ws.filter((w) => w.rect && w.role === "Button" && w.rect[3] < 43.5).map((w) => `${w.name} ${w.rect[3].toFixed(0)}`);
    check("phone: every button is at least 44 px tall", small.length === 0, small.join(", ") || `${ws.filter((w) => w.role === "Button").length} buttons`);
    await ctx.close();
  }

  // 7. A first visit starts on the start screen; a way in opens its view; a returning visit
  // does not show it again, and "Start here" brings it back.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    await open(page, APP_URL);
    let ws = await widgets(page);
    const begin = one(ws, "Begin the lessons", "Button");
    const dock = one(ws, "Run a docking test", "Button");
    await shot(page, "start-screen");
    if (dock) await clickOn(page, dock);
    const view = await app(page, () => window.stewartApp.view());
    await page.waitForTimeout(300);
    await page.goto(APP_URL);
    await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000 });
    await page.waitForTimeout(500);
    ws = await widgets(page);
    const again = one(ws, "Begin the lessons", "Button");
    const startHere = one(ws, "Start here", "Button");
    if (startHere) await clickOn(page, startHere);
    const ws3 = await widgets(page);
    check("first visit: the start screen with three ways in; 'Run a docking test' opens it; not shown again; 'Start here' reopens it",
      begin != null && dock != null && view === "docking" && again == null && startHere != null && one(ws3, "Begin the lessons", "Button") != null,
      `first ${begin != null}, docking way in -> ${view}, on return ${again != null}, start here ${startHere != null}`);
    await ctx.close();
  }
} catch (e) {
  check("person test run", false, String(e && e.stack || e));
} finally {
  await browser.close();
}

// 8. A real high-density screen (Chromium's --force-device-scale-factor=2, not the DevTools
// emulation): the desktop layout at 1280 x 800 CSS px, drawn at two pixels per CSS pixel.
{
  const hidpi = await launch(["--force-device-scale-factor=2", "--window-size=1280,800"]);
  try {
    // No viewport emulation (Playwright's would set the ratio to 1): the window as launched.
    const ctx = await hidpi.newContext({ viewport: null });
    const page = await ctx.newPage();
    const problems = await open(page, APP_URL + "#view=time");
    const dpr = await app(page, () => window.devicePixelRatio);
    const ppp = await app(page, () => window.stewartApp.pixels_per_point());
    const canvas = await app(page, () => { const c = document.getElementById("the_canvas_id"); return [c.width, c.height, c.clientWidth, c.clientHeight]; });
    const ws = await widgets(page);
    const desktop = one(ws, "The stack") != null && one(ws, "Parameters") != null && one(ws, "Stack", "Button") == null;
    const png = await page.screenshot({ path: join(OUT_DIR, "person-dpr2-time.png") });
    const w = png.readUInt32BE(16), h = png.readUInt32BE(20);
    check("a 2x screen: the desktop layout at 1280 x 800 CSS px, drawn at 2 pixels per point",
      dpr === 2 && ppp === 2 && canvas[0] === 2 * canvas[2] && canvas[2] === 1280 && desktop && w === 2560 && problems.length === 0,
      `devicePixelRatio ${dpr}, egui ${ppp} px/pt, canvas ${canvas.join(" x ")}, screenshot ${w} x ${h}, desktop layout ${desktop} ${problems.join(" | ")}`);
    await ctx.close();
  } catch (e) {
    check("2x screen run", false, String(e && e.stack || e));
  } finally {
    await hidpi.close();
  }
}

writeFileSync(join(OUT_DIR, "person-results.json"), JSON.stringify(results, null, 2));
const failed = results.filter((r) => !r.ok).length;
console.log(`person: ${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
