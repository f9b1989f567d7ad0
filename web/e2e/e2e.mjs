// Browser end-to-end test of the built site (dist/), driven by `cargo xtask test` through playwright-core
// on the system Chromium. The xtask serves dist/ on 127.0.0.1, simulates a raw log and calibrates it with
// the native CLI; this script drops the same log into the page and checks what a person would see.
//
// Environment: E2E_BASE_URL, E2E_CHROMIUM, E2E_LOG, E2E_NATIVE_JSON, E2E_NATIVE_SECONDS, E2E_SCREENS,
// E2E_WORK, E2E_MODE (full | bench).

import { chromium } from "playwright-core";
import { readFileSync, writeFileSync, mkdtempSync, statSync, readdirSync, rmSync } from "node:fs";
import { join } from "node:path";
import { tmpdir } from "node:os";

const env = (name) => {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set (run through cargo xtask test)`);
  return value;
};

const BASE = env("E2E_BASE_URL");
const LOG = env("E2E_LOG");
const SCREENS = env("E2E_SCREENS");
const WORK = env("E2E_WORK");
const MODE = process.env.E2E_MODE || "full";
const native = JSON.parse(readFileSync(env("E2E_NATIVE_JSON"), "utf8"));
const nativeSeconds = Number(env("E2E_NATIVE_SECONDS"));

let passed = 0;
let failed = 0;
function check(name, ok, detail = "") {
  if (ok) {
    passed++;
    console.log(`ok   ${name}`);
  } else {
    failed++;
    console.log(`FAIL ${name}${detail ? `: ${detail}` : ""}`);
  }
}

/// The numbers of a calibration file, whatever its exact layout: bias and matrix found by key.
function findKey(object, keys) {
  if (object === null || typeof object !== "object") return undefined;
  for (const key of keys) if (key in object) return object[key];
  for (const value of Object.values(object)) {
    const found = findKey(value, keys);
    if (found !== undefined) return found;
  }
  return undefined;
}

function parametersOf(calibration) {
  const bias = findKey(calibration, ["bias", "bias_v", "U0"]);
  const matrix = findKey(calibration, ["matrix", "K", "scale_matrix"]);
  if (!Array.isArray(bias) || !Array.isArray(matrix)) {
    throw new Error(`no bias and matrix in ${JSON.stringify(calibration).slice(0, 200)}`);
  }
  return { bias: bias.map(Number), matrix: matrix.map((row) => row.map(Number)) };
}

function relativeDifference(a, b) {
  const scale = Math.max(Math.abs(a), Math.abs(b), 1e-300);
  return Math.abs(a - b) / scale;
}

function significantEqual(a, b, digits) {
  return Number(a.toPrecision(digits)) === Number(b.toPrecision(digits)) || relativeDifference(a, b) < 0.5 * 10 ** (1 - digits);
}

const nativeParameters = parametersOf(native);
// Downloads of an earlier run must not pass for this run's.
for (const name of readdirSync(WORK)) if (name.startsWith("exported.")) rmSync(join(WORK, name));

const args = [
  "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
];
// A fresh profile each run.
const context = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "accelcal-chromium-")), {
  executablePath: env("E2E_CHROMIUM"), args, viewport: { width: 1280, height: 900 }, acceptDownloads: true,
});
const browser = { close: () => context.close() };
const outside = [];
await context.route("**/*", (route) => {
  const url = new URL(route.request().url());
  if (url.hostname === "127.0.0.1") return route.continue();
  outside.push(url.href);
  return route.abort();
});
const consoleErrors = [];
function watch(page, label) {
  page.on("console", (message) => {
    if (message.type() === "error") consoleErrors.push(`${label}: ${message.text()}`);
  });
  page.on("pageerror", (error) => consoleErrors.push(`${label}: ${error.message}`));
  page.on("dialog", (dialog) => {
    consoleErrors.push(`${label}: unexpected dialog ${dialog.message()}`);
    dialog.dismiss();
  });
  return page;
}

async function openPage(url, label) {
  const page = watch(await context.newPage(), label);
  await page.goto(url);
  await page.waitForSelector("body[data-ready=true]", { timeout: 60000 });
  return page;
}

async function shot(page, name) {
  await page.screenshot({ path: join(SCREENS, `${name}.png`), fullPage: true });
}

async function tab(page, name) {
  await page.click(`#tab-${name}`);
  await page.waitForSelector(`#view-${name}:not([hidden])`);
}

