// @ts-check
// The joint fit's panels: the Files panel's "Fit jointly" control, offered once two files have their
// plateaus, and the Results view's part: the files and plans it used and each parameter's σ with all
// files and with each file alone (what the static data added). The fit itself is the controller's.

import { $, buttonEl, clear, el, tableEl } from "../dom.js";
import { num } from "../format.js";
import { actions, activeItem, jointEntries, state } from "../state.js";

/** The Files panel's control: offered once two files have their plateaus. */
export function renderJointControl() {
  const entries = jointEntries();
  const box = $("joint-control");
  box.hidden = entries.length < 2 && !state.joint;
  const button = buttonEl("joint-fit");
  button.disabled = entries.length < 2;
  button.setAttribute("aria-pressed", String(state.joint));
  button.textContent = state.joint ? `Fitted jointly (${entries.length} files)` : `Fit ${entries.length} files jointly`;
  const list = $("joint-files");
  clear(list);
  for (const entry of entries) {
    const plan = entry.dataset ? entry.dataset.plan.name : "";
    list.append(el("li", { text: `${entry.name} (plan ${plan})` }));
  }
  box.classList.toggle("selected", state.joint);
}

/** The Results view's part for a joint fit: its files and plans, and σ with all files and each alone. */
export function renderJointResults() {
  const item = activeItem();
  const info = item && item.joint ? item.joint : null;
  $("joint-results").hidden = !info;
  $("joint-sigma").hidden = !info;
  const files = $("joint-results-files");
  clear(files);
  const table = tableEl("joint-sigma-table");
  clear(table);
  $("joint-sigma-wrap").hidden = true;
  const notes = $("joint-sigma-notes");
  clear(notes);
  if (!item || !info) return;
  const fit = info.part;
  for (const [k, line] of info.record.files.entries()) {
    const source = fit.sources[k];
    files.append(el("li", { "data-joint-file": source ? source.name : "", text: `${k + 1}. ${line}`
      + (source ? `, ${source.count} plateaus` : "") }));
  }
  const names = fit.names;
  if (!fit.sigmas || names.length === 0) {
    notes.append(el("li", { class: "hint", text: "The joint fit has no uncertainties to compare." }));
    return;
  }
  $("joint-sigma-wrap").hidden = false;
  const unit = item.calibration.outputUnit;
  table.append(el("caption", { text: `Standard uncertainty σ (${unit}, ${unit}/g; noise only, from the fit's `
    + "covariance), as the CLI prints it. A file's column is the same model fitted to that file alone: the "
    + "difference from the first column is what the other files added." }));
  const heads = ["σ", "all files", ...fit.sources.map((s, k) => `${k + 1}. ${s.name} alone`)];
  table.append(el("tr", {}, ...heads.map((h) => el("th", { scope: "col", text: h }))));
  const sigmas = fit.sigmas;
  names.forEach((name, i) => {
    const row = el("tr", { "data-sigma": name }, el("th", { scope: "row", text: name }),
      el("td", { "data-joint": "all", "data-full": sigmas[i], text: num(sigmas[i], 5) }));
    fit.sources.forEach((s, k) => {
      const alone = s.aloneSigmas ? s.aloneSigmas[i] : undefined;
      row.append(el("td", { "data-joint": String(k + 1), "data-full": alone, text: num(alone, 5) }));
    });
    table.append(row);
  });
  fit.sources.forEach((s, k) => {
    const chi2 = s.chi2PerEquation === null ? "" : `; χ² per equation in the joint fit ${num(s.chi2PerEquation, 3)}`;
    const alone = s.aloneError ? `; alone: ${s.aloneError}` : "";
    const kind = info.kinds[k] === "gravityField" ? "static, " : info.kinds[k] === "centrifuge" ? "centrifuge, " : "";
    notes.append(el("li", { class: "hint",
      text: `${k + 1}. ${s.name} (${kind}plan ${s.plan}, ${s.count} plateaus${chi2}${alone})` }));
  });
}

export function setupJoint() {
  buttonEl("joint-fit").addEventListener("click", () => actions.fitJointly());
}
