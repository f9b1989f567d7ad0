// @ts-check
// The Results view: biases, fit summary, K, K2 and the solver's warnings for the shown calibration.

import * as wasm from "../../pkg/accelcal_wasm.js";
import { $, clear, el, messageOf, svgImage, tableEl } from "../dom.js";
import { AXES, num, short } from "../format.js";
import { figures } from "../figures.js";
import { temperatureNote } from "../options.js";
import { activeItem, state } from "../state.js";

/** @typedef {import("../types.js").Calibration} Calibration */
/** @typedef {import("../../pkg/accelcal_wasm.js").FitSummary} FitSummary */
/** @typedef {import("../../pkg/accelcal_wasm.js").ParameterRow} ParameterRow */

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

/** The budget's sources, in the JSON's names, with their headings. */
const SOURCES = /** @type {const} */ ([
  ["noise", "noise"], ["radius", "radius"], ["element_positions", "element positions"], ["rate", "rate"],
  ["alignment", "alignment"], ["gravity", "gravity"], ["closed_form_bias", "closed-form bias"],
]);

/**
 * A parameter's entry of a model-shaped value by its name (U0x, k_yx, K2z); undefined when unknown.
 * @param {{ bias: number[], matrix: number[][], secondOrder?: number[] | null, second_order?: number[] | null } | null | undefined} m
 * @param {string} name
 * @returns {number | undefined}
 */
function entry(m, name) {
  if (!m) return undefined;
  const axis = (/** @type {string} */ a) => AXES.indexOf(/** @type {"x" | "y" | "z"} */ (a));
  let match = /^U0([xyz])$/.exec(name);
  if (match) return m.bias[axis(match[1])];
  match = /^k_([xyz])([xyz])$/.exec(name);
  if (match) return m.matrix[axis(match[2])][axis(match[1])];
  match = /^(?:K2|k2_)([xyz])$/.exec(name);
  const second = m.secondOrder || m.second_order;
  if (match && second) return second[axis(match[1])];
  return undefined;
}

/**
 * What the ± covers, said next to the numbers (issue 9: never a bare ±).
 * @param {import("../types.js").CalibrationItem} item
 * @returns {string}
 */
function scopeText(item) {
  const b = item.budget;
  if (!b) return "± : the standard uncertainty stored with this calibration; what it covers is not known here.";
  if (!b.stated) return `± (k = 1) covers ${b.scope}.`;
  const k = b.record.coverage_factor || 2;
  return `± is the combined standard uncertainty u (k = 1), ${b.scope}. The expanded uncertainties U `
    + `(k = ${k}) and each source's share are in the budget below.`;
}

/**
 * The budget table: value, u, U and each source's standard uncertainty per parameter, in the core's
 * parameter order.
 * @param {import("../types.js").CalibrationItem} item
 * @param {ParameterRow[]} order
 */
function renderBudget(item, order) {
  const table = tableEl("budget-table");
  clear(table);
  const notes = $("budget-notes");
  clear(notes);
  const b = item.budget;
  const position = (/** @type {string} */ name) => {
    const index = order.findIndex((r) => r.name === name);
    return index < 0 ? order.length : index;
  };
  const rows = [...(b && b.stated ? b.record.uncertainty_budget || [] : [])]
    .sort((a, z) => position(a.parameter) - position(z.parameter));
  $("budget-wrap").hidden = rows.length === 0;
  if (!b || rows.length === 0) return;
  for (const line of b.notes) notes.append(el("li", { class: "hint", text: `note: ${line}` }));
  const c = item.calibration;
  const k = b.record.coverage_factor || 2;
  const sources = SOURCES.filter(([key]) => rows.some((r) => typeof r[key] === "number"));
  table.append(el("caption", { text: `Uncertainty budget (${c.outputUnit}, ${c.outputUnit}/g): each source's `
    + `standard uncertainty (k = 1), the combined u and the expanded U = ${k}u` }));
  table.append(el("tr", {}, ...["parameter", "value", "u (k = 1)", `U (k = ${k})`, ...sources.map(([, h]) => h)]
    .map((h) => el("th", { scope: "col", text: h }))));
  for (const row of rows) {
    const name = row.parameter;
    const shown = order.find((r) => r.name === name);
    const tr = el("tr", { "data-budget": name }, el("th", { scope: "row", text: name }),
      el("td", { text: shown ? shown.valueText : num(entry(c.model, name)) }),
      el("td", { "data-u": name, "data-full": entry(c.uncertainty, name), text: num(entry(c.uncertainty, name), 2) }),
      el("td", { "data-expanded": name, "data-full": entry(b.record.expanded, name),
        text: num(entry(b.record.expanded, name), 2) }));
    for (const [key] of sources) {
      const value = row[key];
      const known = typeof value === "number";
      tr.append(el("td", { "data-source": key, "data-full": known ? value : null, text: known ? num(value, 2) : "–" }));
    }
    table.append(tr);
  }
}

