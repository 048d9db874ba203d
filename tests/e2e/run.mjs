// Browser end-to-end tests: the real web build in headless Chromium, driven through
// window.stewartApp (eframe draws on a canvas, so widgets are not in the DOM).
import { chromium } from "playwright-core";
import { writeFileSync } from "node:fs";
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

const app = (page, expr) => page.evaluate(expr);

try {
  // 1. The page gets ready with no console error and no failed request.
  let page = await context.newPage();
  const first = await open(page, APP_URL);
  metrics.navigation_to_ready_ms = first.ms;
  await page.waitForTimeout(1500);
  check("page ready, no console errors or 404s", first.problems.length === 0, first.problems.join(" | "));
  check("no panic", (await app(page, () => window.stewartApp.panic_message())) == null);
  const shot = await page.screenshot({ path: join(OUT_DIR, "time.png") });
  check("screenshot is a real picture", shot.length > 30000, `${shot.length} bytes`);

  // 2. Invalid edits are refused with their message.
  const err = await app(page, () => window.stewartApp.set_parameter("m1", -1));
  check("invalid edit refused with a message naming the field", typeof err === "string" && err.includes("m1"), String(err));

  // 3. Recompute time over 30 slider-like edits of k4.
  const times = await app(page, () => {
    const out = [];
    for (let i = 0; i < 30; i++) {
      window.stewartApp.set_parameter("k4", 30000 + 1000 * i);
      out.push(window.stewartApp.last_recompute_ms());
    }
    return out;
  });
  times.sort((a, b) => a - b);
  metrics.median_recompute_ms = times[15];
  check("median recompute over 30 edits at most 4 ms", times[15] <= 4, `${times[15].toFixed(3)} ms`);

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

  // 8. Every view's deep link.
  for (const view of ["time", "modes", "frf", "whatif", "derive", "motor", "sysid"]) {
    page = await context.newPage();
    await open(page, APP_URL + "#view=" + view);
    const shown = await app(page, () => window.stewartApp.view());
    await page.waitForTimeout(300);
    await page.screenshot({ path: join(OUT_DIR, `view-${view}.png`) });
    check(`#view=${view} opens that view`, shown === view, String(shown));
    await page.close();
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
