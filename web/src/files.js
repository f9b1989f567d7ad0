// @ts-check
// The Files panel: the list of dropped files (select, cancel, remove), and reading each kind of file:
// plan TOML, calibration JSON (accelcal's or imucal's), plateau tables, and raw logs through the worker.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, el, inputEl, messageOf, setStatus } from "./dom.js";
import { formatBytes } from "./format.js";
import { CANCELLED, cancelJob, runJob } from "./jobs.js";
import { sessionOptions } from "./options.js";
import { planError, showPlan } from "./plan-editor.js";
import { addCalibration, currentPlan, removeCalibrations, state } from "./state.js";
import { unitOfRaw, guessUnit } from "./units.js";
import { leaveReadonly } from "./share.js";
import { jointInputsChanged, setupJoint } from "./joint.js";
import { rereadNote, resolveDataset, selectEntry } from "./pipeline.js";
import { showTab } from "./tabs.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */
/** @typedef {import("./types.js").FileView} FileView */

const PLATEAU_TABLE_LIMIT = 32 * 1024 * 1024;

/**
 * @param {File} file
 * @returns {FileEntry["kind"]}
 */
function fileKind(file) {
  const name = file.name.toLowerCase();
  if (name.endsWith(".json")) return "json";
  if (name.endsWith(".toml")) return "plan";
  return "data";
}

/**
 * A new entry at the top of the list.
 * @param {File} file
 * @param {FileEntry["origin"]} origin
 * @returns {FileEntry}
 */
export function addFileEntry(file, origin) {
  const id = state.nextId++;
  const select = el("button", { type: "button", class: "file-name", "aria-pressed": "false", text: file.name,
    title: "Show this file's results" });
  const meta = el("div", { class: "file-meta", text: formatBytes(file.size) });
  const unit = el("div", { class: "file-unit" });
  unit.hidden = true;
  const bar = el("progress", { max: "1", value: "0", "aria-label": `Progress of ${file.name}` });
  bar.hidden = true;
  const cancel = el("button", { type: "button", class: "cancel", text: "Cancel", "aria-label": `Cancel ${file.name}` });
  cancel.hidden = true;
  const remove = el("button", { type: "button", class: "remove", text: "Remove", "aria-label": `Remove ${file.name}` });
  const error = el("p", { class: "error", role: "alert" });
  error.hidden = true;
  const plan = el("div", { class: "file-plan" });
  plan.hidden = true;
  const planMode = el("select", { class: "file-plan-mode", "aria-label": `Plan of ${file.name}` },
    el("option", { value: "auto", text: "plan: auto (recognised)" }),
    el("option", { value: "plan", text: "plan: the plan panel's" }));
  planMode.value = state.autoPlan ? "auto" : "plan";
  planMode.hidden = fileKind(file) !== "data";
  const actions = el("div", { class: "file-actions" }, planMode, cancel, remove);
  const li = el("li", { "data-file-id": String(id) }, select, meta, unit, plan, bar, error, actions);
  /** @type {FileEntry} */
  const entry = {
    id, file, name: file.name, kind: fileKind(file), origin, status: "loading", error: null, dataset: null,
    calibrationId: null, plan: null, unit: null, job: null, planMode: state.autoPlan ? "auto" : "plan",
    view: { li, select, meta, unit, bar, cancel, remove, error, plan, planMode },
  };
  planMode.addEventListener("change", () => {
    entry.planMode = planMode.value === "auto" ? "auto" : "plan";
    if (entry.status === "loading") return;
    // In a joint fit the file's new plan refits the joint; otherwise the file is shown.
    if (!state.joint) state.selected = entry.id;
    parseLog(entry, true).catch((e) => failEntry(entry, messageOf(e)));
  });
  select.addEventListener("click", () => selectEntry(entry));
  remove.addEventListener("click", () => removeEntry(entry));
  $("file-list").prepend(li);
  state.files.push(entry);
  return entry;
}

/**
 * The entry's line under its name.
 * @param {FileEntry} entry
 * @param {string} text
 */
export function fileMeta(entry, text) {
  entry.view.meta.hidden = false;
  entry.view.meta.textContent = `${formatBytes(entry.file.size)} · ${text}`;
}

/**
 * Shows the entry's state: progress while loading, its error only when it failed, its unit.
 * @param {FileEntry} entry
 */
