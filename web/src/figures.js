// @ts-check
// The figures of the shown calibration (fit, residuals, raw and compensated time series, orientation,
// reading uncertainty, comparison bars), each drawn by the core: the Plots view shows them and the
// Export view saves them.

import * as wasm from "../pkg/accelcal_wasm.js";
import { messageOf } from "./dom.js";
import { comparable } from "./comparison.js";
import { logViews } from "./log-views.js";
import { activeItem, plateausFor, state } from "./state.js";

/**
 * One figure: its SVG, or why it could not be drawn.
 * @typedef {{ name: string, caption: string, svg: string | null, error: string | null }} Figure
 */

/**
 * The figures of the shown calibration on its plateau table; none without one.
 * @returns {Figure[]}
 */
export function figures() {
  const item = activeItem();
  const plateaus = item ? plateausFor(item) : null;
  if (!item || !plateaus) return [];
  const plan = item.calibration.plan;
  const residuals = item.solution && item.plateaus ? item.solution.residuals : null;
  /** @type {[string, string, () => string][]} */
  const makers = [
    ["fit", "Output against input per axis, with the fit and its residuals",
      () => wasm.plotFit(plan, plateaus, item.calibration, residuals)],
    ["residuals", "Residual per plateau", () => wasm.plotResiduals(plan, plateaus, item.calibration, residuals)],
  ];
  const views = logViews(state.dataset ? state.dataset.raw : null);
  if (views && views.previewLength > 0) {
    makers.push(["time-series", "Raw and compensated time series (after the paper's Fig. 4)",
      () => wasm.plotTimeSeries(views, item.calibration)]);
  }
  if (item.calibration.plan.rig.kind === "gravityField") {
    makers.push(["orientation", "Gravity directions of the static plateaus on equal-area discs",
      () => {
        const svg = wasm.plotOrientation(item.calibration, plateaus);
        if (!svg) throw new Error("no plateau to draw");
        return svg;
      }]);
  }
  const budget = item.budget;
  if (budget) {
    makers.push(["reading-uncertainty", "Standard uncertainty of a compensated reading per axis over the input, "
      + "from the full covariance (extrapolation past the highest set point marked)",
    () => wasm.readingUncertaintySvg(budget.json, 720, 420)]);
  }
  const set = comparable();
  if (set) {
    makers.push(["errors", "Absolute error per input for every compared calibration (the paper's Table 4 as bars)",
      () => wasm.plotComparison(set.plan, set.plateaus, set.items.map((c) => c.calibration),
        set.items.map((c) => c.name))]);
  }
  return makers.map(([name, caption, make]) => {
    try {
      return { name, caption, svg: make(), error: null };
    } catch (error) {
      return { name, caption, svg: null, error: messageOf(error) };
    }
  });
}
