// accelcal page: wires the DOM to the wasm engine. Logs are parsed in a worker (worker.js); plans,
// fits, plots and exports run here on the main thread from small inputs (plateau tables, calibrations).
//
// Every string that comes from a user or a file (file names, headers, labels, plan names, messages) is put
// in the page with textContent or as an attribute value, never as HTML. Plots are SVG made by the Rust side
// and shown through <img> from a blob: URL, so nothing in them can run.

import init, * as wasm from "./pkg/accelcal_wasm.js";

const STORAGE_KEY = "accelcal.calibrations.v1";
const STORAGE_LIMIT = 30;
const PERMALINK_LIMIT = 16384;
const PLATEAU_TABLE_LIMIT = 32 * 1024 * 1024;
const AXES = ["x", "y", "z"];
const SIGNED_AXES = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

const $ = (id) => document.getElementById(id);

const state = {
  plan: null,
  files: [],
  nextId: 1,
  dataset: null, // { name, plan, plateaus, raw, file, entry }
  calibrations: [], // { id, name, calibration, solution, plateaus, origin }
  active: null, // id of the calibration shown in Results
  compareIds: new Set(),
  readonly: false,
  plots: [], // { name, svg }
};

// ---------- small DOM helpers (text only) ----------

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === "text") node.textContent = String(value);
    else if (key === "class") node.className = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? "" : String(value));
  }
  for (const child of children) {
    if (child === null || child === undefined) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

function clear(node) {
  while (node.firstChild) node.removeChild(node.firstChild);
}

function messageOf(error) {
  return error instanceof Error ? error.message : String(error);
}

function setStatus(text) {
  $("app-status").textContent = text;
}

/// A number with seven significant digits (at least the five the paper gives), or a dash.
function num(value, digits = 7) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "–";
  if (value === 0) return "0";
  const magnitude = Math.abs(value);
  if (magnitude >= 1e-3 && magnitude < 1e6) {
    return value.toPrecision(digits);
  }
  return value.toExponential(digits - 1);
}

function uncertaintyText(value) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "";
  return ` ± ${value.toPrecision(2)}`;
}

function formatBytes(bytes) {
  if (bytes >= 1 << 30) return `${(bytes / (1 << 30)).toFixed(2)} GiB`;
  if (bytes >= 1 << 20) return `${(bytes / (1 << 20)).toFixed(1)} MiB`;
  if (bytes >= 1 << 10) return `${(bytes / (1 << 10)).toFixed(1)} KiB`;
  return `${bytes} B`;
}

/// An <img> showing SVG text; its blob: URL is released once the image has loaded.
function svgImage(svg, alt) {
  const url = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
  const image = el("img", { alt });
  const release = () => URL.revokeObjectURL(url);
  image.addEventListener("load", release, { once: true });
  image.addEventListener("error", release, { once: true });
  image.src = url;
  return image;
}

function download(name, content, type) {
  const blob = content instanceof Blob ? content : new Blob([content], { type });
  const url = URL.createObjectURL(blob);
  const link = el("a", { href: url, download: name });
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30000);
  $("export-status").textContent = `Saved ${name} (${formatBytes(blob.size)}).`;
}

function safeFileStem(text) {
  const stem = String(text || "calibration").replace(/\.[A-Za-z0-9]+$/, "").replace(/[^A-Za-z0-9._-]+/g, "_");
  return stem.slice(0, 60) || "calibration";
}

// ---------- tabs ----------

const TABS = ["detection", "results", "plots", "compare", "export"];

function showTab(name) {
  for (const tab of TABS) {
    const selected = tab === name;
    const button = $(`tab-${tab}`);
    button.setAttribute("aria-selected", String(selected));
    button.tabIndex = selected ? 0 : -1;
    $(`view-${tab}`).hidden = !selected;
  }
  if (name === "plots") ensurePlots();
  if (name === "compare") renderCompareBars();
}

function setupTabs() {
  for (const [index, tab] of TABS.entries()) {
    const button = $(`tab-${tab}`);
    button.addEventListener("click", () => showTab(tab));
    button.addEventListener("keydown", (event) => {
      let next = null;
      if (event.key === "ArrowRight") next = TABS[(index + 1) % TABS.length];
      if (event.key === "ArrowLeft") next = TABS[(index + TABS.length - 1) % TABS.length];
      if (event.key === "Home") next = TABS[0];
      if (event.key === "End") next = TABS[TABS.length - 1];
      if (next) {
        event.preventDefault();
        showTab(next);
        $(`tab-${next}`).focus();
      }
    });
  }
}

// ---------- the worker ----------

let worker = null;
const jobs = new Map();
let jobCounter = 1;

function getWorker() {
  if (!worker) {
    worker = new Worker("worker.js", { type: "module" });
    worker.onmessage = (event) => {
      const message = event.data;
      const job = jobs.get(message.id);
      if (!job) return;
      if (message.type === "progress") job.onProgress && job.onProgress(message);
      else if (message.type === "done") {
        jobs.delete(message.id);
        job.resolve(message);
      } else if (message.type === "error") {
        jobs.delete(message.id);
        job.reject(new Error(message.message));
      }
    };
    worker.onerror = (event) => {
      const error = new Error(event.message || "the worker failed");
      for (const job of jobs.values()) job.reject(error);
      jobs.clear();
      worker = null;
    };
  }
  return worker;
}

