// The certificate prints to at most four A4 pages in headless Chromium (issue 9), names the serial
// given with --meta and carries the k = 2 expanded uncertainties and the budget. Run by
// `cargo xtask test` after the end-to-end test, on a certificate the native CLI wrote.
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";

function env(name) {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set`);
  return value;
}

const html = readFileSync(env("CERT_HTML"), "utf8");
const serial = env("CERT_SERIAL");
const failures = [];
function check(name, ok, detail = "") {
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${ok || !detail ? "" : `: ${detail}`}`);
  if (!ok) failures.push(name);
}

const args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--no-first-run"];
const browser = await chromium.launch({ executablePath: env("E2E_CHROMIUM"), args });
const page = await browser.newPage();
await page.setContent(html, { waitUntil: "load" });
const text = await page.evaluate(() => document.body.innerText);
check("the certificate names the serial given with --meta", text.includes(serial));
check("it gives k = 2 expanded uncertainties", /k\s*=\s*2/.test(text) && /expanded/i.test(text));
check("it has the uncertainty budget with its sources", /Uncertainty budget/.test(text) && /alignment/i.test(text) && /radius/i.test(text));
check("it gives the SHA-256 of the calibration and of the source", (text.match(/[0-9a-f]{64}/g) || []).length >= 2);
const pdf = await page.pdf({ format: "A4", preferCSSPageSize: true });
const pages = (pdf.toString("latin1").match(/\/Type\s*\/Page(?!s)/g) || []).length;
check("it prints to at most 4 A4 pages", pages >= 1 && pages <= 4, `${pages} pages`);
console.log(`certificate: ${pages} printed pages`);
await browser.close();
if (failures.length) {
  console.log(`${failures.length} certificate checks failed`);
  process.exit(1);
}
