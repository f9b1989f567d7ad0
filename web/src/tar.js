// @ts-check
// A POSIX ustar archive of a few text files, written in the page (so "each plot" is one download).

const BLOCK = 512;

/**
 * @param {Uint8Array} header
 * @param {number} offset
 * @param {number} length
 * @param {string} text  ASCII
 */
function put(header, offset, length, text) {
  for (let i = 0; i < Math.min(text.length, length); i++) header[offset + i] = text.charCodeAt(i) & 0x7f;
}

/**
 * An octal field of `length` bytes: digits, then a NUL.
 * @param {Uint8Array} header
 * @param {number} offset
 * @param {number} length
 * @param {number} value
 */
function octal(header, offset, length, value) {
  put(header, offset, length - 1, value.toString(8).padStart(length - 1, "0"));
}

/**
 * The archive of `files` (names are ASCII, at most 100 bytes; the page makes them so).
 * @param {{ name: string, text: string }[]} files
 * @param {number} [mtime]  Seconds since 1970 for every member.
 * @returns {Uint8Array<ArrayBuffer>}
 */
export function tar(files, mtime = Math.floor(Date.now() / 1000)) {
  const encoder = new TextEncoder();
  const parts = files.map((f) => ({ name: f.name.replace(/[^A-Za-z0-9._-]/g, "_").slice(0, 100), data: encoder.encode(f.text) }));
  const size = parts.reduce((sum, p) => sum + BLOCK + Math.ceil(p.data.length / BLOCK) * BLOCK, 0) + 2 * BLOCK;
  const out = new Uint8Array(size);
  let at = 0;
  for (const part of parts) {
    const header = out.subarray(at, at + BLOCK);
    put(header, 0, 100, part.name);
    octal(header, 100, 8, 0o644);
    octal(header, 108, 8, 0);
    octal(header, 116, 8, 0);
    octal(header, 124, 12, part.data.length);
    octal(header, 136, 12, mtime);
    put(header, 148, 8, "        ");
    header[156] = "0".charCodeAt(0);
    put(header, 257, 6, "ustar");
    put(header, 263, 2, "00");
    const sum = header.reduce((s, b) => s + b, 0);
    put(header, 148, 7, `${sum.toString(8).padStart(6, "0")}\0`);
    out.set(part.data, at + BLOCK);
    at += BLOCK + Math.ceil(part.data.length / BLOCK) * BLOCK;
  }
  return out;
}
