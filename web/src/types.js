// @ts-check
// Shared JSDoc types: the wasm crate's (from its generated .d.ts) and the page's own.

/** @typedef {import("../pkg/accelcal_wasm.js").Plan} Plan */
/** @typedef {import("../pkg/accelcal_wasm.js").Position} Position */
/** @typedef {import("../pkg/accelcal_wasm.js").Plateau} Plateau */
/** @typedef {import("../pkg/accelcal_wasm.js").Calibration} Calibration */
/** @typedef {import("../pkg/accelcal_wasm.js").Solution} Solution */
/** @typedef {import("../pkg/accelcal_wasm.js").SolveOptions} SolveOptions */
/** @typedef {import("../pkg/accelcal_wasm.js").RawResult} RawResult */
/** @typedef {import("../pkg/accelcal_wasm.js").RawSessionOptions} RawSessionOptions */
/** @typedef {import("../pkg/accelcal_wasm.js").ReadOptions} ReadOptions */
/** @typedef {import("../pkg/accelcal_wasm.js").DetectOptions} DetectOptions */
/** @typedef {import("../pkg/accelcal_wasm.js").Evaluation} Evaluation */
/** @typedef {import("../pkg/accelcal_wasm.js").ReportOptions} ReportOptions */
/** @typedef {import("../pkg/accelcal_wasm.js").MethodName} MethodName */
/** @typedef {import("../pkg/accelcal_wasm.js").ModelName} ModelName */
/** @typedef {import("../pkg/accelcal_wasm.js").SimulationOptions} SimulationOptions */

/**
 * Assignment options the CLI has (--max-error, --max-tilt); sent only when the engine takes them.
 * @typedef {{ maxErrorG?: number | null, maxTiltDeg?: number | null }} AssignExtras
 */

/**
 * A plateau table to calibrate: from a raw log (with `raw`) or a plateau CSV.
 * @typedef {object} Dataset
 * @property {string} name
 * @property {Plan} plan
 * @property {Plateau[]} plateaus
 * @property {RawResult | null} raw
 * @property {File | null} file  The log, for re-runs and the compensated CSV.
 * @property {number} entryId  The file entry it came from (-1 for a joint fit's).
 * @property {string | null} [planReason]  A plateau table's plan recognised from its labels, and why.
 * @property {JointInfo | null} [joint]  For a joint fit of several files: its files.
 */

/**
 * What the page keeps of a joint fit, with its calibration and its data set.
 * @typedef {object} JointInfo
 * @property {import("../pkg/accelcal_wasm.js").CalibrationRecord} record
 * @property {import("../pkg/accelcal_wasm.js").JointPart} part
 * @property {number[]} entryIds  The file entries that took part, in order.
 * @property {string[]} kinds  Each file's rig: "centrifuge" or "gravityField".
 */

/**
 * The output unit a file's numbers seem to be in, and why.
 * @typedef {object} UnitGuess
 * @property {string} value
 * @property {string} reason
 * @property {boolean} edited  True once the person changed it.
 */

/**
 * The DOM of one entry in the file list.
 * @typedef {object} FileView
 * @property {HTMLLIElement} li
 * @property {HTMLButtonElement} select
 * @property {HTMLDivElement} meta
 * @property {HTMLDivElement} unit
 * @property {HTMLProgressElement} bar
 * @property {HTMLButtonElement} cancel
 * @property {HTMLButtonElement} remove
 * @property {HTMLParagraphElement} error
 * @property {HTMLDivElement} plan  The plan the log was read with, and why (recognised or chosen).
 * @property {HTMLSelectElement} planMode  This file's plan: "auto" or the plan panel's.
 */

/**
 * One dropped (or simulated) file.
 * @typedef {object} FileEntry
 * @property {number} id
 * @property {File} file
 * @property {string} name
 * @property {"data" | "json" | "plan"} kind  By the name; "data" is a raw log or a plateau table.
 * @property {"dropped" | "example"} origin
 * @property {"loading" | "ready" | "failed" | "cancelled"} status
 * @property {string | null} error
 * @property {Dataset | null} dataset
 * @property {number | null} calibrationId  For a calibration file: the calibration it holds.
 * @property {Plan | null} plan  For a plan file: the plan.
 * @property {UnitGuess | null} unit
 * @property {number | null} job  The worker job reading it.
 * @property {"auto" | "plan"} planMode  Raw logs: plan recognised by the core, or the plan panel's.
 * @property {FileView} view
 */

/**
 * A calibration the page holds.
 * @typedef {object} CalibrationItem
 * @property {number} id
 * @property {string} name
 * @property {Calibration} calibration
 * @property {Solution | null} solution  For calibrations computed here.
 * @property {Plateau[] | null} plateaus  The table it was fitted to.
 * @property {"computed" | "loaded" | "stored" | "shared" | "paper"} origin
 * @property {number | null} entryId  The file it came from.
 * @property {BudgetInfo | null} [budget]  The record's budget and version 2 JSON (calibrateRecord).
 * @property {JointInfo | null} [joint]  For a joint fit: its files and each one's σ.
 */

/**
 * What the version 2 calibration JSON holds that the page shows (checked against the core's document
 * by wasm/tests/typescript.rs).
 * @typedef {import("../pkg/accelcal_wasm.js").CalibrationDocument} BudgetRecord
 */

/**
 * The budget of a calibration computed here.
 * @typedef {object} BudgetInfo
 * @property {string} json  The version 2 calibration JSON, as the CLI's `-o` writes it.
 * @property {string} scope  What the ± covers.
 * @property {string[]} notes
 * @property {boolean} stated  True when the plan states rig tolerances.
 * @property {BudgetRecord} record  The parsed JSON.
 */

/**
 * @typedef {{ name: string, svg: string }} PlotFile
 */

/**
 * How long reading a file took, kept on `window.accelcalTimings` for the speed measurement.
 * @typedef {object} JobTiming
 * @property {number} seconds  From the start of the job to its result.
 * @property {number} bytes
 * @property {Record<string, number>} profile  Seconds by phase, as the parsing worker counted them.
 */

export {};
