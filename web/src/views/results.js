// @ts-check
// The Results view: biases, fit summary, K, K2 and the solver's warnings for the shown calibration.

import { $, clear, el, tableEl } from "../dom.js";
import { AXES, num, uncertaintyText } from "../format.js";
import { activeItem, state } from "../state.js";

/** @typedef {import("../types.js").Calibration} Calibration */
/** @typedef {import("../../pkg/accelcal_wasm.js").FitSummary} FitSummary */

/**
 * What the engine records of a fit beyond the crate's TypeScript (model selection, misfit, exclusions);
 * every field is optional, so an engine without them shows the table as before.
 * @typedef {object} FitRecord
 * @property {boolean | null} [adequate]
 * @property {string | null} [uncertaintyBasis]
 * @property {{ criterion: string, linearChi2Dof: number | null, quadraticChi2Dof: number | null,
 *   chosen: string } | null} [modelSelection]
 * @property {{ plateau: number, position: number, setG: number, kind: string, reason: string }[]} [excluded]
 */

/**
 * @param {Calibration} c
 * @returns {[string, string][]}
 */
function fitRecordRows(c) {
  const fit = /** @type {FitSummary & FitRecord} */ (c.fit);
  /** @type {[string, string][]} */
  const rows = [];
  const kind = c.model.secondOrder ? "quadratic" : "linear";
  const selection = fit.modelSelection;
  rows.push(["model", selection
    ? `${kind}, chosen by ${selection.criterion} (χ²/dof linear ${num(selection.linearChi2Dof, 4)}, quadratic `
      + `${num(selection.quadraticChi2Dof, 4)})`
    : kind]);
  if (fit.adequate !== undefined) {
    rows.push(["model adequate", fit.adequate === true ? "yes: passes its χ² test"
      : fit.adequate === false ? "no: fails its χ² test (uncertainties scaled)" : "cannot be tested"]);
  }
  if (fit.uncertaintyBasis) rows.push(["uncertainties from", fit.uncertaintyBasis.replace(/[-_]/g, " ")]);
  if (fit.excluded) rows.push(["plateaus left out", String(fit.excluded.length)]);
  return rows;
}

/**
 * The fit's exclusions in words.
 * @param {Calibration} c
 * @returns {string[]}
 */
function exclusions(c) {
  const fit = /** @type {FitSummary & FitRecord} */ (c.fit);
  return (fit.excluded || []).map((e) => {
    const position = c.plan.positions[e.position];
    return `left out: position ${position ? position.label : e.position + 1} at ${e.setG} g (${e.kind}): ${e.reason}`;
  });
}

export function renderResults() {
  const item = activeItem();
  const error = $("results-error");
  error.hidden = item !== null || !(state.solveError || state.datasetError);
  error.textContent = item ? "" : (state.solveError || state.datasetError || "");
  $("results-empty").hidden = Boolean(item) || !error.hidden;
  $("results").hidden = !item;
  if (!item) return;
  const c = item.calibration;
  const u = c.uncertainty;
  const unit = c.outputUnit;
  $("results-source").textContent = `${item.name} — method ${c.method}, plan ${c.plan.name}, `
    + `g = ${c.gravityMS2} m/s², unit ${unit}, source ${c.source || "–"}`;

  const bias = tableEl("bias-table");
  clear(bias);
  bias.append(el("caption", { text: `Biases U0 (${unit})` }));
  bias.append(el("tr", {}, el("th", { scope: "col", text: "parameter" }), el("th", { scope: "col", text: "value" })));
  AXES.forEach((axis, i) => {
    bias.append(el("tr", {}, el("th", { scope: "row", text: `U0${axis}` }),
      el("td", { "data-param": `U0${axis}`, text: `${num(c.model.bias[i])}${uncertaintyText(u && u.bias[i])}` })));
  });

  const fit = tableEl("fit-table");
  clear(fit);
  fit.append(el("caption", { text: "Fit" }));
  const fitRows = [
    ["residual RMS", `${num(c.fit.residualRms, 4)} ${unit}`],
    ["χ²/dof", c.fit.chi2Dof === null ? "–" : num(c.fit.chi2Dof, 4)],
    ["condition number", num(c.fit.condition, 4)],
    ["plateaus used", String(c.fit.plateaus)],
    ...fitRecordRows(c),
  ];
  for (const [name, value] of fitRows) {
    fit.append(el("tr", {}, el("th", { scope: "row", text: name }), el("td", { "data-fit": name, text: value })));
  }

  const matrix = tableEl("matrix-table");
  clear(matrix);
  matrix.append(el("caption", { text: `Scale factors and cross-couplings K (${unit}/g); row = output, column = input` }));
  matrix.append(el("tr", {}, el("th", { scope: "col", text: "output \\ input" }),
    ...AXES.map((a) => el("th", { scope: "col", text: a }))));
  AXES.forEach((out, row) => {
    const tr = el("tr", {}, el("th", { scope: "row", text: out }));
    AXES.forEach((input, col) => {
      const name = `k_${input}${out}`;
      tr.append(el("td", { "data-param": name, title: name },
        el("span", { class: "pname", text: `${name} = ` }),
        `${num(c.model.matrix[row][col])}${uncertaintyText(u && u.matrix[row][col])}`));
    });
    matrix.append(tr);
  });

  const k2 = tableEl("k2-table");
  clear(k2);
  const second = c.model.secondOrder;
  $("k2-wrap").hidden = !second;
  if (second) {
    k2.append(el("caption", { text: `Second-order K2 (${unit}/g²)` }));
    const sigmas = u ? u.secondOrder : null;
    AXES.forEach((axis, i) => {
      k2.append(el("tr", {}, el("th", { scope: "row", text: `K2${axis}` }),
        el("td", { "data-param": `K2${axis}`, text: `${num(second[i])}${uncertaintyText(sigmas && sigmas[i])}` })));
    });
  }
  const warnings = $("warnings");
  clear(warnings);
  const stored = /** @type {Calibration & { warnings?: string[] }} */ (c).warnings || [];
  const all = [...((item.solution && item.solution.warnings) || []), ...stored, ...exclusions(c)];
  for (const w of new Set(all)) warnings.append(el("li", { text: w }));
}