/**
 * A table of parameters as the core lists them (the paper's order, its names and digits, as the CLI
 * prints them): parameter, value ± standard uncertainty, unit.
 * @param {string} id
 * @param {string} caption
 * @param {ParameterRow[]} rows
 */
function parameterTable(id, caption, rows) {
  const table = tableEl(id);
  clear(table);
  if (rows.length === 0) return;
  table.append(el("caption", { text: caption }));
  table.append(el("tr", {}, ...["parameter", "value ± u (k = 1)", "unit"].map((h) => el("th", { scope: "col", text: h }))));
  for (const row of rows) {
    // The core writes "—" for an uncertainty that is not known (or a parameter the gauge fixes).
    const text = row.sigmaText === "—" ? row.valueText : `${row.valueText} ± ${row.sigmaText}`;
    table.append(el("tr", { "data-row": row.group }, el("th", { scope: "row", text: row.name }),
      el("td", { "data-param": row.name, "data-value": String(row.value), text }),
      el("td", { class: "unit", text: row.unit })));
  }
}

/**
 * The gravity directions of the plateaus on equal-area discs (the core's orientation plot, as in the
 * CLI's report), for a calibration on a gravity-field plan (tumble6, free); nothing for a centrifuge.
 * @param {import("../types.js").CalibrationItem} item
 */
function renderOrientation(item) {
  let host = document.getElementById("orientation-figure");
  if (!host) {
    host = el("div", { id: "orientation-figure", class: "plots" });
    $("warnings").before(host);
  }
  clear(host);
  // The list's orientation figure of the shown calibration (the CLI's report has the same).
  for (const figure of item === activeItem() ? figures(["orientation"]) : []) {
    if (figure.svg === null) {
      host.append(el("p", { class: "error", text: `${figure.caption}: ${figure.error || ""}` }));
    } else {
      host.append(el("figure", { "data-plot": figure.id }, svgImage(figure.svg, figure.caption),
        el("figcaption", { text: figure.caption })));
    }
  }
  host.hidden = host.childElementCount === 0;
}

/**
 * The thermal model of the shown calibration (its JSON's "thermal"): T_ref, the calibrated range, each
 * group's degree and the temperature coefficients (degree ≥ 1) with their standard uncertainties.
 * @param {import("../types.js").CalibrationItem} item
 */
