// @ts-check
// "Try the example": the paper's centrifuge run simulated in the worker (Table 2 parameters), detected and
// calibrated like a dropped log, with the paper's gravity-field calibration (Table 3) to compare.

import * as wasm from "../pkg/accelcal_wasm.js";
import { failEntry, selectEntry } from "./controller.js";
import { buttonEl, messageOf, setStatus } from "./dom.js";
import { addFileEntry, fileMeta, renderEntry } from "./files.js";
import { formatBytes } from "./format.js";
import { cancelJob, CANCELLED, runJob } from "./jobs.js";
import { sessionOptions } from "./options.js";
import { showPlan } from "./plan-editor.js";
import { leaveReadonly } from "./share.js";
import { addCalibration, currentPlan, state } from "./state.js";
import { showTab } from "./tabs.js";
import { unitOfRaw } from "./units.js";

let running = false;

async function runExample() {
  // The button stays enabled (and focused) while the example runs; a second press does nothing.
  if (running) return;
  running = true;
  const button = buttonEl("example");
  button.setAttribute("aria-disabled", "true");
  if (state.readonly) leaveReadonly();
  const name = "example-centrifuge12.csv";
  const entry = addFileEntry(new File([], name), "example");
  try {
    showPlan(wasm.planPreset("centrifuge12"));
    selectEntry(entry);
    setStatus("Simulating the paper's centrifuge run (Table 2 parameters)…");
    const job = runJob({ type: "example", fileName: name, simulation: { plan: currentPlan(), model: "table2", seed: 1 },
      options: sessionOptions() }, (p) => {
      entry.view.bar.value = p.total > 0 ? p.bytes / p.total : 0;
      fileMeta(entry, `${p.phase} ${formatBytes(p.bytes)}`);
    });
    entry.job = job.id;
    entry.view.cancel.onclick = () => cancelJob(job.id);
    renderEntry(entry);
    const message = await job.promise;
    entry.job = null;
    if (!state.files.includes(entry)) return;
    const file = message.file;
    if (!file) throw new Error("the worker sent no simulated log");
    entry.file = file;
    const result = message.result;
    entry.status = "ready";
    entry.dataset = { name, plan: currentPlan(), plateaus: result.plateaus, raw: result, file, entryId: entry.id };
    entry.unit = unitOfRaw(result);
    fileMeta(entry, `simulated, ${result.samples.toLocaleString("en")} samples, ${result.plateaus.length} plateaus`);
    if (!state.calibrations.some((c) => c.origin === "paper")) {
      addCalibration(wasm.paperCalibration("table3"), null, "gravity-field calibration (Zhang et al. 2022, Table 3)",
        "paper", null);
    }
    selectEntry(entry);
    showTab("detection");
    setStatus("Example ready: see Detection, Results, Plots and Compare.");
  } catch (error) {
    entry.job = null;
    if (!state.files.includes(entry)) {
      setStatus("Example removed.");
    } else if (messageOf(error) === CANCELLED) {
      entry.status = "cancelled";
      fileMeta(entry, "cancelled");
      selectEntry(entry);
      setStatus("Example cancelled.");
    } else if (state.files.includes(entry)) {
      failEntry(entry, messageOf(error));
      setStatus(`Example failed: ${messageOf(error)}`);
    }
  } finally {
    running = false;
    button.removeAttribute("aria-disabled");
  }
}

export function setupExample() {
  buttonEl("example").addEventListener("click", runExample);
}
