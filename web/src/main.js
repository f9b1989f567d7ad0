// @ts-check
// The page's start: load the engine, wire the panels, open a permalink if the address has one.
//
// Logs are parsed in a worker (worker.js); plans, fits, plots and exports run here on the main thread
// from small inputs (plateau tables, calibrations). Every string from a user or a file is put in the page
// as text; plots are SVG made by the Rust side and shown through <img> from a blob: URL, so nothing in
// them can run.

import init, * as wasm from "../pkg/accelcal_wasm.js";
import { $, inputEl, messageOf, setStatus } from "./dom.js";
import { setupExample } from "./example.js";
import { setupExport } from "./exports.js";
import { setupFiles } from "./files.js";
import { probeAssignOptions } from "./options.js";
import { refresh, rerunDetection, resolveDataset, solveDataset, unitEdited } from "./pipeline.js";
import { setupPlanPanel } from "./plan-editor.js";
import { leaveReadonly, openPermalink } from "./share.js";
import { addCalibration, state } from "./state.js";
import { setupSaved } from "./storage.js";
import { setupTabs, showTab, whenShown } from "./tabs.js";
import { onCompareChoice, renderCompareBars } from "./views/compare.js";
import { setupHistory } from "./views/history.js";
import { ensurePlots } from "./views/plots.js";

/** Max error and max tilt are offered; an engine that does not take them yet says so. */
function setupAssignFields() {
  state.assignOptions = probeAssignOptions((options) => new wasm.RawSession(options));
  for (const id of ["assign-max-error", "assign-max-tilt"]) inputEl(id).disabled = !state.assignOptions;
  $("assign-note").hidden = state.assignOptions;
}

export async function main() {
  try {
    await init();
  } catch (error) {
    setStatus(`The engine did not load: ${messageOf(error)}`);
    return;
  }
  $("version").textContent = wasm.version();
  setupTabs();
  whenShown("plots", ensurePlots);
  whenShown("compare", renderCompareBars);
  onCompareChoice(() => {
    if (!$("view-plots").hidden) ensurePlots();
  });
  setupPlanPanel(resolveDataset);
  setupAssignFields();
  setupFiles();
  setupExport();
  setupExample();
  $("detect-form").addEventListener("submit", (event) => {
    event.preventDefault();
    rerunDetection();
  });
  $("solve-form").addEventListener("submit", (event) => event.preventDefault());
  for (const id of ["solve-method", "solve-model", "solve-rails", "solve-outlier"]) {
    $(id).addEventListener("change", solveDataset);
  }
  $("solve-unit").addEventListener("change", unitEdited);
  setupSaved((name, calibration) => {
    const existing = state.calibrations.find((c) => c.name === name);
    const item = existing || addCalibration(calibration, null, name, "stored", null);
    state.active = item.id;
    refresh();
    showTab("results");
  });
  setupHistory();
  $("readonly-leave").addEventListener("click", leaveReadonly);
  refresh();
  const fragment = location.hash.slice(1);
  if (fragment) openPermalink(fragment);
  setStatus("Ready.");
  document.body.dataset.ready = "true";
}
