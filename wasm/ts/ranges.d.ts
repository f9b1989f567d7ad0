/** Rows of a range of whole lines, parsed on its own by a RangeWorker (lines counted from 1). */
export interface ParsedRange {
  time: Float64Array;
  x: Float64Array;
  y: Float64Array;
  z: Float64Array;
  /** The measured rate (rad/s) per row; empty without a rate column. */
  omega: Float64Array;
  /** The temperature (°C) per row; empty without a temperature column. */
  temperature: Float64Array;
  /** The one array the number columns above are views of: transfer its buffer, and hand it back to
   * RangeWorker.takeRange once the range is merged. */
  storage: Float64Array;
  /** Indexes into labelNames. */
  labels: Uint32Array;
  labelNames: string[];
  lines: number;
  firstTimeLine: number | null;
  error: { line?: number; column?: number | null; message: string } | null;
}

/** A range a RangeWorker read: the bytes before its first line end and after its last, the whole
 * lines between parsed (null when there are none) and how many bytes those lines are. */
export interface RangeParts {
  head: Uint8Array;
  tail: Uint8Array;
  parsed: ParsedRange | null;
  wholeBytes: number;
}

/** A range for a helper worker (RawSession.nextRange): its number and bytes start..end of the file. */
export interface RangeJob {
  index: number;
  start: number;
  end: number;
}
