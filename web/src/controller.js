// @ts-check
// The page's one controller: it changes the state and owns the flow selected file → data set →
// calibration record → views, with the one `refresh` that redraws every view after any change. Panels
// announce user actions through `actions` (state.js), which `startController` registers; an error clears
// everything it invalidates.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, inputEl, messageOf, setStatus } from "./dom.js";
import { renderExport } from "./exports.js";
import { addFileEntry, detachEntry, fileKind, renderEntry } from "./files.js";
import { cancelJob } from "./jobs.js";
import { model, solveOptions } from "./options.js";
import { showPlan } from "./plan-editor.js";
import { readCalibrationFile, readLog, readPlanFile, readPlateauTable, sniffEntry } from "./reading.js";
import { budgetInfo, calibrateRecord, dataSetOf, storedBudget } from "./record.js";
import { leaveReadonly, showLinkError, showReadonly } from "./share.js";
import {
  actions, addCalibration, currentPlan, entryById, JOINT_ENTRY, jointEntries, removeCalibrations, state,
} from "./state.js";
import { saveCalibration } from "./storage.js";
import { isShown, showTab } from "./tabs.js";
import { renderCompare } from "./views/compare.js";
import { renderDetection, rereadNote } from "./views/detection.js";
import { renderJointControl, renderJointResults } from "./views/joint.js";
import { ensureNoise } from "./views/noise.js";
import { ensurePlots } from "./views/plots.js";
import { renderResults } from "./views/results.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */
/** @typedef {import("./types.js").Calibration} Calibration */
/** @typedef {import("./types.js").JointInfo} JointInfo */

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
  if (isShown("noise")) ensureNoise();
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
    const thermal = item.budget.record.thermal ? ", thermal" : "";
    item.name = `${dataset.name} (${solution.calibration.method}, ${kind}${model() ? "" : ", auto"}${thermal})`;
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

/** @returns {import("./types.js").CalibrationItem | undefined} */
function jointItem() {
  return state.calibrations.find((c) => c.origin === "computed" && Boolean(c.joint));
}

/**
 * A file as the core's joint fit takes it.
 * @param {FileEntry} entry
 */
function sourceOf(entry) {
  if (!entry.dataset) throw new Error(`${entry.name} has no plateaus`);
  return dataSetOf(entry.name, entry.dataset);
}

/** Shows the joint fit of the files in the list (the "Fit jointly" button). */
function showJoint() {
  state.joint = true;
  state.selected = null;
  solveJoint();
}

/**
 * Fits the files jointly with the solver settings (the CLI's `accelcal calibrate A.csv@centrifuge12
 * B.csv@tumble6`): one model to the plateaus of every data file in the list, each under its own plan. A
 * failure clears the joint results and says why, in the core's (the CLI's) words. Fewer than two files
 * left: nothing to fit, and the page says so.
 */
function solveJoint() {
  const entries = jointEntries();
  const clearJoint = (/** @type {string} */ why) => {
    removeCalibrations((c) => c.origin === "computed" && Boolean(c.joint));
    state.dataset = null;
    state.solveError = null;
    state.datasetError = why;
    setStatus(why);
  };
  if (entries.length < 2) {
    clearJoint(`A joint fit needs two or more files with plateaus; ${entries.length === 1 ? "one is" : "none are"} `
      + "left in the list.");
    refresh();
    return;
  }
  const names = entries.map((e) => e.name);
  try {
    const fit = calibrateRecord(entries.map(sourceOf), solveOptions(names.join(" + ")));
    const solution = fit.solution;
    if (!fit.joint) throw new Error("the core made no joint fit of these files");
    /** @type {JointInfo} */
    const info = { record: fit, part: fit.joint, entryIds: entries.map((e) => e.id),
      kinds: entries.map((e) => (e.dataset ? e.dataset.plan.rig.kind : "")) };
    state.dataset = { name: `joint fit of ${names.join(" + ")}`, plan: fit.plan, plateaus: fit.plateaus, raw: null,
      file: null, entryId: JOINT_ENTRY, joint: info };
    state.datasetError = null;
    state.solveError = null;
    const item = jointItem() || addCalibration(solution.calibration, solution, "", "computed", null);
    item.calibration = solution.calibration;
    item.solution = solution;
    item.plateaus = fit.plateaus;
    item.joint = info;
    item.budget = budgetInfo(fit);
    const kind = solution.calibration.model.secondOrder ? "quadratic" : "linear";
    item.name = `joint fit of ${names.join(" + ")} (${solution.calibration.method}, ${kind}${model() ? "" : ", auto"})`;
    state.active = item.id;
    saveCalibration(item);
    setStatus(`Calibrated jointly: ${names.join(" + ")} (${solution.calibration.method}).`);
  } catch (error) {
    clearJoint(`Could not fit jointly: ${messageOf(error)}`);
  }
  refresh();
}

/** After a file was read, failed or removed: a shown joint fit is made again from the files left. */
function jointInputsChanged() {
  if (state.joint) solveJoint();
  else refresh();
}

/**
 * After a file was read or cancelled: it is shown when selected, else a shown joint fit is redone.
 * @param {FileEntry} entry
 */
function showRead(entry) {
  if (state.selected === entry.id) selectEntry(entry);
  else jointInputsChanged();
}

/**
 * Reads a raw log and shows what it gave; see `readLog`.
 * @param {FileEntry} entry
 * @param {boolean} [again]
 */
async function parseLog(entry, again = false) {
  if (await readLog(entry, again)) showRead(entry);
}

