// @ts-check
// Calibrations compared on one plateau table (the paper's Table 4): each is evaluated on its own, so one
// that cannot be evaluated on this data carries its error and the others still compare.

import * as wasm from "../pkg/accelcal_wasm.js";
import { messageOf } from "./dom.js";
import { compareItems, comparisonBasis } from "./state.js";

/** @typedef {import("./types.js").CalibrationItem} CalibrationItem */
/** @typedef {import("./types.js").Evaluation} Evaluation */
/** @typedef {import("./types.js").Plan} Plan */
/** @typedef {import("./types.js").Plateau} Plateau */

/**
 * One column of the comparison.
 * @typedef {{ item: CalibrationItem, evaluation: Evaluation | null, error: string | null }} Column
 */

/**
 * Evaluates each calibration on the table by itself.
 * @param {{ plan: Plan, plateaus: Plateau[] }} basis
 * @param {CalibrationItem[]} items
 * @returns {Column[]}
 */
export function evaluateEach(basis, items) {
  return items.map((item) => {
    try {
      return { item, evaluation: wasm.evaluate(basis.plan, basis.plateaus, [item.calibration]), error: null };
    } catch (error) {
      return { item, evaluation: null, error: messageOf(error) };
    }
  });
}

/**
 * The chosen calibrations that can be evaluated on the comparison table, with that table.
 * @returns {{ plan: Plan, plateaus: Plateau[], items: CalibrationItem[] } | null}
 */
export function comparable() {
  const basis = comparisonBasis();
  if (!basis) return null;
  const items = evaluateEach(basis, compareItems()).filter((c) => c.evaluation).map((c) => c.item);
  return items.length > 0 ? { plan: basis.plan, plateaus: basis.plateaus, items } : null;
}
