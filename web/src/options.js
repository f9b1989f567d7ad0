// @ts-check
// The settings forms: detection and reading (the CLI's detect and read flags) and the solver, whose
// methods are the core's registry (`Method::ALL`, through `methods()`).

import * as wasm from "../pkg/accelcal_wasm.js";
import { el, inputEl, selectEl } from "./dom.js";
import { currentPlan, state } from "./state.js";

/** @typedef {import("./types.js").RawSessionOptions} RawSessionOptions */
/** @typedef {import("./types.js").ReadOptions} ReadOptions */
/** @typedef {import("./types.js").DetectOptions} DetectOptions */
/** @typedef {import("./types.js").AssignExtras} AssignExtras */
/** @typedef {import("./types.js").SolveOptions} SolveOptions */
/** @typedef {import("./types.js").MethodName} MethodName */
/** @typedef {import("./types.js").ModelName} ModelName */

/**
 * A number field: null when empty (the engine's default), NaN when not a number (the engine says so).
 * @param {string} id
 * @returns {number | null}
 */
function numberField(id) {
  const input = inputEl(id);
  const text = input.value.trim();
  if (text === "") return input.validity.badInput ? Number.NaN : null;
  return Number(text);
}

/** @type {Record<string, NonNullable<ReadOptions["delimiter"]>>} */
const DELIMITERS = { comma: "comma", tab: "tab", semicolon: "semicolon", whitespace: "whitespace" };

/** @returns {ReadOptions} */
export function readOptions() {
  const columnsText = inputEl("read-columns").value.trim();
  const label = inputEl("read-label").value.trim();
  const temperatureColumn = inputEl("read-temperature-column").value.trim();
  const delimiter = DELIMITERS[selectEl("read-delimiter").value] || null;
  return {
    columns: columnsText || null,
    rateHz: numberField("read-rate"),
    delimiter,
    label: label || null,
    temperatureColumn: temperatureColumn || null,
  };
}

/**
 * Where the shown data's temperatures come from, in words: the log's column (found by name or named in
 * Detection), a plateau table's temperature_c, or none.
 * @param {import("./types.js").Dataset | null} dataset
 * @returns {string}
 */
export function temperatureNote(dataset) {
  if (!dataset) return "";
  const header = dataset.raw ? dataset.raw.header : null;
  if (header && header.temperature) {
    const how = inputEl("read-temperature-column").value.trim() ? "as named" : "found by name";
    return `Temperature: column ${header.temperature} (${how}), averaged per plateau.`;
  }
  const carried = dataset.plateaus.filter((p) => typeof p.temperatureC === "number").length;
  if (!dataset.raw && carried > 0) {
    return `Temperature: the table's temperature_c on ${carried} of ${dataset.plateaus.length} plateaus.`;
  }
  return "Temperature: no column found (a thermal fit needs one: name it in Detection's Temperature column).";
}

/**
 * The options of a raw-log session. Max error and max tilt go only to an engine that takes them.
 * @param {boolean} [auto]  Plan "auto" (the default when the plan selector says so).
 * @returns {RawSessionOptions}
 */
export function sessionOptions(auto = state.autoPlan) {
  /** @type {DetectOptions & AssignExtras} */
  const detect = {
    band: numberField("detect-band"),
    minDurationS: numberField("detect-min-duration"),
    settleS: numberField("detect-settle"),
    noise: numberField("detect-noise"),
  };
  if (state.assignOptions) {
    detect.maxErrorG = numberField("assign-max-error");
    detect.maxTiltDeg = numberField("assign-max-tilt");
  }
  // Plan "auto": the core recognises the plan among the centrifuge plan last chosen, tumble6 and free.
  const plan = auto && state.lastCentrifuge ? state.lastCentrifuge : currentPlan();
  return { plan, recognise: auto, read: readOptions(), detect };
}

/**
 * Whether this engine's session takes maxErrorG and maxTiltDeg. The probe gives invalid values: an engine
 * that takes them refuses them naming them, one that does not refuses the unknown members instead.
 * @param {(options: RawSessionOptions) => { free(): void }} open
 * @returns {boolean}
 */
export function probeAssignOptions(open) {
  /** @type {DetectOptions & AssignExtras} */
  const detect = { maxErrorG: -1, maxTiltDeg: -1 };
  try {
    open({ plan: currentPlan(), detect }).free();
    return false;
  } catch (error) {
    return /max.?error|max.?tilt|tilt/i.test(error instanceof Error ? error.message : String(error));
  }
}

/**
 * Output rails "LOW,HIGH", or null when empty; a malformed pair is an error naming the field.
 * @returns {[number, number] | null}
 */
function rails() {
  const text = inputEl("solve-rails").value.trim();
  if (text === "") return null;
  const parts = text.split(/[\s,;]+/).filter((p) => p.length > 0).map(Number);
  if (parts.length !== 2 || !parts.every(Number.isFinite)) {
    throw new Error(`rails: expected LOW,HIGH (two numbers), got ${JSON.stringify(text)}`);
  }
  return [parts[0], parts[1]];
}

/** The solver selector's options: every method of the core, named and described by it; lsq first. */
export function setupMethods() {
  const select = selectEl("solve-method");
  select.replaceChildren(...wasm.methods().map((m) => el("option", { value: m.name, text: `${m.name}: ${m.description}` })));
  select.value = "lsq";
}

/** @returns {MethodName} */
function method() {
  const value = selectEl("solve-method").value;
  const known = wasm.methods().find((m) => m.name === value);
  return known ? known.name : "lsq";
}

/**
 * The model asked for; undefined is "auto" (the engine's default: it fits both and chooses).
 * @returns {ModelName | undefined}
 */
export function model() {
  const value = selectEl("solve-model").value;
  return value === "quadratic" || value === "linear" ? value : undefined;
}

/**
 * @param {string} source
 * @returns {SolveOptions}
 */
export function solveOptions(source) {
  const chosen = model();
  return {
    method: method(),
    ...(chosen ? { model: chosen } : {}),
    outputUnit: inputEl("solve-unit").value.trim() || "V",
    source,
    rails: rails(),
    outlierThreshold: numberField("solve-outlier"),
    thermal: inputEl("solve-thermal").checked,
    referenceTemperature: numberField("solve-reference-temperature"),
  };
}