async function shownBias(page) {
  return page.$$eval("[data-param^=U0]", (cells) => cells.map((c) => Number(c.textContent.split("±")[0].trim())));
}

/// Drops a file into the input and waits for the results; returns seconds from drop to results.
async function dropAndWait(page, files, timeout) {
  const before = await page.$$eval("#file-list li", (items) => items.length);
  const started = Date.now();
  await page.setInputFiles("#file-input", files);
  await page.waitForFunction(
    (count) => {
      const items = document.querySelectorAll("#file-list li");
      if (items.length <= count) return false;
      const newest = items[0];
      const error = newest.querySelector(".error:not([hidden])");
      return Boolean(error) || (!document.getElementById("results").hidden
        && newest.querySelector("progress").hidden);
    },
    before,
    { timeout, polling: 100 },
  );
  const seconds = (Date.now() - started) / 1000;
  const error = await page.$eval("#file-list li", (li) => {
    const node = li.querySelector(".error:not([hidden])");
    return node ? node.textContent : null;
  });
  if (error) throw new Error(`the page reported: ${error}`);
  return seconds;
}

/// Clicks an export button and saves what it downloads; null (and a failed check) when nothing comes.
async function savedDownload(page, selector, name) {
  try {
    const [download] = await Promise.all([page.waitForEvent("download", { timeout: 60000 }), page.click(selector)]);
    const path = join(WORK, name);
    await download.saveAs(path);
    return path;
  } catch (error) {
    const status = await page.$eval("#export-status", (n) => n.textContent).catch(() => "");
    check(`${name} is downloaded`, false, `${error.message.split("\n")[0]} ${status}`);
    return null;
  }
}

