// @ts-check
// Calibrations kept in this browser (localStorage), newest first.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, clear, el, messageOf, setStatus } from "./dom.js";

/** @typedef {import("./types.js").CalibrationItem} CalibrationItem */
/** @typedef {import("./types.js").Calibration} Calibration */
/** @typedef {{ name: string, savedAt: string, json: string }} Stored */

const STORAGE_KEY = "accelcal.calibrations.v1";
const STORAGE_LIMIT = 30;

/** @returns {Stored[]} */
function storedList() {
  try {
    /** @type {unknown} */
    const parsed = JSON.parse(localStorage.getItem(STORAGE_KEY) || "[]");
    if (!Array.isArray(parsed)) return [];
    /** @type {Stored[]} */
    const list = [];
    for (const s of /** @type {unknown[]} */ (parsed)) {
      if (typeof s === "object" && s !== null && "json" in s && typeof s.json === "string") {
        const name = "name" in s ? String(s.name) : "calibration";
        const savedAt = "savedAt" in s ? String(s.savedAt) : "";
        list.push({ name, savedAt, json: s.json });
      }
    }
    return list;
  } catch {
    return [];
  }
}

/** The calibration JSONs kept in this browser, for the history view. */
export function storedDocuments() {
  return storedList().map((s) => s.json);
}

/** @type {(name: string, calibration: Calibration) => void} */
let show = () => {};

/** @param {CalibrationItem} item */
export function saveCalibration(item) {
  try {
    const list = storedList().filter((s) => s.name !== item.name);
    list.unshift({ name: item.name, savedAt: new Date().toISOString(), json: wasm.calibrationToJson(item.calibration) });
    localStorage.setItem(STORAGE_KEY, JSON.stringify(list.slice(0, STORAGE_LIMIT)));
  } catch (error) {
    setStatus(`Not saved in this browser: ${messageOf(error)}`);
  }
  renderSaved();
}

export function renderSaved() {
  const list = $("saved-list");
  clear(list);
  const stored = storedList();
  if (stored.length === 0) list.append(el("li", { class: "hint", text: "None yet." }));
  for (const entry of stored) {
    const when = entry.savedAt.replace("T", " ").slice(0, 16);
    const button = el("button", { type: "button", text: "Show", "aria-label": `Show ${entry.name}` });
    button.addEventListener("click", () => {
      try {
        show(entry.name, wasm.calibrationFromJson(entry.json));
      } catch (error) {
        setStatus(`Stored calibration unreadable: ${messageOf(error)}`);
      }
    });
    list.append(el("li", {}, el("span", { text: `${entry.name} · ${when}` }), button));
  }
}

/**
 * Wires the list; `onShow` puts a stored calibration on the page.
 * @param {(name: string, calibration: Calibration) => void} onShow
 */
export function setupSaved(onShow) {
  show = onShow;
  $("saved-clear").addEventListener("click", () => {
    localStorage.removeItem(STORAGE_KEY);
    renderSaved();
  });
  renderSaved();
}
