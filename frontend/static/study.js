// The study page: define a sweep over one field, follow its progress, show the summary curves (the API's Plotly JSON).
// User text (labels, server messages) is always inserted with textContent, never as HTML.

import { API, apiJson, compareUrl, el, fmtG, loadFields, plotlyReady, POLL_MS, problemText, rangeText } from "./common.js";
import { FieldGroups, friendly, loadNames } from "./fields.js";

const $ = (id) => document.getElementById(id);
const FIGURES = [
  ["peak_grf", "Peak vertical ground reaction force"],
  ["peak_torque_Nm", "Peak joint torques"],
  ["peak_torque_Nm_per_kg", "Peak joint torques per body mass"],
  ["seat_off_pct", "Seat-off"],
  ["peak_trunk_flexion_deg", "Peak trunk flexion"],
];
const PLOT_CONFIG = { responsive: true, displaylogo: false };
let fields = [];
let timer = null;
let base = null; // the base scenario's field groups (fields.js, as on the form)

function showErrors(messages) {
  $("errors").replaceChildren(...messages.map((m) => el("p", { class: "error", text: m })));
}

function currentField() {
  return fields.find((f) => f.name === $("sweep-field").value);
}

function fillRange() {
  const f = currentField();
  if (!f) return;
  $("sweep-range").textContent = `allowed ${rangeText(f)}`;
  for (const id of ["unit-start", "unit-stop"]) $(id).textContent = f.unit || "";
  $("sweep-start").value = String(f.minimum);
  $("sweep-stop").value = String(f.maximum);
  for (const id of ["sweep-start", "sweep-stop"]) {
    $(id).min = String(f.minimum);
    $(id).max = String(f.maximum);
  }
}

async function renderFigures(figs) {
  await plotlyReady();
  const box = $("figures");
  box.replaceChildren();
  for (const [key, title] of FIGURES) {
    const fig = figs[key];
    if (!fig) continue;
    const div = el("div", { class: "plot", "data-figure": key });
    box.append(el("section", { class: "card", "aria-label": title }, el("h2", { text: title }), div));
    await window.Plotly.newPlot(div, fig.data, fig.layout, PLOT_CONFIG);
  }
}

function renderStudy(study) {
  $("progress-card").hidden = false;
  const p = study.progress;
  const name = study.label ? `“${study.label}”: ` : "";
  $("progress-text").textContent = `${name}${study.status} — ${p.finished} of ${p.total} points finished` +
    (p.failed ? `, ${p.failed} failed` : "");
  $("progress-bar").value = p.fraction;
  $("points").replaceChildren(...study.points.map((pt) => {
    const values = Object.entries(pt.values).map(([k, v]) => `${k} = ${fmtG(v)}`).join(", ");
    const item = el("li", {}, el("a", { href: `${API}/solves/${pt.solve_id}`, text: values }), ` — ${pt.status}`);
    if (pt.seed_id) {
      const seed = study.points.find((other) => other.solve_id === pt.seed_id);
      const from = seed ? Object.values(seed.values).map(fmtG).join(", ") : "a neighbour";
      item.append(el("span", { class: "hint", text: ` (starts from ${from})` }));
    }
    if (pt.error) item.append(el("span", { class: "error", text: ` (${pt.error.message})` }));
    return item;
  }));
  const done = study.status === "finished" || study.status === "failed";
  if (done) {
    const finished = study.points.filter((pt) => pt.status === "finished").map((pt) => pt.solve_id);
    const csv = $("actuators-csv");
    csv.href = study.links.actuators_csv;
    csv.hidden = finished.length === 0;
    const cmp = $("compare-link");
    cmp.href = compareUrl(finished.slice(0, 12));
    cmp.hidden = finished.length === 0;
  }
  return done;
}

async function follow(id) {
  clearTimeout(timer);
  const url = new URL(window.location.href);
  url.searchParams.set("id", id);
  window.history.replaceState(null, "", url);
  const r = await apiJson(`${API}/studies/${encodeURIComponent(id)}`);
  if (!r.ok) {
    showErrors([problemText(r.body, r.status)]);
    return;
  }
  if (renderStudy(r.body)) {
    if (r.body.figures) await renderFigures(r.body.figures);
    $("run").disabled = false;
    document.body.dataset.ready = "study";
  } else {
    timer = setTimeout(() => follow(id), POLL_MS.study);
  }
}

async function submit(event) {
  event.preventDefault();
  showErrors([]);
  const f = currentField();
  const num = Number($("sweep-num").value);
  const scenario = base.collect();
  if (scenario.errors.length) {
    $("base").open = true;
    showErrors(scenario.errors.map((e) => e.error));
    scenario.errors[0].input.focus();
    return;
  }
  delete scenario.body[f.name]; // the sweep gives this field its values
  const body = {
    base: scenario.body,
    sweep: [{ field: f.name, start: Number($("sweep-start").value), stop: Number($("sweep-stop").value), num }],
  };
  const label = $("study-label").value;
  if (label) body.label = label;
  body.warm_start = $("warm-start").checked;
  $("run").disabled = true;
  const r = await apiJson(`${API}/studies`, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body: JSON.stringify(body),
  });
  if (!r.ok) {
    $("run").disabled = false;
    const errs = r.body && Array.isArray(r.body.errors)
      ? r.body.errors.map((e) => `${friendly(String(e.field).replace(/^base\./, "").split(".")[0])}: ${e.message}`) : [];
    showErrors(errs.length ? errs : [problemText(r.body, r.status)]);
    return;
  }
  $("figures").replaceChildren();
  delete document.body.dataset.ready;
  await follow(r.body.id);
}

async function main() {
  const table = await loadFields();
  await loadNames();
  fields = table.fields.filter((f) => f.type !== "text");
  $("sweep-field").replaceChildren(...fields.filter((f) => f.sweepable).map((f) => el("option", { value: f.name, text: `${friendly(f.name)} (${f.name})` })));
  base = new FieldGroups($("base-groups"), table, { prefix: "b", only: fields.map((f) => f.name) });
  base.fill({ num_nodes: 50 });
  $("sweep-field").value = "seat_height_pct";
  fillRange();
  $("sweep-start").value = "70";
  $("sweep-stop").value = "130";
  $("sweep-field").addEventListener("change", fillRange);
  $("study-form").addEventListener("submit", submit);
  document.body.dataset.form = "ready";
  const id = new URLSearchParams(window.location.search).get("id");
  if (id) await follow(id);
}

main().catch((err) => showErrors([String(err && err.message ? err.message : err)]));
