// @ts-check
// The core's plot inputs of the shown log (its envelope with the plateaus marked, its preview samples):
// the worker's session packs them into the RawResult's `views` bytes; here they are opened once into the
// wasm handle that plotDetection, the figures and the HTML report take.

import * as wasm from "../pkg/accelcal_wasm.js";

/** @typedef {import("./types.js").RawResult} RawResult */

/** @type {{ raw: RawResult, views: wasm.LogViews } | null} */
let opened = null;

/**
 * The handle of a log's views, opened on first use; the previous log's handle is freed. Null when the
 * result has no views or they do not open (the views that need them then show no log plots).
 * @param {RawResult | null | undefined} raw
 * @returns {wasm.LogViews | null}
 */
export function logViews(raw) {
  if (!raw || !raw.views) return null;
  if (opened && opened.raw === raw) return opened.views;
  if (opened) opened.views.free();
  opened = null;
  try {
    opened = { raw, views: new wasm.LogViews(raw.views) };
  } catch (error) {
    console.warn(`the log's plot inputs do not open: ${error instanceof Error ? error.message : String(error)}`);
    return null;
  }
  return opened.views;
}

/** @type {wasm.LogViews | null} */
let none = null;

/**
 * The handle of a log's views, or the views of no log (the figures of a calibration alone).
 * @param {RawResult | null | undefined} raw
 * @returns {wasm.LogViews}
 */
export function logViewsOrNone(raw) {
  const views = logViews(raw);
  if (views) return views;
  if (!none) none = wasm.LogViews.empty();
  return none;
}
