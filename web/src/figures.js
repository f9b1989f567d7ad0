// @ts-check
// The figures of the shown calibration, from the core's one figure list (the same ids and captions as
// the CLI's HTML report and the certificate): the Plots view shows them and the Export view saves them.

import * as wasm from "../pkg/accelcal_wasm.js";
import { messageOf } from "./dom.js";
import { comparable } from "./comparison.js";
import { logViewsOrNone } from "./log-views.js";
import { activeItem, plateausFor, state } from "./state.js";

/** @typedef {import("../pkg/accelcal_wasm.js").Figure} Figure */

/**
 * What the core draws the shown calibration's figures and report from: the report options, the log's
 * views (the current log's) and the solver's residuals; null without a calibration.
 * @returns {{ options: import("./types.js").ReportOptions, views: wasm.LogViews,
 *   residuals: import("../pkg/accelcal_wasm.js").PlateauResidual[] | null } | null}
 */
export function figureInputs() {
  const item = activeItem();
  if (!item) return null;
  const plateaus = plateausFor(item) || [];
  const set = comparable();
  const dataset = state.dataset;
  return {
    options: {
      calibration: item.calibration,
      title: `Calibration: ${item.name}`,
      plateaus,
      warnings: (item.solution && item.solution.warnings) || [],
      files: dataset ? [dataset.name] : [],
      compare: set ? { plan: set.plan, plateaus: set.plateaus, calibrations: set.items.map((c) => c.calibration),
        names: set.items.map((c) => c.name) } : null,
      record: item.budget ? item.budget.json : null,
    },
    views: logViewsOrNone(dataset ? dataset.raw : null),
    residuals: item.solution && item.plateaus ? item.solution.residuals : null,
  };
}

/**
 * The figures of the shown calibration (none without one), or those of the ids in `only`.
 * @param {string[]} [only]
 * @returns {Figure[]}
 */
export function figures(only) {
  const inputs = figureInputs();
  if (!inputs) return [];
  try {
    return wasm.figures(inputs.options, inputs.views, inputs.residuals, only);
  } catch (error) {
    return [{ id: "figures", caption: "Figures", svg: null, error: messageOf(error) }];
  }
}

/**
 * The list's comparison figure (the paper's Table 4 as bars) of calibrations on one plateau table.
 * @param {{ plan: import("./types.js").Plan, plateaus: import("./types.js").Plateau[],
 *   items: import("./types.js").CalibrationItem[] }} set
 * @returns {Figure}
 */
export function comparisonFigure(set) {
  const compare = { plan: set.plan, plateaus: set.plateaus, calibrations: set.items.map((c) => c.calibration),
    names: set.items.map((c) => c.name) };
  try {
    const [figure] = wasm.figures({ calibration: set.items[0].calibration, compare }, logViewsOrNone(null), null,
      ["errors"]);
    if (figure) return figure;
    throw new Error("no comparison figure");
  } catch (error) {
    return { id: "errors", caption: "Comparison", svg: null, error: messageOf(error) };
  }
}
