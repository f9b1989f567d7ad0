// @ts-check
// The Export and share view: calibration JSON, imucal JSON, plateau CSV, compensated CSV (streamed in
// the worker), C header, the plots as one tar of SVG files, the HTML report and the permalink.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, inputEl, messageOf } from "./dom.js";
import { download, MEMORY_WARNING_BYTES, openSaveStream } from "./download.js";
import { formatBytes, safeFileStem } from "./format.js";
import { runJob } from "./jobs.js";
import { readOptions } from "./options.js";
import { activeItem, plateausFor, state } from "./state.js";
import { figureInputs, figures } from "./figures.js";
import { tar } from "./tar.js";

/** @param {string} kind */
function exportButton(kind) {
  const node = document.querySelector(`[data-export=${kind}]`);
  if (!(node instanceof HTMLButtonElement)) throw new Error(`no export button ${kind}`);
  return node;
}

export function renderExport() {
  const item = activeItem();
  for (const button of document.querySelectorAll("[data-export]")) {
    if (button instanceof HTMLButtonElement) button.disabled = !item;
  }
  const permalink = inputEl("permalink");
  permalink.value = "";
  const header = $("c-header");
  header.textContent = "";
  const why = state.solveError || state.datasetError;
  const note = $("export-empty");
  note.hidden = Boolean(item);
  note.textContent = why ? `Nothing to export: ${why}` : "Nothing to export yet: drop a log or try the example.";
  note.className = why ? "error" : "hint";
  if (!item) return;
  try {
    header.textContent = wasm.cHeader(item.calibration, item.budget?.json);
  } catch (error) {
    header.textContent = messageOf(error);
  }
  try {
    // With a budget the link carries the whole version 2 record, as the certificate does.
    const packed = item.budget ? wasm.permalinkEncodeRecord(item.budget.json) : wasm.permalinkEncode(item.calibration);
    permalink.value = `${location.origin}${location.pathname}#${packed}`;
  } catch (error) {
    permalink.value = messageOf(error);
  }
  exportButton("compensated-csv").disabled = !(state.dataset && state.dataset.file);
  exportButton("plateau-csv").disabled = !plateausFor(item);
  exportButton("certificate").disabled = !item.budget;
}

/**
 * The HTML report of the shown calibration: the core's report with the figures of the Plots view.
 * @returns {string}
 */
function htmlReport() {
  const inputs = figureInputs();
  if (!inputs) throw new Error("no calibration");
  return wasm.htmlReport(inputs.options, inputs.views, inputs.residuals);
}

/** Bytes per slice when hashing the source file. */
const HASH_SLICE_BYTES = 8 * 1024 * 1024;

/**
 * SHA-256 (hex) of a file, read in slices so that no log is held whole.
 * @param {File} file
 * @param {(bytes: number) => void} onProgress
 * @returns {Promise<string>}
 */
export async function fileSha256(file, onProgress) {
  const hasher = new wasm.Sha256Hasher();
  try {
    for (let offset = 0; offset < file.size; offset += HASH_SLICE_BYTES) {
      const end = Math.min(offset + HASH_SLICE_BYTES, file.size);
      hasher.update(new Uint8Array(await file.slice(offset, end).arrayBuffer()));
      onProgress(end);
    }
    return hasher.finish();
  } finally {
    hasher.free();
  }
}

/** @returns {Record<string, string>} The certificate details typed in the Export view. */
function certificateMeta() {
  /** @type {Record<string, string>} */
  const meta = {};
  for (const input of document.querySelectorAll("[data-meta]")) {
    if (!(input instanceof HTMLInputElement)) continue;
    const value = input.value.trim();
    if (value && input.dataset.meta) meta[input.dataset.meta] = value;
  }
  return meta;
}

/**
 * The certificate of the shown calibration's record, with the meta typed in and, when it was computed
 * from the current file, the source's SHA-256.
 * @param {(text: string) => void} say
 * @returns {Promise<string>}
 */
async function certificate(say) {
  const item = activeItem();
  if (!item) throw new Error("no calibration");
  const meta = certificateMeta();
  const dataset = state.dataset;
  if (dataset && item.entryId === dataset.entryId && item.origin === "computed") {
    const file = dataset.file;
    const sha = file ? await fileSha256(file, (b) => say(`Hashing ${formatBytes(b)} of ${formatBytes(file.size)}…`))
      : undefined;
    if (!item.budget) throw new Error("no uncertainty budget");
    return wasm.certificateHtml(item.budget.json, meta, sha);
  }
  if (item.budget) return wasm.certificateHtml(item.budget.json, meta, undefined);
  throw new Error("a certificate needs a calibration computed in this page (its budget and plateaus)");
}

/**
 * The compensated CSV of the current log, made in the worker slice by slice: written to disk as it is
 * made where the browser has the File System Access API, else collected as Blob parts and downloaded,
 * with a warning when that holds more than 1 GB in memory.
 * @param {import("./types.js").CalibrationItem} item
 * @param {HTMLElement} status
 */