function renderThermal(item) {
  const thermal = item.budget ? item.budget.record.thermal : undefined;
  $("thermal-results").hidden = !thermal;
  const table = tableEl("thermal-table");
  clear(table);
  if (!thermal) return;
  const degrees = Object.entries(thermal.degrees).map(([group, degree]) => `${group} ${degree}`).join(", ");
  $("thermal-summary").textContent = `T_ref ${short(thermal.reference_c)} °C; calibrated from `
    + `${short(thermal.range_c[0])} to ${short(thermal.range_c[1])} °C (${thermal.temperatures_c.length} `
    + `temperatures); degree of each group: ${degrees}; ${thermal.adequate ? "passes" : "fails"} its χ² test. `
    + "Compensation follows each sample's temperature; outside the range it is not covered."
    + (thermal.uncertainty ? ` Each u is a standard uncertainty (k = 1): ${thermal.uncertainty}.` : "");
  const terms = thermal.channels.flatMap((c) => c.terms).filter((t) => t.degree > 0);
  const unit = item.calibration.outputUnit;
  table.append(el("caption", { text: terms.length > 0
    ? `Temperature coefficients: parameter(T) = Σ c_d (T − T_ref)^d (${unit}/°C^d, ${unit}/g/°C^d)`
    : "No parameter moves with temperature beyond the noise: every degree is 0" }));
  if (terms.length === 0) return;
  table.append(el("tr", {}, ...["parameter", "degree d", "c_d ± u (k = 1)", "u by source"]
    .map((h) => el("th", { scope: "col", text: h }))));
  for (const t of terms) {
    const shares = Object.entries(t.u_by_source || {})
      .sort(([a], [b]) => Number(b === "noise") - Number(a === "noise"))
      .map(([source, u]) => `${source.replace("_", " ")} ${num(u, 2)}`);
    table.append(el("tr", {}, el("th", { scope: "row", text: t.parameter }), el("td", { text: String(t.degree) }),
      el("td", { "data-thermal": `${t.parameter}:${t.degree}`, "data-full": t.value,
        text: `${num(t.value, 5)} ± ${num(t.u, 2)}` }),
      el("td", { "data-thermal-sources": `${t.parameter}:${t.degree}`, text: shares.join(", ") || "–" })));
  }
}

export function renderResults() {
  $("temperature-found").textContent = temperatureNote(state.dataset);
  const item = activeItem();
  const error = $("results-error");
  error.hidden = item !== null || !(state.solveError || state.datasetError);
  error.textContent = item ? "" : (state.solveError || state.datasetError || "");
  $("results-empty").hidden = Boolean(item) || !error.hidden;
  $("results").hidden = !item;
  if (!item) return;
  const c = item.calibration;
  const unit = c.outputUnit;
  $("results-source").textContent = `${item.name} — method ${c.method}, plan ${c.plan.name}, `
    + `g = ${c.gravityMS2} m/s², unit ${unit}, source ${c.source || "–"}`;

  $("uncertainty-scope").textContent = scopeText(item);
  const gauge = wasm.calibrationGauge(c);
  $("results-gauge").hidden = !gauge;
  $("results-gauge").textContent = gauge ? `Gauge: ${gauge}` : "";
  /** @type {ParameterRow[]} */
  let rows = [];
  try {
    rows = wasm.parameterRows(c);
  } catch (rowsError) {
    $("uncertainty-scope").textContent += ` Parameters: ${messageOf(rowsError)}`;
  }
  renderBudget(item, rows);
  renderThermal(item);
  parameterTable("bias-table", `Biases U0 (${unit})`, rows.filter((r) => r.group === "bias"));
  parameterTable("matrix-table", `Scale factors and cross-couplings K (${unit}/g); k_ij is the effect of input `
    + "axis i on output axis j", rows.filter((r) => r.group === "scale factor" || r.group === "cross-coupling"));
  const second = rows.filter((r) => r.group === "second order");
  $("k2-wrap").hidden = second.length === 0;
  parameterTable("k2-table", `Second-order terms K2 (${unit}/g²)`, second);
  renderOrientation(item);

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

  const warnings = $("warnings");
  clear(warnings);
  const stored = /** @type {Calibration & { warnings?: string[] }} */ (c).warnings || [];
  const all = [...((item.solution && item.solution.warnings) || []), ...stored, ...exclusions(c)];
  for (const w of new Set(all)) warnings.append(el("li", { text: w }));
}
