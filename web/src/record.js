// @ts-check
// The core's calibration record for the page: the files as the core takes them (plan, plateaus, the
// session's findings), one call for one file or a joint fit, and what the page keeps of the result.
// Nothing is assembled here: the record, its budget and its JSON are the core's.

import * as wasm from "../pkg/accelcal_wasm.js";

/** @typedef {import("../pkg/accelcal_wasm.js").CalibrationRecord} CalibrationRecord */
/** @typedef {import("../pkg/accelcal_wasm.js").DataSet} DataSet */

/**
 * A data set as the core's record takes it.
 * @param {string} name
 * @param {import("./types.js").Dataset} dataset
 * @returns {DataSet}
 */
export function dataSetOf(name, dataset) {
  const raw = dataset.raw;
  return {
    name,
    plan: dataset.plan,
    plateaus: dataset.plateaus,
    findings: raw ? raw.findings : [],
    planReason: raw && raw.planChoice ? raw.planChoice.reason : dataset.planReason || null,
  };
}

/**
 * The record of one data set or several (a joint fit), as the CLI's `calibrate` makes it.
 * @param {DataSet[]} dataSets
 * @param {import("./types.js").SolveOptions} options
 * @returns {CalibrationRecord}
 */
export function calibrateRecord(dataSets, options) {
  // Counted for the E2E, which checks one fit per change of input (none for an export or a view).
  const counted = /** @type {{ accelcalFits?: number }} */ (/** @type {unknown} */ (window));
  counted.accelcalFits = (counted.accelcalFits || 0) + 1;
  return wasm.calibrateRecord(dataSets, options, {});
}

/**
 * What the page keeps of a record's version 2 JSON: what the ± covers, the budget's notes and rows.
 * @param {CalibrationRecord} record
 * @returns {import("./types.js").BudgetInfo}
 */
export function budgetInfo(record) {
  const u = record.plan.rigUncertainty;
  const stated = Boolean(u) && Object.values(u || {}).some((v) => typeof v === "number");
  const parsed = /** @type {import("./types.js").BudgetRecord} */ (JSON.parse(record.calibrationJson));
  return { json: record.calibrationJson, scope: record.scope, notes: record.notes, stated, record: parsed };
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
