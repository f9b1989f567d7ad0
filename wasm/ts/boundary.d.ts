/** A vector in the sensor frame: x, y, z. */
export type Vec3 = [number, number, number];
/** A 3×3 matrix, row-major; row = output axis, column = input axis. */
export type Mat3 = [Vec3, Vec3, Vec3];
/** A signed sensor axis such as "+X" or "-Z". */
export type SignedAxis = string;

export type Rig =
  | { kind: "centrifuge"; radiusM: number; gravityMS2: number; elementPositionsM: [Vec3, Vec3, Vec3] }
  | { kind: "gravityField"; gravityMS2: number };

export interface Position {
  label: string;
  /** Axis toward the spin axis; null on a gravity rig. */
  towardCentre: SignedAxis | null;
  up: SignedAxis;
  stepsG: number[];
}

export interface Plan {
  name: string;
  description: string;
  rig: Rig;
  positions: Position[];
  /** The rig's [rig.uncertainty] standard uncertainties (k = 1); null or absent when the plan states none. */
  rigUncertainty?: RigUncertainty | null;
}

/** Standard uncertainties (k = 1) of the rig; gravity-field plans take alignmentDeg and gravityRel only. */
export interface RigUncertainty {
  radiusM?: number | null;
  /** Each component of each element's offset (m). */
  elementPositionsM?: number | null;
  /** The angular rate, relative, one systematic value for the campaign. */
  rateRel?: number | null;
  /** Mounting misalignment (degrees) about each axis, each position on its own. */
  alignmentDeg?: number | null;
  gravityRel?: number | null;
  /** The temperature sensor's standard uncertainty (K), each plateau's reading on its own. */
  temperatureK?: number | null;
}

export interface SampleSpan { start: number; end: number; startTimeS: number | null; endTimeS: number | null }

export interface Plateau {
  /** Index into plan.positions. */
  position: number;
  label: string;
  setG: number;
  mean: Vec3;
  std: Vec3 | null;
  count: number | null;
  span: SampleSpan | null;
  /** The rig's measured mean rate (rad/s) over the plateau, when the log carried one. */
  omegaRadS?: number | null;
  /** Each channel's variance of the mean from batch means (correlated noise), when it was used. */
  meanVariance?: Vec3 | null;
  /** The sensor's mean temperature over the plateau (°C), when the data carried one. */
  temperatureC?: number | null;
}

export interface Model { bias: Vec3; matrix: Mat3; secondOrder: Vec3 | null }

export interface ModelSelection {
  criterion: "F test" | "BIC";
  linearChi2Dof: number | null;
  quadraticChi2Dof: number | null;
  /** Per channel: the F statistic, or BIC(linear) − BIC(quadratic). */
  statistic: Vec3;
  /** The F test's 99.9% critical values; null for BIC. */
  threshold: Vec3 | null;
  chosen: ModelName;
}

export interface Exclusion { plateau: number; position: number; setG: number; kind: "saturated" | "by hand" | "outlier"; reason: string }

export interface FitSummary {
  residualRms: number;
  chi2Dof: number | null;
  condition: number;
  plateaus: number;
  /** Whether the model passes its χ² test; null when it cannot be tested. */
  adequate?: boolean | null;
  /** What the ± rests on: "plateau variances", "plateau variances scaled for misfit", "residual scatter", "unknown". */
  uncertaintyBasis?: string | null;
  modelSelection?: ModelSelection | null;
  excluded?: Exclusion[];
}

/** The core's solvers (`Method::ALL`); wasm/tests/typescript.rs checks the list. */
export type MethodName = "lsq" | "paper" | "ferraris" | "ellipsoid";
/** One solver as methods() gives it: its name and what it does, in the core's words. */
export interface MethodInfo { name: MethodName; description: string }
export type ModelName = "linear" | "quadratic";

export interface Calibration {
  method: MethodName;
  model: Model;
  outputUnit: string;
  gravityMS2: number;
  /** Standard uncertainties (1σ), same layout as the model. */
  uncertainty: Model | null;
  fit: FitSummary;
  plan: Plan;
  source: string;
  /** Everything the user was warned about when the calibration was made. */
  warnings?: string[];
}

export interface SolveOptions {
  method?: MethodName | null;
  /** "auto" (the default) fits both and chooses by the F test or BIC. */
  model?: ModelName | "auto" | null;
  outputUnit?: string | null;
  source?: string | null;
  /** Output rails [low, high]: plateaus at or beyond them are saturated and left out. */
  rails?: [number, number] | null;
  /** When the model fails its χ² test, a plateau above this studentized residual is left out if that makes the test pass (lsq, default 4); 0 turns it off. */
  outlierThreshold?: number | null;
  /** Plateaus to leave out by hand: position index (0-based) and set point. */
  exclude?: { position: number; setG: number }[];
  /** Accept an exactly determined fit; its uncertainty is then unknown. */
  allowExact?: boolean | null;
  /** Also fit the thermal model (the CLI's --thermal): every plateau needs a temperature. */
  thermal?: boolean | null;
  /** T_ref of the thermal model (°C); 25 when null. */
  referenceTemperature?: number | null;
}

export interface PlateauResidual { plateau: number; residual: Vec3; normalized: Vec3 | null }

export interface SimulationOptions {
  plan: Plan;
  /** "table2" (default: Zhang et al. 2022, Table 2), "table3", or a model. */
  model?: "table2" | "table3" | Model;
  seed?: number;
  rateHz?: number;
  holdS?: number;
  noiseStd?: Vec3;
  /** The temperature example: the core's example thermal sensor through -40, -10, 25, 55 and 85 °C. */
  thermalExample?: boolean;
}

