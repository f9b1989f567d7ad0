// @ts-check
// DOM helpers. Every string from a user or a file goes in as text (textContent or an attribute value),
// never as HTML.

/**
 * An element by id; a missing one is a bug in the page, so it throws.
 * @param {string} id
 * @returns {HTMLElement}
 */
export function $(id) {
  const node = document.getElementById(id);
  if (!node) throw new Error(`the page has no #${id}`);
  return node;
}

/**
 * An element by id that must be of a given class.
 * @template {HTMLElement} T
 * @param {string} id
 * @param {{ new (): T }} kind
 * @returns {T}
 */
export function typed(id, kind) {
  const node = $(id);
  if (!(node instanceof kind)) throw new Error(`#${id} is not a ${kind.name}`);
  return node;
}

/** @param {string} id */
export const inputEl = (id) => typed(id, HTMLInputElement);
/** @param {string} id */
export const selectEl = (id) => typed(id, HTMLSelectElement);
/** @param {string} id */
export const buttonEl = (id) => typed(id, HTMLButtonElement);
/** @param {string} id */
export const tableEl = (id) => typed(id, HTMLTableElement);

/**
 * Attribute values of {@link el}: `text` sets textContent, `class` the class name, `on…` a listener,
 * everything else an attribute (true gives an empty value; false, null and undefined leave it out).
 * @typedef {{ [key: string]: string | number | boolean | null | undefined | ((event: Event) => void) }} Attrs
 */

/**
 * A new element with text-only content.
 * @template {keyof HTMLElementTagNameMap} K
 * @param {K} tag
 * @param {Attrs} [attrs]
 * @param {...(Node | string | null | undefined)} children
 * @returns {HTMLElementTagNameMap[K]}
 */
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (typeof value === "function") {
      if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
      continue;
    }
    if (key === "text") node.textContent = String(value);
    else if (key === "class") node.className = String(value);
    else node.setAttribute(key, value === true ? "" : String(value));
  }
  for (const child of children) {
    if (child === null || child === undefined) continue;
    node.append(child instanceof Node ? child : document.createTextNode(child));
  }
  return node;
}

/** @param {Element} node */
export function clear(node) {
  while (node.firstChild) node.removeChild(node.firstChild);
}

/**
 * The message of anything thrown.
 * @param {unknown} error
 * @returns {string}
 */
export function messageOf(error) {
  return error instanceof Error ? error.message : String(error);
}

/** @param {string} text */
export function setStatus(text) {
  $("app-status").textContent = text;
}

/**
 * An <img> showing SVG text; its blob: URL is released once the image has loaded.
 * @param {string} svg
 * @param {string} alt
 * @returns {HTMLImageElement}
 */
export function svgImage(svg, alt) {
  const url = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
  const image = el("img", { alt });
  const release = () => URL.revokeObjectURL(url);
  image.addEventListener("load", release, { once: true });
  image.addEventListener("error", release, { once: true });
  image.src = url;
  return image;
}

/**
 * A box that scrolls its content (a wide table) and that the keyboard can reach and scroll.
 * @param {string} label
 * @param {Node} content
 * @returns {HTMLDivElement}
 */
export function scrollBox(label, content) {
  return el("div", { class: "table-wrap", tabindex: "0", role: "region", "aria-label": label }, content);
}
