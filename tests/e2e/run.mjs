// Browser end-to-end tests: the real web build in headless Chromium, driven through
// window.stewartApp (eframe draws on a canvas, so widgets are not in the DOM).
import { chromium } from "playwright-core";
import { readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";

const APP_URL = process.env.APP_URL;
const CLI_LINK = process.env.CLI_LINK;
const OUT_DIR = process.env.OUT_DIR || ".";
const results = [];
const metrics = {};

function check(name, ok, detail = "") {
  results.push({ name, ok, detail });
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? ": " + detail : ""}`);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
  ],
});
const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });

async function open(page, url) {
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  page.on("response", (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()} ${r.url()}`); });
  page.on("requestfailed", (r) => problems.push(`failed request ${r.url()}`));
  const start = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000, polling: 100 });
  return { ms: Date.now() - start, problems };
}

const app = (page, expr, arg) => page.evaluate(expr, arg);

// Pixel checks. eframe draws everything on one canvas, so the screenshots are what a user sees.
// A blank page of the same browser decodes them (PNG -> RGBA through a 2D canvas) and keeps them,
// so only small summaries cross back to node.
const decoder = await context.newPage();
await decoder.goto("about:blank");
async function keepShot(name, png) {
  return decoder.evaluate(async ([name, b64]) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = document.createElement("canvas");
    c.width = img.width;
    c.height = img.height;
    const g = c.getContext("2d", { willReadFrequently: true });
    g.drawImage(img, 0, 0);
    (window.shots ||= {})[name] = { w: c.width, h: c.height, d: g.getImageData(0, 0, c.width, c.height).data };
    return [c.width, c.height];
  }, [name, png.toString("base64")]);
}
// Distinct colours, and "ink": strongly coloured pixels (max - min channel >= 60: plot lines,
// markers, coloured labels and the stack's blocks; egui's own widgets are grey).
const shotStats = (name) => decoder.evaluate((name) => {
  const { d } = window.shots[name];
  const colours = new Set();
  let ink = 0;
  for (let i = 0; i < d.length; i += 4) {
    const r = d[i], g = d[i + 1], b = d[i + 2];
    colours.add((r << 16) | (g << 8) | b);
    if (Math.max(r, g, b) - Math.min(r, g, b) >= 60) ink++;
  }
  return { colours: colours.size, ink };
}, name);
// The share of pixels where two screenshots differ by more than 24 in some channel.
const shotDiff = (a, b) => decoder.evaluate(([a, b]) => {
  const A = window.shots[a], B = window.shots[b];
  if (A.w !== B.w || A.h !== B.h) return 1;
  let n = 0;
  for (let i = 0; i < A.d.length; i += 4) {
    if (Math.abs(A.d[i] - B.d[i]) > 24 || Math.abs(A.d[i + 1] - B.d[i + 1]) > 24 || Math.abs(A.d[i + 2] - B.d[i + 2]) > 24) n++;
  }
  return n / (A.w * A.h);
}, [a, b]);
// The same share inside one rectangle [left, top, width, height] (CSS px) of both shots.
const shotDiffIn = (a, b, rect) => decoder.evaluate(([a, b, rect]) => {
  const A = window.shots[a], B = window.shots[b];
  if (A.w !== B.w || A.h !== B.h) return 1;
  const x0 = Math.max(0, Math.floor(rect[0])), y0 = Math.max(0, Math.floor(rect[1]));
  const x1 = Math.min(A.w, Math.ceil(rect[0] + rect[2])), y1 = Math.min(A.h, Math.ceil(rect[1] + rect[3]));
  let n = 0;
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      const i = 4 * (y * A.w + x);
      if (Math.abs(A.d[i] - B.d[i]) > 24 || Math.abs(A.d[i + 1] - B.d[i + 1]) > 24 || Math.abs(A.d[i + 2] - B.d[i + 2]) > 24) n++;
    }
  }
  return n / Math.max(1, (x1 - x0) * (y1 - y0));
}, [a, b, rect]);
// What one rectangle of a shot holds: the share of it on screen, its distinct colours, its
// "ink" (strongly coloured pixels, as above), and for each of the given colours the pixels
// within 60 of it (sum of the channels' differences: a curve's core and its anti-aliased edge).
const regionStats = (name, rect, colours) => decoder.evaluate(([name, rect, colours]) => {
  const { w, h, d } = window.shots[name];
  const x0 = Math.max(0, Math.floor(rect[0])), y0 = Math.max(0, Math.floor(rect[1]));
  const x1 = Math.min(w, Math.ceil(rect[0] + rect[2])), y1 = Math.min(h, Math.ceil(rect[1] + rect[3]));
  const near = colours.map(() => 0);
  if (x1 <= x0 || y1 <= y0) return { visible: 0, colours: 0, ink: 0, near };
  const seen = new Set();
  let ink = 0;
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      const i = 4 * (y * w + x);
      const r = d[i], g = d[i + 1], b = d[i + 2];
      seen.add((r << 16) | (g << 8) | b);
      if (Math.max(r, g, b) - Math.min(r, g, b) >= 60) ink++;
      for (let j = 0; j < colours.length; j++) {
        const c = colours[j];
        if (Math.abs(r - c[0]) + Math.abs(g - c[1]) + Math.abs(b - c[2]) <= 60) near[j]++;
      }
    }
  }
  return { visible: ((x1 - x0) * (y1 - y0)) / (rect[2] * rect[3]), colours: seen.size, ink, near };
}, [name, rect, colours]);
// Plotted curves: a curve is a thin path of one strongly coloured hue (max - min channel >= 60,
// hue in 30-degree classes, so that its anti-aliased edges belong to it) running unbroken across
// a plot, column after column. Text breaks at every space, filled buttons and the stack's
// coloured blocks are thick, and egui's own lines and frames are grey. For each band of 80 rows
// and each hue: the longest run of consecutive pixel columns in which that hue takes 1 to 6
// pixels of the band (bridging gaps of up to 2 columns). A band where such a run reaches 150
// columns holds a curve.
const curveBands = (name) => decoder.evaluate((name) => {
  const { w, h, d } = window.shots[name];
  const bands = [];
  for (let top = 0; top < h; top += 80) {
    const counts = Array.from({ length: 12 }, () => new Uint8Array(w));
    for (let y = top; y < Math.min(top + 80, h); y++) {
      for (let x = 0; x < w; x++) {
        const i = 4 * (y * w + x);
        const r = d[i], g = d[i + 1], b = d[i + 2];
        const max = Math.max(r, g, b), min = Math.min(r, g, b);
        if (max - min < 60) continue;
        const c = max - min;
        let hue = max === r ? ((g - b) / c + 6) % 6 : max === g ? (b - r) / c + 2 : (r - g) / c + 4;
        const bin = Math.floor(hue * 2) % 12;
        if (counts[bin][x] < 255) counts[bin][x]++;
      }
    }
    let longest = 0;
    for (const cols of counts) {
      // A run survives gaps of up to 2 columns (where a grid or marker line of another colour
      // crosses the curve); a space between words is wider.
      let start = -1, last = -10;
      for (let x = 0; x < w; x++) {
        if (!(cols[x] >= 1 && cols[x] <= 6)) continue;
        if (x - last > 3) start = x;
        last = x;
        longest = Math.max(longest, x - start + 1);
      }
    }
    bands.push(longest);
  }
  return bands;
}, name);
// Thresholds: a region with more than a handful of colours (text is anti-aliased: hundreds), and
// views whose own regions (the central panel) differ from each other in at least 3 % of it.
const MIN_COLOURS = 64;
const MIN_VIEW_DIFF = 0.03;

