// @ts-check
// "Try the example": the paper's centrifuge run simulated in the worker (Table 2 parameters), detected and
// calibrated like a dropped log, with the paper's gravity-field calibration (Table 3) to compare.
// "Temperature example": the same run with the core's example thermal sensor stepped from -40 to 85 °C,
// calibrated with the thermal fit ticked.

import * as wasm from "../pkg/accelcal_wasm.js";
import { failEntry, selectEntry } from "./controller.js";
import { buttonEl, inputEl, messageOf, setStatus } from "./dom.js";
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

/**
 * Simulates the example log in the worker and shows it: the paper's centrifuge run, or with `thermal`
 * the temperature example (the core's example thermal sensor at -40 to 85 °C, the thermal fit ticked).
 * @param {boolean} thermal
 */
async function runExample(thermal) {
  // The buttons stay enabled (and focused) while an example runs; a second press does nothing.
  if (running) return;
  running = true;
  const button = buttonEl(thermal ? "example-thermal" : "example");
  button.setAttribute("aria-disabled", "true");
  if (state.readonly) leaveReadonly();
  const name = thermal ? "example-thermal-centrifuge12.csv" : "example-centrifuge12.csv";
  const entry = addFileEntry(new File([], name), "example");
  try {
    showPlan(wasm.planPreset("centrifuge12"));
    selectEntry(entry);
    setStatus(thermal ? "Simulating a centrifuge run at -40 to 85 °C (a sensor whose parameters follow the temperature)…"
      : "Simulating the paper's centrifuge run (Table 2 parameters)…");
    // The thermal fit follows the example: the paper's run has no temperature column to fit against.
    inputEl("solve-thermal").checked = thermal;
    const simulation = { plan: currentPlan(), model: "table2", seed: 1, thermalExample: thermal };
    const job = runJob({ type: "example", fileName: name, simulation, options: sessionOptions() }, (p) => {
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
    setStatus(thermal ? "Temperature example ready: Results shows the thermal model, Plots its figure."
      : "Example ready: see Detection, Results, Plots and Compare.");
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
  buttonEl("example").addEventListener("click", () => runExample(false));
  buttonEl("example-thermal").addEventListener("click", () => runExample(true));
}
