// @ts-check
// Saving a file from the page: a download of what is already made, or a file on disk written as it is
// made (the File System Access API, where the browser has it).

import { $, el } from "./dom.js";
import { formatBytes } from "./format.js";

/**
 * Offers `content` as a download named `name`; says so under the export buttons.
 * @param {string} name
 * @param {string | Blob | Uint8Array<ArrayBuffer>} content
 * @param {string} type
 */
export function download(name, content, type) {
  const blob = content instanceof Blob ? content : new Blob([content], { type });
  const url = URL.createObjectURL(blob);
  const link = el("a", { href: url, download: name });
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30000);
  $("export-status").textContent = `Saved ${name} (${formatBytes(blob.size)}).`;
}

/**
 * The options of the File System Access API's save picker (TypeScript's DOM types do not have it yet).
 * @typedef {object} SaveFilePickerOptions
 * @property {string} [suggestedName]
 * @property {{ description?: string, accept: Record<string, string[]> }[]} [types]
 */

/** @typedef {(options?: SaveFilePickerOptions) => Promise<FileSystemFileHandle>} ShowSaveFilePicker */

/**
 * A file on disk that bytes are written into as they are made.
 * @typedef {object} SaveStream
 * @property {WritableStream<Uint8Array>} stream  Transferable to the worker; it forwards to the file.
 * @property {string} name  The name the person chose.
 */

/**
 * Asks where to save `name` and opens it for writing, or gives null when the browser has no File System
 * Access API. Closing the dialog rejects with the picker's AbortError.
 * @param {string} name
 * @param {string} type  The MIME type.
 * @param {string} description
 * @param {string} extension  With its dot.
 * @returns {Promise<SaveStream | null>}
 */
export async function openSaveStream(name, type, description, extension) {
  const w = /** @type {Window & { showSaveFilePicker?: ShowSaveFilePicker }} */ (window);
  if (typeof w.showSaveFilePicker !== "function") return null;
  const handle = await w.showSaveFilePicker({ suggestedName: name, types: [{ description, accept: { [type]: [extension] } }] });
  const writer = (await handle.createWritable()).getWriter();
  // A stream made here can be transferred to the worker (a file's own stream may not be); each chunk
  // written into it waits for the file, so the worker is held back to the disk's pace.
  /** @type {WritableStream<Uint8Array>} */
  const stream = new WritableStream({
    write: (chunk) => writer.write(chunk),
    close: () => writer.close(),
    abort: (reason) => writer.abort(reason),
  });
  return { stream, name: handle.name };
}

/** Above this size a file held in memory until it is saved is worth a warning. */
export const MEMORY_WARNING_BYTES = 1e9;
