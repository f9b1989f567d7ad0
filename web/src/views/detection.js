// @ts-check
// The Detection view: what was read, the envelope plot, missing steps, unused plateaus, the plateau table.

import * as wasm from "../../pkg/accelcal_wasm.js";
import { $, clear, el, inputEl, messageOf, svgImage, tableEl, typed } from "../dom.js";
import { num, short } from "../format.js";
import { logViews } from "../log-views.js";
import { temperatureNote } from "../options.js";
import { state } from "../state.js";

/** @typedef {import("../types.js").Plan} Plan */

/** @param {Plan} plan */
function stepCount(plan) {
  return plan.positions.reduce((sum, p) => sum + p.stepsG.length, 0);
}

/**
 * @param {HTMLElement} list
 * @param {string[]} items
 * @param {string} emptyText
 */
function listInto(list, items, emptyText) {
  clear(list);
  if (items.length === 0) {
    list.append(el("li", { class: "hint", text: emptyText }));
    return;
  }
  for (const item of items) list.append(el("li", { text: item }));
}

/** The output unit as the Results form has it. */
export function unitText() {
  return inputEl("solve-unit").value.trim() || "V";
}

export function renderDetection() {
  const dataset = state.dataset;
  const summary = $("detection-summary");
  clear(summary);
  clear($("missing-list"));
  clear($("extra-list"));
  const figure = $("envelope-figure");
  figure.hidden = true;
  clear($("envelope-plot"));
  state.detectionSvg = null;
  const table = tableEl("plateau-table");
  clear(table);
  const error = $("detection-error");
  error.hidden = !state.datasetError;
  error.textContent = state.datasetError || "";
  $("detection-empty").hidden = Boolean(dataset || state.datasetError);
  $("detection-details").hidden = !dataset;
  if (!dataset) return;
  const raw = dataset.raw;
  summary.append(el("p", {}, el("strong", { text: dataset.name }), ` — plan ${dataset.plan.name}`));
  if (raw) {
    const header = raw.header;
    if (header) {
      summary.append(el("p", { class: "hint", text: `Columns used: ${header.chosen.join(", ")}. ${header.reason}` }));
      if (header.columns.length > 0) {
        summary.append(el("p", { class: "hint", text: `Columns in the file: ${header.columns.join(", ")}` }));
      }
      summary.append(el("p", { class: "hint", "data-temperature": header.temperature || "", text: temperatureNote(dataset) }));
    }
    summary.append(el("p", { text: raw.labelled
      ? `${raw.samples.toLocaleString("en")} labelled samples averaged into ${raw.plateaus.length} plateaus.`
      : `${raw.samples.toLocaleString("en")} samples; ${raw.detected.length} steady segments detected; `
        + `${raw.plateaus.length} assigned to the plan's ${stepCount(dataset.plan)} steps.` }));
    for (const line of raw.report) summary.append(el("p", { class: "hint", text: line }));
    const views = logViews(raw);
    if (views && views.hasEnvelope) {
      try {
        const svg = wasm.plotDetection(views, unitText());
        $("envelope-plot").append(svgImage(svg, "Envelope of the three channels with the detected plateaus shaded"));
        state.detectionSvg = svg;
        figure.hidden = false;
      } catch (plotError) {
        summary.append(el("p", { class: "error", text: `Plot: ${messageOf(plotError)}` }));
      }
    }
    listInto($("missing-list"), raw.missing, "none");
    listInto($("extra-list"), raw.extra, "none");
    $("missing-count").textContent = String(raw.missing.length);
    $("extra-count").textContent = String(raw.extra.length);
  } else {
    summary.append(el("p", { text: `Plateau table with ${dataset.plateaus.length} plateaus.` }));
    listInto($("missing-list"), [], "none");
    listInto($("extra-list"), [], "none");
    $("missing-count").textContent = "0";
    $("extra-count").textContent = "0";
  }
  $("plateau-count").textContent = String(dataset.plateaus.length);
  table.append(el("thead", {}, el("tr", {}, ...["position", "set (g)", "mean x", "mean y", "mean z", "std x",
    "std y", "std z", "samples"].map((h) => el("th", { scope: "col", text: h })))));
  const body = el("tbody");
  for (const p of dataset.plateaus) {
    const std = p.std;
    body.append(el("tr", {},
      el("th", { scope: "row", text: p.label || String(p.position + 1) }),
      el("td", { text: short(p.setG) }),
      ...p.mean.map((v) => el("td", { text: num(v) })),
      ...[0, 1, 2].map((i) => el("td", { text: std ? num(std[i], 3) : "–" })),
      el("td", { text: p.count === null ? "–" : String(p.count) })));
  }
  table.append(body);
}

/**
 * The line above the Detection view's progress bar for a re-read; the bar shows only while reading.
 * @param {string} text
 * @param {number | null} [fraction]  Read so far (0 to 1) while reading, null when done.
 */
export function rereadNote(text, fraction = null) {
  $("reread").hidden = text === "";
  $("reread-text").textContent = text;
  const bar = typed("reread-bar", HTMLProgressElement);
  bar.hidden = fraction === null;
  bar.value = fraction === null ? 0 : fraction;
}
