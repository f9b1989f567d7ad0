// @ts-check
// The plan panel: presets, the rig, the element positions and the positions with their steps.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, clear, el, inputEl, messageOf, selectEl } from "./dom.js";
import { AXES, safeFileStem } from "./format.js";
import { state } from "./state.js";
import { download } from "./download.js";

/** @typedef {import("./types.js").Plan} Plan */
/** @typedef {import("./types.js").Position} Position */
/** @typedef {import("../pkg/accelcal_wasm.js").Vec3} Vec3 */

const SIGNED_AXES = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/** The `[rig.uncertainty]` keys: editor field, plan key, whether only a centrifuge takes it. */
const TOLERANCES = /** @type {const} */ ([
  ["tol-radius", "radiusM", true],
  ["tol-positions", "elementPositionsM", true],
  ["tol-rate", "rateRel", true],
  ["tol-alignment", "alignmentDeg", false],
  ["tol-gravity", "gravityRel", false],
]);

/**
 * The editor's rig tolerances; an empty field is not stated, none stated gives null.
 * @returns {import("./types.js").Plan["rigUncertainty"]}
 */
function readTolerances() {
  /** @type {Record<string, number>} */
  const stated = {};
  for (const [id, key] of TOLERANCES) {
    const input = inputEl(id);
    if (!input.disabled && input.value.trim() !== "") stated[key] = numberOf(input.value);
  }
  return Object.keys(stated).length > 0 ? stated : null;
}

/** @type {() => void} */
let planChanged = () => {};

/**
 * @param {string} text
 * @returns {number}
 */
function numberOf(text) {
  return text.trim() === "" ? Number.NaN : Number(text);
}

/**
 * The plan as the editor shows it (not yet validated).
 * @returns {Plan}
 */
export function readPlanFromEditor() {
  const kind = selectEl("rig-kind").value;
  const gravity = numberOf(inputEl("rig-gravity").value);
  /** @param {number} e @param {number} k */
  const at = (e, k) => numberOf(inputEl(`element-${e}-${k}`).value);
  /** @param {number} e @returns {Vec3} */
  const element = (e) => [at(e, 0), at(e, 1), at(e, 2)];
  /** @type {Plan["rig"]} */
  const rig = kind === "centrifuge"
    ? { kind, radiusM: numberOf(inputEl("rig-radius").value), gravityMS2: gravity,
      elementPositionsM: [element(0), element(1), element(2)] }
    : { kind: "gravityField", gravityMS2: gravity };
  /** @type {Position[]} */
  const positions = [];
  for (const row of $("position-rows").querySelectorAll("tr")) {
    const cells = /** @type {NodeListOf<HTMLInputElement | HTMLSelectElement>} */ (row.querySelectorAll("input, select"));
    const steps = cells[3].value.split(/[\s,;]+/).filter((s) => s.length > 0).map(Number);
    positions.push({
      label: cells[0].value,
      towardCentre: kind === "centrifuge" ? cells[1].value : null,
      up: cells[2].value,
      stepsG: steps,
    });
  }
  return {
    name: state.plan ? state.plan.name : "custom",
    description: state.plan ? state.plan.description : "",
    rig,
    positions,
    rigUncertainty: readTolerances(),
  };
}

/**
 * @param {string | null} value
 * @param {string} label
 * @param {boolean} allowNone
 * @returns {HTMLSelectElement}
 */
function axisSelect(value, label, allowNone) {
  const select = el("select", { "aria-label": label });
  if (allowNone) select.append(el("option", { value: "", text: "–" }));
  for (const axis of SIGNED_AXES) select.append(el("option", { value: axis, text: axis }));
  select.value = value || "";
  return select;
}

/**
 * @param {Position} position
 * @param {number} index
 * @param {boolean} centrifuge
 * @returns {HTMLTableRowElement}
 */
function positionRow(position, index, centrifuge) {
  const label = el("input", { type: "text", value: position.label, "aria-label": `Position ${index + 1} label` });
  const toward = axisSelect(position.towardCentre, `Position ${index + 1} axis toward the centre`, true);
  toward.disabled = !centrifuge;
  const up = axisSelect(position.up, `Position ${index + 1} axis up`, false);
  const steps = el("input", {
    type: "text", value: position.stepsG.join(", "), "aria-label": `Position ${index + 1} steps in g`,
  });
  return el("tr", {}, el("td", {}, label), el("td", {}, toward), el("td", {}, up), el("td", {}, steps));
}

/**
 * Shows a plan in the editor and makes it the current one.
 * @param {Plan} plan
 */
