// Accessibility in the browser (issue 23): axe-core on every view and every lesson step at the
// desktop and phone sizes (no WCAG 2.1 A or AA violation), a keyboard-only run (no mouse event)
// that opens lesson 4, types a new k4 and reads the new first frequency from the page's
// accessibility tree (equal to the CLI's), the same for a docking setting and the restitution,
// a figure's data table opened from the keyboard, reduced motion starting paused, the 320 px and
// 200 % zoom layouts, and the mirror's cost per frame.
import { chromium } from "playwright-core";
import { AxeBuilder } from "@axe-core/playwright";
import { writeFileSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { join } from "node:path";

const APP_URL = process.env.APP_URL;
const OUT_DIR = process.env.OUT_DIR || ".";
const results = [];
const metrics = {};

function check(name, ok, detail = "") {
  results.push({ name, ok, detail });
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? ": " + detail : ""}`);
}

const ARGS = [
  "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
];
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || "/usr/bin/chromium", args: ARGS });
const app = (page, fn, arg) => page.evaluate(fn, arg);
// The engine's answer for the page's own scenario: the CLI run on the scenario the page holds.
const STEWART = process.env.STEWART_CLI;
function cli(page_scenario, args) {
  const file = join(OUT_DIR, "access-scenario.json");
  writeFileSync(file, page_scenario);
  return JSON.parse(execFileSync(STEWART, [...args, "--json", "--scenario", file]).toString());
}

// Opens a page and waits for the app and its mirror (the widgets as page elements).
async function open(ctx, url) {
  const page = await ctx.newPage();
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  await page.goto(url);
  await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000, polling: 100 });
  await page.waitForFunction(() => document.querySelectorAll("#stewart-a11y-tree [data-node]").length > 10, null, { timeout: 30000, polling: 100 });
  await page.waitForTimeout(500);
  return { page, problems };
}

const SIZES = [
  { name: "desktop", viewport: { width: 1280, height: 800 } },
  { name: "phone", viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true, deviceScaleFactor: 1 },
];
const VIEWS = ["time", "modes", "frf", "whatif", "derive", "motor", "sysid", "docking", "calibrate"];
const LESSONS = 7;
const TAGS = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"];

async function axe(page) {
  const r = await new AxeBuilder({ page }).withTags(TAGS).analyze();
  return r.violations.map((v) => `${v.id} (${v.impact}): ${v.nodes.length}x, e.g. ${v.nodes[0] && v.nodes[0].html.slice(0, 120)}`);
}

try {
  // 1. axe-core on every view and lesson step at both sizes.
  for (const size of SIZES) {
    const ctx = await browser.newContext({ viewport: size.viewport, isMobile: size.isMobile, hasTouch: size.hasTouch, deviceScaleFactor: size.deviceScaleFactor });
    // Every page opens by a link, so the start screen (checked on its own below) stays closed.
    const pages = [...VIEWS.map((v) => ["#view=" + v, v]), ...Array.from({ length: LESSONS }, (_, i) => ["#lesson=" + (i + 1), "lesson " + (i + 1)])];
    const bad = [];
    let elements = 0;
    for (const [frag, what] of pages) {
      const { page, problems } = await open(ctx, APP_URL + frag);
      const v = await axe(page);
      const n = await app(page, () => document.querySelectorAll("#stewart-a11y-tree [data-node]").length);
      elements = Math.max(elements, n);
      if (v.length || problems.length) bad.push(`${what}: ${[...v, ...problems].join(" | ")}`);
      await page.close();
    }
    check(`axe-core: no WCAG 2.1 A or AA violation on ${VIEWS.length} views and ${LESSONS} lesson steps (${size.name})`, bad.length === 0,
      bad.length ? bad.join(" || ") : `up to ${elements} mirrored elements a page`);
    await ctx.close();
  }
  {
    // The start screen, as a first visitor sees it.
    const ctx = await browser.newContext({ viewport: SIZES[0].viewport });
    const { page } = await open(ctx, APP_URL);
    const v = await axe(page);
    check("axe-core: the start screen has no WCAG 2.1 A or AA violation", v.length === 0, v.join(" | "));
    await ctx.close();
  }

  // 2. Keyboard only: no mouse event from here on.
  {
    const ctx = await browser.newContext({ viewport: SIZES[0].viewport });
    const { page, problems } = await open(ctx, APP_URL + "#view=time");
    const active = () => app(page, () => {
      const a = document.activeElement;
      return a ? { name: (a.getAttribute("aria-label") || a.textContent || "").trim(), type: a.type || a.tagName } : { name: "", type: "" };
    });
    // Tab until the focused element's name matches (and its type, for a text field), at most n
    // presses.
    async function tabTo(re, n = 400, type = null) {
      for (let i = 0; i < n; i++) {
        await page.keyboard.press("Tab");
        const a = await active();
        if (re.test(a.name) && (!type || a.type === type)) return a.name;
      }
      return null;
    }
    const menu = await tabTo(/^Lessons$/);
    await page.keyboard.press("Enter");
    await page.waitForTimeout(400);
    const item = await tabTo(/^4\. /, 60);
    await page.keyboard.press("Enter");
    await page.waitForTimeout(800);
    const lesson = JSON.parse((await app(page, () => window.stewartApp.lesson())) || "null");
    const field = await tabTo(/^k4, coil spring stiffness/, 400, "text");
    await page.keyboard.press("Control+A");
    await page.keyboard.type("80000");
    await page.keyboard.press("Enter");
    // The live region says the settled results: read it through the accessibility tree.
    const status = page.getByRole("status");
    await page.waitForFunction(() => /first natural frequency/.test(document.getElementById("stewart-live").textContent), null, { timeout: 10000 }).catch(() => {});
    const said = (await status.textContent()) || "";
    const m = /first natural frequency ([0-9.e+-]+) Hz/.exec(said);
    const k4 = (await app(page, () => JSON.parse(window.stewartApp.scenario()).parameters.k4));
    const want1 = cli(await app(page, () => window.stewartApp.scenario()), ["modal"]).natural_frequencies_hz[0];
    check("keyboard only: Lessons, lesson 4, type k4 = 80000, Enter; the live region's first frequency is the CLI's",
      menu && item && lesson && lesson.step === 4 && field && k4 === 80000 && m && Math.abs(Number(m[1]) - want1) <= 5e-4 && problems.length === 0,
      `menu '${menu}', item '${item}', lesson ${lesson && lesson.step}, field '${field}', k4 ${k4}, said '${said}', CLI ${want1} ${problems.join(" | ")}`);
    // The aria snapshot names the field with its new value.
    const snap = await page.locator("#stewart-a11y").ariaSnapshot();
    check("keyboard only: the aria snapshot reads the k4 field with its quantity, value and unit",
      /textbox "k4, coil spring stiffness, 80000 N\/m"/.test(snap), snap.split("\n").filter((l) => /k4/.test(l)).join(" / "));
    // Docking: the view's button, a setting typed, the restitution read back.
    const dockButton = await tabTo(/^Docking$/, 400);
    await page.keyboard.press("Enter");
    await page.waitForTimeout(1500);
    const velocity = await tabTo(/^closing velocity/i, 400, "text");
    const before = (await status.textContent()) || "";
    await page.keyboard.press("Control+A");
    await page.keyboard.type("0.06");
    await page.keyboard.press("Enter");
    // A new announcement (the view's opening said the old one).
    await page.waitForFunction((b) => { const t = document.getElementById("stewart-live").textContent; return t !== b && /emulated restitution [0-9]/.test(t); }, before, { timeout: 15000 }).catch(() => {});
    const said2 = (await status.textContent()) || "";
    const r = /emulated restitution ([0-9.e+-]+)/.exec(said2);
    const scen = await app(page, () => window.stewartApp.scenario());
    const closing = JSON.parse(scen).docking.closing_velocity_m_s;
    const want = cli(scen, ["dock"]).emulated.restitution;
    check("keyboard only: Docking, closing velocity = 0.06 m/s typed; the live region's restitution is the CLI's",
      dockButton && velocity && closing === 0.06 && r && Math.abs(Number(r[1]) - want) <= 5e-4,
      `button '${dockButton}', field '${velocity}', closing velocity ${closing}, said '${said2}', CLI ${want}`);
    // A figure's data table, opened from the keyboard.
    const summary = await tabTo(/^Data table: /, 400);
    await page.keyboard.press("Enter");
    await page.waitForFunction(() => { const d = document.activeElement && document.activeElement.closest("details"); return d && d.querySelector("table"); }, null, { timeout: 5000 }).catch(() => {});
    const table = await app(page, () => {
      const d = document.activeElement && document.activeElement.closest("details");
      const t = d && d.querySelector("table");
      return t ? { rows: t.querySelectorAll("tbody tr").length, head: [...t.querySelectorAll("th")].map((h) => h.textContent) } : null;
    });
    check("keyboard only: a figure's data table opens with its columns and rows", summary && table && table.rows > 10 && table.head.length >= 2 && table.head.every((h) => /\[/.test(h)),
      `'${summary}': ${JSON.stringify(table && { rows: table.rows, head: table.head })}`);
    // The skip link goes to the first figure.
    await page.keyboard.press("Control+Home").catch(() => {});
    await app(page, () => document.getElementById("stewart-skip").focus());
    await page.keyboard.press("Enter");
    const onFigure = await app(page, () => document.activeElement && document.activeElement.tagName);
    check("keyboard only: 'Skip to results' moves the focus to the first figure", onFigure === "FIGURE", String(onFigure));
    await page.screenshot({ path: join(OUT_DIR, "access-keyboard.png") });
    // The lessons start to end: lesson 1 from the menu, then "Next" to the last step.
    await page.keyboard.press("Escape");
    const menu2 = await tabTo(/^Lessons$/);
    await page.keyboard.press("Enter");
    await page.waitForTimeout(400);
    const first = await tabTo(/^1\. /, 60);
    await page.keyboard.press("Enter");
    await page.waitForTimeout(800);
    const steps = [];
    for (let i = 0; i < LESSONS; i++) {
      const l = JSON.parse((await app(page, () => window.stewartApp.lesson())) || "null");
      steps.push(l && l.step);
      if (!l || l.step === LESSONS) break;
      if (!(await tabTo(/^Next/, 400))) break;
      await page.keyboard.press("Enter");
      await page.waitForTimeout(800);
    }
    check("keyboard only: the lessons run from step 1 to step 7 with Tab and Enter", menu2 && first && steps.join(",") === "1,2,3,4,5,6,7", `steps ${steps.join(",")}`);
    // The mirror's cost, measured over everything above.
    const stats = JSON.parse(await app(page, () => window.stewartApp.access_stats()));
    metrics.mirror = stats;
    const mean = stats.total_ms / Math.max(1, stats.syncs);
    check("the mirror's time per tree (measured: mean and longest)", stats.syncs > 0, `${stats.syncs} trees, mean ${mean.toFixed(3)} ms, longest ${stats.max_ms.toFixed(2)} ms, ${stats.elements} elements`);
    await ctx.close();
  }

  // 3. The mirror's cost per frame in every view (the animation playing: the worst case), over
  // 3 s after the page has settled: the time spent keeping the page's elements in step, divided
  // by the frames drawn.
  {
    const ctx = await browser.newContext({ viewport: SIZES[0].viewport });
    const perView = {};
    for (const v of VIEWS) {
      const { page } = await open(ctx, APP_URL + "#view=" + v);
      await page.waitForTimeout(1500);
      const read = () => app(page, () => ({ s: JSON.parse(window.stewartApp.access_stats()), f: window.stewartApp.frames() }));
      const a = await read();
      await page.waitForTimeout(3000);
      const b = await read();
      const frames = b.f - a.f, trees = b.s.syncs - a.s.syncs, ms = b.s.total_ms - a.s.total_ms;
      perView[v] = { frames, trees, ms_per_frame: Number((ms / Math.max(1, frames)).toFixed(3)), ms_per_tree: Number((ms / Math.max(1, trees)).toFixed(3)), elements: b.s.elements };
      await page.close();
    }
    metrics.mirror_per_view = perView;
    const worst = Math.max(...Object.values(perView).map((p) => p.ms_per_frame));
    check("the mirror's time per frame in every view (measured; the aim is under 1 ms)", Object.values(perView).every((p) => p.frames > 0),
      Object.entries(perView).map(([v, p]) => `${v} ${p.ms_per_frame} ms/frame (${p.trees} new trees in ${p.frames} frames, ${p.elements} elements)`).join("; ") + `; worst ${worst} ms`);
    await ctx.close();
  }

  // 4. Reduced motion starts paused; without it the animation plays.
  for (const reducedMotion of ["reduce", "no-preference"]) {
    const ctx = await browser.newContext({ viewport: SIZES[0].viewport, reducedMotion });
    const { page } = await open(ctx, APP_URL + "#view=time");
    const playing = await app(page, () => window.stewartApp.playing());
    check(`prefers-reduced-motion: ${reducedMotion} -> the animation ${reducedMotion === "reduce" ? "starts paused" : "plays"}`, playing === (reducedMotion !== "reduce"), String(playing));
    await ctx.close();
  }
  {
    const ctx = await browser.newContext({ viewport: SIZES[0].viewport, forcedColors: "active" });
    const { page } = await open(ctx, APP_URL + "#view=time");
    const hc = await app(page, () => window.stewartApp.high_contrast());
    await page.screenshot({ path: join(OUT_DIR, "access-high-contrast.png") });
    check("forced colours -> the high-contrast theme", hc === true, String(hc));
    await ctx.close();
  }

  // 5. 320 CSS px wide and 200 % zoom (a 1280 px window at 200 % is 640 CSS px): every control
  // on the page, none cut off at the sides.
  for (const [what, viewport] of [["320 CSS px", { width: 320, height: 640 }], ["200 % zoom", { width: 640, height: 400 }]]) {
    const ctx = await browser.newContext({ viewport });
    const { page } = await open(ctx, APP_URL + "#view=time");
    const ws = JSON.parse(await app(page, () => window.stewartApp.widgets()));
    const controls = ws.filter((w) => w.rect && (w.clickable || w.focusable) && w.rect[2] > 0);
    const off = controls.filter((w) => w.rect[0] < -1 || w.rect[0] + w.rect[2] > viewport.width + 1);
    await page.screenshot({ path: join(OUT_DIR, `access-${viewport.width}.png`) });
    check(`${what}: every control within the width`, controls.length > 10 && off.length === 0,
      `${controls.length} controls, ${off.length} beyond the sides ${off.slice(0, 5).map((w) => w.name).join(", ")}`);
    await ctx.close();
  }
} catch (e) {
  check("access test run", false, String(e && e.stack || e));
} finally {
  await browser.close();
}

writeFileSync(join(OUT_DIR, "access-results.json"), JSON.stringify({ results, metrics }, null, 2));
const failed = results.filter((r) => !r.ok).length;
console.log(`access: ${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
