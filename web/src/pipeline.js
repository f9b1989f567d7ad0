// @ts-check
// From the selected file to what every view shows: the data set, its calibration, and the one refresh
// that redraws the views after any change. An error clears everything it invalidates.

import { $, inputEl, messageOf, setStatus, typed } from "./dom.js";
import { parseLog, failEntry, renderEntry } from "./files.js";
import { model, solveOptions } from "./options.js";
import { showPlan } from "./plan-editor.js";
import { addCalibration, currentPlan, entryById, removeCalibrations, state } from "./state.js";
import { budgetInfo, calibrateRecord, dataSetOf } from "./record.js";
import { saveCalibration } from "./storage.js";
import { isShown } from "./tabs.js";
import { renderCompare } from "./views/compare.js";
import { renderDetection } from "./views/detection.js";
import { ensurePlots } from "./views/plots.js";
import { renderResults } from "./views/results.js";
import { renderExport } from "./exports.js";
import { renderJointControl, renderJointResults, solveJoint } from "./joint.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */

/** Redraws every view from the state. */
export function refresh() {
  for (const entry of state.files) renderEntry(entry);
  renderJointControl();
  renderDetection();
  renderResults();
  renderJointResults();
  renderCompare();
  renderExport();
  state.plotsStale = true;
  if (isShown("plots")) ensurePlots();
}

/** Computed calibrations are tied to their data set; others (loaded, stored, shared) stand alone. */
function dropComputedActive() {
  const active = state.calibrations.find((c) => c.id === state.active);
  if (active && active.origin === "computed") state.active = null;
}

/**
 * Shows a file: a data file's data set and calibration (or its error), a calibration file's
 * calibration, a plan file's plan.
 * @param {FileEntry} entry
 */
export function selectEntry(entry) {
  if (entry.kind === "json") {
    if (entry.calibrationId !== null) state.active = entry.calibrationId;
    refresh();
    return;
  }
  if (entry.kind === "plan") {
    if (entry.plan) {
      showPlan(entry.plan);
      resolveDataset();
    }
    return;
  }
  if (state.selected !== entry.id) rereadNote("");
  state.selected = entry.id;
  state.joint = false;
  state.solveError = null;
  if (entry.status === "ready" && entry.dataset) {
    state.dataset = entry.dataset;
    state.datasetError = null;
    if (entry.unit) inputEl("solve-unit").value = entry.unit.value;
    solveDataset();
    return;
  }
  state.dataset = null;
  dropComputedActive();
  state.datasetError = entry.status === "failed" ? `${entry.name}: ${entry.error || "failed"}`
    : entry.status === "cancelled" ? `${entry.name}: reading was cancelled.` : null;
  if (entry.status === "loading") setStatus(`Reading ${entry.name}…`);
  refresh();
}

/** Fits the data set with the solver settings; a failure removes the old fit and says why. */
export function solveDataset() {
  if (state.joint) {
    solveJoint();
    return;
  }
  const dataset = state.dataset;
  if (!dataset) {
    refresh();
    return;
  }
  try {
    // One call of the core: the session's refusal and warnings, the fit, the budget and the version 2
    // JSON, as the CLI's `calibrate` makes them.
    const record = calibrateRecord([dataSetOf(dataset.name, dataset)], solveOptions(dataset.name));
    const solution = record.solution;
    const computed = state.calibrations.find((c) => c.origin === "computed" && c.entryId === dataset.entryId);
    const item = computed || addCalibration(solution.calibration, solution, dataset.name, "computed", dataset.entryId);
    item.calibration = solution.calibration;
    item.solution = solution;
    item.plateaus = dataset.plateaus;
    item.budget = budgetInfo(record);
    const kind = solution.calibration.model.secondOrder ? "quadratic" : "linear";
    item.name = `${dataset.name} (${solution.calibration.method}, ${kind}${model() ? "" : ", auto"})`;
    state.active = item.id;
    state.solveError = null;
    saveCalibration(item);
    setStatus(`Calibrated ${dataset.name} (${solution.calibration.method}).`);
  } catch (error) {
    removeCalibrations((c) => c.origin === "computed" && c.entryId === dataset.entryId);
    dropComputedActive();
    state.solveError = `Could not calibrate ${dataset.name}: ${messageOf(error)}`;
    setStatus(state.solveError);
  }
  refresh();
}

/**
 * Reads the selected log again (new detection settings or plan); the tab stays. The first pass keeps
 * the plateaus, the envelope and a decimated preview, not the samples, so new settings read the whole
 * file again, and the Detection view says so with a progress bar.
 */
export function rerunDetection() {
  const entry = state.selected === null ? null : entryById(state.selected);
  if (!entry && state.joint) {
    rereadNote("Detection settings apply to one file: select it in the Files panel, then re-run.");
    return;
  }
  if (!entry || entry.kind !== "data" || entry.status === "loading") return;
  if (entry.dataset && !entry.dataset.raw) {
    // A plateau table: nothing to detect; the plan may have changed.
    entry.dataset = { ...entry.dataset, plan: currentPlan() };
    selectEntry(entry);
    return;
  }
  parseLog(entry, true).catch((error) => failEntry(entry, messageOf(error)));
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

/** After a plan change: re-read the current log with the new plan, or re-fit the table. */
export function resolveDataset() {
  // A plan chosen in the plan panel (or "auto") applies to the shown log.
  const entry = state.selected === null ? null : entryById(state.selected);
  if (entry && entry.kind === "data") entry.planMode = state.autoPlan ? "auto" : "plan";
  if (state.dataset || state.selected !== null) rerunDetection();
}

/** The person typed a unit: it sticks to the file and the fit is redone. */
export function unitEdited() {
  const entry = state.selected === null ? null : entryById(state.selected);
  const value = inputEl("solve-unit").value.trim() || "V";
  if (entry && entry.unit) entry.unit = { value, reason: "set by hand", edited: true };
  solveDataset();
}
