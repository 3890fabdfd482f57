// The scenario's fields in their groups, shared by the form (`/`) and the study page's base scenario: one field
// table from the server (/static/fields.json: ranges, units, defaults), one table of friendly names
// (/static/names.json, app/names.py), one validation that mirrors the API's messages (common.js validateField).
// Numbers are typed as text: "1,5" is read as 1.5 (a decimal comma), never as 15.

import { el, fmtG, normalizeNumber, rangeText, validateField } from "./common.js";
import { ProfileEditor } from "./profile.js";

export const GROUPS = [
  { id: "name", title: "Name", fields: ["label"], note: "Shown in the comparison legends and tables." },
  { id: "movement", title: "Movement", fields: ["duration_s"] },
  { id: "seat", title: "Seat", fields: ["seat_height_pct", "shank_angle_deg"],
    note: "Feet set back (a larger shank inclination) bring the body over the feet sooner." },
  { id: "knee", title: "Knee", fields: ["knee_effort_weight", "knee_strength_pct"],
    note: "A weak knee: raise the effort weight (knee torque costs more) or lower the strength (a share of the "
      + "norm's, below)." },
  { id: "strength", title: "Measured strength", collapsed: true,
    fields: ["knee_extensor_torque_Nm", "knee_measured_angle_deg", "hip_extensor_torque_Nm", "hip_measured_angle_deg"],
    note: "A dynamometer's peak isometric extensor torque, per leg, with the joint's flexion when it was measured "
      + "(each torque needs its angle). It sets that joint's strength in the model, scaled to the joint's best angle "
      + "by the norm's torque-angle relationship (Anderson et al. 2007); a measured knee replaces Knee strength "
      + "(leave that at 100 %). Empty: not measured, the norm's strength." },
  { id: "trunk", title: "Trunk", fields: ["trunk_flexion_deg"] },
  { id: "patient", title: "Patient", fields: ["body_mass_kg", "body_height_m", "sex", "age_group", "strength_pct"],
    note: "Strength follows the norm of the sex and age group (Anderson et al. 2007), scaled to the body, at each "
      + "joint's angle and speed; the whole-body strength is a share of it (frailty)." },
  { id: "assist", title: "Assistive device", fields: ["assist_knee_pct", "assist_hip_pct"], collapsed: true, profile: true,
    note: "A device at the knee and/or the hip, of either kind: a constant share of that joint's torque, or a torque "
      + "profile it plays over the movement (below). One kind per joint." },
  { id: "advanced", title: "Advanced", fields: ["model_variant", "num_nodes"], collapsed: true,
    note: "More nodes: a finer time grid and a slower solve." },
];

// What an empty field means where the server's default is null and it is not a body field.
const NULL_MEANS = {
  shank_angle_deg: "the model's own (physical 10 deg, paper 0 deg)",
  knee_extensor_torque_Nm: "not measured", knee_measured_angle_deg: "not measured",
  hip_extensor_torque_Nm: "not measured", hip_measured_angle_deg: "not measured",
};

let NAMES = {};

export async function loadNames() {
  try {
    const r = await fetch("/static/names.json");
    NAMES = r.ok ? (await r.json()).names : {};
  } catch {
    NAMES = {};
  }
  return NAMES;
}

export const friendly = (name) => NAMES[name] ?? name;

export class FieldGroups {
  // container: where the groups go; prefix: input ids (`f` -> #f-duration_s); opts.only: field names to offer
  constructor(container, table, { prefix = "f", only = null, profile = true } = {}) {
    this.container = container;
    this.prefix = prefix;
    this.fields = Object.fromEntries(table.fields.map((f) => [f.name, f]));
    this.paper = table.paper_subject;
    this.profile = null;
    const placed = new Set(GROUPS.flatMap((g) => g.fields));
    const groups = GROUPS.map((g) => ({ ...g, fields: g.fields.filter((n) => !only || only.includes(n)) }));
    for (const f of table.fields) if (!placed.has(f.name)) groups.at(-1).fields.push(f.name); // new server fields
    const nodes = groups.filter((g) => g.fields.length).map((g) => this.group(g, profile));
    container.replaceChildren(...nodes);
  }

  group(g, withProfile) {
    const paper = this.paper;
    const note = g.id === "patient"
      ? `Leave both empty for the paper's subject (${fmtG(paper.body_mass_kg)} kg, ${fmtG(paper.body_height_m)} m, its `
        + "Table 1 segments); set either to scale the de Leva (1996) body, the other taking the subject's value."
      : g.note;
    const inner = [el("legend", { class: g.collapsed ? "visually-hidden" : null }, g.title),
      note ? el("p", { class: "note" }, note) : null,
      ...g.fields.filter((n) => this.fields[n]).map((n) => this.input(this.fields[n]))];
    if (g.profile && withProfile) {
      this.profile = new ProfileEditor(`${this.prefix}-profile`);
      inner.push(this.profile.node);
    }
    if (g.collapsed) {
      return el("details", { class: `group group-${g.id}`, id: `${this.prefix === "f" ? "" : `${this.prefix}-`}group-${g.id}` },
        el("summary", {}, g.title), el("fieldset", {}, ...inner));
    }
    return el("fieldset", { class: `group group-${g.id}`, id: `${this.prefix === "f" ? "" : `${this.prefix}-`}group-${g.id}` }, ...inner);
  }