export interface ReadOptions {
  /** Three column names or 1-based indexes for x, y, z, "A,B,C"; null for the automatic choice. */
  columns?: string | null;
  /** Sample rate when the log has no time column. */
  rateHz?: number | null;
  delimiter?: "comma" | "tab" | "semicolon" | "whitespace" | null;
  /** A column whose text labels each sample (labelled logs). */
  label?: string | null;
  /** The time column, by name or 1-based index. */
  time?: string | null;
  /** The centrifuge's measured rate column (rpm when its name says so, else rad/s). */
  rateColumn?: string | null;
  /** The temperature column (°C), by name or 1-based index; else one named like a temperature. */
  temperatureColumn?: string | null;
}

export interface DetectOptions {
  /** Samples must stay within this many σ of the plateau mean. */
  band?: number | null;
  /** Shortest plateau (s). */
  minDurationS?: number | null;
  /** Noise standard deviation (output unit) instead of the estimate. */
  noise?: number | null;
  /** Time cut from both ends of each plateau (s). */
  settleS?: number | null;
  /** Largest difference (g) between a plateau and the step it is assigned to. */
  maxErrorG?: number | null;
  /** Gravity plans: largest tilt (degrees) of a plateau from its axis. */
  maxTiltDeg?: number | null;
  /** Calibrate on what is there when missing steps leave a parameter without redundancy. */
  allowPartial?: boolean;
  /** Each plateau mean's type A as s/√n even where batch means show correlated noise. */
  whiteNoiseTypeA?: boolean;
}

/** Something the core's session found; severity "error" is a refusal. */
export interface Finding { kind: string; severity: "note" | "warning" | "error"; message: string; plateaus: number[] }

export interface RawSessionOptions {
  plan: Plan;
  /** Plan "auto": the core recognises the log's plan among `plan` (when a centrifuge plan), tumble6 and free. */
  recognise?: boolean | null;
  read?: ReadOptions;
  detect?: DetectOptions;
}

/** The plan recognised for a log and why. */
export interface PlanChoice { plan: Plan; reason: string }
/** What a dropped file is, by the core's sniffing (the CLI's decision). */
export interface Sniffed { kind: "raw-log" | "labelled-log" | "imucal-session" | "plateau-table" | "calibration-json" | "imucal-json" | "plan-toml"; description: string; label: string | null }

export interface ReaderInfo {
  delimiter: string;
  hasHeader: boolean;
  /** Column names from the file (or "column 1"...). */
  columns: string[];
  /** The columns used as x, y, z. */
  chosen: string[];
  reason: string;
  time: string;
  labels: string[];
  description: string;
  /** The temperature column found (by name) or named, or null. */
  temperature: string | null;
}

export interface DetectedPlateau {
  start: number;
  end: number;
  startTimeS: number | null;
  endTimeS: number | null;
  mean: Vec3;
  std: Vec3;
  count: number;
  /** The plan position and step it was assigned to, or null for an extra plateau. */
  position: number | null;
  setG: number | null;
  label: string | null;
}

/** Evenly spaced samples of the whole log. */
export interface Preview { time: Float64Array; channels: [Float64Array, Float64Array, Float64Array] }

export interface RawResult {
  header: ReaderInfo | null;
  samples: number;
  bytes: number;
  /** The plateau table assigned to the plan's steps, what the solvers take. */
  plateaus: Plateau[];
  detected: DetectedPlateau[];
  /** Plan steps with no plateau, in words. */
  missing: string[];
  /** Plateaus that match no step, in words. */
  extra: string[];
  report: string[];
  noise: Vec3 | null;
  /** True for a labelled log (averaged per label, no detection). */
  labelled: boolean;
  /** The core's plot inputs of this log, packed: open them with `new LogViews(views)`. */
  views: Uint8Array;
  preview: Preview;
  /** Everything the core found: notes, warnings and errors. */
  findings: Finding[];
  /** Why the log does not fit its plan (the CLI's message), or null. */
  refusal: string | null;
  /** Plan "auto": the plan recognised and why; null when the plan was given. */
  planChoice: PlanChoice | null;
  /** The output unit the core guesses from the log's numbers. */
  unitGuess: GuessedUnit;
}

/** The core's guess of a file's output unit: counts for integer samples, m/s² or g by the length at rest, else V. */
export interface GuessedUnit {
  unit: string;
  reason: string;
}

export interface EvaluationError {
  /** |error| on the active (radial) axis as the paper's Table 4 reports it; the largest component without one. */
  absolute: number;
  error: Vec3;
  compensated: Vec3;
}
export interface EvaluationRow {
  label: string;
  position: number;
  setG: number;
  activeAxis: number | null;
  input: Vec3;
  /** One per calibration, in the order given. */
  errors: EvaluationError[];
}
/** maxAbsolute and rmsAbsolute: the core's headline rule (active-axis errors when a row has an active axis, else every component). */
export interface EvaluationSummary { maxAbsolute: number; rmsAbsolute: number; max: Vec3; rms: Vec3 }
export interface Evaluation { rows: EvaluationRow[]; summaries: EvaluationSummary[] }

export interface ReportOptions {
  calibration: Calibration;
  title?: string;
  /** The plateau table the calibration was fitted to. */
  plateaus?: Plateau[];
  warnings?: string[];
  files?: string[];
  /** Calibrations compared on one plateau table (the paper's Table 4). */
  compare?: { plan: Plan; plateaus: Plateau[]; calibrations: Calibration[]; names: string[] } | null;
  /** The record's version 2 calibration JSON: its budget gives the reading-uncertainty figure. */
  record?: string | null;
}

export interface Solution {
  calibration: Calibration;
  residuals: PlateauResidual[];
  parameterNames: string[];
  covariance: number[][] | null;
  warnings: string[];
  saturated: number[];
  outliers: number[];
}
