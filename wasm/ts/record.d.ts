/** One data file: its plan, plateaus and its session's findings (none for a plateau table). */
export interface DataSet {
  name: string;
  plan: Plan;
  plateaus: Plateau[];
  /** Its session's findings; one of severity "error" refuses the file. */
  findings?: Finding[];
  /** Why its plan was recognised (plan "auto"), or null. */
  planReason?: string | null;
  sourceSha256?: string | null;
}

export interface JointSourceFit {
  name: string;
  plan: string;
  /** Its plateaus in the merged table: first .. first + count. */
  first: number;
  count: number;
  chi2PerEquation: number | null;
  /** Why the file cannot be fitted alone with the joint model, or null. */
  aloneError: string | null;
  /** Each parameter's σ fitted alone, in JointPart.names order; null without one. */
  aloneSigmas: number[] | null;
}

export interface JointPart {
  sources: JointSourceFit[];
  /** The parameter names in the paper's order (Zhang et al. 2022, Table 2), the order of the σ lists. */
  names: string[];
  /** Each parameter's σ in the joint fit (solver's, from its covariance), in names order. */
  sigmas: number[] | null;
  /** The CLI's table of each parameter's σ with all files and with each file alone. */
  sigmaTable: string;
}

/** The members of the version 2 calibration JSON (`calibrationJson`) that the page reads; the file has
 *  more. Absent without a budget. */
export interface CalibrationDocument {
  /** What the ± covers. */
  uncertainty_scope?: string;
  budget_notes?: string[];
  coverage_factor?: number;
  /** The expanded uncertainties U = k·u, in the model's layout. */
  expanded?: UncertaintyDocument;
  uncertainty_budget?: BudgetRowDocument[];
  /** The thermal model (version 3), when the calibration has one. */
  thermal?: ThermalDocument;
}

/** `"thermal"`: each parameter group as a polynomial in T − T_ref. */
export interface ThermalDocument {
  reference_c: number;
  /** The plateaus' temperatures (°C): where the polynomials are evidence. */
  range_c: number[];
  temperatures_c: number[];
  model: string;
  /** Each group's degree (0 to 3), by the group's name. */
  degrees: Record<string, number>;
  /** Channels x, y, z. */
  channels: ThermalChannelDocument[];
  weighted: boolean;
  adequate: boolean;
  selection: string[];
  /** What each `u` covers (type A, the temperature sensor, the rig's type B). */
  uncertainty: string;
}

export interface ThermalChannelDocument {
  /** The coefficient of (T − T_ref)^degree of each parameter, with its standard uncertainty. */
  terms: { parameter: string; degree: number; value: number; u: number; u_by_source?: Record<string, number> }[];
  covariance: number[][];
  chi2: number;
  dof: number;
}

export interface UncertaintyDocument { bias: Vec3; matrix: Mat3; second_order: Vec3 | null }

/** One parameter's row of the budget: each source's standard uncertainty (k = 1), null where it has none. */
export interface BudgetRowDocument {
  parameter: string;
  noise: number | null;
  radius: number | null;
  element_positions: number | null;
  rate: number | null;
  alignment: number | null;
  gravity: number | null;
  closed_form_bias: number | null;
}

/** The core's calibration record: what the CLI's calibrate makes of the same data. */
export interface CalibrationRecord {
  /** The solution; with a budget its uncertainty is the combined one, its warnings every warning. */
  solution: Solution;
  /** The plan and plateau table fitted (merged for a joint fit). */
  plan: Plan;
  plateaus: Plateau[];
  /** The version 2 calibration JSON, byte for byte the CLI's. */
  calibrationJson: string;
  /** What the ± covers. */
  scope: string;
  notes: string[];
  /** The files and their plans, in the CLI's words. */
  files: string[];
  joint: JointPart | null;
  /** The Table 4 style check's headline error on the stored plateaus (g), or null. */
  headlineErrorG: number | null;
}