function runJob(message, onProgress) {
  const id = jobCounter++;
  const promise = new Promise((resolve, reject) => {
    jobs.set(id, { resolve, reject, onProgress });
  });
  getWorker().postMessage({ ...message, id });
  return { id, promise };
}

/// Cancels a job: the worker is stopped and a fresh one starts with the next job.
function cancelJob(id) {
  const job = jobs.get(id);
  if (!job) return;
  if (worker) worker.terminate();
  worker = null;
  for (const [otherId, other] of jobs) {
    other.reject(new Error(otherId === id ? "cancelled" : "cancelled with another job"));
  }
  jobs.clear();
}

// ---------- plan panel ----------

function readPlanFromEditor() {
  const kind = $("rig-kind").value;
  const gravity = Number($("rig-gravity").value);
  const rig = kind === "centrifuge"
    ? {
      kind,
      radiusM: Number($("rig-radius").value),
      gravityMS2: gravity,
      elementPositionsM: [0, 1, 2].map((e) => [0, 1, 2].map((k) => Number($(`element-${e}-${k}`).value))),
    }
    : { kind, gravityMS2: gravity };
  const positions = [];
  for (const row of $("position-rows").querySelectorAll("tr")) {
    const cells = row.querySelectorAll("input, select");
    const steps = cells[3].value.split(/[\s,;]+/).filter((s) => s.length > 0).map(Number);
    positions.push({
      label: cells[0].value,
      towardCentre: kind === "centrifuge" ? cells[1].value : null,
      up: cells[2].value,
      stepsG: steps,
    });
  }
  return {
    name: state.plan ? state.plan.name : "custom",
    description: state.plan ? state.plan.description : "",
    rig,
    positions,
  };
}

function axisSelect(value, label, allowNone) {
  const select = el("select", { "aria-label": label });
  if (allowNone) select.append(el("option", { value: "", text: "–" }));
  for (const axis of SIGNED_AXES) select.append(el("option", { value: axis, text: axis }));
  select.value = value || "";
  return select;
}

function positionRow(position, index, centrifuge) {
  const label = el("input", { type: "text", value: position.label, "aria-label": `Position ${index + 1} label` });
  const toward = axisSelect(position.towardCentre, `Position ${index + 1} axis toward the centre`, true);
  toward.disabled = !centrifuge;
  const up = axisSelect(position.up, `Position ${index + 1} axis up`, false);
  const steps = el("input", {
    type: "text", value: position.stepsG.join(", "), "aria-label": `Position ${index + 1} steps in g`,
  });
  return el("tr", {}, el("td", {}, label), el("td", {}, toward), el("td", {}, up), el("td", {}, steps));
}

function showPlan(plan) {
  state.plan = plan;
  $("plan-description").textContent = `${plan.name}: ${plan.description}`;
  const centrifuge = plan.rig.kind === "centrifuge";
  $("rig-kind").value = plan.rig.kind;
  $("rig-gravity").value = String(plan.rig.gravityMS2);
  $("rig-radius").value = centrifuge ? String(plan.rig.radiusM) : "";
  $("rig-radius").disabled = !centrifuge;
  const elements = $("element-rows");
  clear(elements);
  for (let e = 0; e < 3; e++) {
    const row = el("tr", {}, el("th", { scope: "row", text: AXES[e] }));
    for (let k = 0; k < 3; k++) {
      const value = centrifuge ? plan.rig.elementPositionsM[e][k] : 0;
      row.append(el("td", {}, el("input", {
        id: `element-${e}-${k}`, type: "number", step: "any", value: String(value),
        "aria-label": `Element ${AXES[e]} position ${AXES[k]} (m)`, disabled: !centrifuge,
      })));
    }
    elements.append(row);
  }
  const rows = $("position-rows");
  clear(rows);
  plan.positions.forEach((p, i) => rows.append(positionRow(p, i, centrifuge)));
  $("position-count").textContent = String(plan.positions.length);
  const preset = $("plan-preset");
  preset.value = [...preset.options].some((o) => o.value === plan.name) ? plan.name : "";
}

function planError(message) {
  const node = $("plan-error");
  node.hidden = !message;
  node.textContent = message || "";
}

function applyPlanFromEditor() {
  try {
    const plan = wasm.validatePlan(readPlanFromEditor());
    showPlan(plan);
    planError("");
    resolveDataset();
    return true;
  } catch (error) {
    planError(messageOf(error));
    return false;
  }
}

function setupPlanPanel() {
  const preset = $("plan-preset");
  for (const name of wasm.planPresetNames()) preset.append(el("option", { value: name, text: name }));
  preset.append(el("option", { value: "", text: "(edited)" }));
  preset.addEventListener("change", () => {
    if (!preset.value) return;
    showPlan(wasm.planPreset(preset.value));
    planError("");
    resolveDataset();
  });
  $("rig-kind").addEventListener("change", () => {
    const kind = $("rig-kind").value;
    const base = wasm.planPreset(kind === "centrifuge" ? "centrifuge12" : "tumble6");
    showPlan({ ...base, name: "custom" });
  });
  $("plan-apply").addEventListener("click", applyPlanFromEditor);
  $("position-add").addEventListener("click", () => {
    const rows = $("position-rows");
    const count = rows.querySelectorAll("tr").length;
    const centrifuge = $("rig-kind").value === "centrifuge";
    rows.append(positionRow({ label: String(count + 1), towardCentre: centrifuge ? "+X" : null, up: "+Z",
      stepsG: centrifuge ? [0, 10, 20, 30] : [0] }, count, centrifuge));
    $("position-count").textContent = String(count + 1);
  });
  $("position-remove").addEventListener("click", () => {
    const rows = $("position-rows");
    if (rows.lastElementChild) rows.lastElementChild.remove();
    $("position-count").textContent = String(rows.querySelectorAll("tr").length);
  });
  $("plan-export").addEventListener("click", () => {
    try {
      const plan = wasm.validatePlan(readPlanFromEditor());
      download(`${safeFileStem(plan.name)}.toml`, wasm.planToToml(plan), "application/toml");
    } catch (error) {
      planError(messageOf(error));
    }
  });
  showPlan(wasm.planPreset("centrifuge12"));
}