  input(f) {
    const id = `${this.prefix}-${f.name}`;
    const hintId = `${id}-hint`;
    const errId = `${id}-error`;
    let input;
    let hint;
    if (f.type === "choice") {
      input = el("select", { id, name: f.name }, ...Object.entries(f.choices).map(([k, v]) =>
        el("option", { value: k, selected: k === f.default ? "" : null }, `${k}: ${v}`)));
      hint = f.description;
    } else if (f.type === "text") {
      input = el("input", { type: "text", id, name: f.name, maxlength: f.max_length * 2, autocomplete: "off",
        placeholder: "e.g. patient A, low seat" });
      hint = `Text, at most ${f.max_length} characters; optional. ${f.description}`;
    } else {
      const dflt = f.default ?? this.paper[f.name];
      input = el("input", { type: "text", id, name: f.name, inputmode: f.integer ? "numeric" : "decimal",
        autocomplete: "off", value: f.default ?? "",
        placeholder: f.default === null ? (NULL_MEANS[f.name] ?? `paper subject: ${fmtG(dflt)}`) : null });
      const dText = NULL_MEANS[f.name] ? `empty = ${NULL_MEANS[f.name]}`
        : f.default === null ? `empty = the paper's subject (${fmtG(dflt)}${f.unit ? ` ${f.unit}` : ""})`
        : `default ${fmtG(f.default)}${f.unit ? ` ${f.unit}` : ""}`;
      // the body fields' descriptions speak of null: the Patient group's note says it for a clinician
      hint = `${rangeText(f)}; ${dText}.` + (f.default === null ? "" : ` ${f.description}`);
    }
    input.dataset.field = f.name;
    input.setAttribute("aria-describedby", `${hintId} ${errId}`);
    input.addEventListener("input", () => this.check(input));
    input.addEventListener("blur", () => this.check(input));
    const unit = f.type === "text" || f.type === "choice" ? null : el("span", { class: "unit" }, f.unit || "no unit");
    return el("div", { class: "field" },
      el("label", { for: id }, friendly(f.name), " ", el("code", { class: "fname" }, f.name)),
      el("div", { class: "input-row" }, input, unit),
      el("p", { class: "hint", id: hintId }, hint),
      el("p", { class: "field-error", id: errId, "aria-live": "polite" }));
  }

  setError(input, message) {
    const err = document.getElementById(`${input.id}-error`);
    if (err) err.textContent = message ?? "";
    input.setAttribute("aria-invalid", message ? "true" : "false");
    input.closest(".field")?.classList.toggle("invalid", Boolean(message));
    if (message) input.closest("details")?.setAttribute("open", "");
  }

  check(input) {
    const f = this.fields[input.dataset.field];
    const raw = f.type === "text" || f.type === "choice" ? input.value : normalizeNumber(input.value);
    const { value, error } = validateField(f, raw);
    this.setError(input, error);
    return { value, error };
  }

  inputs() {
    return [...this.container.querySelectorAll("[data-field]")];
  }

  // The scenario as the API takes it, and the errors (each with its friendly name, the API's message after it).
  collect() {
    const body = {};
    const errors = [];
    for (const input of this.inputs()) {
      const { value, error } = this.check(input);
      if (error) errors.push({ input, error: `${friendly(input.dataset.field)}: ${error}` });
      else if (value !== undefined) body[input.dataset.field] = value;
    }
    const profile = this.profile?.value();
    if (profile) body.assist_profile = profile;
    return { body, errors };
  }

  fill(scenario) {
    for (const input of this.inputs()) {
      const f = this.fields[input.dataset.field];
      const v = Object.hasOwn(scenario, f.name) ? scenario[f.name] : f.default;
      input.value = v === null || v === undefined ? (f.type === "choice" ? f.default : "") : String(v);
      this.setError(input, null);
    }
    this.profile?.set(scenario.assist_profile ?? null);
  }

  // A 422's errors at their fields (the profile's at its rows); returns the list for the box above the form.
  showServerErrors(body) {
    let first = null;
    const items = [];
    for (const e of body?.errors ?? []) {
      const field = String(e.field);
      const input = this.container.querySelector(`[data-field="${CSS.escape(field)}"]`);
      if (input) {
        this.setError(input, e.message);
        first ??= input;
      } else if (field.startsWith("assist_profile")) {
        first ??= this.profile?.showError(field, e.message);
      }
      const top = field.split(".")[0];
      items.push(el("li", {}, `${friendly(top)}: ${e.message}`));
    }
    return { items, first };
  }
}
