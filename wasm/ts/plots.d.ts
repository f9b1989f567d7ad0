/** One parameter as the tables show it, in the paper's order (plots.rs, the core's parameter rows). */
export interface ParameterRow {
  group: "bias" | "scale factor" | "cross-coupling" | "second order";
  /** U0x, k_xx, k_yx, k2_x...: the calibration JSON's names. */
  name: string;
  /** The output axis the parameter acts on (0, 1, 2). */
  output: number;
  value: number;
  sigma: number | null;
  unit: string;
  /** The value as the CLI and the HTML report print it. */
  valueText: string;
  /** Its standard uncertainty as they print it, or "—". */
  sigmaText: string;
}

/** One figure of the core's figure list (`accelcal::export::figures`): the same id and caption as in
 * the CLI's HTML report and the certificate. */
export interface Figure {
  /** fit, residuals, detection, time-series, errors, reading-uncertainty, orientation, allan... */
  id: string;
  caption: string;
  /** The SVG, or null when it could not be drawn (then `error` says why). */
  svg: string | null;
  error: string | null;
}
