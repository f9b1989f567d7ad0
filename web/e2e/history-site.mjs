// The static site of a record store (issue 18) opened from file:// in headless Chromium: no console
// error, no request outside its folder, the hostile serial shown as text, the index sorts without a
// server, and a sensor page has its plots and links to each calibration's report and certificate.
// Run by `cargo xtask test` on a site the native CLI wrote (SITE_DIR, with a sensor named SITE_SERIAL).
import { pathToFileURL } from "node:url";
import { join } from "node:path";
import { chromium } from "playwright-core";

function env(name) {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set`);
  return value;
}

const dir = env("SITE_DIR");
const serial = env("SITE_SERIAL");
const base = pathToFileURL(dir).href.replace(/\/?$/, "/");
const failures = [];
function check(name, ok, detail = "") {
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${ok || !detail ? "" : `: ${detail}`}`);
  if (!ok) failures.push(name);
}

const args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--no-first-run", "--allow-file-access-from-files"];
const browser = await chromium.launch({ executablePath: env("E2E_CHROMIUM"), args });
const page = await browser.newPage();
const errors = [];
const outside = [];
let dialogs = 0;
page.on("console", (message) => { if (message.type() === "error") errors.push(`${page.url()}: ${message.text()}`); });
page.on("pageerror", (error) => errors.push(`${page.url()}: ${error.message}`));
page.on("request", (request) => { if (!request.url().startsWith(base) && !request.url().startsWith("data:")) outside.push(request.url()); });
page.on("dialog", async (dialog) => { dialogs += 1; await dialog.dismiss(); });

await page.goto(base + "index.html", { waitUntil: "load" });
const serials = await page.$$eval("tbody tr td:first-child", (cells) => cells.map((c) => c.textContent));
check("the index lists the hostile serial as text", serials.includes(serial), JSON.stringify(serials));
check("no element came from a serial", (await page.$$("img, iframe, object")).length === 0);
const counts = async () => page.$$eval("tbody tr td:nth-child(3)", (cells) => cells.map((c) => Number(c.textContent)));
await page.click("th button[data-column='2']");
const up = await counts();
check("sorting by calibrations puts them in ascending order", up.every((v, i) => i === 0 || up[i - 1] <= v), JSON.stringify(up));
await page.click("th button[data-column='2']");
const down = await counts();
check("a second click puts them in descending order", down.every((v, i) => i === 0 || down[i - 1] >= v), JSON.stringify(down));

const link = await page.$$eval("tbody tr td:first-child a", (links, wanted) => {
  const found = links.find((a) => a.textContent === wanted);
  return found ? found.getAttribute("href") : null;
}, serial);
check("the hostile serial links to its page", Boolean(link));
await page.goto(base + link, { waitUntil: "load" });
const heading = await page.$eval("h1", (h) => h.textContent);
check("the sensor page names the serial as text", heading === `Sensor ${serial}`, heading);
const plots = await page.$$("figure svg");
check("the sensor page plots each parameter's history", plots.length >= 12, `${plots.length} plots`);
const reports = await page.$$eval("a[href$='-report.html']", (links) => links.map((a) => a.getAttribute("href")));
const certificates = await page.$$eval("a[href$='-certificate.html']", (links) => links.map((a) => a.getAttribute("href")));
check("each calibration links to its report and certificate", reports.length >= 5 && certificates.length === reports.length);
await page.screenshot({ path: join(env("SITE_SCREENS"), "history-sensor.png"), fullPage: true });
await page.setViewportSize({ width: 390, height: 900 });
await page.screenshot({ path: join(env("SITE_SCREENS"), "history-sensor-phone.png"), fullPage: false });
await page.setViewportSize({ width: 1280, height: 900 });
for (const href of [reports[0], certificates[0]]) {
  await page.goto(base + href, { waitUntil: "load" });
  check(`${href} opens`, (await page.title()).length > 0);
}
check("no console error on any page", errors.length === 0, errors.join("; "));
check("no request outside the site's folder", outside.length === 0, outside.join(", "));
check("no script of a serial ran", dialogs === 0, `${dialogs} dialogs`);
await browser.close();
if (failures.length) {
  console.log(`${failures.length} history site checks failed`);
  process.exit(1);
}
console.log("history site: all checks passed");
