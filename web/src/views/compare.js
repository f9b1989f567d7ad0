// @ts-check
// The Compare view: every chosen calibration evaluated on one plateau table (the paper's Table 4, from
// comparison.js); one that cannot be evaluated on this data shows its error in its own column.

import { $, clear, el, svgImage, tableEl } from "../dom.js";
import { AXES, num, short } from "../format.js";
import { comparable, evaluateEach } from "../comparison.js";
import { comparisonFigure } from "../figures.js";
import { actions, compareItems, comparisonBasis, state } from "../state.js";
import { isShown } from "../tabs.js";

export function renderCompare() {
  const choices = $("compare-choices");
  clear(choices);
  for (const item of state.calibrations) {
    const box = el("input", { type: "checkbox", id: `compare-${item.id}` });
    box.checked = state.compareIds.has(item.id);
    box.addEventListener("change", () => actions.chooseCompared(item.id, box.checked));
    choices.append(el("li", {}, box, " ", el("label", { for: `compare-${item.id}`, text: item.name })));
  }
  const table = tableEl("compare-table");
  clear(table);
  const summary = $("compare-summary");
  clear(summary);
  clear($("compare-plot"));
  state.compareBarsStale = true;
  const basis = comparisonBasis();
  const items = compareItems();
  $("compare-wrap").hidden = true;
  if (!basis || items.length === 0) {
    summary.append(el("p", { class: "hint", text: "Load or compute calibrations and a plateau table to compare." }));
    return;
  }
  const columns = evaluateEach(basis, items);
  const failed = columns.filter((c) => c.error).length;
  summary.append(el("p", { text: `Evaluated on the ${basis.plateaus.length} plateaus of ${basis.name}`
    + (failed > 0 ? `; ${failed} of ${columns.length} calibrations cannot be evaluated on them.` : ".") }));
  const reference = columns.find((c) => c.evaluation);
  const rows = reference && reference.evaluation ? reference.evaluation.rows : [];
  const head = el("tr", {}, el("th", { scope: "col", text: "position" }), el("th", { scope: "col", text: "set (g)" }),
    el("th", { scope: "col", text: "input on the active axis (g)" }));
  for (const column of columns) {
    head.append(el("th", { scope: "col", class: "wrap", text: `|error| (g): ${column.item.name}` }));
  }
  table.append(el("thead", {}, head));
  const body = el("tbody");
  if (!reference) {
    // Nothing evaluates: one row that carries every column's error.
    const tr = el("tr", {}, el("th", { scope: "row", colspan: "3", text: "cannot be evaluated" }));
    for (const column of columns) tr.append(el("td", { class: "error cell-error", text: column.error || "" }));
    body.append(tr);
  }
  rows.forEach((row, r) => {
    const active = row.activeAxis;
    const inputText = active === null
      ? row.input.map((v) => short(v)).join(", ")
      : `${AXES[active]}: ${short(row.input[active])}`;
    const tr = el("tr", {}, el("th", { scope: "row", text: row.label }), el("td", { text: short(row.setG) }),
      el("td", { text: inputText }));
    const values = columns.map((c) => (c.evaluation ? c.evaluation.rows[r].errors[0].absolute : Number.NaN));
    const best = Math.min(...values.filter(Number.isFinite));
    columns.forEach((column, i) => {
      if (column.error) {
        if (r === 0) {
          tr.append(el("td", { class: "error cell-error", rowspan: String(rows.length), "data-error": "true",
            text: `cannot be evaluated: ${column.error}` }));
        }
        return;
      }
      tr.append(el("td", { class: values[i] === best ? "best" : null, text: num(values[i], 5) }));
    });
    body.append(tr);
  });
  table.append(body);
  if (reference) {
    const foot = el("tfoot");
    for (const [key, label] of /** @type {const} */ ([["maxAbsolute", "max |error| (g), active axis"],
      ["rmsAbsolute", "RMS |error| (g), active axis"]])) {
      const tr = el("tr", {}, el("th", { scope: "row", colspan: "3", text: label }));
      for (const column of columns) {
        const s = column.evaluation ? column.evaluation.summaries[0] : null;
        tr.append(el("td", { text: s ? num(s[key], 5) : "–" }));
      }
      foot.append(tr);
    }
    table.append(foot);
  }
  $("compare-wrap").hidden = false;
  if (isShown("compare")) renderCompareBars();
}

/** The grouped-bar plot under the comparison table, drawn when the Compare tab is shown. */
export function renderCompareBars() {
  if (!state.compareBarsStale) return;
  state.compareBarsStale = false;
  const host = $("compare-plot");
  clear(host);
  const set = comparable();
  if (!set) return;
  const figure = comparisonFigure(set);
  if (figure.svg !== null) host.append(svgImage(figure.svg, figure.caption));
  else host.append(el("p", { class: "error", text: figure.error || "" }));
}