try {
  // 1. The page gets ready with no console error and no failed request.
  let page = await context.newPage();
  const first = await open(page, APP_URL);
  metrics.navigation_to_ready_ms = first.ms;
  await page.waitForTimeout(1500);
  check("page ready, no console errors or 404s", first.problems.length === 0, first.problems.join(" | "));
  check("no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  const shot = await page.screenshot({ path: join(OUT_DIR, "time.png") });
  await keepShot("first", shot);
  const firstStats = await shotStats("first");
  check("screenshot is a real picture", firstStats.colours >= MIN_COLOURS && firstStats.ink > 0,
    `${firstStats.colours} colours, ${firstStats.ink} coloured pixels`);

  // 2. Invalid edits are refused with their message.
  const err = await app(page, () => window.stewartApp.set_parameter("m1", -1));
  check("invalid edit refused with a message naming the field", typeof err === "string" && err.includes("m1"), String(err));

  // 3. Recompute time over 30 slider-like edits of k4, three rounds; the least of the three
  // medians counts (on 2 cores the browser's own raster threads compete with the page).
  const rounds = [];
  const allTimes = [];
  for (let round = 0; round < 3; round++) {
    const times = await app(page, () => {
      const out = [];
      for (let i = 0; i < 30; i++) {
        window.stewartApp.set_parameter("k4", 30000 + 1000 * i);
        out.push(window.stewartApp.last_recompute_ms());
      }
      return out;
    });
    times.sort((a, b) => a - b);
    rounds.push(times[15]);
    allTimes.push(...times);
  }
  const median = Math.min(...rounds);
  metrics.median_recompute_ms = median;
  metrics.median_recompute_rounds_ms = rounds;
  // A measurement, not a gate (issue 40, item 10: 5 ms was within this machine's noise, 3.7 to
  // 4.4 ms measured in one hour under SwiftShader). Gated is what is deterministic: every edit
  // ran one recompute, whose time the app reports.
  check("every one of the 30 x 3 edits ran a recompute (its time reported, not gated)",
    allTimes.length === 90 && allTimes.every((t) => Number.isFinite(t) && t >= 0),
    `median ${median.toFixed(3)} ms (rounds ${rounds.map((t) => t.toFixed(2)).join(", ")}), a measurement`);

  // 3b. The frame after an edit: what the user waits for beyond the recompute (building the
  // views and their figures, egui's layout, then the paint). Twelve edits of k4, the animation
  // paused; each read in the page: the app's own time for the frame's user interface (read in
  // the animation frame right after eframe's, which ran the edit's frame) and the wall time
  // from the edit to the next animation frame after it (the paint submitted). Not gated: under
  // SwiftShader the paint is the software GPU's. Gated, because it is deterministic: the
  // figures that frame built are the time view's two, holding no more points than the
  // decimation allows (2,000 a channel: three displacements and the force).
  await app(page, () => window.stewartApp.set_playing(false));
  await page.waitForTimeout(500);
  const edits = [];
  for (let i = 0; i < 12; i++) {
    edits.push(await page.evaluate(async (k4) => {
      const before = window.stewartApp.frames();
      const t0 = performance.now();
      window.stewartApp.set_parameter("k4", k4);
      const report = await new Promise((res) => requestAnimationFrame(() => res(JSON.parse(window.stewartApp.frame_report()))));
      const framesRun = window.stewartApp.frames() - before;
      await new Promise((res) => requestAnimationFrame(res));
      return { wall_ms: performance.now() - t0, framesRun, ...report };
    }, 40000 + 500 * i));
  }
  const med = (xs) => { const a = [...xs].sort((x, y) => x - y); return a[Math.floor(a.length / 2)]; };
  metrics.edit_frame = {
    wall_ms: med(edits.map((e) => e.wall_ms)),
    ui_ms: med(edits.map((e) => e.ui_ms)),
    recompute_ms: med(edits.map((e) => e.recompute_ms)),
    ui_minus_recompute_ms: med(edits.map((e) => e.ui_ms - e.recompute_ms)),
    frames_run: edits.map((e) => e.framesRun),
    figures: edits[edits.length - 1].figures,
  };
  const budget = { time_x: 3 * 2000, time_fa: 2000 };
  const editsWithin = edits.every((e) => e.framesRun === 1
    && JSON.stringify(e.figures.map((f) => f[0])) === JSON.stringify(Object.keys(budget))
    && e.figures.every(([id, points]) => points > 0 && points <= budget[id]));
  check("the frame after an edit built the time view's two figures within the decimation's points", editsWithin,
    `figures ${JSON.stringify(metrics.edit_frame.figures)}, frames run ${metrics.edit_frame.frames_run.join(" ")}; `
    + `median: ui ${metrics.edit_frame.ui_ms.toFixed(1)} ms (recompute ${metrics.edit_frame.recompute_ms.toFixed(1)}), to the next frame ${metrics.edit_frame.wall_ms.toFixed(0)} ms`);

  // 4. An edit survives a reload.
  await app(page, () => window.stewartApp.set_parameter("k4", 61234));
  await page.waitForTimeout(1000);
  await page.reload();
  await page.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 120000 });
  const reloaded = JSON.parse(await app(page, () => window.stewartApp.scenario()));
  check("an edit survives a reload", reloaded.parameters.k4 === 61234, `k4 = ${reloaded.parameters.k4}`);
  await page.close();

  // 5. A link made by `stewart link` opens on its scenario.
  page = await context.newPage();
  const linked = await open(page, APP_URL + CLI_LINK);
  const s = JSON.parse(await app(page, () => window.stewartApp.scenario()));
  check("stewart link opens its scenario", s.parameters.k4 === 12345 && s.parameters.m3 === 9.5,
    `k4 = ${s.parameters.k4}, m3 = ${s.parameters.m3}`);
  check("stewart link opens its view", (await app(page, () => window.stewartApp.view())) === "time");
  check("linked page has no errors", linked.problems.length === 0, linked.problems.join(" | "));
  // The numbers the app shows agree with the CLI's for the same scenario (wasm vs native build).
  const shown = JSON.parse(await app(page, () => window.stewartApp.modal_summary()));
  const cli = JSON.parse(process.env.CLI_MODAL || "{}");
  const close = (a, b) => a.length === b.length && a.every((v, i) => Math.abs(v - b[i]) <= 1e-12 * Math.max(Math.abs(b[i]), 1e-300));
  check("app's modal numbers equal the CLI's",
    close(shown.natural_frequencies_hz, cli.natural_frequencies_hz) && close(shown.damping_ratios, cli.damping_ratios)
      && close(shown.static_deflection_m_per_n, cli.static_deflection_m_per_n),
    `app ${JSON.stringify(shown.natural_frequencies_hz)} vs CLI ${JSON.stringify(cli.natural_frequencies_hz)}`);
  await page.close();

  // 6. A malformed fragment leaves a working page with a notice.
  page = await context.newPage();
  const bad = await open(page, APP_URL + "#scenario=%%%not-base64&view=time");
  check("malformed fragment: no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  const notices = await app(page, () => window.stewartApp.notices());
  check("malformed fragment: a notice", notices.includes("could not be opened"), notices);
  check("malformed fragment: working page", bad.problems.filter((p) => !p.startsWith("console")).length === 0, bad.problems.join(" | "));
  await page.screenshot({ path: join(OUT_DIR, "bad-fragment.png") });
  await page.close();

  // 7. The motor and system identification views: the chirp test runs in the browser and its
  // fit lands near the Table III poles (computed here from the printed coefficients).
  page = await context.newPage();
  const sys = await open(page, APP_URL + "#view=sysid");
  await page.waitForFunction(() => window.stewartApp.sysid_summary() != null, null, { timeout: 120000, polling: 200 });
  const summary = JSON.parse(await app(page, () => window.stewartApp.sysid_summary()));
  const cubic = (b2, b1, b0) => {
    // Real roots of s^3 + b2 s^2 + b1 s + b0 by bisection on sign changes over a log grid.
    const p = (s) => ((s + b2) * s + b1) * s + b0;
    const roots = [];
    let prev = -1e-3, fp = p(prev);
    for (let x = -1e-3; x > -1e5; x *= 1.01) {
      const fx = p(x);
      if (fp * fx <= 0) {
        let a = prev, b = x;
        for (let i = 0; i < 200; i++) { const m = (a + b) / 2; if (p(a) * p(m) <= 0) b = m; else a = m; }
        roots.push((a + b) / 2);
      }
      prev = x; fp = fx;
    }
    return roots;
  };
  const truth = cubic(788.3805, 3.34462e4, 4.17849e4).concat([0]);
  const fitted = summary.poles.map((p) => [p.re, p.im]);
  const worst = Math.max(...truth.map((t) => Math.min(...fitted.map(([re, im]) => Math.hypot(re - t, im))) / Math.max(Math.abs(t), 1)));
  metrics.sysid_worst_pole_error = worst;
  metrics.sysid_simulate_ms = summary.simulate_ms;
  metrics.sysid_estimate_ms = summary.estimate_ms;
  metrics.sysid_fit_ms = summary.fit_ms;
  check("sysid: the chirp -> H1 -> fit chain lands near the Table III poles", truth.length === 4 && worst < 2e-3, `worst relative pole error ${worst.toExponential(2)}, ${summary.samples} samples`);
  check("sysid: no console errors", sys.problems.length === 0, sys.problems.join(" | "));
  await page.screenshot({ path: join(OUT_DIR, "sysid.png") });
  const motor = JSON.parse(await app(page, () => window.stewartApp.motor_summary()));
  check("motor: two right-half-plane zeros", motor.right_half_plane_zeros.length === 2 && motor.right_half_plane_zeros.every((z) => z.re > 0), JSON.stringify(motor.right_half_plane_zeros));
  check("sysid: no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  await page.close();

  // 8a. The docking view: no console error; a longer delay changes the emulated restitution;
  // the app's figures equal the CLI's for the same scenario (wasm against native); bad input is
  // refused with the field named; the map runs in the browser and equals the CLI's map.
  // A fresh context: the earlier steps left edited parameters in this one's local storage.
  const dockContext = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  page = await dockContext.newPage();
  const dock = await open(page, APP_URL + "#view=docking");
  await page.waitForFunction(() => window.stewartApp.docking_summary() != null, null, { timeout: 120000, polling: 200 });
  const d0 = JSON.parse(await app(page, () => window.stewartApp.docking_summary()));
  await page.waitForTimeout(500);
  await page.screenshot({ path: join(OUT_DIR, "docking.png") });
  const setErr = await app(page, () => window.stewartApp.set_docking("delay_s", 0.012))
    || await app(page, () => window.stewartApp.set_docking("closing_velocity_m_s", 0.08));
  await page.waitForTimeout(300);
  const d1 = JSON.parse(await app(page, () => window.stewartApp.docking_summary()));
  metrics.docking_compute_ms = d1.compute_ms;
  check("docking: moving the delay changes the emulated restitution", setErr == null && d1.emulated.restitution !== d0.emulated.restitution,
    `${d0.emulated.restitution} -> ${d1.emulated.restitution} ${setErr || ""}`);
  const cliDock = JSON.parse(process.env.CLI_DOCK || "{}");
  // Numbers to 1e-9 relative, everything else (verdict sentences, configurations, intervals)
  // field by field.
  const near = (a, b) => (a === null && b === null) || (typeof a === "number" && typeof b === "number" && Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(b), 1e-12))
    || (typeof a === "boolean" && a === b) || (typeof a === "string" && a === b)
    || (Array.isArray(a) && Array.isArray(b) && a.length === b.length && a.every((x, i) => near(x, b[i])))
    || (a !== null && b !== null && typeof a === "object" && typeof b === "object" && !Array.isArray(a)
      && Object.keys(b).every((k) => near(a[k], b[k])));
  const diffs = [];
  for (const part of ["ideal", "emulated", "stability"]) {
    for (const [k, v] of Object.entries(cliDock[part] || {})) {
      if (!near(d1[part][k], v)) diffs.push(`${part}.${k}: app ${d1[part][k]} vs CLI ${v}`);
    }
  }
  check("docking: the app's figures equal the CLI's (1e-9)", cliDock.ideal && diffs.length === 0, diffs.join("; ") || `restitution ${d1.emulated.restitution}`);
  const badDelay = await app(page, () => window.stewartApp.set_docking("delay_s", 5));
  const kept = JSON.parse(await app(page, () => window.stewartApp.scenario())).docking.delay_s;
  check("docking: a bad delay is refused, naming the field, and the settings kept", badDelay != null && badDelay.includes("delay_s") && kept === 0.012, `${badDelay}; delay_s ${kept}`);
  const mapStart = Date.now();
  await app(page, () => window.stewartApp.docking_map_run());
  await page.waitForFunction(() => window.stewartApp.docking_map_summary() != null, null, { timeout: 300000, polling: 50 });
  metrics.docking_map_wall_ms = Date.now() - mapStart;
  const map = JSON.parse(await app(page, () => window.stewartApp.docking_map_summary()));
  metrics.docking_map_compute_ms = map.compute_ms;
  const cliMap = JSON.parse(process.env.CLI_DOCK_MAP || "{}");
  let mapDiffs = 0, cells = 0;
  for (let r = 0; r < (cliMap.y || []).length; r++) {
    for (let c = 0; c < cliMap.x.length; c++) {
      cells++;
      if (!near(map.restitution[r][c], cliMap.restitution[r][c]) || map.stable[r][c] !== cliMap.stable[r][c]) mapDiffs++;
    }
  }
  check("docking: the browser's 41 x 31 map equals the CLI's", cells === 41 * 31 && mapDiffs === 0 && map.error == null,
    `${mapDiffs} of ${cells} cells differ; ${map.compute_ms.toFixed(0)} ms computing on the page, ${map.wall_ms.toFixed(0)} ms start to done`);
  {
    // The same map with the prediction compensating, against the CLI's, and its time.
    const refused = await app(page, () => window.stewartApp.set_compensator("smith"));
    await app(page, () => window.stewartApp.set_compensator("prediction"));
    await page.waitForTimeout(300);
    await app(page, () => window.stewartApp.docking_map_run());
    await page.waitForFunction(() => {
      const m = window.stewartApp.docking_map_summary();
      return m != null && JSON.parse(m).compensator === "prediction";
    }, null, { timeout: 300000, polling: 50 });
    const pm = JSON.parse(await app(page, () => window.stewartApp.docking_map_summary()));
    metrics.docking_map_prediction_compute_ms = pm.compute_ms;
    metrics.docking_map_prediction_wall_ms = pm.wall_ms;
    const cliP = JSON.parse(process.env.CLI_DOCK_MAP_PREDICTION || "{}");
    let pDiffs = 0, pCells = 0;
    for (let r = 0; r < (cliP.y || []).length; r++) {
      for (let c = 0; c < cliP.x.length; c++) {
        pCells++;
        if (!near(pm.restitution[r][c], cliP.restitution[r][c]) || pm.stable[r][c] !== cliP.stable[r][c]) pDiffs++;
      }
    }
    check("docking: the browser's compensated map (prediction) equals the CLI's; an unknown compensator is refused by name",
      pCells === 41 * 31 && pDiffs === 0 && refused != null && refused.includes("virtual_compliance"),
      `${pDiffs} of ${pCells} cells differ; ${pm.compute_ms.toFixed(0)} ms computing (plain ${map.compute_ms.toFixed(0)} ms); ${refused}`);
    await app(page, () => window.stewartApp.set_compensator("none"));
    await page.waitForTimeout(300);
  }
  {
    // The map (plain and with the prediction) and a 2,000-sample dispersion on the page's own
    // thread, on one Web Worker and on two (one per core here), the animation paused: the same
    // numbers every way, and the wall times (start to done) with the page's longest task. Each
    // job starts as a user's would, with input (a pointer move) and so the frame that shows it;
    // the workers are warm (a map ran on them first, as the second map a user runs); each job
    // runs three times and the median is kept.
    await app(page, () => window.stewartApp.set_playing(false));
    await app(page, () => window.stewartApp.set_dispersion_samples(2000));
    await page.waitForTimeout(300);
    const runs = {};
    const jobs = ["map", "map_prediction", "dispersion"];
    const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
    let pointer = 0;
    const runJob = async (job) => {
      const compensator = job === "map_prediction" ? "prediction" : "none";
      await app(page, (c) => window.stewartApp.set_compensator(c), compensator);
      await page.waitForTimeout(300);
      await page.evaluate(() => {
        window.__longest = 0;
        window.__longObserver ||= new PerformanceObserver((l) => {
          for (const e of l.getEntries()) window.__longest = Math.max(window.__longest, e.duration);
        });
        window.__longObserver.observe({ type: "longtask" });
      });
      const f0 = await app(page, () => window.stewartApp.frames());
      await page.mouse.move(640 + (pointer++ % 7), 4);
      if (job === "dispersion") {
        await app(page, () => window.stewartApp.dispersion_run());
        await page.waitForFunction(() => window.stewartApp.dispersion_summary() != null, null, { timeout: 300000, polling: 100 });
      } else {
        await app(page, () => window.stewartApp.docking_map_run());
        await page.waitForFunction((c) => {
          const m = window.stewartApp.docking_map_summary();
          return m != null && (JSON.parse(m).compensator || "none") === c;
        }, compensator, { timeout: 300000, polling: 100 });
      }
      const summary = JSON.parse(await page.evaluate((j) => j === "dispersion" ? window.stewartApp.dispersion_summary() : window.stewartApp.docking_map_summary(), job));
      const one = {
        summary,
        wall_ms: summary.wall_ms,
        page_compute_ms: summary.compute_ms,
        frames: (await app(page, () => window.stewartApp.frames())) - f0,
        longest_task_ms: await page.evaluate(() => window.__longest),
      };
      await page.waitForTimeout(500);
      return one;
    };
    for (const n of [0, 1, 2]) {
      await page.evaluate((k) => window.stewartApp.set_workers(k), n);
      if (n > 0) {
        await page.waitForFunction((k) => JSON.parse(window.stewartApp.workers()).ready === k, n, { timeout: 60000, polling: 50 });
        await runJob("map_prediction");
      }
      await page.waitForTimeout(500);
      const one = {};
      for (const job of jobs) {
        const tries = [];
        for (let i = 0; i < (n > 0 ? 3 : 1); i++) tries.push(await runJob(job));
        const mid = median(tries.map((t) => t.wall_ms));
        one[job] = { ...tries.find((t) => t.wall_ms === mid), tries };
      }
      one.workers = JSON.parse(await app(page, () => window.stewartApp.workers()));
      runs[n] = one;
    }
    const strip = (o) => { const c = { ...o }; delete c.compute_ms; delete c.wall_ms; return JSON.stringify(c); };
    const cliMapAgain = JSON.parse(process.env.CLI_DOCK_MAP || "{}");
    const cliPAgain = JSON.parse(process.env.CLI_DOCK_MAP_PREDICTION || "{}");
    const mapsSame = [0, 1, 2].every((n) => runs[n].map.tries.every((t) => t.summary.error == null
      && JSON.stringify(t.summary.restitution) === JSON.stringify(runs[0].map.summary.restitution)
      && JSON.stringify(t.summary.stable) === JSON.stringify(cliMapAgain.stable))
      && runs[n].map_prediction.tries.every((t) => t.summary.error == null
        && JSON.stringify(t.summary.stable) === JSON.stringify(cliPAgain.stable)
        && JSON.stringify(t.summary.restitution) === JSON.stringify(runs[0].map_prediction.summary.restitution)));
    const dispSame = [1, 2].every((n) => runs[n].dispersion.tries.every((t) => strip(t.summary) === strip(runs[0].dispersion.summary)))
      && runs[0].dispersion.summary.samples === 2000;
    check("workers: the maps (plain and prediction) are the same on the page, on one worker and on two (and their verdicts the CLI's)", mapsSame,
      [0, 1, 2].map((n) => `${n}: ${runs[n].map.wall_ms.toFixed(0)} / ${runs[n].map_prediction.wall_ms.toFixed(0)} ms`).join(", "));
    check("workers: the 2,000-sample dispersion's report is the same on the page, on one worker and on two", dispSame,
      [0, 1, 2].map((n) => `${n}: ${runs[n].dispersion.wall_ms.toFixed(0)} ms`).join(", "));
    check("workers: two workers ran, the page computed nothing, no piece is left out and none failed",
      runs[2].workers.count === 2 && runs[2].workers.pieces_out === 0 && runs[2].workers.failures.length === 0
        && jobs.every((j) => runs[2][j].tries.every((t) => t.page_compute_ms === 0)) && runs[0].map.page_compute_ms > 0,
      JSON.stringify(runs[2].workers));
    metrics.workers = {};
    for (const n of [0, 1, 2]) {
      metrics.workers[n] = Object.fromEntries(jobs.map((j) => [j, {
        wall_ms: Math.round(runs[n][j].wall_ms), frames: runs[n][j].frames, longest_task_ms: Math.round(runs[n][j].longest_task_ms),
        tries_wall_ms: runs[n][j].tries.map((t) => Math.round(t.wall_ms)),
        tries_longest_task_ms: runs[n][j].tries.map((t) => Math.round(t.longest_task_ms)),
      }]));
      metrics.workers[n].busy_ms = (runs[n].workers.busy_ms || []).map(Math.round);
    }
    metrics.workers.speedup_two_over_one = Object.fromEntries(jobs.map((j) => [j, Number((runs[1][j].wall_ms / runs[2][j].wall_ms).toFixed(2))]));
    metrics.workers.longest_task_two_minus_one_ms = Object.fromEntries(jobs.map((j) => [j,
      Math.round(Math.max(...runs[2][j].tries.map((t) => t.longest_task_ms)) - Math.max(...runs[1][j].tries.map((t) => t.longest_task_ms)))]));
    metrics.docking_map_prediction_two_workers_wall_ms = Math.round(runs[2].map_prediction.wall_ms);
    console.log(`workers (measured): ${JSON.stringify(metrics.workers)}`);
    await app(page, () => window.stewartApp.set_workers(-1));
    await app(page, () => window.stewartApp.set_compensator("none"));
    await app(page, () => window.stewartApp.set_playing(true));
  }
  await page.waitForTimeout(500);
  await page.screenshot({ path: join(OUT_DIR, "docking-map.png"), fullPage: true });
  {
    // The heat map saved as a figure: every cell, the colour bar, parsed by the browser.
    const dl = page.waitForEvent("download", { timeout: 30000 });
    const err = await page.evaluate(() => window.stewartApp.save_figure("docking_map", "svg"));
    let facts = { error: err };
    if (err == null) {
      const txt = readFileSync(await (await dl).path(), "utf8");
      writeFileSync(join(OUT_DIR, "stewart-docking_map.svg"), txt);
      facts = await page.evaluate((t) => {
        const doc = new DOMParser().parseFromString(t, "image/svg+xml");
        return { parse_errors: doc.getElementsByTagName("parsererror").length, cells: doc.querySelectorAll("rect.cell").length, colour_bars: doc.querySelectorAll("g.colour-bar").length };
      }, txt);
      const show = await dockContext.newPage();
      await show.setContent(`<html><body style="margin:0;background:white">${txt}</body></html>`);
      await show.screenshot({ path: join(OUT_DIR, "figure-docking_map-svg.png") });
      await show.close();
    } else {
      dl.catch(() => {});
    }
    check("docking: the heat map saves as an SVG with every cell and its colour bar", facts.parse_errors === 0 && facts.cells === 41 * 31 && facts.colour_bars === 1, JSON.stringify(facts));
  }
  check("docking: no console errors", dock.problems.length === 0, dock.problems.join(" | "));
  check("docking: no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  await page.close();
  await dockContext.close();

  // 8b. The calibrate view: a synthetic test (written by `stewart calibrate --synthesize`, true
  // c1 = 2.6e4, k4 = 5.8e4) is loaded through the page's file input, as the file dialog would;
  // the fit in the browser equals the CLI's (wasm against native) and lands within three
  // standard errors of the truth; "apply to model" puts it in with its source.
  const calContext = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  page = await calContext.newPage();
  const calOpen = await open(page, APP_URL + "#view=calibrate");
  check("calibrate: #view=calibrate opens it", (await app(page, () => window.stewartApp.view())) === "calibrate");
  await page.waitForSelector("#stewart_file_input", { state: "attached", timeout: 10000 });
  await page.setInputFiles("#stewart_file_input", { name: "bench-test.csv", mimeType: "text/csv", buffer: readFileSync(process.env.CAL_CSV) });
  await page.waitForFunction(() => window.stewartApp.calibration_summary() != null, null, { timeout: 30000, polling: 100 });
  const loadedCal = JSON.parse(await app(page, () => window.stewartApp.calibration_summary()));
  check("calibrate: the file input loads the CSV", loadedCal.name === "bench-test.csv" && loadedCal.samples === 2001 && loadedCal.channels.join(",") === "x1,a1",
    `${loadedCal.name}: ${loadedCal.samples} samples of ${loadedCal.channels}`);
  await page.waitForTimeout(500);
  await page.screenshot({ path: join(OUT_DIR, "calibrate-loaded.png") });
  await app(page, () => window.stewartApp.calibration_action("run"));
  await page.waitForFunction(() => { const s = window.stewartApp.calibration_summary(); return s && JSON.parse(s).run; }, null, { timeout: 60000, polling: 100 });
  const calRun = JSON.parse(await app(page, () => window.stewartApp.calibration_summary())).run;
  metrics.calibrate_compute_ms = calRun.compute_ms;
  const cliCal = JSON.parse(process.env.CLI_CAL || "{}");
  const calDiffs = [];
  for (const name of ["c1", "k4"]) {
    const a = calRun.parameters[name], b = (cliCal.parameters || {})[name] || {};
    for (const k of ["estimate", "std_error"]) {
      if (!(typeof a[k] === "number" && Math.abs(a[k] - b[k]) <= 1e-9 * Math.abs(b[k]))) calDiffs.push(`${name}.${k}: app ${a[k]} vs CLI ${b[k]}`);
    }
  }
  check("calibrate: the browser's estimates equal the CLI's (1e-9)", cliCal.parameters && calDiffs.length === 0,
    calDiffs.join("; ") || `c1 ${calRun.parameters.c1.estimate} +- ${calRun.parameters.c1.std_error}, ${calRun.compute_ms.toFixed(1)} ms`);
  const within = [["c1", 2.6e4], ["k4", 5.8e4]].every(([n, t]) => Math.abs(calRun.parameters[n].estimate - t) < 3 * calRun.parameters[n].std_error);
  check("calibrate: the true c1 and k4 lie within three standard errors", within && calRun.converged && calRun.warnings.length === 0,
    `c1 ${calRun.parameters.c1.estimate.toFixed(1)}, k4 ${calRun.parameters.k4.estimate.toFixed(1)}; warnings ${JSON.stringify(calRun.warnings)}`);
  await page.waitForTimeout(500);
  await page.screenshot({ path: join(OUT_DIR, "calibrate-run.png") });
  await app(page, () => window.stewartApp.calibration_action("apply"));
  await page.waitForTimeout(300);
  const calScenario = JSON.parse(await app(page, () => window.stewartApp.scenario()));
  check("calibrate: apply puts c1 into the model with its source",
    calScenario.parameters.c1 === calRun.parameters.c1.estimate && (calScenario.sources || {}).c1 && calScenario.sources.c1.startsWith("calibrated from bench-test.csv"),
    `c1 ${calScenario.parameters.c1}; source ${JSON.stringify(calScenario.sources)}`);
  await page.screenshot({ path: join(OUT_DIR, "calibrate-applied.png") });
  const badLoad = await app(page, () => { window.stewartApp.calibration_load("broken.csv", "t,Fa,x1\n0,0,0\n0.001,0,abc\n"); return window.stewartApp.notices(); });
  const keptCal = JSON.parse(await app(page, () => window.stewartApp.calibration_summary()));
  check("calibrate: a broken CSV is refused naming its line, the data kept", badLoad.includes("broken.csv was not loaded") && badLoad.includes("line 3") && keptCal.name === "bench-test.csv", badLoad.split("\n").pop());
  await app(page, () => window.stewartApp.calibration_action("experiment:7"));
  await app(page, () => window.stewartApp.calibration_action("run"));
  await app(page, () => window.stewartApp.calibration_action("reveal"));
  await page.waitForTimeout(300);
  const exp = JSON.parse(await app(page, () => window.stewartApp.calibration_summary()));
  const expOk = exp.run && exp.truth && ["c1", "k4"].every((n) => Math.abs(exp.run.parameters[n].estimate - exp.truth[n]) < 4 * exp.run.parameters[n].std_error);
  check("calibrate: a made experiment is fitted near its hidden truth", expOk,
    exp.run ? `c1 ${exp.run.parameters.c1.estimate.toFixed(0)} vs ${exp.truth && exp.truth.c1.toFixed(0)}` : String(exp.error));
  await page.waitForTimeout(500);
  await page.screenshot({ path: join(OUT_DIR, "calibrate-experiment.png") });
  check("calibrate: no console errors", calOpen.problems.length === 0, calOpen.problems.join(" | "));
  check("calibrate: no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  await page.close();
  await calContext.close();

  // 8. Every view's deep link, and what each draws in its own region (the central panel,
  // between the parameters and the stack, which every view shares): the plots it must draw,
  // listed here (not taken from the app), each on screen with at least one of its series traced
  // across it in that series' colour (a blank plot frame has grid and labels only, in greys);
  // views without a plot show their own words and colours there; and every two views' own
  // regions differ. Plots below the fold are brought up with the mouse wheel, as a user would.
  const views = ["time", "modes", "frf", "whatif", "derive", "motor", "sysid", "docking", "calibrate"];
  const expectedPlots = {
    time: ["time_x", "time_fa"],
    modes: ["mode_shapes"],
    frf: ["frf_mag", "frf_phase"],
    whatif: ["whatif_f", "whatif_zeta", "whatif_static", "whatif_peak", "pole_map"],
    derive: [],
    motor: ["motor_mag", "motor_phase", "motor_step", "motor_pz"],
    sysid: ["sysid_mag", "sysid_phase", "sysid_torque", "sysid_position", "sysid_coherence"],
    docking: ["docking_force", "docking_velocity", "docking_motion"],
    calibrate: [],
  };
  const markerPlots = new Set(["pole_map", "motor_pz"]);
  const stats = {};
  const viewRects = {};
  metrics.plot_regions = {};
  for (const view of views) {
    page = await context.newPage();
    await open(page, APP_URL + "#view=" + view);
    const shown = await app(page, () => window.stewartApp.view());
    if (view === "sysid") {
      // Its plots appear once the chirp test it starts has run.
      await page.waitForFunction(() => window.stewartApp.sysid_summary() != null, null, { timeout: 120000, polling: 200 });
    }
    await app(page, () => window.stewartApp.set_playing(false));
    await page.waitForTimeout(1000);
    const png = await page.screenshot({ path: join(OUT_DIR, `view-${view}.png`) });
    check(`#view=${view} opens that view`, shown === view, String(shown));
    await keepShot(view, png);
    const frame = JSON.parse(await app(page, () => window.stewartApp.frame_report()));
    viewRects[view] = frame.view_rect;
    stats[view] = await regionStats(view, frame.view_rect, []);
    check(`#view=${view}: its own region has more than a handful of colours`, stats[view].colours >= MIN_COLOURS,
      `${stats[view].colours} colours in [${frame.view_rect.map(Math.round).join(", ")}]`);
    const drawn = frame.figures.map((f) => f[0]);
    check(`#view=${view}: draws the plots it must`, JSON.stringify(drawn) === JSON.stringify(expectedPlots[view]),
      `drew [${drawn.join(", ")}], expected [${expectedPlots[view].join(", ")}]`);
    metrics.plot_regions[view] = {};
    for (const id of expectedPlots[view]) {
      let placed = JSON.parse((await app(page, (i) => window.stewartApp.plot_placed(i), id)) || "null");
      let shotName = view;
      if (placed && placed.rect[1] + placed.rect[3] > 800) {
        // Below the fold: wheel over the view until the plot's bottom is on screen.
        const [vx, vy, vw] = frame.view_rect;
        await page.mouse.move(vx + vw / 2, vy + 200);
        await page.mouse.wheel(0, placed.rect[1] + placed.rect[3] - 780);
        await page.waitForTimeout(700);
        shotName = `${view}-${id}`;
        await keepShot(shotName, await page.screenshot({ path: join(OUT_DIR, `view-${view}-${id}.png`) }));
        placed = JSON.parse((await app(page, (i) => window.stewartApp.plot_placed(i), id)) || "null");
      }
      if (!placed) {
        check(`#view=${view}: ${id} is drawn`, false, "not placed");
        continue;
      }
      const r = await regionStats(shotName, placed.rect, placed.colours);
      // A line runs across the plot (at least half its width of pixels); a map of poles and
      // zeros has markers only (at least 20 pixels of one of them).
      const traced = Math.max(0, ...r.near);
      const need = markerPlots.has(id) ? 20 : Math.max(40, placed.rect[2] / 2);
      metrics.plot_regions[view][id] = { rect: placed.rect.map(Math.round), visible: Number(r.visible.toFixed(3)), near: r.near };
      check(`#view=${view}: ${id} is on screen with a series traced across it`, r.visible >= 0.95 && traced >= need,
        `${(100 * r.visible).toFixed(0)} % visible${shotName === view ? "" : " after the wheel"}; pixels in each series' colour ${r.near.join(", ")} (need one >= ${need.toFixed(0)})`);
    }
    if (expectedPlots[view].length === 0) {
      // No plot: the view's own words, and for the derivation its coloured verdicts.
      const need = view === "derive" ? 500 : 0;
      check(`#view=${view}: its own region holds its words${need ? " and coloured verdicts" : ""}`,
        stats[view].colours >= MIN_COLOURS && stats[view].ink >= need, `${stats[view].colours} colours, ${stats[view].ink} coloured pixels`);
    }
    check(`#view=${view}: no panic`, (await app(page, () => window.stewartApp.panic_message())) == null);
    await page.close();
  }
  metrics.view_colours = Object.fromEntries(views.map((v) => [v, stats[v].colours]));
  metrics.view_ink = Object.fromEntries(views.map((v) => [v, stats[v].ink]));
  metrics.view_differences = {};
  for (let i = 0; i < views.length; i++) {
    for (let j = 0; j < i; j++) {
      // Inside the region both views drew themselves in (the shared panels left out).
      const [a, b] = [viewRects[views[i]], viewRects[views[j]]];
      const left = Math.max(a[0], b[0]), top = Math.max(a[1], b[1]);
      const rect = [left, top, Math.min(a[0] + a[2], b[0] + b[2]) - left, Math.min(a[1] + a[3], b[1] + b[3]) - top];
      const share = await shotDiffIn(views[i], views[j], rect);
      metrics.view_differences[`${views[i]}-${views[j]}`] = Number(share.toFixed(4));
      check(`${views[i]} and ${views[j]} views differ in their own region`, share >= MIN_VIEW_DIFF,
        `${(100 * share).toFixed(1)} % of its pixels`);
    }
  }
  // The motor view draws its four plots (Bode magnitude and phase, step response, pole-zero
  // map, a 2 x 2 grid): their curves run across at least two bands of rows. The derivation view
  // (a table with coloured verdicts, no plot) is the control: the same measure finds none there.
  metrics.curve_bands = {};
  for (const v of views) metrics.curve_bands[v] = await curveBands(v);
  const withCurves = (v) => metrics.curve_bands[v].filter((n) => n >= 150).length;
  check("motor view draws its plots", withCurves("motor") >= 2,
    `curves in ${withCurves("motor")} bands (longest runs ${metrics.curve_bands.motor.join(" ")})`);
  check("the curve measure finds none in the derivation view", withCurves("derive") === 0,
    `longest runs ${metrics.curve_bands.derive.join(" ")}`);

  // 8d. Published on a sub-path of another site (`cargo xtask publish`'s folder), it runs, and
  // after the first visit it runs offline (the service worker).
  const pubContext = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const pubPage = await pubContext.newPage();
  const pub = await open(pubPage, process.env.SUBPATH_URL + "#lesson=2");
  check("published on a sub-path: ready, no console error or 404", pub.problems.length === 0, pub.problems.join(" | ") || process.env.SUBPATH_URL);
  await pubPage.waitForFunction(() => navigator.serviceWorker && navigator.serviceWorker.controller != null, null, { timeout: 30000, polling: 200 }).catch(() => {});
  // The page hands the worker its files 2 s after load (web-checks.js).
  await pubPage.waitForTimeout(6000);
  await pubContext.setOffline(true);
  let offlineOk = false, offlineDetail = "";
  try {
    await pubPage.reload();
    await pubPage.waitForFunction(() => window.stewartApp && window.stewartApp.ready(), null, { timeout: 60000, polling: 100 });
    offlineOk = (await app(pubPage, () => window.stewartApp.view())) === "modes";
  } catch (e) {
    offlineDetail = String(e).split("\n")[0];
  }
  check("published: it reloads and runs offline", offlineOk, offlineDetail);
  await pubContext.close();

  // 8c. Every lesson link opens its step (its view, its computed text) with no console error.
  const lessonViews = ["time", "modes", "frf", "whatif", "docking", "docking", "docking"];
  const lessonProblems = [];
  for (let n = 1; n <= lessonViews.length; n++) {
    const lctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const lpage = await lctx.newPage();
    const lo = await open(lpage, APP_URL + "#lesson=" + n);
    await lpage.waitForTimeout(400);
    const lesson = JSON.parse(await app(lpage, () => window.stewartApp.lesson()) || "null");
    const shownView = await app(lpage, () => window.stewartApp.view());
    if (!lesson || lesson.step !== n || shownView !== lessonViews[n - 1] || !(lesson.text.length > 100) || lesson.text.includes("cannot be computed")) {
      lessonProblems.push(`#lesson=${n}: ${JSON.stringify(lesson)} in view ${shownView}`);
    }
    lessonProblems.push(...lo.problems.map((p) => `#lesson=${n}: ${p}`));
    if ((await app(lpage, () => window.stewartApp.panic_message())) != null) lessonProblems.push(`#lesson=${n}: panic`);
    await lpage.screenshot({ path: join(OUT_DIR, `lesson-${n}.png`) });
    await lctx.close();
  }
  check("every lesson link opens its step with its view and text, no console error", lessonProblems.length === 0, lessonProblems.join(" | "));

  // 10. Figures: plots saved as their Export menu saves them (SVG, PNG drawn by the browser from
  // that SVG, CSV), caught as downloads; the SVG parsed by the browser's own XML parser.
  {
    const fctx = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
    const fpage = await fctx.newPage();
    const fo = await open(fpage, APP_URL + "#view=frf");
    const figProblems = [...fo.problems];
    const saveFig = async (id, format) => {
      const download = fpage.waitForEvent("download", { timeout: 30000 });
      const err = await fpage.evaluate(([i, f]) => window.stewartApp.save_figure(i, f), [id, format]);
      if (err != null) { download.catch(() => {}); throw new Error(`${id}.${format}: ${err}`); }
      const d = await download;
      return { name: d.suggestedFilename(), bytes: readFileSync(await d.path()) };
    };
    const svgFacts = (text) => fpage.evaluate((t) => {
      const doc = new DOMParser().parseFromString(t, "image/svg+xml");
      if (doc.getElementsByTagName("parsererror").length) return { error: "parse error" };
      const paths = [...doc.querySelectorAll("path.series")].map((p) => ({ name: p.getAttribute("data-name"), points: (p.getAttribute("d").match(/[ML]/g) || []).length }));
      return { root: doc.documentElement.localName, paths, x: doc.querySelector(".x-label").textContent, y: doc.querySelector(".y-label").textContent, width: Number(doc.documentElement.getAttribute("width")), height: Number(doc.documentElement.getAttribute("height")) };
    }, text);
    try {
      await fpage.waitForTimeout(500);
      const ids = JSON.parse(await app(fpage, () => window.stewartApp.figures()));
      check("figures: the frequency response view lists its plots", ids.includes("frf_mag") && ids.includes("frf_phase"), ids.join(", "));
      const frfPoints = await fpage.evaluate(() => JSON.parse(window.stewartApp.modal_summary()).frf_points);
      const svg = await saveFig("frf_mag", "svg");
      writeFileSync(join(OUT_DIR, svg.name), svg.bytes);
      const f = await svgFacts(svg.bytes.toString("utf8"));
      const names = (f.paths || []).map((p) => p.name).join(",");
      check("figures: the Bode magnitude saves as SVG with one path per curve and units on its axes",
        svg.name === "stewart-frf_mag.svg" && f.root === "svg" && names === "X1/Fa,X2/Fa,X3/Fa,transmissibility" && f.paths.every((p) => p.points === f.paths[0].points && p.points > 100) && f.paths[0].points === frfPoints && f.x === "frequency [Hz]" && f.y.includes("[µm / N]"),
        JSON.stringify({ name: svg.name, names, points: (f.paths || []).map((p) => p.points), frfPoints, x: f.x, y: f.y, error: f.error }));
      const png = await saveFig("frf_mag", "png");
      writeFileSync(join(OUT_DIR, png.name), png.bytes);
      const sig = png.bytes.subarray(0, 8).toString("hex");
      const pw = png.bytes.readUInt32BE(16), ph = png.bytes.readUInt32BE(20);
      check("figures: the PNG is the SVG drawn at twice its size", png.name === "stewart-frf_mag.png" && sig === "89504e470d0a1a0a" && pw === 2 * f.width && ph === 2 * f.height,
        `${png.name}: ${pw} x ${ph} px (SVG ${f.width} x ${f.height}), ${png.bytes.length} bytes`);
      const csv = (await saveFig("frf_mag", "csv")).bytes.toString("utf8").split("\n");
      check("figures: the CSV has units in its header and a row per point", csv[0] === "frequency [Hz],X1/Fa [µm / N],X2/Fa [µm / N],X3/Fa [µm / N],transmissibility [-]" && csv.filter((l) => l.length).length === f.paths[0].points + 1, csv[0]);
      const bad = await fpage.evaluate(() => window.stewartApp.save_figure("no_such_plot", "svg"));
      check("figures: an unknown plot is refused in a sentence", typeof bad === "string" && bad.includes("no plot 'no_such_plot'"), bad);
      for (const [view, id] of [["time", "time_x"], ["modes", "mode_shapes"], ["whatif", "pole_map"]]) {
        await fpage.evaluate((v) => window.stewartApp.set_view(v), view);
        await fpage.waitForTimeout(600);
        const s2 = await saveFig(id, "svg");
        writeFileSync(join(OUT_DIR, s2.name), s2.bytes);
        const f2 = await svgFacts(s2.bytes.toString("utf8"));
        if (f2.error || !(f2.paths.length > 0) || !f2.x.includes("[") || !f2.y.includes("[")) figProblems.push(`${id}: ${JSON.stringify(f2)}`);
      }
      // What a report gets: the saved SVG shown on its own page.
      const show = await fctx.newPage();
      await show.setContent(`<html><body style="margin:0;background:white">${svg.bytes.toString("utf8")}</body></html>`);
      await show.screenshot({ path: join(OUT_DIR, "figure-frf_mag-svg.png") });
      await show.close();
    } catch (e) {
      figProblems.push(String(e).split("\n")[0]);
    }
    if ((await app(fpage, () => window.stewartApp.panic_message())) != null) figProblems.push("panic");
    check("figures: time, mode shape and pole map plots save as SVG with units, no console error", figProblems.length === 0, figProblems.join(" | "));
    await fctx.close();
  }

  // 9. Every screen: a phone (390 x 844, touch), a tablet-sized 1024 x 768 and 1920 x 1080. Every
  // view opens with no panic and is on screen: on the phone two views give clearly different
  // pictures, and the time view's plot curves are there (not only the top bar).
  const sizes = [
    { name: "phone", viewport: { width: 390, height: 844 }, touch: true },
    { name: "1024", viewport: { width: 1024, height: 768 }, touch: false },
    { name: "1920", viewport: { width: 1920, height: 1080 }, touch: false },
  ];
  metrics.screens = {};
  for (const size of sizes) {
    const sctx = await browser.newContext({ viewport: size.viewport, hasTouch: size.touch, isMobile: size.touch });
    const problems = [];
    for (const view of views) {
      const spage = await sctx.newPage();
      const opened = await open(spage, APP_URL + "#view=" + view);
      problems.push(...opened.problems);
      if (view === "sysid") {
        await spage.waitForFunction(() => window.stewartApp.sysid_summary() != null, null, { timeout: 120000, polling: 200 });
      }
      await spage.waitForTimeout(700);
      const png = await spage.screenshot({ path: join(OUT_DIR, `screen-${size.name}-${view}.png`) });
      await keepShot(`${size.name}-${view}`, png);
      if ((await app(spage, () => window.stewartApp.panic_message())) != null) problems.push(`${view}: panic`);
      await spage.close();
    }
    check(`${size.name} (${size.viewport.width} x ${size.viewport.height}): every view opens, no console error or panic`, problems.length === 0, problems.join(" | "));
    const timeStats = await shotStats(`${size.name}-time`);
    const bands = await curveBands(`${size.name}-time`);
    const curves = bands.filter((n) => n >= Math.min(150, size.viewport.width / 3)).length;
    metrics.screens[size.name] = { time_colours: timeStats.colours, time_curve_bands: curves, time_vs_modes: Number((await shotDiff(`${size.name}-time`, `${size.name}-modes`)).toFixed(4)), time_vs_docking: Number((await shotDiff(`${size.name}-time`, `${size.name}-docking`)).toFixed(4)) };
    check(`${size.name}: the time view's plots are on screen`, curves >= 1 && timeStats.colours >= MIN_COLOURS, `curves in ${curves} bands (${bands.join(" ")}), ${timeStats.colours} colours`);
    if (size.touch) {
      const d1 = metrics.screens[size.name].time_vs_modes, d2 = metrics.screens[size.name].time_vs_docking;
      // The desktop's views must differ in 3 % of the canvas (MIN_VIEW_DIFF); on the phone the
      // view fills the screen below the bars, so 5 % (text-heavy views measured 9 to 15 %).
      check("phone: two views give clearly different pictures", d1 >= 0.05 && d2 >= 0.05, `time vs modes ${(100 * d1).toFixed(1)} %, time vs docking ${(100 * d2).toFixed(1)} % of the pixels`);
    }
    await sctx.close();
  }
} catch (e) {
  check("browser test run", false, String(e && e.stack || e));
} finally {
  await browser.close();
}

writeFileSync(join(OUT_DIR, "metrics.json"), JSON.stringify(metrics, null, 2));
console.log("metrics:", JSON.stringify(metrics));
const failed = results.filter((r) => !r.ok).length;
console.log(`browser: ${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
