// @ts-check
// The Plots view: fit, residuals, raw and compensated time series, the comparison bars. Drawn when
// first needed (the Plots tab, an export), not with every result.

import * as wasm from "../../pkg/accelcal_wasm.js";
import { $, clear, el, messageOf, svgImage } from "../dom.js";
import { activeItem, plateausFor, state } from "../state.js";
import { comparable } from "./compare.js";
import { logViews } from "./log-views.js";

/** Draws the plots if anything changed since they were last drawn. */
export function ensurePlots() {
  if (state.plotsStale) {
    state.plotsStale = false;
    renderPlots();
  }
}

function renderPlots() {
  const host = $("plots");
  clear(host);
  state.plots = [];
  const item = activeItem();
  const plateaus = item ? plateausFor(item) : null;
  const empty = $("plots-empty");
  empty.hidden = Boolean(item && plateaus);
  const why = state.solveError || state.datasetError;
  empty.textContent = why ? `No plots: ${why}` : "Plots appear with a calibration.";
  empty.className = why ? "error" : "hint";
  if (!item || !plateaus) return;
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
  for (const [name, caption, make] of makers) {
    const figure = el("figure", { "data-plot": name });
    try {
      const svg = make();
      state.plots.push({ name, svg });
      figure.append(svgImage(svg, caption));
    } catch (error) {
      figure.append(el("p", { class: "error", text: `${caption}: ${messageOf(error)}` }));
    }
    figure.append(el("figcaption", { text: caption }));
    host.append(figure);
  }
}