// ---------- files ----------

function fileKind(file) {
  const name = file.name.toLowerCase();
  if (name.endsWith(".json")) return "json";
  if (name.endsWith(".toml")) return "plan";
  return "table";
}

function addFileEntry(file, origin) {
  const entry = { id: state.nextId++, file, name: file.name, kind: fileKind(file), origin };
  const name = el("div", { class: "file-name", text: file.name });
  const meta = el("div", { class: "file-meta", text: formatBytes(file.size) });
  const bar = el("progress", { max: "1", value: "0", "aria-label": `Progress of ${file.name}` });
  bar.hidden = true;
  const cancel = el("button", { type: "button", text: "Cancel", "aria-label": `Cancel ${file.name}` });
  cancel.hidden = true;
  const error = el("p", { class: "error", role: "alert" });
  error.hidden = true;
  const li = el("li", { "data-file-id": String(entry.id) }, name, meta, bar, cancel, error);
  entry.view = { li, meta, bar, cancel, error };
  $("file-list").prepend(li);
  state.files.push(entry);
  return entry;
}

function fileError(entry, message) {
  entry.view.error.hidden = false;
  entry.view.error.textContent = message;
  entry.view.bar.hidden = true;
  entry.view.cancel.hidden = true;
}

function fileMeta(entry, text) {
  entry.view.meta.textContent = `${formatBytes(entry.file.size)} · ${text}`;
}

async function handleFiles(fileList) {
  if (state.readonly) leaveReadonly();
  const files = [...fileList];
  // Plans first, so that logs dropped with them use them.
  files.sort((a, b) => Number(fileKind(b) === "plan") - Number(fileKind(a) === "plan"));
  for (const file of files) {
    const entry = addFileEntry(file, "dropped");
    try {
      await loadFile(entry);
    } catch (error) {
      fileError(entry, messageOf(error));
    }
  }
}

async function loadFile(entry) {
  if (entry.kind === "plan") {
    const plan = wasm.planFromToml(await entry.file.text());
    showPlan(plan);
    planError("");
    fileMeta(entry, `plan ${plan.name} (${plan.positions.length} positions)`);
    resolveDataset();
    return;
  }
  if (entry.kind === "json") {
    if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("a calibration file this large is not a calibration");
    const text = await entry.file.text();
    let calibration;
    try {
      calibration = wasm.calibrationFromJson(text);
    } catch (first) {
      try {
        calibration = wasm.imucalFromJson(text, state.plan);
      } catch (second) {
        throw new Error(`not a calibration JSON (${messageOf(first)}) nor an imucal JSON (${messageOf(second)})`);
      }
    }
    fileMeta(entry, `calibration (${calibration.method})`);
    const item = addCalibration(calibration, null, entry.name, "loaded");
    selectCalibration(item.id);
    return;
  }
  const head = new TextDecoder().decode(await entry.file.slice(0, 4096).arrayBuffer());
  if (looksLikePlateauTable(head)) {
    if (entry.file.size > PLATEAU_TABLE_LIMIT) throw new Error("too large for a plateau table");
    const plateaus = wasm.readPlateauCsv(new Uint8Array(await entry.file.arrayBuffer()), state.plan);
    fileMeta(entry, `plateau table, ${plateaus.length} plateaus`);
    setDataset({ name: entry.name, plan: state.plan, plateaus, raw: null, file: null, entry });
    return;
  }
  await parseLog(entry);
}

function looksLikePlateauTable(head) {
  const firstLine = head.split(/\r?\n/).find((line) => line.trim().length > 0 && !line.startsWith("#")) || "";
  const lower = firstLine.toLowerCase();
  return lower.includes("position") && (lower.includes("set_g") || lower.includes("setg"));
}

function sessionOptions() {
  const number = (id) => {
    const text = $(id).value.trim();
    return text === "" ? null : Number(text);
  };
  const columnsText = $("read-columns").value.trim();
  const label = $("read-label").value.trim();
  return {
    plan: state.plan,
    read: {
      columns: columnsText ? columnsText.split(",").map((c) => c.trim()) : null,
      rateHz: number("read-rate"),
      label: label || null,
    },
    detect: {
      band: number("detect-band"),
      minDurationS: number("detect-min-duration"),
      settleS: number("detect-settle"),
      noise: number("detect-noise"),
    },
  };
}

