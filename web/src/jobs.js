// @ts-check
// The parsing worker (worker.js) as promises: one job at a time, progress by callback, cancel by
// terminating the worker (a fresh one starts with the next job).

/** @typedef {import("./types.js").RawResult} RawResult */

/**
 * @typedef {object} Progress
 * @property {number} bytes
 * @property {number} total
 * @property {string} phase
 */

/**
 * What a finished job posts: the result, and for the example the simulated file.
 * @typedef {object} JobDone
 * @property {RawResult & { blob?: Blob, written?: number, warning?: string | null, outside?: string | null }} result
 * @property {File} [file]
 * @property {number} [seconds]
 * @property {Record<string, number>} [profile]  A parse job's seconds by phase (the speed measurement).
 */

/**
 * @typedef {object} Job
 * @property {(done: JobDone) => void} resolve
 * @property {(error: Error) => void} reject
 * @property {((progress: Progress) => void) | undefined} onProgress
 */

/** @type {Worker | null} */
let worker = null;
/** @type {Map<number, Job>} */
const jobs = new Map();
let jobCounter = 1;

/**
 * @param {unknown} value
 * @returns {value is Record<string, unknown>}
 */
function isRecord(value) {
  return typeof value === "object" && value !== null;
}

/** @returns {Worker} */
function getWorker() {
  if (worker) return worker;
  const fresh = new Worker("worker.js", { type: "module" });
  fresh.onmessage = (event) => {
    /** @type {unknown} */
    const message = event.data;
    if (!isRecord(message) || typeof message.id !== "number") return;
    const job = jobs.get(message.id);
    if (!job) return;
    if (message.type === "progress") {
      if (job.onProgress) {
        job.onProgress({ bytes: Number(message.bytes), total: Number(message.total), phase: String(message.phase) });
      }
    } else if (message.type === "done") {
      jobs.delete(message.id);
      job.resolve(/** @type {JobDone} */ (/** @type {unknown} */ (message)));
    } else if (message.type === "error") {
      jobs.delete(message.id);
      job.reject(new Error(String(message.message)));
    }
  };
  fresh.onerror = (event) => {
    const error = new Error(event.message || "the worker failed");
    for (const job of jobs.values()) job.reject(error);
    jobs.clear();
    worker = null;
  };
  worker = fresh;
  return fresh;
}

/**
 * Starts a job; `transfer` lists what moves to the worker (a WritableStream to write into).
 * @param {Record<string, unknown>} message
 * @param {(progress: Progress) => void} [onProgress]
 * @param {Transferable[]} [transfer]
 * @returns {{ id: number, promise: Promise<JobDone> }}
 */
export function runJob(message, onProgress, transfer = []) {
  const id = jobCounter++;
  /** @type {Promise<JobDone>} */
  const promise = new Promise((resolve, reject) => {
    jobs.set(id, { resolve, reject, onProgress });
  });
  getWorker().postMessage({ ...message, id }, transfer);
  return { id, promise };
}

/** The message a cancelled job rejects with. */
export const CANCELLED = "cancelled";

/**
 * Cancels a job: the worker is stopped, and every job it had fails.
 * @param {number} id
 */
export function cancelJob(id) {
  if (!jobs.has(id)) return;
  if (worker) worker.terminate();
  worker = null;
  for (const [otherId, other] of jobs) {
    other.reject(new Error(otherId === id ? CANCELLED : "cancelled with another job"));
  }
  jobs.clear();
}
