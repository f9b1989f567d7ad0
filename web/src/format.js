// @ts-check
// Number and size formatting for the page.

/**
 * A number with `digits` significant digits (seven by default, at least the five the paper gives), or a dash.
 * @param {number | null | undefined} value
 * @param {number} [digits]
 * @returns {string}
 */
export function num(value, digits = 7) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "–";
  if (value === 0) return "0";
  const magnitude = Math.abs(value);
  if (magnitude >= 1e-3 && magnitude < 1e6) return value.toPrecision(digits);
  return value.toExponential(digits - 1);
}

/**
 * A set point or an input in g, as short as it is exact to six digits (10.12, not 10.120000000000001).
 * @param {number | null | undefined} value
 * @returns {string}
 */
export function short(value) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "–";
  return String(Number(value.toPrecision(6)));
}

/**
 * @param {number} bytes
 * @returns {string}
 */
export function formatBytes(bytes) {
  if (bytes >= 1 << 30) return `${(bytes / (1 << 30)).toFixed(2)} GiB`;
  if (bytes >= 1 << 20) return `${(bytes / (1 << 20)).toFixed(1)} MiB`;
  if (bytes >= 1 << 10) return `${(bytes / (1 << 10)).toFixed(1)} KiB`;
  return `${bytes} B`;
}

/**
 * A file name stem safe to download as.
 * @param {string | null | undefined} text
 * @returns {string}
 */
export function safeFileStem(text) {
  const stem = String(text || "calibration").replace(/\.[A-Za-z0-9]+$/, "").replace(/[^A-Za-z0-9._-]+/g, "_");
  return stem.slice(0, 60) || "calibration";
}

/** The axis names in order. */
export const AXES = /** @type {const} */ (["x", "y", "z"]);
