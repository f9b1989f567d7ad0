// @ts-check
// Reading each kind of file into its entry: plan TOML, calibration JSON (accelcal's or imucal's), plateau
// tables, and raw logs through the worker. Each function fills the entry and says what it read; the
// controller decides what is shown next.

import * as wasm from "../pkg/accelcal_wasm.js";
import { messageOf, setStatus } from "./dom.js";
import { fileMeta, renderEntry } from "./files.js";
import { formatBytes } from "./format.js";
import { CANCELLED, cancelJob, runJob } from "./jobs.js";
import { sessionOptions } from "./options.js";
import { planError, showPlan } from "./plan-editor.js";
import { storedBudget } from "./record.js";
import { addCalibration, currentPlan, removeCalibrations, state } from "./state.js";
import { guessUnit, unitOfRaw } from "./units.js";
import { rereadNote } from "./views/detection.js";

/** @typedef {import("./types.js").FileEntry} FileEntry */

const PLATEAU_TABLE_LIMIT = 32 * 1024 * 1024;

/**
 * A plan file: its plan becomes the plan panel's.
 * @param {FileEntry} entry
 */
export async function readPlanFile(entry) {
  const plan = wasm.planFromToml(await entry.file.text());
  entry.plan = plan;
  entry.status = "ready";
  state.autoPlan = false;
  showPlan(plan);
  planError("");
  fileMeta(entry, `plan ${plan.name} (${plan.positions.length} positions)`);
  renderEntry(entry);
}

/**
 * A calibration file (accelcal's JSON, else imucal's on the current plan): a new calibration.
 * @param {FileEntry} entry
 */
export async function readCalibrationFile(entry) {
  if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("a calibration file this large is not a calibration");
  const text = await entry.file.text();
  let calibration;
  try {
    calibration = wasm.calibrationFromJson(text);
  } catch (first) {
    try {
      calibration = wasm.imucalFromJson(text, currentPlan());
    } catch (second) {
      throw new Error(`not a calibration JSON (${messageOf(first)}) nor an imucal JSON (${messageOf(second)})`);
    }
  }
  entry.status = "ready";
  fileMeta(entry, `calibration (${calibration.method}, unit ${calibration.outputUnit})`);
  const item = addCalibration(calibration, null, entry.name, "loaded", entry.id);
  item.budget = storedBudget(text);
  entry.calibrationId = item.id;
}

/**
 * @param {string} head  The first bytes of the file as text.
 * @returns {boolean}
 */
function looksLikePlateauTable(head) {
  const firstLine = head.split(/\r?\n/).find((line) => line.trim().length > 0 && !line.startsWith("#")) || "";
  const lower = firstLine.toLowerCase();
  return lower.includes("position") && (lower.includes("set_g") || lower.includes("setg"));
}

/**
 * A data file that is a plateau table is read on the current plan; false when it is not one (a log).
 * @param {FileEntry} entry
 * @returns {Promise<boolean>}
 */
export async function readPlateauTable(entry) {
  const head = new TextDecoder().decode(await entry.file.slice(0, 4096).arrayBuffer());
  if (!looksLikePlateauTable(head)) return false;
  if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("too large for a plateau table");
  const plan = currentPlan();
  const plateaus = wasm.readPlateauCsv(new Uint8Array(await entry.file.arrayBuffer()), plan);
  entry.status = "ready";
  entry.dataset = { name: entry.name, plan, plateaus, raw: null, file: null, entryId: entry.id };
  if (!entry.unit || !entry.unit.edited) entry.unit = guessUnit([], null, plateaus);
  fileMeta(entry, `plateau table, ${plateaus.length} plateaus`);
  return true;
}

/**
 * Reads a raw log in the worker with the current plan and settings; the entry shows the progress.
 * A failure is thrown (the caller marks the entry). `again`: a re-read for new settings or a new plan,
 * which the Detection view announces with its own progress bar (the first pass keeps no samples).
 * @param {FileEntry} entry
 * @param {boolean} [again]
 * @returns {Promise<boolean>}  True when the entry is ready or cancelled, false when it left the list.
 */
export async function readLog(entry, again = false) {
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
    if (!state.files.includes(entry)) return false;
    if (messageOf(error) === CANCELLED) {
      entry.status = "cancelled";
      entry.dataset = null;
      removeCalibrations((c) => c.entryId === entry.id);
      fileMeta(entry, "cancelled");
      setStatus(`Cancelled reading ${entry.name}.`);
      return true;
    }
    throw error;
  }
  entry.job = null;
  if (!state.files.includes(entry)) return false;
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
  return true;
}