export function showPlan(plan) {
  state.plan = plan;
  if (plan.rig.kind === "centrifuge") state.lastCentrifuge = plan;
  $("plan-description").textContent = `${plan.name}: ${plan.description}`;
  const rig = plan.rig;
  const centrifuge = rig.kind === "centrifuge";
  selectEl("rig-kind").value = rig.kind;
  inputEl("rig-gravity").value = String(rig.gravityMS2);
  const radius = inputEl("rig-radius");
  radius.value = rig.kind === "centrifuge" ? String(rig.radiusM) : "";
  radius.disabled = !centrifuge;
  const elements = $("element-rows");
  clear(elements);
  for (let e = 0; e < 3; e++) {
    const row = el("tr", {}, el("th", { scope: "row", text: AXES[e] }));
    for (let k = 0; k < 3; k++) {
      const value = rig.kind === "centrifuge" ? rig.elementPositionsM[e][k] : 0;
      row.append(el("td", {}, el("input", {
        id: `element-${e}-${k}`, type: "number", step: "any", value: String(value),
        "aria-label": `Element ${AXES[e]} position ${AXES[k]} (m)`, disabled: !centrifuge,
      })));
    }
    elements.append(row);
  }
  const rows = $("position-rows");
  clear(rows);
  plan.positions.forEach((p, i) => rows.append(positionRow(p, i, centrifuge)));
  $("position-count").textContent = String(plan.positions.length);
  const tolerances = plan.rigUncertainty || {};
  for (const [id, key, centrifugeOnly] of TOLERANCES) {
    const input = inputEl(id);
    const value = tolerances[key];
    input.value = typeof value === "number" ? String(value) : "";
    input.disabled = centrifugeOnly && !centrifuge;
  }
  const preset = selectEl("plan-preset");
  preset.value = state.autoPlan ? "auto"
    : [...preset.options].some((o) => o.value === plan.name) ? plan.name : "";
}

/** @param {string} message */
export function planError(message) {
  const node = $("plan-error");
  node.hidden = !message;
  node.textContent = message;
}

function applyPlanFromEditor() {
  try {
    const plan = wasm.validatePlan(readPlanFromEditor());
    state.autoPlan = false;
    showPlan(plan);
    planError("");
    planChanged();
  } catch (error) {
    planError(messageOf(error));
  }
}

/**
 * Fills the preset list and wires the editor; `onChange` runs after a plan is applied.
 * @param {() => void} onChange
 */
export function setupPlanPanel(onChange) {
  planChanged = onChange;
  const preset = selectEl("plan-preset");
  preset.append(el("option", { value: "auto", text: "auto: recognised from each log" }));
  for (const name of wasm.planPresetNames()) preset.append(el("option", { value: name, text: name }));
  preset.append(el("option", { value: "", text: "(edited)" }));
  preset.addEventListener("change", () => {
    if (!preset.value) return;
    state.autoPlan = preset.value === "auto";
    // "auto" shows the centrifuge plan last chosen: the candidate for accelerated logs.
    showPlan(state.autoPlan ? state.lastCentrifuge || wasm.planPreset("centrifuge12") : wasm.planPreset(preset.value));
    planError("");
    planChanged();
  });
  selectEl("rig-kind").addEventListener("change", () => {
    const kind = selectEl("rig-kind").value;
    const base = wasm.planPreset(kind === "centrifuge" ? "centrifuge12" : "tumble6");
    showPlan({ ...base, name: "custom" });
  });
  $("plan-apply").addEventListener("click", applyPlanFromEditor);
  $("position-add").addEventListener("click", () => {
    const rows = $("position-rows");
    const count = rows.querySelectorAll("tr").length;
    const centrifuge = selectEl("rig-kind").value === "centrifuge";
    rows.append(positionRow({ label: String(count + 1), towardCentre: centrifuge ? "+X" : null, up: "+Z",
      stepsG: centrifuge ? [0, 10, 20, 30] : [0] }, count, centrifuge));
    $("position-count").textContent = String(count + 1);
  });
  $("position-remove").addEventListener("click", () => {
    const rows = $("position-rows");
    if (rows.lastElementChild) rows.lastElementChild.remove();
    $("position-count").textContent = String(rows.querySelectorAll("tr").length);
  });
  $("plan-export").addEventListener("click", () => {
    try {
      const plan = wasm.validatePlan(readPlanFromEditor());
      download(`${safeFileStem(plan.name)}.toml`, wasm.planToToml(plan), "application/toml");
    } catch (error) {
      planError(messageOf(error));
    }
  });
  showPlan(wasm.planPreset("centrifuge12"));
}
