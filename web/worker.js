// The parsing worker: streams a file through the wasm RawSession in fixed-size slices, so a log of any
// size is never held in memory whole, and the page stays responsive. One job at a time; the page cancels a
// job by terminating this worker and starting a new one.

import init, { RawSession, Simulation, CompensatedCsvWriter } from "./pkg/accelcal_wasm.js";

const CHUNK_BYTES = 8 * 1024 * 1024;
const ready = init();

self.onmessage = async (event) => {
  const job = event.data;
  try {
    await ready;
    if (job.type === "parse") {
      await parse(job);
    } else if (job.type === "example") {
      await example(job);
    } else if (job.type === "compensate") {
      await compensate(job);
    } else {
      throw new Error(`unknown job ${String(job.type)}`);
    }
  } catch (error) {
    self.postMessage({ type: "error", id: job.id, message: messageOf(error) });
  }
};

function messageOf(error) {
  return error instanceof Error ? error.message : String(error);
}

function progress(id, bytes, total, phase) {
  self.postMessage({ type: "progress", id, bytes, total, phase });
}

/// Reads `file` slice by slice into `sink(chunk)`.
async function streamFile(id, file, sink, phase) {
  const total = file.size;
  let offset = 0;
  progress(id, 0, total, phase);
  while (offset < total) {
    const end = Math.min(offset + CHUNK_BYTES, total);
    const chunk = new Uint8Array(await file.slice(offset, end).arrayBuffer());
    sink(chunk);
    offset = end;
    progress(id, offset, total, phase);
  }
}

/// Transferable buffers of a result (the Float64Arrays of the envelope).
function transfers(result) {
  const list = [];
  const envelope = result && result.envelope;
  if (envelope) {
    for (const key of Object.keys(envelope)) {
      const value = envelope[key];
      if (value instanceof Float64Array) list.push(value.buffer);
      if (Array.isArray(value)) for (const v of value) if (v instanceof Float64Array) list.push(v.buffer);
    }
  }
  return list;
}

async function parse(job) {
  const started = performance.now();
  const session = new RawSession(job.options);
  try {
    await streamFile(job.id, job.file, (chunk) => session.push(chunk), "reading");
    const result = session.finish();
    const seconds = (performance.now() - started) / 1000;
    self.postMessage({ type: "done", id: job.id, result, seconds }, transfers(result));
  } finally {
    session.free();
  }
}

async function example(job) {
  const started = performance.now();
  const simulation = new Simulation(job.simulation);
  const session = new RawSession(job.options);
  const parts = [];
  try {
    let bytes = 0;
    const total = simulation.estimatedBytes();
    for (;;) {
      const chunk = simulation.nextChunk();
      if (chunk === undefined) break;
      parts.push(chunk);
      session.push(chunk);
      bytes += chunk.length;
      progress(job.id, bytes, Math.max(total, bytes), "simulating");
    }
    const result = session.finish();
    const file = new File(parts, job.fileName, { type: "text/csv" });
    const seconds = (performance.now() - started) / 1000;
    self.postMessage({ type: "done", id: job.id, result, file, truth: simulation.truth(), seconds },
      transfers(result));
  } finally {
    session.free();
    simulation.free();
  }
}

async function compensate(job) {
  const writer = new CompensatedCsvWriter(job.calibration, job.options);
  const parts = [];
  try {
    await streamFile(job.id, job.file, (chunk) => {
      const out = writer.push(chunk);
      if (out.length > 0) parts.push(out);
    }, "compensating");
    const last = writer.finish();
    if (last.length > 0) parts.push(last);
    const blob = new Blob(parts, { type: "text/csv" });
    self.postMessage({ type: "done", id: job.id, result: { blob } });
  } finally {
    writer.free();
  }
}
