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
import { unitOfRaw, unitOfTable } from "./units.js";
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
 * What a file is: the core's decision from its name and first bytes, as the CLI takes it. The entry's
 * kind follows it (plan, calibration JSON, or data).
 * @param {FileEntry} entry
 * @returns {Promise<import("../pkg/accelcal_wasm.js").Sniffed>}
 */
export async function sniffEntry(entry) {
  const head = new Uint8Array(await entry.file.slice(0, 64 * 1024).arrayBuffer());
  const sniffed = wasm.sniffInput(entry.name, head, undefined);
  entry.kind = sniffed.kind === "plan-toml" ? "plan"
    : sniffed.kind === "calibration-json" || sniffed.kind === "imucal-json" ? "json" : "data";
  return sniffed;
}

/**
 * A calibration file (accelcal's JSON, or imucal's on the current plan): a new calibration.
 * @param {FileEntry} entry
 * @param {import("../pkg/accelcal_wasm.js").Sniffed} sniffed
 */
export async function readCalibrationFile(entry, sniffed) {
  if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("a calibration file this large is not a calibration");
  const text = await entry.file.text();
  const calibration = sniffed.kind === "calibration-json" ? wasm.calibrationFromJson(text)
    : wasm.imucalFromJson(text, currentPlan());
  entry.status = "ready";
  fileMeta(entry, `${sniffed.description} (${calibration.method}, unit ${calibration.outputUnit})`);
  const item = addCalibration(calibration, null, entry.name, "loaded", entry.id);
  item.budget = storedBudget(text);
  entry.calibrationId = item.id;
}

/**
 * A plateau table: on plan "auto" under the plan its position labels name (as the CLI recognises it),
 * else on the current plan.
 * @param {FileEntry} entry
 */
export async function readPlateauTable(entry) {
  if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("too large for a plateau table");
  const bytes = new Uint8Array(await entry.file.arrayBuffer());
  const choice = entry.planMode === "auto" ? wasm.recognisePlateauTable(new TextDecoder().decode(bytes), currentPlan())
    : null;
  const plan = choice ? choice.plan : currentPlan();
  const plateaus = wasm.readPlateauCsv(bytes, plan);
  entry.status = "ready";
  entry.dataset = { name: entry.name, plan, plateaus, raw: null, file: null, entryId: entry.id,
    planReason: choice ? choice.reason : null };
  if (!entry.unit || !entry.unit.edited) entry.unit = unitOfTable(plan, plateaus);
  fileMeta(entry, `plateau table, ${plateaus.length} plateaus${choice ? `, plan ${plan.name} recognised` : ""}`);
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