async function compensatedCsv(item, status) {
  const dataset = state.dataset;
  if (!dataset || !dataset.file) throw new Error("no log to compensate");
  const file = dataset.file;
  // A thermal calibration follows each sample's temperature: the log's column, else the field's value.
  const thermal = Boolean(item.budget && item.budget.record.thermal);
  const given = inputEl("compensate-temperature").value.trim();
  const temperature = thermal && given !== "" ? Number(given) : undefined;
  const header = dataset.raw ? dataset.raw.header : null;
  if (thermal && temperature === undefined && header && !header.temperature) {
    throw new Error(`the calibration has a thermal model and ${dataset.name} has no temperature column: give the `
      + "log's temperature in “Log temperature (°C)” above, or name its column in Detection's “Temperature column”");
  }
  const name = `${safeFileStem(dataset.name)}.compensated.csv`;
  /** @type {import("./download.js").SaveStream | null} */
  let target = null;
  try {
    target = await openSaveStream(name, "text/csv", "Compensated CSV", ".csv");
  } catch (error) {
    if (error instanceof DOMException && error.name === "AbortError") {
      status.textContent = "Not saved: the save dialog was closed.";
      return;
    }
    throw error;
  }
  const how = target ? `writing ${target.name} to disk as it is made`
    : "held in memory until it is saved (this browser cannot write a file as it is made)";
  const big = !target && file.size > MEMORY_WARNING_BYTES
    ? ` Warning: a ${formatBytes(file.size)} log makes a CSV of more than 1 GB, all of it in memory.` : "";
  status.textContent = `Compensating: ${how}.${big}`;
  const job = runJob({ type: "compensate", file, calibration: item.calibration, options: readOptions(),
    record: thermal && item.budget ? item.budget.json : undefined, temperature,
    sink: target ? target.stream : null }, (p) => {
    status.textContent = `Compensating ${formatBytes(p.bytes)} of ${formatBytes(p.total)}: ${how}.${big}`;
  }, target ? [target.stream] : []);
  const result = (await job.promise).result;
  const outside = result.outside ? ` Warning: ${result.outside}.` : "";
  if (target) {
    status.textContent = `Wrote ${target.name} (${formatBytes(result.written || 0)}) to disk as it was made.${outside}`;
    return;
  }
  if (!result.blob) throw new Error("the worker sent no CSV");
  download(name, result.blob, "text/csv");
  status.textContent += ` It was held in memory until saved${result.warning ? `: warning, ${result.warning}` : ""}.`
    + outside;
}

/** @param {string} kind */
async function exportAction(kind) {
  const item = activeItem();
  if (!item) return;
  const stem = safeFileStem(item.calibration.source || item.name);
  const status = $("export-status");
  try {
    if (kind === "calibration-json") {
      // With a budget: the version 2 JSON the CLI's `calibrate -o` writes (covariance, budget, plateaus).
      const json = item.budget ? item.budget.json : wasm.calibrationToJson(item.calibration);
      download(`${stem}.calibration.json`, json, "application/json");
    } else if (kind === "imucal-json") {
      download(`${stem}.imucal.json`, wasm.imucalToJson(item.calibration, item.budget?.json), "application/json");
    } else if (kind === "plateau-csv") {
      const plateaus = plateausFor(item);
      if (!plateaus) throw new Error("no plateau table");
      download(`${stem}.plateaus.csv`, wasm.writePlateauCsv(item.calibration.plan, plateaus), "text/csv");
    } else if (kind === "c-header") {
      download(`${stem}.h`, wasm.cHeader(item.calibration, item.budget?.json), "text/x-c");
    } else if (kind === "svg") {
      // The figures as the Plots view shows them (drawn now when it has not drawn them yet).
      const drawn = state.plotsStale
        ? figures().flatMap((f) => (f.svg === null ? [] : [{ name: f.id, svg: f.svg }]))
        : state.plots;
      const files = drawn.map((p) => ({ name: `${stem}.${p.name}.svg`, text: p.svg }));
      if (state.detectionSvg && !drawn.some((p) => p.name === "detection")) {
        files.push({ name: `${stem}.detection.svg`, text: state.detectionSvg });
      }
      if (files.length === 0) throw new Error("no plots to save");
      download(`${stem}.plots.tar`, tar(files), "application/x-tar");
      status.textContent += ` ${files.length} SVG files in one tar archive: ${files.map((f) => f.name).join(", ")}.`;
    } else if (kind === "html-report") {
      download(`${stem}.report.html`, htmlReport(), "text/html");
    } else if (kind === "certificate") {
      const html = await certificate((text) => { status.textContent = text; });
      download(`${stem}.certificate.html`, html, "text/html");
    } else if (kind === "compensated-csv") {
      await compensatedCsv(item, status);
    }
  } catch (error) {
    status.textContent = `Export failed: ${messageOf(error)}`;
  }
}

export function setupExport() {
  for (const button of document.querySelectorAll("[data-export]")) {
    if (!(button instanceof HTMLButtonElement)) continue;
    const kind = button.dataset.export || "";
    button.addEventListener("click", () => exportAction(kind));
  }
  $("permalink-copy").addEventListener("click", async () => {
    const permalink = inputEl("permalink");
    try {
      await navigator.clipboard.writeText(permalink.value);
      $("export-status").textContent = "Permalink copied.";
    } catch {
      permalink.select();
      $("export-status").textContent = "Select and copy the permalink.";
    }
  });
}