/**
 * Marks the entry failed; what it showed before is cleared.
 * @param {FileEntry} entry
 * @param {string} message
 */
export function failEntry(entry, message) {
  entry.status = "failed";
  entry.error = message;
  entry.dataset = null;
  entry.job = null;
  removeCalibrations((c) => c.entryId === entry.id);
  setStatus(`${entry.name} failed: ${message}`);
  rereadNote("");
  if (state.selected === entry.id) selectEntry(entry);
  else jointInputsChanged();
}

/**
 * Takes the entry off the list, with what it produced; a running read is cancelled.
 * @param {FileEntry} entry
 */
function removeEntry(entry) {
  if (entry.status === "loading" && entry.job !== null) cancelJob(entry.job);
  state.files = state.files.filter((f) => f !== entry);
  const focusNext = detachEntry(entry);
  removeCalibrations((c) => c.entryId === entry.id);
  if (state.selected === entry.id) {
    state.selected = null;
    state.dataset = null;
    state.datasetError = null;
    state.solveError = null;
  }
  // A removed file drops out of a shown joint fit.
  jointInputsChanged();
  if (!state.joint) setStatus(`Removed ${entry.name}.`);
  else if (state.dataset) setStatus(`Removed ${entry.name}: the joint fit is now of the files left.`);
  focusNext();
}

/**
 * A file's plan changed (auto or the plan panel's): the log is read again with it. In a joint fit the
 * file's new plan refits the joint; otherwise the file is shown.
 * @param {FileEntry} entry
 * @param {FileEntry["planMode"]} mode
 */
function choosePlanMode(entry, mode) {
  entry.planMode = mode;
  if (entry.status === "loading") return;
  if (!state.joint) state.selected = entry.id;
  parseLog(entry, true).catch((e) => failEntry(entry, messageOf(e)));
}

/**
 * Reads a new file by its kind and shows what it gave.
 * @param {FileEntry} entry
 */
async function loadFile(entry) {
  const sniffed = await sniffEntry(entry);
  if (sniffed.kind === "plan-toml") {
    await readPlanFile(entry);
    resolveDataset();
  } else if (entry.kind === "json") {
    await readCalibrationFile(entry, sniffed);
    selectEntry(entry);
  } else if (sniffed.kind === "plateau-table") {
    await readPlateauTable(entry);
    if (state.selected === entry.id) selectEntry(entry);
    else renderEntry(entry);
  } else {
    await parseLog(entry);
  }
}

/**
 * Reads dropped or chosen files, plans first (so logs dropped with them use them).
 * @param {FileList | File[]} fileList
 */
async function openFiles(fileList) {
  if (state.readonly) leaveReadonly();
  const files = [...fileList];
  files.sort((a, b) => Number(fileKind(b) === "plan") - Number(fileKind(a) === "plan"));
  for (const file of files) {
    const entry = addFileEntry(file, "dropped");
    if (entry.kind === "data") selectEntry(entry);
    renderEntry(entry);
    try {
      await loadFile(entry);
    } catch (error) {
      if (state.files.includes(entry)) failEntry(entry, messageOf(error));
      continue;
    }
    // A new result is shown in Results; re-runs and plan changes keep the tab.
    if (entry.kind === "data" && entry.status === "ready" && state.selected === entry.id && state.active !== null) {
      showTab("results");
    }
  }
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

/**
 * A calibration kept in this browser, shown in Results.
 * @param {string} name
 * @param {Calibration} calibration
 */
export function showStored(name, calibration) {
  const existing = state.calibrations.find((c) => c.name === name);
  const item = existing || addCalibration(calibration, null, name, "stored", null);
  state.active = item.id;
  refresh();
  showTab("results");
}

/**
 * A calibration ticked or unticked in Compare: the comparison and the plots follow.
 * @param {number} id
 * @param {boolean} chosen
 */
function chooseCompared(id, chosen) {
  if (chosen) state.compareIds.add(id);
  else state.compareIds.delete(id);
  state.plotsStale = true;
  renderCompare();
  if (!$("view-plots").hidden) ensurePlots();
}

const PERMALINK_LIMIT = 16384;

/**
 * The permalink: a calibration (its version 2 record) packed into the address after #, opened read-only.
 * @param {string} fragment  The address after #.
 */
export function openPermalink(fragment) {
  try {
    if (fragment.length > PERMALINK_LIMIT) {
      throw new Error(`the link is ${fragment.length} characters; a permalink has at most ${PERMALINK_LIMIT}`);
    }
    const record = wasm.permalinkDecodeRecord(fragment);
    const calibration = wasm.calibrationFromJson(record);
    showReadonly(`${calibration.source || "calibration"} (${calibration.method}, plan ${calibration.plan.name}).`);
    const item = addCalibration(calibration, null, `shared: ${calibration.source || calibration.method}`, "shared", null);
    item.budget = storedBudget(record);
    showPlan(calibration.plan);
    state.active = item.id;
    refresh();
    showTab("results");
  } catch (error) {
    showLinkError(`This link does not hold a valid calibration: ${messageOf(error)}`);
  }
}

/** Registers the user actions the panels announce. */
export function startController() {
  actions.openFiles = (files) => {
    openFiles(files);
  };
  actions.selectFile = selectEntry;
  actions.removeFile = removeEntry;
  actions.choosePlanMode = choosePlanMode;
  actions.fitJointly = showJoint;
  actions.chooseCompared = chooseCompared;
}
