// @ts-check
// The page's one state object, the queries on it, and `actions`: what a panel calls to announce a user
// action. The controller (controller.js) changes the state and registers the actions; panels read the
// state and call the actions, so no panel imports the controller.

/** @typedef {import("./types.js").Plan} Plan */
/** @typedef {import("./types.js").Plateau} Plateau */
/** @typedef {import("./types.js").Dataset} Dataset */
/** @typedef {import("./types.js").FileEntry} FileEntry */
/** @typedef {import("./types.js").CalibrationItem} CalibrationItem */
/** @typedef {import("./types.js").Calibration} Calibration */
/** @typedef {import("./types.js").Solution} Solution */
/** @typedef {import("./types.js").PlotFile} PlotFile */

/**
 * @typedef {object} State
 * @property {Plan | null} plan  The plan in the editor, as last applied.
 * @property {FileEntry[]} files
 * @property {number} nextId
 * @property {number | null} selected  The data file whose results are shown (or whose error).
 * @property {Dataset | null} dataset  What Detection and Results show.
 * @property {string | null} datasetError  Why the selected file gave no data set.
 * @property {string | null} solveError  Why the data set gave no calibration.
 * @property {CalibrationItem[]} calibrations
 * @property {number | null} active  The calibration shown in Results.
 * @property {Set<number>} compareIds
 * @property {boolean} readonly
 * @property {PlotFile[]} plots
 * @property {boolean} plotsStale
 * @property {boolean} compareBarsStale
 * @property {string | null} detectionSvg
 * @property {boolean} assignOptions  True when the engine takes maxErrorG and maxTiltDeg.
 * @property {boolean} autoPlan  Plan "auto": new logs' plans are recognised by the core.
 * @property {Plan | null} lastCentrifuge  The centrifuge plan last chosen, the candidate for "auto".
 * @property {boolean} joint  The joint fit of the files in the list is shown (no single file selected).
 */

/** @type {State} */
export const state = {
  plan: null,
  files: [],
  nextId: 1,
  selected: null,
  dataset: null,
  datasetError: null,
  solveError: null,
  calibrations: [],
  active: null,
  compareIds: new Set(),
  readonly: false,
  plots: [],
  plotsStale: true,
  compareBarsStale: true,
  detectionSvg: null,
  assignOptions: false,
  autoPlan: true,
  lastCentrifuge: null,
  joint: false,
};

/** @returns {Plan} */
export function currentPlan() {
  if (!state.plan) throw new Error("no plan yet");
  return state.plan;
}

/** @returns {CalibrationItem | null} */
export function activeItem() {
  return state.calibrations.find((c) => c.id === state.active) || null;
}

/**
 * @param {number} id
 * @returns {FileEntry | null}
 */
export function entryById(id) {
  return state.files.find((f) => f.id === id) || null;
}

/**
 * The plateau table a calibration is drawn on: its own, else the current data set's.
 * @param {CalibrationItem} item
 * @returns {Plateau[] | null}
 */
export function plateausFor(item) {
  if (item.plateaus) return item.plateaus;
  if (state.dataset) return state.dataset.plateaus;
  return null;
}

/** @returns {CalibrationItem[]} */
export function compareItems() {
  return state.calibrations.filter((c) => state.compareIds.has(c.id));
}

/**
 * The plateau table calibrations are compared on: the current data set, else the shown calibration's.
 * @returns {{ plan: Plan, plateaus: Plateau[], name: string } | null}
 */
export function comparisonBasis() {
  if (state.dataset) return { plan: state.dataset.plan, plateaus: state.dataset.plateaus, name: state.dataset.name };
  const active = activeItem();
  if (active && active.plateaus) return { plan: active.calibration.plan, plateaus: active.plateaus, name: active.name };
  return null;
}

/**
 * A new calibration, shown in Compare.
 * @param {Calibration} calibration
 * @param {Solution | null} solution
 * @param {string} name
 * @param {CalibrationItem["origin"]} origin
 * @param {number | null} entryId
 * @returns {CalibrationItem}
 */
export function addCalibration(calibration, solution, name, origin, entryId) {
  /** @type {CalibrationItem} */
  const item = { id: state.nextId++, calibration, solution, plateaus: null, name, origin, entryId };
  state.calibrations.push(item);
  state.compareIds.add(item.id);
  return item;
}

/**
 * Forgets calibrations; the shown one falls back to none.
 * @param {(item: CalibrationItem) => boolean} which
 */
export function removeCalibrations(which) {
  for (const item of state.calibrations.filter(which)) {
    state.compareIds.delete(item.id);
    if (state.active === item.id) state.active = null;
  }
  state.calibrations = state.calibrations.filter((c) => !which(c));
}

/** The data set of a joint fit has no file entry of its own. */
export const JOINT_ENTRY = -1;

/**
 * The files that can take part in a joint fit: data files read to a plateau table (refused ones too,
 * so that the fit says why), in the order they were dropped.
 * @returns {FileEntry[]}
 */
export function jointEntries() {
  return state.files.filter((f) => f.kind === "data" && f.status === "ready" && f.dataset !== null);
}

/**
 * The user actions panels announce; the controller registers them at startup.
 * @typedef {object} Actions
 * @property {(files: File[]) => void} openFiles  Files dropped or chosen.
 * @property {(entry: FileEntry) => void} selectFile  A file of the list chosen to show.
 * @property {(entry: FileEntry) => void} removeFile
 * @property {(entry: FileEntry, mode: FileEntry["planMode"]) => void} choosePlanMode  A file's plan: auto or the panel's.
 * @property {() => void} fitJointly  The "Fit jointly" button.
 * @property {(id: number, chosen: boolean) => void} chooseCompared  A calibration ticked or unticked in Compare.
 */

/**
 * @param {string} name
 * @returns {() => never}
 */
function unregistered(name) {
  return () => {
    throw new Error(`the action ${name} ran before the controller registered it`);
  };
}

/** @type {Actions} */
export const actions = {
  openFiles: unregistered("openFiles"),
  selectFile: unregistered("selectFile"),
  removeFile: unregistered("removeFile"),
  choosePlanMode: unregistered("choosePlanMode"),
  fitJointly: unregistered("fitJointly"),
  chooseCompared: unregistered("chooseCompared"),
};