export function renderEntry(entry) {
  const view = entry.view;
  const loading = entry.status === "loading";
  view.bar.hidden = !loading;
  view.cancel.hidden = !(loading && entry.job !== null);
  view.error.hidden = entry.status !== "failed";
  view.error.textContent = entry.error || "";
  if (entry.status === "failed") view.meta.hidden = true;
  view.unit.hidden = !entry.unit || entry.status !== "ready";
  view.planMode.value = entry.planMode;
  const raw = entry.dataset ? entry.dataset.raw : null;
  view.plan.hidden = !raw || entry.status !== "ready";
  if (raw && entry.dataset) {
    view.plan.textContent = raw.planChoice
      ? `plan ${raw.planChoice.plan.name} recognised: ${raw.planChoice.reason}`
      : `plan ${entry.dataset.plan.name} (from the plan panel)`;
  }
  if (entry.unit) {
    view.unit.textContent = `unit ${entry.unit.value}${entry.unit.edited ? " (set by hand)" : ` (${entry.unit.reason})`}`;
  }
  const pressed = entry.kind === "json"
    ? entry.calibrationId !== null && state.active === entry.calibrationId
    : state.selected === entry.id;
  view.select.setAttribute("aria-pressed", String(pressed));
  view.li.classList.toggle("selected", pressed);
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
export function removeEntry(entry) {
  if (entry.status === "loading" && entry.job !== null) cancelJob(entry.job);
  const index = state.files.indexOf(entry);
  state.files = state.files.filter((f) => f !== entry);
  const next = entry.view.li.nextElementSibling || entry.view.li.previousElementSibling;
  entry.view.li.remove();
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
  const focusTarget = next ? next.querySelector("button.file-name") : null;
  if (focusTarget instanceof HTMLElement) focusTarget.focus();
  else inputEl("file-input").focus();
  return index;
}

/**
 * Reads dropped or chosen files, plans first (so logs dropped with them use them).
 * @param {FileList | File[]} fileList
 */
export async function handleFiles(fileList) {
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
 * The budget a version 2 calibration JSON carries (what its ± covers, u, U, each source), or null.
 * @param {string} text
 * @returns {import("./types.js").BudgetInfo | null}
 */
export function storedBudget(text) {
  try {
    const record = JSON.parse(text);
    const scope = record && record.uncertainty_scope;
    if (typeof scope !== "string") return null;
    const notes = Array.isArray(record.budget_notes) ? record.budget_notes.map(String) : [];
    const stated = Array.isArray(record.uncertainty_budget) && !scope.startsWith("type A only");
    return { json: text, scope, notes, stated, record };
  } catch {
    return null;
  }
}

/** @param {FileEntry} entry */
async function loadFile(entry) {
  // What the file is: the core's decision from its name and first bytes, as the CLI takes it.
  const head = new Uint8Array(await entry.file.slice(0, 64 * 1024).arrayBuffer());
  const sniffed = wasm.sniffInput(entry.name, head, undefined);
  entry.kind = sniffed.kind === "plan-toml" ? "plan"
    : sniffed.kind === "calibration-json" || sniffed.kind === "imucal-json" ? "json" : "data";
  if (sniffed.kind === "plan-toml") {
    const plan = wasm.planFromToml(await entry.file.text());
    entry.plan = plan;
    entry.status = "ready";
    state.autoPlan = false;
    showPlan(plan);
    planError("");
    fileMeta(entry, `plan ${plan.name} (${plan.positions.length} positions)`);
    renderEntry(entry);
    resolveDataset();
    return;
  }
  if (entry.kind === "json") {
    if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("a calibration file this large is not a calibration");
    const text = await entry.file.text();
    const calibration = sniffed.kind === "calibration-json" ? wasm.calibrationFromJson(text)
      : wasm.imucalFromJson(text, currentPlan());
    entry.status = "ready";
    fileMeta(entry, `${sniffed.description} (${calibration.method}, unit ${calibration.outputUnit})`);
    const item = addCalibration(calibration, null, entry.name, "loaded", entry.id);
    item.budget = storedBudget(text);
    entry.calibrationId = item.id;
    selectEntry(entry);
    return;
  }
  if (sniffed.kind === "plateau-table") {
    if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("too large for a plateau table");
    const bytes = new Uint8Array(await entry.file.arrayBuffer());
    // Plan "auto": the plan the table's position labels name, as the CLI recognises it.
    const choice = entry.planMode === "auto" ? wasm.recognisePlateauTable(new TextDecoder().decode(bytes), currentPlan())
      : null;
    const plan = choice ? choice.plan : currentPlan();
    const plateaus = wasm.readPlateauCsv(bytes, plan);
    entry.status = "ready";
    entry.dataset = { name: entry.name, plan, plateaus, raw: null, file: null, entryId: entry.id,
      planReason: choice ? choice.reason : null };
    if (!entry.unit || !entry.unit.edited) entry.unit = guessUnit([], null, plateaus);
    fileMeta(entry, `plateau table, ${plateaus.length} plateaus${choice ? `, plan ${plan.name} recognised` : ""}`);
    if (state.selected === entry.id) selectEntry(entry);
    else renderEntry(entry);
    return;
  }
  await parseLog(entry);
}

/**
 * Reads a raw log in the worker with the current plan and settings; the entry shows the progress.
 * A failure is thrown (the caller marks the entry). `again`: a re-read for new settings or a new plan,
 * which the Detection view announces with its own progress bar (the first pass keeps no samples).
 * @param {FileEntry} entry
 * @param {boolean} [again]
 */
export async function parseLog(entry, again = false) {
  const view = entry.view;
  entry.status = "loading";
  entry.error = null;
  view.bar.value = 0;
  fileMeta(entry, "reading…");
  const started = performance.now();
  const options = sessionOptions(entry.planMode === "auto");
  const rereading = (/** @type {number} */ bytes) => rereadNote(`Reading ${entry.name} again with the new `
    + "settings: the first pass kept its plateaus, envelope and a preview, not the samples, so detection reads "
    + `the whole file again (${formatBytes(bytes)} of ${formatBytes(entry.file.size)}).`,
  entry.file.size > 0 ? bytes / entry.file.size : 1);
  if (again) rereading(0);
  const job = runJob({ type: "parse", file: entry.file, options }, (p) => {
    view.bar.value = p.total > 0 ? p.bytes / p.total : 0;
    fileMeta(entry, `${p.phase} ${formatBytes(p.bytes)} of ${formatBytes(p.total)}`);
    if (again) rereading(p.bytes);
  });
  entry.job = job.id;
  view.cancel.onclick = () => cancelJob(job.id);
  renderEntry(entry);
  let message;
  try {
    message = await job.promise;
  } catch (error) {
    entry.job = null;
    if (again) rereadNote("");
    if (!state.files.includes(entry)) return;
    if (messageOf(error) === CANCELLED) {
      entry.status = "cancelled";
      entry.dataset = null;
      removeCalibrations((c) => c.entryId === entry.id);
      fileMeta(entry, "cancelled");
      setStatus(`Cancelled reading ${entry.name}.`);
      if (state.selected === entry.id) selectEntry(entry);
      else jointInputsChanged();
      return;
    }
    throw error;
  }
  entry.job = null;
  if (!state.files.includes(entry)) return;
  const seconds = (performance.now() - started) / 1000;
  const result = message.result;
  entry.status = "ready";
  const plan = result.planChoice ? result.planChoice.plan : options.plan;
  entry.dataset = { name: entry.name, plan, plateaus: result.plateaus, raw: result, file: entry.file,
    entryId: entry.id };
  if (!entry.unit || !entry.unit.edited) entry.unit = unitOfRaw(result);
  const rate = entry.file.size / Math.max(seconds, 1e-9);
  fileMeta(entry, `${result.samples.toLocaleString("en")} samples, ${result.plateaus.length} plateaus, `
    + `${seconds.toFixed(2)} s (${formatBytes(rate)}/s)`);
  const timings = /** @type {{ accelcalTimings?: Record<string, import("./types.js").JobTiming> }} */ (
    /** @type {unknown} */ (window));
  timings.accelcalTimings = { ...(timings.accelcalTimings || {}),
    [entry.name]: { seconds, bytes: entry.file.size, profile: message.profile || {} } };
  if (again) {
    rereadNote(`Read ${entry.name} again (the whole file, ${formatBytes(entry.file.size)}) in ${seconds.toFixed(2)} s `
      + "with the new settings: the first pass keeps no samples to detect on.");
  }
  if (state.selected === entry.id) selectEntry(entry);
  else jointInputsChanged();
}

export function setupFiles() {
  setupJoint();
  const input = inputEl("file-input");
  input.addEventListener("change", () => {
    if (input.files) handleFiles([...input.files]);
    input.value = "";
  });
  const zone = $("drop-zone");
  zone.addEventListener("dragover", (event) => {
    event.preventDefault();
    zone.classList.add("over");
  });
  zone.addEventListener("dragleave", () => zone.classList.remove("over"));
  zone.addEventListener("drop", (event) => {
    event.preventDefault();
    zone.classList.remove("over");
    if (event.dataTransfer && event.dataTransfer.files.length > 0) handleFiles([...event.dataTransfer.files]);
  });
  document.addEventListener("dragover", (event) => event.preventDefault());
  document.addEventListener("drop", (event) => event.preventDefault());
}