async function parseLog(entry) {
  const view = entry.view;
  view.error.hidden = true;
  view.bar.hidden = false;
  view.bar.value = 0;
  view.cancel.hidden = false;
  fileMeta(entry, "reading…");
  const started = performance.now();
  const job = runJob({ type: "parse", file: entry.file, options: sessionOptions() }, (p) => {
    view.bar.value = p.total > 0 ? p.bytes / p.total : 0;
    fileMeta(entry, `${p.phase} ${formatBytes(p.bytes)} of ${formatBytes(p.total)}`);
  });
  view.cancel.onclick = () => cancelJob(job.id);
  let message;
  try {
    message = await job.promise;
  } catch (error) {
    if (messageOf(error) === "cancelled") {
      view.bar.hidden = true;
      view.cancel.hidden = true;
      fileMeta(entry, "cancelled");
      return;
    }
    throw error;
  }
  view.bar.hidden = true;
  view.cancel.hidden = true;
  const seconds = (performance.now() - started) / 1000;
  entry.result = message.result;
  const result = message.result;
  const rate = entry.file.size / Math.max(seconds, 1e-9);
  fileMeta(entry, `${result.samples.toLocaleString("en")} samples, ${result.plateaus.length} plateaus, `
    + `${seconds.toFixed(2)} s (${formatBytes(rate)}/s)`);
  window.accelcalTimings = { ...(window.accelcalTimings || {}), [entry.name]: { seconds, bytes: entry.file.size } };
  setDataset({ name: entry.name, plan: state.plan, plateaus: result.plateaus, raw: result, file: entry.file, entry });
}

function setupFiles() {
  const input = $("file-input");
  input.addEventListener("change", () => {
    handleFiles(input.files);
    input.value = "";
  });
  const zone = $("drop-zone");
  zone.addEventListener("dragover", (event) => {
    event.preventDefault();
    zone.classList.add("over");
  });
  zone.addEventListener("dragleave", () => zone.classList.remove("over"));
  zone.addEventListener("drop", (event) => {
    event.preventDefault();
    zone.classList.remove("over");
    if (event.dataTransfer && event.dataTransfer.files.length > 0) handleFiles(event.dataTransfer.files);
  });
  zone.addEventListener("keydown", (event) => {
    if (event.key === "Enter" || event.key === " ") {
      event.preventDefault();
      input.click();
    }
  });
  document.addEventListener("dragover", (event) => event.preventDefault());
  document.addEventListener("drop", (event) => event.preventDefault());
}

// ---------- dataset → calibration ----------

function setDataset(dataset) {
  state.dataset = dataset;
  renderDetection();
  solveDataset();
}

/// After a plan change: re-run the current log with the new plan, or re-solve the table.
function resolveDataset() {
  const dataset = state.dataset;
  if (!dataset) return;
  if (dataset.entry && dataset.file && dataset.raw) {
    parseLog(dataset.entry).catch((error) => fileError(dataset.entry, messageOf(error)));
  } else {
    dataset.plan = state.plan;
    solveDataset();
  }
}

function solveOptions(source) {
  return {
    method: $("solve-method").value,
    model: $("solve-model").value,
    outputUnit: $("solve-unit").value.trim() || "V",
    source,
  };
}

function solveDataset() {
  const dataset = state.dataset;
  if (!dataset) return;
  try {
    const solution = wasm.calibrate(dataset.plan, dataset.plateaus, solveOptions(dataset.name));
    const previous = state.calibrations.find((c) => c.origin === "computed" && c.datasetName === dataset.name);
    const item = previous || addCalibration(solution.calibration, solution, dataset.name, "computed");
    item.calibration = solution.calibration;
    item.solution = solution;
    item.plateaus = dataset.plateaus;
    item.datasetName = dataset.name;
    item.name = `${dataset.name} (${solution.calibration.method}, ${$("solve-model").value})`;
    saveCalibration(item);
    selectCalibration(item.id);
    showTab("results");
    setStatus(`Calibrated ${dataset.name}.`);
  } catch (error) {
    const message = messageOf(error);
    if (dataset.entry) fileError(dataset.entry, message);
    setStatus(`Could not calibrate: ${message}`);
  }
}

function addCalibration(calibration, solution, name, origin) {
  const item = { id: state.nextId++, calibration, solution, plateaus: null, name, origin };
  state.calibrations.push(item);
  state.compareIds.add(item.id);
  return item;
}

function selectCalibration(id) {
  state.active = id;
  state.plotsStale = true;
  renderResults();
  if (!$("view-plots").hidden) ensurePlots();
  renderCompare();
  renderExport();
}

/// Plots are drawn when first needed (the Plots tab, an export), not with every result.
function ensurePlots() {
  if (state.plotsStale) {
    state.plotsStale = false;
    renderPlots();
  }
}

function activeItem() {
  return state.calibrations.find((c) => c.id === state.active) || null;
}

// ---------- detection view ----------

