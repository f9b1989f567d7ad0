// @ts-check
// The permalink: a calibration packed into the address after #, opened read-only.

import * as wasm from "../pkg/accelcal_wasm.js";
import { $, messageOf } from "./dom.js";
import { showPlan } from "./plan-editor.js";
import { addCalibration, state } from "./state.js";
import { refresh } from "./pipeline.js";
import { showTab } from "./tabs.js";
import { storedBudget } from "./files.js";

const PERMALINK_LIMIT = 16384;

/** @param {string} fragment  The address after #. */
export function openPermalink(fragment) {
  try {
    if (fragment.length > PERMALINK_LIMIT) {
      throw new Error(`the link is ${fragment.length} characters; a permalink has at most ${PERMALINK_LIMIT}`);
    }
    const record = wasm.permalinkDecodeRecord(fragment);
    const calibration = wasm.calibrationFromJson(record);
    state.readonly = true;
    document.body.classList.add("readonly");
    $("readonly-banner").hidden = false;
    $("readonly-text").textContent = `${calibration.source || "calibration"} (${calibration.method}, plan ${calibration.plan.name}).`;
    const item = addCalibration(calibration, null, `shared: ${calibration.source || calibration.method}`, "shared", null);
    item.budget = storedBudget(record);
    showPlan(calibration.plan);
    state.active = item.id;
    refresh();
    showTab("results");
  } catch (error) {
    $("readonly-banner").hidden = false;
    $("readonly-text").textContent = `This link does not hold a valid calibration: ${messageOf(error)}`;
  }
}

export function leaveReadonly() {
  state.readonly = false;
  document.body.classList.remove("readonly");
  $("readonly-banner").hidden = true;
  history.replaceState(null, "", location.pathname + location.search);
}
