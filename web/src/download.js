// @ts-check
// Saving a file from the page.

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