function renderDetection() {
  const dataset = state.dataset;
  const summary = $("detection-summary");
  clear(summary);
  clear($("missing-list"));
  clear($("extra-list"));
  const figure = $("envelope-figure");
  figure.hidden = true;
  const table = $("plateau-table");
  clear(table);
  $("detection-empty").hidden = Boolean(dataset);
  $("detection-details").hidden = !dataset;
  if (!dataset) return;
  const raw = dataset.raw;
  summary.append(el("p", {}, el("strong", { text: dataset.name }), ` — plan ${dataset.plan.name}`));
  if (raw) {
    const header = raw.header;
    if (header) {
      summary.append(el("p", { class: "hint", text: `Columns used: ${header.chosen.join(", ")}. ${header.reason}` }));
      if (header.columns.length > 0) {
        summary.append(el("p", { class: "hint", text: `Columns in the file: ${header.columns.join(", ")}` }));
      }
    }
    summary.append(el("p", { text: raw.labelled
      ? `${raw.samples.toLocaleString("en")} labelled samples averaged into ${raw.plateaus.length} plateaus.`
      : `${raw.samples.toLocaleString("en")} samples; ${raw.detected.length} steady segments detected; `
        + `${raw.plateaus.length} assigned to the plan's ${stepCount(dataset.plan)} steps.` }));
    for (const line of raw.report) summary.append(el("p", { class: "hint", text: line }));
    if (raw.envelope) try {
      const svg = wasm.plotDetection(raw, $("solve-unit").value.trim() || "V");
      const host = $("envelope-plot");
      clear(host);
      host.append(svgImage(svg, "Envelope of the three channels with the detected plateaus shaded"));
      state.detectionSvg = svg;
      figure.hidden = false;
    } catch (error) {
      summary.append(el("p", { class: "error", text: `Plot: ${messageOf(error)}` }));
    }
    listInto($("missing-list"), raw.missing, "none");
    listInto($("extra-list"), raw.extra, "none");
    $("missing-count").textContent = String(raw.missing.length);
    $("extra-count").textContent = String(raw.extra.length);
  } else {
    summary.append(el("p", { text: `Plateau table with ${dataset.plateaus.length} plateaus.` }));
  }
  $("plateau-count").textContent = String(dataset.plateaus.length);
  table.append(el("thead", {}, el("tr", {}, ...["position", "set (g)", "mean x", "mean y", "mean z", "std x",
    "std y", "std z", "samples"].map((h) => el("th", { scope: "col", text: h })))));
  const body = el("tbody");
  for (const p of dataset.plateaus) {
    body.append(el("tr", {},
      el("th", { scope: "row", text: p.label || String(p.position + 1) }),
      el("td", { text: num(p.setG, 4) }),
      ...p.mean.map((v) => el("td", { text: num(v) })),
      ...[0, 1, 2].map((i) => el("td", { text: p.std ? num(p.std[i], 3) : "–" })),
      el("td", { text: p.count === null ? "–" : String(p.count) })));
  }
  table.append(body);
}

function stepCount(plan) {
  return plan.positions.reduce((sum, p) => sum + p.stepsG.length, 0);
}

function listInto(list, items, emptyText) {
  clear(list);
  if (!items || items.length === 0) {
    list.append(el("li", { class: "hint", text: emptyText }));
    return;
  }
  for (const item of items) list.append(el("li", { text: item }));
}

// ---------- results view ----------

function renderResults() {
  const item = activeItem();
  $("results-empty").hidden = Boolean(item);
  $("results").hidden = !item;
  if (!item) return;
  const c = item.calibration;
  const u = c.uncertainty;
  const unit = c.outputUnit;
  $("results-source").textContent = `${item.name} — method ${c.method}, plan ${c.plan.name}, `
    + `g = ${c.gravityMS2} m/s², source ${c.source || "–"}`;

  const bias = $("bias-table");
  clear(bias);
  bias.append(el("caption", { text: `Biases U0 (${unit})` }));
  bias.append(el("tr", {}, el("th", { scope: "col", text: "parameter" }), el("th", { scope: "col", text: "value" })));
  AXES.forEach((axis, i) => {
    bias.append(el("tr", {}, el("th", { scope: "row", text: `U0${axis}` }),
      el("td", { "data-param": `U0${axis}`, text: `${num(c.model.bias[i])}${uncertaintyText(u && u.bias[i])}` })));
  });

  const fit = $("fit-table");
  clear(fit);
  fit.append(el("caption", { text: "Fit" }));
  const fitRows = [
    ["residual RMS", `${num(c.fit.residualRms, 4)} ${unit}`],
    ["χ²/dof", c.fit.chi2Dof === null ? "–" : num(c.fit.chi2Dof, 4)],
    ["condition number", num(c.fit.condition, 4)],
    ["plateaus used", String(c.fit.plateaus)],
  ];
  for (const [name, value] of fitRows) {
    fit.append(el("tr", {}, el("th", { scope: "row", text: name }), el("td", { text: value })));
  }

  const matrix = $("matrix-table");
  clear(matrix);
  matrix.append(el("caption", { text: `Scale factors and cross-couplings K (${unit}/g); row = output, column = input` }));
  matrix.append(el("tr", {}, el("th", { scope: "col", text: "output \\ input" }),
    ...AXES.map((a) => el("th", { scope: "col", text: a }))));
  AXES.forEach((out, row) => {
    const tr = el("tr", {}, el("th", { scope: "row", text: out }));
    AXES.forEach((input, col) => {
      const name = `k_${input}${out}`;
      tr.append(el("td", { "data-param": name, title: name },
        el("span", { class: "pname", text: `${name} = ` }),
        `${num(c.model.matrix[row][col])}${uncertaintyText(u && u.matrix[row][col])}`));
    });
    matrix.append(tr);
  });

  const k2 = $("k2-table");
  clear(k2);
  k2.hidden = !c.model.secondOrder;
  if (c.model.secondOrder) {
    k2.append(el("caption", { text: `Second-order K2 (${unit}/g²)` }));
    AXES.forEach((axis, i) => {
      const sigma = u && u.secondOrder ? u.secondOrder[i] : null;
      k2.append(el("tr", {}, el("th", { scope: "row", text: `K2${axis}` }),
        el("td", { "data-param": `K2${axis}`, text: `${num(c.model.secondOrder[i])}${uncertaintyText(sigma)}` })));
    });
  }
  const warnings = $("warnings");
  clear(warnings);
  for (const w of (item.solution && item.solution.warnings) || []) warnings.append(el("li", { text: w }));
}

