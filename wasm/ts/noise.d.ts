/** What a `NoiseSession` takes besides the log's bytes (the CLI's `accelcal noise` flags). */
export interface NoiseOptions {
  /** The file name the JSON's `source` gives. */
  source?: string;
  read?: ReadOptions;
  /** Every sample (a static log); else the times given, else the longest static interval. */
  whole?: boolean;
  fromS?: number | null;
  toS?: number | null;
}

/** The noise analysis: the JSON of `accelcal noise --json` and the Allan-deviation figures. */
export interface NoiseResult {
  /** Parses to a `NoiseDocument`. */
  json: string;
  figures: Figure[];
}

/** A fitted noise coefficient: value, standard uncertainty, 95 % interval, unit. */
export interface NoiseTermDocument {
  value: number;
  uncertainty: number;
  low: number;
  high: number;
  unit: string;
}

/** The bias instability read at the Allan deviation's floor. */
export interface BiasInstabilityDocument {
  value: number;
  low: number;
  high: number;
  tau_s: number;
  /** False when B is an upper bound (the lowest point is the longest τ). */
  floor_reached: boolean;
  unit: string;
}

/** One channel's Allan deviation and noise terms (`accelcal noise --json`). */
export interface NoiseChannelDocument {
  name: string;
  unit: string;
  tau_s: number[];
  adev: number[];
  adev_low: number[];
  adev_high: number[];
  edf: number[];
  terms: {
    velocity_random_walk: NoiseTermDocument | null;
    bias_instability: BiasInstabilityDocument | null;
    rate_random_walk: NoiseTermDocument | null;
    fit_chi2: number;
    fit_dof: number;
  };
}

/** The JSON of `accelcal noise --json` (core/src/formats/noise_json.rs). */
export interface NoiseDocument {
  source: string;
  interval: { basis: string; first_sample: number; samples: number; start_s: number; end_s: number };
  rate_hz: number;
  confidence: number;
  /** What the terms' ± and intervals cover. */
  uncertainty_scope: string;
  channels: NoiseChannelDocument[];
}
