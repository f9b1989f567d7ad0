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