// ---------- plots ----------

function plateausFor(item) {
  if (item.plateaus) return item.plateaus;
  if (state.dataset) return state.dataset.plateaus;
  return null;
}

function renderPlots() {
  const host = $("plots");
  clear(host);
  state.plots = [];
  const item = activeItem();
  const plateaus = item ? plateausFor(item) : null;
  $("plots-empty").hidden = Boolean(item && plateaus);
  if (!item || !plateaus) return;
  const plan = item.calibration.plan;
  const residuals = item.solution && item.plateaus ? item.solution.residuals : null;
  const makers = [
    ["fit", "Output against input per axis, with the fit and its residuals",
      () => wasm.plotFit(plan, plateaus, item.calibration, residuals)],
    ["residuals", "Residual per plateau", () => wasm.plotResiduals(plan, plateaus, item.calibration, residuals)],
  ];
  if (state.dataset && state.dataset.raw && state.dataset.raw.preview) {
    makers.push(["time-series", "Raw and compensated time series (after the paper's Fig. 4)",
      () => wasm.plotTimeSeries(state.dataset.raw.preview, item.calibration)]);
  }
  const compared = compareItems();
  const basis = comparisonBasis();
  if (compared.length >= 1 && basis) {
    makers.push(["errors", "Absolute error per input for every loaded calibration (the paper's Table 4 as bars)",
      () => wasm.plotComparison(basis.plan, basis.plateaus, compared.map((c) => c.calibration),
        compared.map((c) => c.name))]);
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

// ---------- compare ----------

/// The plateau table calibrations are compared on: the current data set, else the shown calibration's.
function comparisonBasis() {
  if (state.dataset) return { plan: state.dataset.plan, plateaus: state.dataset.plateaus, name: state.dataset.name };
  const active = activeItem();
  if (active && active.plateaus) return { plan: active.calibration.plan, plateaus: active.plateaus, name: active.name };
  return null;
}

function compareItems() {
  return state.calibrations.filter((c) => state.compareIds.has(c.id));
}

function renderCompare() {
  const choices = $("compare-choices");
  clear(choices);
  for (const item of state.calibrations) {
    const box = el("input", { type: "checkbox", id: `compare-${item.id}` });
    box.checked = state.compareIds.has(item.id);
    box.addEventListener("change", () => {
      if (box.checked) state.compareIds.add(item.id);
      else state.compareIds.delete(item.id);
      state.plotsStale = true;
      renderCompare();
      renderCompareBars();
      if (!$("view-plots").hidden) ensurePlots();
    });
    choices.append(el("li", {}, box, " ", el("label", { for: `compare-${item.id}`, text: item.name })));
  }
  const table = $("compare-table");
  clear(table);
  const summary = $("compare-summary");
  clear(summary);
  const plotHost = $("compare-plot");
  clear(plotHost);
  const basis = comparisonBasis();
  const items = compareItems();
  if (!basis || items.length === 0) {
    summary.append(el("p", { class: "hint", text: "Load or compute calibrations and a plateau table to compare." }));
    return;
  }
  const { plan, plateaus } = basis;
  let evaluation;
  try {
    evaluation = wasm.evaluate(plan, plateaus, items.map((c) => c.calibration));
  } catch (error) {
    summary.append(el("p", { class: "error", text: messageOf(error) }));
    return;
  }
  summary.append(el("p", { text: `Evaluated on the ${plateaus.length} plateaus of ${basis.name}.` }));
  const head = el("tr", {}, el("th", { scope: "col", text: "position" }), el("th", { scope: "col", text: "set (g)" }),
    el("th", { scope: "col", text: "input on the active axis (g)" }));
  for (const item of items) head.append(el("th", { scope: "col", class: "wrap", text: `|error| (g): ${item.name}` }));
  table.append(el("thead", {}, head));
  const body = el("tbody");
  for (const row of evaluation.rows) {
    const inputText = row.activeAxis === null
      ? row.input.map((v) => num(v, 5)).join(", ")
      : `${AXES[row.activeAxis]}: ${num(row.input[row.activeAxis], 5)}`;
    const tr = el("tr", {}, el("th", { scope: "row", text: row.label }), el("td", { text: num(row.setG, 4) }),
      el("td", { text: inputText }));
    const best = Math.min(...row.errors.map((e) => e.absolute));
    for (const e of row.errors) {
      tr.append(el("td", { class: e.absolute === best ? "best" : null, text: num(e.absolute, 5) }));
    }
    body.append(tr);
  }
  table.append(body);
  const foot = el("tfoot");
  for (const [key, label] of [["maxAbsolute", "max |error| (g), active axis"], ["rmsAbsolute", "RMS |error| (g), all axes"]]) {
    const tr = el("tr", {}, el("th", { scope: "row", colspan: "3", text: label }));
    for (const s of evaluation.summaries) tr.append(el("td", { text: num(s[key], 5) }));
    foot.append(tr);
  }
  table.append(foot);
  state.compareBarsStale = true;
  if (!$("view-compare").hidden) renderCompareBars();
}

/// The grouped-bar plot under the comparison table, drawn when the Compare tab is shown.
function renderCompareBars() {
  if (!state.compareBarsStale) return;
  state.compareBarsStale = false;
  const host = $("compare-plot");
  clear(host);
  const basis = comparisonBasis();
  const items = compareItems();
  if (!basis || items.length === 0) return;
  try {
    const svg = wasm.plotComparison(basis.plan, basis.plateaus, items.map((c) => c.calibration), items.map((c) => c.name));
    host.append(svgImage(svg, "Absolute error per input, grouped by calibration"));
  } catch (error) {
    host.append(el("p", { class: "error", text: messageOf(error) }));
  }
}

// ---------- export and share ----------

function renderExport() {
  const item = activeItem();
  const buttons = document.querySelectorAll("[data-export]");
  for (const button of buttons) button.disabled = !item;
  $("permalink").value = "";
  $("c-header").textContent = "";
  if (!item) return;
  try {
    $("c-header").textContent = wasm.cHeader(item.calibration);
  } catch (error) {
    $("c-header").textContent = messageOf(error);
  }
  try {
    const fragment = wasm.permalinkEncode(item.calibration);
    $("permalink").value = `${location.origin}${location.pathname}#${fragment}`;
  } catch (error) {
    $("permalink").value = messageOf(error);
  }
  const needsLog = document.querySelector("[data-export=compensated-csv]");
  needsLog.disabled = !(state.dataset && state.dataset.file);
  const needsTable = document.querySelector("[data-export=plateau-csv]");
  needsTable.disabled = !plateausFor(item);
}

async function exportAction(kind) {
  const item = activeItem();
  if (!item) return;
  const stem = safeFileStem(item.calibration.source || item.name);
  const status = $("export-status");
  try {
    if (kind === "calibration-json") {
      download(`${stem}.calibration.json`, wasm.calibrationToJson(item.calibration), "application/json");
    } else if (kind === "imucal-json") {
      download(`${stem}.imucal.json`, wasm.imucalToJson(item.calibration), "application/json");
    } else if (kind === "plateau-csv") {
      download(`${stem}.plateaus.csv`, wasm.writePlateauCsv(item.calibration.plan, plateausFor(item)), "text/csv");
    } else if (kind === "c-header") {
      download(`${stem}.h`, wasm.cHeader(item.calibration), "text/x-c");
    } else if (kind === "svg") {
      ensurePlots();
      for (const plot of state.plots) download(`${stem}.${plot.name}.svg`, plot.svg, "image/svg+xml");
      if (state.detectionSvg) download(`${stem}.detection.svg`, state.detectionSvg, "image/svg+xml");
    } else if (kind === "html-report") {
      const compared = compareItems();
      const basis = comparisonBasis();
      const options = {
        calibration: item.calibration,
        title: `Calibration: ${item.name}`,
        plateaus: item.plateaus || [],
        warnings: (item.solution && item.solution.warnings) || [],
        files: state.dataset ? [state.dataset.name] : [],
        compare: basis && compared.length > 0 ? { plan: basis.plan, plateaus: basis.plateaus,
          calibrations: compared.map((c) => c.calibration), names: compared.map((c) => c.name) } : null,
      };
      const raw = state.dataset && item.datasetName === state.dataset.name ? state.dataset.raw : null;
      const residuals = item.solution && item.plateaus ? item.solution.residuals : null;
      const report = wasm.htmlReport(options, raw, residuals);
      download(`${stem}.report.html`, report, "text/html");
    } else if (kind === "compensated-csv") {
      const dataset = state.dataset;
      status.textContent = "Compensating…";
      const job = runJob({ type: "compensate", file: dataset.file, calibration: item.calibration,
        options: sessionOptions().read }, (p) => {
        status.textContent = `Compensating ${formatBytes(p.bytes)} of ${formatBytes(p.total)}…`;
      });
      const message = await job.promise;
      download(`${safeFileStem(dataset.name)}.compensated.csv`, message.result.blob, "text/csv");
    }
  } catch (error) {
    status.textContent = `Export failed: ${messageOf(error)}`;
  }
}

function setupExport() {
  for (const button of document.querySelectorAll("[data-export]")) {
    button.addEventListener("click", () => exportAction(button.dataset.export));
  }
  $("permalink-copy").addEventListener("click", async () => {
    const text = $("permalink").value;
    try {
      await navigator.clipboard.writeText(text);
      $("export-status").textContent = "Permalink copied.";
    } catch {
      $("permalink").select();
      $("export-status").textContent = "Select and copy the permalink.";
    }
  });
}

// ---------- local storage ----------

function storedList() {
  try {
    const parsed = JSON.parse(localStorage.getItem(STORAGE_KEY) || "[]");
    return Array.isArray(parsed) ? parsed.filter((s) => s && typeof s.json === "string") : [];
  } catch {
    return [];
  }
}

function saveCalibration(item) {
  try {
    const list = storedList().filter((s) => s.name !== item.name);
    list.unshift({ name: item.name, savedAt: new Date().toISOString(), json: wasm.calibrationToJson(item.calibration) });
    localStorage.setItem(STORAGE_KEY, JSON.stringify(list.slice(0, STORAGE_LIMIT)));
  } catch (error) {
    setStatus(`Not saved in this browser: ${messageOf(error)}`);
  }
  renderSaved();
}

function renderSaved() {
  const list = $("saved-list");
  clear(list);
  const stored = storedList();
  if (stored.length === 0) list.append(el("li", { class: "hint", text: "None yet." }));
  for (const entry of stored) {
    const when = String(entry.savedAt || "").replace("T", " ").slice(0, 16);
    const button = el("button", { type: "button", text: "Show", "aria-label": `Show ${entry.name}` });
    button.addEventListener("click", () => {
      try {
        const calibration = wasm.calibrationFromJson(entry.json);
        const existing = state.calibrations.find((c) => c.name === entry.name);
        const item = existing || addCalibration(calibration, null, String(entry.name), "stored");
        selectCalibration(item.id);
        showTab("results");
      } catch (error) {
        setStatus(`Stored calibration unreadable: ${messageOf(error)}`);
      }
    });
    list.append(el("li", {}, el("span", { text: `${entry.name} · ${when}` }), button));
  }
}

// ---------- permalink (read-only view) ----------

function openPermalink(fragment) {
  try {
    if (fragment.length > PERMALINK_LIMIT) {
      throw new Error(`the link is ${fragment.length} characters; a permalink has at most ${PERMALINK_LIMIT}`);
    }
    const calibration = wasm.permalinkDecode(fragment);
    state.readonly = true;
    document.body.classList.add("readonly");
    $("readonly-banner").hidden = false;
    $("readonly-text").textContent = `${calibration.source || "calibration"} (${calibration.method}, plan ${calibration.plan.name}).`;
    const item = addCalibration(calibration, null, `shared: ${calibration.source || calibration.method}`, "shared");
    showPlan(calibration.plan);
    selectCalibration(item.id);
    showTab("results");
  } catch (error) {
    $("readonly-banner").hidden = false;
    $("readonly-text").textContent = `This link does not hold a valid calibration: ${messageOf(error)}`;
  }
}

function leaveReadonly() {
  state.readonly = false;
  document.body.classList.remove("readonly");
  $("readonly-banner").hidden = true;
  history.replaceState(null, "", location.pathname + location.search);
}

// ---------- the example ----------

async function runExample() {
  const button = $("example");
  button.disabled = true;
  if (state.readonly) leaveReadonly();
  try {
    showPlan(wasm.planPreset("centrifuge12"));
    $("plan-preset").value = "centrifuge12";
    const name = "example-centrifuge12.csv";
    const entry = addFileEntry(new File([], name), "example");
    entry.view.bar.hidden = false;
    setStatus("Simulating the paper's centrifuge run (Table 2 parameters)…");
    const job = runJob({ type: "example", fileName: name, simulation: { plan: state.plan, model: "table2", seed: 1 },
      options: sessionOptions() }, (p) => {
      entry.view.bar.value = p.total > 0 ? p.bytes / p.total : 0;
      fileMeta(entry, `${p.phase} ${formatBytes(p.bytes)}`);
    });
    entry.view.cancel.hidden = false;
    entry.view.cancel.onclick = () => cancelJob(job.id);
    const message = await job.promise;
    entry.file = message.file;
    entry.result = message.result;
    entry.view.bar.hidden = true;
    entry.view.cancel.hidden = true;
    fileMeta(entry, `simulated, ${message.result.samples.toLocaleString("en")} samples, `
      + `${message.result.plateaus.length} plateaus`);
    // The gravity-field calibration the paper compares with (Table 3).
    const gravity = wasm.paperCalibration("table3");
    if (!state.calibrations.some((c) => c.origin === "paper")) {
      addCalibration(gravity, null, "gravity-field calibration (Zhang et al. 2022, Table 3)", "paper");
    }
    setDataset({ name, plan: state.plan, plateaus: message.result.plateaus, raw: message.result, file: message.file, entry });
    showTab("detection");
    setStatus("Example ready: see Detection, Results, Plots and Compare.");
  } catch (error) {
    setStatus(`Example failed: ${messageOf(error)}`);
  } finally {
    button.disabled = false;
  }
}

// ---------- start ----------

async function main() {
  try {
    await init();
  } catch (error) {
    setStatus(`The engine did not load: ${messageOf(error)}`);
    return;
  }
  $("version").textContent = wasm.version();
  setupTabs();
  setupPlanPanel();
  setupFiles();
  setupExport();
  $("example").addEventListener("click", runExample);
  $("detect-form").addEventListener("submit", (event) => {
    event.preventDefault();
    const dataset = state.dataset;
    if (dataset && dataset.entry && dataset.file) {
      parseLog(dataset.entry).catch((error) => fileError(dataset.entry, messageOf(error)));
    }
  });
  for (const id of ["solve-method", "solve-model", "solve-unit"]) $(id).addEventListener("change", solveDataset);
  $("saved-clear").addEventListener("click", () => {
    localStorage.removeItem(STORAGE_KEY);
    renderSaved();
  });
  $("readonly-leave").addEventListener("click", leaveReadonly);
  renderSaved();
  renderResults();
  renderExport();
  renderCompare();
  const fragment = location.hash.slice(1);
  if (fragment) openPermalink(fragment);
  setStatus("Ready.");
  document.body.dataset.ready = "true";
}

main();