if (MODE === "bench") {
  const page = await openPage(BASE, "bench");
  const bytes = statSync(LOG).size;
  const seconds = await dropAndWait(page, LOG, 30 * 60 * 1000);
  const browserRate = bytes / seconds / 1e6;
  const nativeRate = bytes / nativeSeconds / 1e6;
  console.log(`browser: ${(bytes / 1e6).toFixed(1)} MB from drop to results in ${seconds.toFixed(2)} s `
    + `(${browserRate.toFixed(1)} MB/s)`);
  console.log(`native CLI: ${nativeSeconds.toFixed(2)} s (${nativeRate.toFixed(1)} MB/s)`);
  console.log(`browser throughput / native throughput = ${(browserRate / nativeRate).toFixed(2)}`);
  // The page's own timing of the parse job (worker start to results), without the drop and the polling.
  const timings = Object.values(await page.evaluate(() => window.accelcalTimings || {}));
  if (timings.length > 0) {
    const job = timings[timings.length - 1].seconds;
    console.log(`page parse job: ${job.toFixed(2)} s (${(bytes / job / 1e6).toFixed(1)} MB/s), `
      + `${(bytes / job / 1e6 / nativeRate).toFixed(2)} of native`);
  }
  const bias = await shownBias(page);
  check("bench: biases equal the native CLI's to 5 significant digits",
    bias.every((b, i) => significantEqual(b, nativeParameters.bias[i], 5)), `${bias} vs ${nativeParameters.bias}`);
  await browser.close();
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

// 1. The empty page.
const page = await openPage(BASE, "main");
await shot(page, "01-start");
check("the page starts with the centrifuge12 plan", (await page.$eval("#plan-preset", (s) => s.value)) === "centrifuge12");

// 2. Drop the simulated log: the biases shown equal the native CLI's.
const dropSeconds = await dropAndWait(page, LOG, 5 * 60 * 1000);
console.log(`drop → results: ${dropSeconds.toFixed(2)} s for ${(statSync(LOG).size / 1e6).toFixed(1)} MB`);
const bias = await shownBias(page);
check("three biases are shown", bias.length === 3 && bias.every(Number.isFinite), String(bias));
check("biases equal the native CLI's to 5 significant digits",
  bias.every((b, i) => significantEqual(b, nativeParameters.bias[i], 5)), `${bias} vs ${nativeParameters.bias}`);
await shot(page, "02-results");
await tab(page, "detection");
check("the detection plot is shown", await page.$$eval("#envelope-plot img",
  (images) => images.length === 1 && images[0].complete && images[0].naturalWidth > 0));
await shot(page, "03-detection");

// 3. Plots.
await tab(page, "plots");
await page.waitForFunction(() => [...document.querySelectorAll("#plots img")].every((i) => i.complete));
const plots = await page.$$eval("#plots img", (images) => images.map((i) => i.naturalWidth));
check("at least three plots are drawn", plots.length >= 3 && plots.every((w) => w > 0), String(plots));
check("no plot failed", (await page.$$("#plots .error")).length === 0,
  (await page.$$eval("#plots .error", (e) => e.map((n) => n.textContent))).join("; "));
await shot(page, "04-plots");

// 4. Export: the calibration JSON has the native numbers to 1e-12 and re-imports to the same values.
await tab(page, "export");
await shot(page, "05-export");
const exported = await savedDownload(page, "[data-export=calibration-json]", "exported.calibration.json");
const exportedParameters = parametersOf(JSON.parse(readFileSync(exported, "utf8")));
const worst = Math.max(
  ...exportedParameters.bias.map((b, i) => relativeDifference(b, nativeParameters.bias[i])),
  ...exportedParameters.matrix.flatMap((row, r) => row.map((k, c) => relativeDifference(k, nativeParameters.matrix[r][c]))),
);
console.log(`wasm vs native: largest relative difference of a parameter ${worst.toExponential(2)}`);
check("wasm and native give the same parameters to 1e-12 relative", worst <= 1e-12, String(worst));
for (const [selector, name] of [["[data-export=imucal-json]", "exported.imucal.json"],
  ["[data-export=plateau-csv]", "exported.plateaus.csv"], ["[data-export=c-header]", "exported.h"],
  ["[data-export=html-report]", "exported.report.html"]]) {
  const path = await savedDownload(page, selector, name);
  if (path) check(`export ${name} is not empty`, statSync(path).size > 100);
}
const reportPath = join(WORK, "exported.report.html");
const report = statSync(reportPath, { throwIfNoEntry: false }) ? readFileSync(reportPath, "utf8") : "";
check("the HTML report embeds SVG plots and the calibration JSON", report.includes("<svg") && report.includes("\"bias"));
const compensated = await savedDownload(page, "[data-export=compensated-csv]", "exported.compensated.csv");
if (compensated) {
  const rows = readFileSync(compensated, "utf8").split("\n").filter((l) => l.length > 0).length - 1;
  const samples = readFileSync(LOG, "utf8").split("\n").filter((l) => l.length > 0).length - 1;
  check("the compensated CSV has a row per sample", rows === samples, `${rows} rows, ${samples} samples`);
}
const permalink = await page.$eval("#permalink", (input) => input.value);
check("a permalink is offered", permalink.startsWith(BASE) && permalink.includes("#"));

const second = await openPage(BASE, "reimport");
await dropAndWait(second, exported, 60000);
const reimported = await shownBias(second);
check("the exported JSON re-imports to the same values", reimported.every((b, i) => b === bias[i]), `${reimported}`);
await second.close();

// 5. The permalink restores the values, read-only.
const shared = await openPage(permalink, "permalink");
await shared.waitForSelector("#readonly-banner:not([hidden])");
const sharedBias = await shownBias(shared);
check("the permalink restores the biases", sharedBias.every((b, i) => b === bias[i]), `${sharedBias}`);
await shot(shared, "06-permalink");
await shared.close();
const broken = await openPage(`${BASE}#not-a-permalink`, "broken-permalink");
const brokenText = await broken.$eval("#readonly-text", (n) => n.textContent);
check("a malformed permalink is rejected with a message", /not hold a valid calibration/.test(brokenText), brokenText);
const huge = await openPage(`${BASE}#${"A".repeat(20000)}`, "huge-permalink");
const hugeText = await huge.$eval("#readonly-text", (n) => n.textContent);
check("an oversized permalink is rejected with a message", /at most/.test(hugeText), hugeText);
await broken.close();
await huge.close();

// 6. Hostile file names and headers show as text and run nothing.
const hostile = await openPage(BASE, "hostile");
const payloadName = "<img src=x onerror=\"window.__pwned=1\">run<script>window.__pwned=2</script>.csv";
const original = readFileSync(LOG, "utf8");
const lines = original.split("\n");
const headerIndex = lines.findIndex((line) => line.length > 0 && !line.startsWith("#"));
const header = lines[headerIndex].split(",");
const payloadHeader = header.map((h, i) => (i === 0 ? h : `${h}<img src=y onerror="window.__pwned=3">`));
lines[headerIndex] = payloadHeader.join(",");
const hostilePath = join(WORK, "hostile.csv");
writeFileSync(hostilePath, lines.slice(0, 20000).join("\n"));
await hostile.setInputFiles("#file-input", { name: payloadName, mimeType: "text/csv", buffer: readFileSync(hostilePath) });
await hostile.waitForFunction(() => {
  const li = document.querySelector("#file-list li");
  return li && li.querySelector("progress").hidden;
}, null, { timeout: 60000 });
await hostile.waitForTimeout(500);
const shownName = await hostile.$eval("#file-list .file-name", (n) => n.textContent);
check("a file name with markup shows literally", shownName === payloadName, shownName);
check("nothing in the name or headers ran", (await hostile.evaluate(() => window.__pwned)) === undefined);
check("no element came from the payload", (await hostile.$$("#file-list img, #detection-summary img, script:not([src])")).length === 0);
const pageText = await hostile.evaluate(() => document.body.innerText);
check("the headers show literally (or the error names them literally)",
  pageText.includes("onerror=\"window.__pwned=3\""), pageText.slice(0, 300));
await hostile.click("#tab-detection");
await shot(hostile, "07-hostile-file");
await hostile.close();

// 7. Cancel stops a running parse and says so next to the file.
const cancelling = await openPage(BASE, "cancel");
await cancelling.setInputFiles("#file-input", LOG);
await cancelling.click("#file-list li button:not([hidden])", { timeout: 10000 });
await cancelling.waitForFunction(() => document.querySelector("#file-list .file-meta").textContent.includes("cancelled"),
  null, { timeout: 10000 }).catch(() => {});
const cancelledMeta = await cancelling.$eval("#file-list .file-meta", (n) => n.textContent);
check("cancel stops the parse", cancelledMeta.includes("cancelled"), cancelledMeta);
check("a cancelled parse gives no results", await cancelling.$eval("#results", (n) => n.hidden));
await cancelling.close();

// 8. The example: simulation, detection, results, comparison with a gravity-field calibration.
const example = await openPage(BASE, "example");
await example.click("#example");
await example.waitForFunction(() => /Example ready|failed/.test(document.getElementById("app-status").textContent),
  null, { timeout: 120000 });
const status = await example.$eval("#app-status", (n) => n.textContent);
check("the example runs", status.startsWith("Example ready"), status);
await shot(example, "08-example-detection");
await tab(example, "results");
await shot(example, "09-example-results");
await tab(example, "compare");
const compareRows = await example.$$eval("#compare-table tbody tr", (rows) => rows.length);
const compareColumns = await example.$$eval("#compare-table thead th", (cells) => cells.length);
check("the comparison has a row per plateau and two calibrations", compareRows >= 12 && compareColumns >= 5,
  `${compareRows} rows, ${compareColumns} columns`);
await shot(example, "10-example-compare");
await tab(example, "plots");
await example.waitForFunction(() => [...document.querySelectorAll("#plots img")].every((i) => i.complete));
await shot(example, "11-example-plots");

// 9. Stored calibrations are listed after a reload.
await example.reload();
await example.waitForSelector("body[data-ready=true]");
const saved = await example.$$eval("#saved-list li button", (b) => b.length);
check("calibrations made here are listed after a reload", saved >= 1, String(saved));
await shot(example, "12-after-reload");

check("no request left 127.0.0.1", outside.length === 0, outside.join(", "));
check("no console errors", consoleErrors.length === 0, consoleErrors.join(" | "));
await browser.close();
console.log(`screenshots in ${SCREENS}`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
