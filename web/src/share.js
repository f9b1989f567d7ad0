// @ts-check
// The read-only banner of a permalink (a calibration packed into the address after #); the controller
// opens the link.

import { $ } from "./dom.js";
import { state } from "./state.js";

/**
 * The page shows a shared calibration, read-only.
 * @param {string} text  What it is.
 */
export function showReadonly(text) {
  state.readonly = true;
  document.body.classList.add("readonly");
  $("readonly-banner").hidden = false;
  $("readonly-text").textContent = text;
}

/** @param {string} text  Why the link holds no calibration. */
export function showLinkError(text) {
  $("readonly-banner").hidden = false;
  $("readonly-text").textContent = text;
}

export function leaveReadonly() {
  state.readonly = false;
  document.body.classList.remove("readonly");
  $("readonly-banner").hidden = true;
  history.replaceState(null, "", location.pathname + location.search);
}

export function setupReadonly() {
  $("readonly-leave").addEventListener("click", leaveReadonly);
}
