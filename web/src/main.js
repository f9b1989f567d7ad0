// @ts-check
// The page's start: load the engine, wire the panels, open a permalink if the address has one.
//
// Logs are parsed in a worker (worker.js); plans, fits, plots and exports run here on the main thread
// from small inputs (plateau tables, calibrations). Every string from a user or a file is put in the page
// as text; plots are SVG made by the Rust side and shown through <img> from a blob: URL, so nothing in
// them can run.

import init, * as wasm from "../pkg/accelcal_wasm.js";
import {
  openPermalink, refresh, rerunDetection, resolveDataset, showStored, solveDataset, startController, unitEdited,
} from "./controller.js";
import { $, inputEl, messageOf, setStatus } from "./dom.js";
import { setupExample } from "./example.js";
import { setupExport } from "./exports.js";
import { setupFiles } from "./files.js";
import { probeAssignOptions, setupMethods } from "./options.js";
import { setupPlanPanel } from "./plan-editor.js";
import { setupReadonly } from "./share.js";
import { state } from "./state.js";
import { setupSaved, storedDocuments } from "./storage.js";
import { setupTabs, whenShown } from "./tabs.js";
import { renderCompareBars } from "./views/compare.js";
import { setupJoint } from "./views/joint.js";
import { setupHistory } from "./views/history.js";
import { ensureNoise } from "./views/noise.js";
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
  startController();
  setupTabs();
  whenShown("plots", ensurePlots);
  whenShown("noise", ensureNoise);
  whenShown("compare", renderCompareBars);
  setupPlanPanel(resolveDataset);
  setupAssignFields();
  setupMethods();
  setupFiles();
  setupJoint();
  setupExport();
  setupExample();
  $("detect-form").addEventListener("submit", (event) => {
    event.preventDefault();
    rerunDetection();
  });
  $("solve-form").addEventListener("submit", (event) => event.preventDefault());
  for (const id of ["solve-method", "solve-model", "solve-rails", "solve-outlier", "solve-thermal",
    "solve-reference-temperature"]) {
    $(id).addEventListener("change", solveDataset);
  }
  $("solve-unit").addEventListener("change", unitEdited);
  setupSaved(showStored);
  setupReadonly();
  setupHistory(storedDocuments);
  refresh();
  const fragment = location.hash.slice(1);
  if (fragment) openPermalink(fragment);
  setStatus("Ready.");
  document.body.dataset.ready = "true";
}
