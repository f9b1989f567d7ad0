// @ts-check
// The Plots view: the shown calibration's figures (figures.js, the core's figure list), each with its
// caption. Drawn when first needed (the Plots tab,
// an export), not with every result.

import { $, clear, el, svgImage } from "../dom.js";
import { figures } from "../figures.js";
import { activeItem, plateausFor, state } from "../state.js";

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
  for (const figure of figures()) {
    const node = el("figure", { "data-plot": figure.id });
    if (figure.svg !== null) {
      state.plots.push({ name: figure.id, svg: figure.svg });
      node.append(svgImage(figure.svg, figure.caption));
    } else {
      node.append(el("p", { class: "error", text: `${figure.caption}: ${figure.error || ""}` }));
    }
    node.append(el("figcaption", { text: figure.caption }));
    host.append(node);
  }
}
