// @ts-check
// The Noise view: the overlapping Allan deviation and the IEEE 952 / 1293 noise terms of the shown log's
// static part, as `accelcal noise` computes them (the core's analysis through the wasm crate's
// NoiseSession: the same interval, numbers and figure). Computed when the view is first shown for a log,
// in the worker, which streams the file through it (the Allan deviation at long τ needs every sample, the
// page's thread and memory do not need the bytes).

import { $, clear, el, messageOf, svgImage, tableEl } from "../dom.js";
import { formatBytes, num } from "../format.js";
import { runJob } from "../jobs.js";
import { readOptions } from "../options.js";
import { state } from "../state.js";

/** @typedef {import("../../pkg/accelcal_wasm.js").NoiseDocument} NoiseDocument */
/** @typedef {import("../../pkg/accelcal_wasm.js").NoiseTermDocument} NoiseTermDocument */
/** @typedef {import("../../pkg/accelcal_wasm.js").Figure} Figure */
/** @typedef {import("../../pkg/accelcal_wasm.js").NoiseResult} NoiseResult */

/**
 * The analysis of one log, kept while it is shown.
 * @typedef {{ file: File, result: Promise<{ document: NoiseDocument, figures: Figure[] }> }} Analysis
 */

/** @type {Analysis | null} */
let analysed = null;

/**
 * The core's analysis of a log file, with the page's reading options.
 * @param {File} file
 * @param {string} name
 */
async function analyse(file, name) {
  const job = runJob({ type: "noise", file, options: { source: name, read: readOptions() } }, (p) => {
    if (analysed && analysed.file === file) say(`Analysing the noise of ${name}: ${formatBytes(p.bytes)} of ${formatBytes(p.total)}…`, "hint");
  });
  const result = /** @type {NoiseResult} */ (/** @type {unknown} */ ((await job.promise).result));
  return { document: /** @type {NoiseDocument} */ (JSON.parse(result.json)), figures: result.figures };
}

/**
 * @param {string} text
 * @param {"hint" | "error"} kind
 */
function say(text, kind) {
  const note = $("noise-empty");
  note.hidden = false;
  note.textContent = text;
  note.className = kind;
}

/** Shows the analysis of the shown log, computing it the first time. */
export async function ensureNoise() {
  const dataset = state.dataset;
  const file = dataset && dataset.raw && dataset.file && dataset.file.size > 0 ? dataset.file : null;
  for (const id of ["noise-figures", "noise-terms", "noise-points"]) clear($(id));
  $("noise-meta").textContent = "";
  $("noise-scope").textContent = "";
  $("noise-result").hidden = true;
  if (!dataset || !file) {
    analysed = null;
    say("The Noise view shows the Allan deviation of a raw log's static part: drop a log or try the example.", "hint");
    return;
  }
  if (!analysed || analysed.file !== file) analysed = { file, result: analyse(file, dataset.name) };
  const mine = analysed;
  say(`Analysing the noise of ${dataset.name}…`, "hint");
  try {
    const { document: doc, figures } = await mine.result;
    if (analysed !== mine || state.dataset !== dataset) return;
    $("noise-empty").hidden = true;
    render(doc, figures);
  } catch (error) {
    if (analysed === mine) say(`No noise analysis of ${dataset.name}: ${messageOf(error)}`, "error");
  }
}

/**
 * A term as the CLI prints it: value ± u unit (95 %: low to high).
 * @param {NoiseTermDocument | null} term
 */
function termText(term) {
  if (!term) return "not resolved";
  return `${num(term.value, 4)} ± ${num(term.uncertainty, 2)} ${term.unit} (95 %: ${num(term.low, 4)} to ${num(term.high, 4)})`;
}

/**
 * @param {NoiseDocument} doc
 * @param {Figure[]} figures
 */
function render(doc, figures) {
  const interval = doc.interval;
  $("noise-meta").textContent = `${doc.source}: ${interval.basis}, samples ${interval.first_sample} to `
    + `${interval.first_sample + interval.samples - 1} (${interval.samples} samples, ${num(interval.start_s, 6)} s to `
    + `${num(interval.end_s, 6)} s) at ${num(doc.rate_hz, 6)} Hz. Overlapping Allan deviation (IEEE 1139) at `
    + "octave-spaced τ up to a ninth of the record; noise terms per IEEE Std 952 / 1293.";
  $("noise-scope").textContent = `${doc.uncertainty_scope}.`;
  const host = $("noise-figures");
  for (const figure of figures) {
    const node = el("figure", { "data-plot": figure.id });
    if (figure.svg === null) node.append(el("p", { class: "error", text: `${figure.caption}: ${figure.error || ""}` }));
    else node.append(svgImage(figure.svg, figure.caption));
    node.append(el("figcaption", { text: figure.caption }));
    host.append(node);
  }
  const terms = tableEl("noise-terms");
  terms.append(el("caption", { text: "Noise terms (IEEE Std 952 / 1293)" }));
  terms.append(el("tr", {}, el("th", { text: "Channel" }), el("th", { text: "Velocity random walk N" }),
    el("th", { text: "Bias instability B (at τ)" }), el("th", { text: "Rate random walk K" })));
  for (const channel of doc.channels) {
    const t = channel.terms;
    const b = t.bias_instability;
    const bias = b ? `${b.floor_reached ? "" : "at most "}${num(b.value, 4)} ${b.unit} at ${num(b.tau_s, 4)} s `
      + `(95 %: ${num(b.low, 4)} to ${num(b.high, 4)})` : "not resolved";
    terms.append(el("tr", { "data-channel": channel.name }, el("th", { text: `${channel.name} (${channel.unit})` }),
      el("td", { "data-term": "N", text: termText(t.velocity_random_walk) }), el("td", { "data-term": "B", text: bias }),
      el("td", { "data-term": "K", text: termText(t.rate_random_walk) })));
  }
  const points = tableEl("noise-points");
  points.append(el("caption", { text: "Allan deviation per τ with its 95 % interval" }));
  const head = el("tr", {}, el("th", { text: "τ (s)" }));
  for (const channel of doc.channels) head.append(el("th", { text: `${channel.name} σ` }), el("th", { text: "95 %" }));
  points.append(head);
  const rows = Math.max(0, ...doc.channels.map((c) => c.tau_s.length));
  for (let row = 0; row < rows; row++) {
    const first = doc.channels.find((c) => row < c.tau_s.length);
    const tr = el("tr", {}, el("td", { text: first ? num(first.tau_s[row], 4) : "" }));
    for (const channel of doc.channels) {
      tr.append(el("td", { "data-adev": channel.name, "data-full": String(channel.adev[row]), text: num(channel.adev[row], 4) }),
        el("td", { text: `${num(channel.adev_low[row], 4)} to ${num(channel.adev_high[row], 4)}` }));
    }
    points.append(tr);
  }
  $("noise-result").hidden = false;
}
