// @ts-check
// The Results view: biases, fit summary, K, K2 and the solver's warnings for the shown calibration.

import { $, clear, el, tableEl } from "../dom.js";
import { AXES, num, uncertaintyText } from "../format.js";
import { activeItem, state } from "../state.js";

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
  for (const w of (item.solution && item.solution.warnings) || []) warnings.append(el("li", { text: w }));
}
