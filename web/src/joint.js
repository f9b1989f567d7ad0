// @ts-check
// Joint fits: one model fitted to the plateaus of every data file in the list, each under its own plan,
// through the core's joint fit (the CLI's `accelcal calibrate A.csv@centrifuge12 B.csv@tumble6`). The
// Files panel offers it once two files have their plateaus; Results then lists the files and plans it
// used and each parameter's σ with all files and with each file alone (what the static data added).

import { $, buttonEl, clear, el, messageOf, setStatus, tableEl } from "./dom.js";
import { num } from "./format.js";
import { model, solveOptions } from "./options.js";
import { refresh } from "./pipeline.js";
import { budgetInfo, calibrateRecord, dataSetOf } from "./record.js";
import { activeItem, addCalibration, removeCalibrations, state } from "./state.js";
import { saveCalibration } from "./storage.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */
/** @typedef {import("../pkg/accelcal_wasm.js").CalibrationRecord} CalibrationRecord */
/** @typedef {import("../pkg/accelcal_wasm.js").JointPart} JointPart */

/**
 * What the page keeps of a joint fit, with its calibration and its data set.
 * @typedef {object} JointInfo
 * @property {CalibrationRecord} record
 * @property {JointPart} part
 * @property {number[]} entryIds  The file entries that took part, in order.
 * @property {string[]} kinds  Each file's rig: "centrifuge" or "gravityField".
 */

/** The data set of a joint fit has no file entry of its own. */
export const JOINT_ENTRY = -1;

/**
 * The files that can take part: data files read to a plateau table (refused ones too, so that the
 * fit says why), in the order they were dropped.
 * @returns {FileEntry[]}
 */
export function jointEntries() {
  return state.files.filter((f) => f.kind === "data" && f.status === "ready" && f.dataset !== null);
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
export function showJoint() {
  state.joint = true;
  state.selected = null;
  solveJoint();
}

/**
 * Fits the files jointly with the solver settings; a failure clears the joint results and says why,
 * in the core's (the CLI's) words. Fewer than two files left: nothing to fit, and the page says so.
 */
export function solveJoint() {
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
export function jointInputsChanged() {
  if (state.joint) solveJoint();
  else refresh();
}

/** The Files panel's control: offered once two files have their plateaus. */
export function renderJointControl() {
  const entries = jointEntries();
  const box = $("joint-control");
  box.hidden = entries.length < 2 && !state.joint;
  const button = buttonEl("joint-fit");
  button.disabled = entries.length < 2;
  button.setAttribute("aria-pressed", String(state.joint));
  button.textContent = state.joint ? `Fitted jointly (${entries.length} files)` : `Fit ${entries.length} files jointly`;
  const list = $("joint-files");
  clear(list);
  for (const entry of entries) {
    const plan = entry.dataset ? entry.dataset.plan.name : "";
    list.append(el("li", { text: `${entry.name} (plan ${plan})` }));
  }
  box.classList.toggle("selected", state.joint);
}

/** The Results view's part for a joint fit: its files and plans, and σ with all files and each alone. */
export function renderJointResults() {
  const item = activeItem();
  const info = item && item.joint ? item.joint : null;
  $("joint-results").hidden = !info;
  $("joint-sigma").hidden = !info;
  const files = $("joint-results-files");
  clear(files);
  const table = tableEl("joint-sigma-table");
  clear(table);
  $("joint-sigma-wrap").hidden = true;
  const notes = $("joint-sigma-notes");
  clear(notes);
  if (!item || !info) return;
  const fit = info.part;
  for (const [k, line] of info.record.files.entries()) {
    const source = fit.sources[k];
    files.append(el("li", { "data-joint-file": source ? source.name : "", text: `${k + 1}. ${line}`
      + (source ? `, ${source.count} plateaus` : "") }));
  }
  const names = fit.names;
  if (!fit.sigmas || names.length === 0) {
    notes.append(el("li", { class: "hint", text: "The joint fit has no uncertainties to compare." }));
    return;
  }
  $("joint-sigma-wrap").hidden = false;
  const unit = item.calibration.outputUnit;
  table.append(el("caption", { text: `Standard uncertainty σ (${unit}, ${unit}/g; noise only, from the fit's `
    + "covariance), as the CLI prints it. A file's column is the same model fitted to that file alone: the "
    + "difference from the first column is what the other files added." }));
  const heads = ["σ", "all files", ...fit.sources.map((s, k) => `${k + 1}. ${s.name} alone`)];
  table.append(el("tr", {}, ...heads.map((h) => el("th", { scope: "col", text: h }))));
  const sigmas = fit.sigmas;
  names.forEach((name, i) => {
    const row = el("tr", { "data-sigma": name }, el("th", { scope: "row", text: name }),
      el("td", { "data-joint": "all", "data-full": sigmas[i], text: num(sigmas[i], 5) }));
    fit.sources.forEach((s, k) => {
      const alone = s.aloneSigmas ? s.aloneSigmas[i] : undefined;
      row.append(el("td", { "data-joint": String(k + 1), "data-full": alone, text: num(alone, 5) }));
    });
    table.append(row);
  });
  fit.sources.forEach((s, k) => {
    const chi2 = s.chi2PerEquation === null ? "" : `; χ² per equation in the joint fit ${num(s.chi2PerEquation, 3)}`;
    const alone = s.aloneError ? `; alone: ${s.aloneError}` : "";
    const kind = info.kinds[k] === "gravityField" ? "static, " : info.kinds[k] === "centrifuge" ? "centrifuge, " : "";
    notes.append(el("li", { class: "hint",
      text: `${k + 1}. ${s.name} (${kind}plan ${s.plan}, ${s.count} plateaus${chi2}${alone})` }));
  });
}

export function setupJoint() {
  buttonEl("joint-fit").addEventListener("click", showJoint);
}
