// @ts-check
// The Files panel: the list of dropped files (select, cancel, remove, each log's plan), the drop zone and
// the file chooser. What a file holds is read by reading.js; the controller decides what is shown.

import { $, el, inputEl } from "./dom.js";
import { formatBytes } from "./format.js";
import { actions, state } from "./state.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */
/** @typedef {import("./types.js").FileView} FileView */

/**
 * The kind of a file, by its name.
 * @param {File} file
 * @returns {FileEntry["kind"]}
 */
export function fileKind(file) {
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
  const buttons = el("div", { class: "file-actions" }, planMode, cancel, remove);
  const li = el("li", { "data-file-id": String(id) }, select, meta, unit, plan, bar, error, buttons);
  /** @type {FileEntry} */
  const entry = {
    id, file, name: file.name, kind: fileKind(file), origin, status: "loading", error: null, dataset: null,
    calibrationId: null, plan: null, unit: null, job: null, planMode: state.autoPlan ? "auto" : "plan",
    view: { li, select, meta, unit, bar, cancel, remove, error, plan, planMode },
  };
  planMode.addEventListener("change", () => {
    actions.choosePlanMode(entry, planMode.value === "auto" ? "auto" : "plan");
  });
  select.addEventListener("click", () => actions.selectFile(entry));
  remove.addEventListener("click", () => actions.removeFile(entry));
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
 * Takes the entry's line off the list; the returned function moves the focus to its neighbour (or the
 * file chooser), once the page is redrawn.
 * @param {FileEntry} entry
 * @returns {() => void}
 */
export function detachEntry(entry) {
  const next = entry.view.li.nextElementSibling || entry.view.li.previousElementSibling;
  entry.view.li.remove();
  return () => {
    const focusTarget = next ? next.querySelector("button.file-name") : null;
    if (focusTarget instanceof HTMLElement) focusTarget.focus();
    else inputEl("file-input").focus();
  };
}

export function setupFiles() {
  const input = inputEl("file-input");
  input.addEventListener("change", () => {
    if (input.files) actions.openFiles([...input.files]);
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
    if (event.dataTransfer && event.dataTransfer.files.length > 0) actions.openFiles([...event.dataTransfer.files]);
  });
  document.addEventListener("dragover", (event) => event.preventDefault());
  document.addEventListener("drop", (event) => event.preventDefault());
}
