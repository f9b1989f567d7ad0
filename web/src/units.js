// @ts-check
// The output unit a file's numbers are in, as the core guesses it (`accelcal::raw::unit`, the CLI's
// and Python's default too): a raw log's guess comes in its result, a plateau table's from its means.

import * as wasm from "../pkg/accelcal_wasm.js";

/** @typedef {import("./types.js").RawResult} RawResult */
/** @typedef {import("./types.js").Plateau} Plateau */
/** @typedef {import("./types.js").UnitGuess} UnitGuess */
/** @typedef {import("../pkg/accelcal_wasm.js").Plan} Plan */

/**
 * The guess for a raw log's result.
 * @param {RawResult} result
 * @returns {UnitGuess}
 */
export function unitOfRaw(result) {
  return { value: result.unitGuess.unit, reason: result.unitGuess.reason, edited: false };
}

/**
 * The guess for a plateau table under its plan.
 * @param {Plan} plan
 * @param {Plateau[]} plateaus
 * @returns {UnitGuess}
 */
export function unitOfTable(plan, plateaus) {
  const guess = wasm.guessUnit(plan, plateaus);
  return { value: guess.unit, reason: guess.reason, edited: false };
}
