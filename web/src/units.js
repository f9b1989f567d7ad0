// @ts-check
// The output unit a file's numbers are in, guessed from its columns: integer samples are counts, floats
// that read about 9.8 at rest are m/s², anything else volts (the paper's unit).

/** @typedef {import("./types.js").RawResult} RawResult */
/** @typedef {import("./types.js").Plateau} Plateau */
/** @typedef {import("./types.js").UnitGuess} UnitGuess */

const STANDARD_GRAVITY = 9.80665;

/**
 * @param {number[]} values
 * @returns {number}
 */
function median(values) {
  const sorted = [...values].sort((a, b) => a - b);
  return sorted.length === 0 ? Number.NaN : sorted[Math.floor(sorted.length / 2)];
}

/**
 * The median length of the mean vector of plateaus at rest (set point 0 g), or of all plateaus when none
 * is at rest (a gravity-field session), or of the samples when nothing was assigned.
 * @param {Plateau[]} plateaus
 * @param {Float64Array[] | null} samples
 * @returns {number}
 */
function restMagnitude(plateaus, samples) {
  const rest = plateaus.filter((p) => p.setG === 0);
  const use = rest.length > 0 ? rest : plateaus;
  if (use.length > 0) return median(use.map((p) => Math.hypot(p.mean[0], p.mean[1], p.mean[2])));
  if (!samples || samples.length !== 3) return Number.NaN;
  const [x, y, z] = samples;
  const count = Math.min(x.length, y.length, z.length);
  const step = Math.max(1, Math.floor(count / 2000));
  /** @type {number[]} */
  const norms = [];
  for (let i = 0; i < count; i += step) norms.push(Math.hypot(x[i], y[i], z[i]));
  return median(norms);
}

/**
 * @param {string[]} names  The three channel columns.
 * @param {Float64Array[] | null} samples  Samples of the three channels, when the file had them.
 * @param {Plateau[]} plateaus
 * @returns {UnitGuess}
 */
export function guessUnit(names, samples, plateaus) {
  const columns = names.length > 0 ? `columns ${names.join(", ")}` : "the columns";
  if (samples && samples.every((c) => c.length > 0 && c.every((v) => Number.isInteger(v)))) {
    return { value: "counts", reason: `${columns} hold integers`, edited: false };
  }
  const magnitude = restMagnitude(plateaus, samples);
  if (Number.isFinite(magnitude) && Math.abs(magnitude - STANDARD_GRAVITY) < 1.5) {
    return { value: "m/s²", reason: `${columns} read ${magnitude.toFixed(2)} at rest, about 1 g in m/s²`, edited: false };
  }
  const shown = Number.isFinite(magnitude) ? `; ${magnitude.toPrecision(3)} at rest` : "";
  return { value: "V", reason: `${columns} are not integers nor m/s²${shown}`, edited: false };
}

/**
 * The guess for a raw log's result.
 * @param {RawResult} result
 * @returns {UnitGuess}
 */
export function unitOfRaw(result) {
  const names = result.header ? result.header.chosen : [];
  const channels = result.preview ? [...result.preview.channels] : null;
  return guessUnit(names, channels, result.plateaus);
}
