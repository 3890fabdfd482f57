// The clinicians' form: fields grouped for a clinician, presets, inline validation with the API's messages, submit
// with live progress (Server-Sent Events, polling as the fallback), the result, and the comparison set.

import {
  addToCompare, API, apiJson, apiKey, BATCH_TRANSIENT_RETRIES, clearCompare, color, compareUrl, COMPARE_MAX,
  displayLabel, el, escapeHtml, fmt, fmtG, getCompareSet, JOINT_NAMES, loadFields, PHASE_NAMES, plotlyReady, POLL_MS,
  problemText, removeFromCompare,
} from "./common.js";
import { mountCapabilityPanel } from "./capability.js";
import { FieldGroups, loadNames } from "./fields.js";
import { renderPlainSummary } from "./summary.js";
import { StickFigure, TimeControl } from "./stick.js";
import { addTimeMarkers, frameThrottle, moveTimeMarkers, PLOT_CONFIG, renderSummaryTable } from "./views.js";

const $ = (id) => document.getElementById(id);
let current = null; // {id, events: EventSource, pollTimer}
let resultListeners = null; // the shown result's window listeners, removed with it (AbortController)

// --- the form: the field groups (fields.js, shared with the study page) --------------------------------------
let GROUPS_UI = null;

function collect() {
  return GROUPS_UI.collect();
}

function fill(scenario) {
  GROUPS_UI.fill(scenario);
  $("form-errors").replaceChildren();
}

function showServerErrors(body, status) {
  const { items, first } = GROUPS_UI.showServerErrors(body);
  const box = $("form-errors");
  box.replaceChildren(el("p", {}, `The service refused the scenario: ${problemText(body, status)}`), el("ul", {}, ...items));
  (first ?? box).focus?.();
}

// --- presets ----------------------------------------------------------------------------------------------------
async function buildPresets() {
  const box = $("presets");
  const { ok, body, status } = await apiJson(`${API}/presets`);
  if (!ok) {
    box.replaceChildren(el("p", { class: "error" }, `Presets unavailable: ${problemText(body, status)}`));
    return;
  }
  box.replaceChildren(...body.presets.map((p) => {
    const unit = (GROUPS_UI.fields[p.varies]?.unit ?? "").split(" ")[0]; // "80 %", the full unit is in the form
    return el("div", { class: "preset", role: "group", "aria-label": p.title },
      el("h3", {}, p.title),
      el("div", { class: "preset-buttons" },
        ...p.scenarios.map((sc, k) => el("button", { type: "button", class: "preset-value", "data-preset": p.name,
          "data-value": p.values[k], "aria-label": `Fill the form: ${sc.label}`,
          onclick: () => { fill(sc); announce(`Form filled: ${sc.label}`); } },
        `${fmtG(p.values[k])}${unit ? ` ${unit}` : ""}`)),
        el("button", { type: "button", class: "run-all", "data-preset": p.name, onclick: () => runAll(p) },
          `Run all ${p.scenarios.length}`)));
  }));
}

function announce(text) {
  const box = $("form-errors");
  box.replaceChildren(el("p", { class: "ok" }, text));
}

async function runAll(preset) {
  const nodes = collect().body.num_nodes;
  const ids = [];
  showRun();
  setProgress(`Submitting ${preset.scenarios.length} scenarios of “${preset.title}”…`, 0, 1);
  for (const sc of preset.scenarios) {
    const body = nodes ? { ...sc, num_nodes: nodes } : sc;
    let r;
    try {
      r = await apiJson(`${API}/solves`, { method: "POST", headers: { "Content-Type": "application/json" },
        body: JSON.stringify(body) });
    } catch (err) {
      r = { ok: false, status: 0, body: { detail: `the service cannot be reached (${err.message})` } };
    }
    if (!r.ok) { setProgress(`Refused: ${problemText(r.body, r.status)}`, 0, 1); return; }
    ids.push({ id: r.body.id, label: sc.label });
  }
  let done = 0;
  const finals = await Promise.all(ids.map(async (x) => {
    const s = await waitForSolve(x);
    done += 1;
    setProgress(`“${preset.title}”: ${done} of ${ids.length} solves done`, done, ids.length);
    return s;
  }));
  const finished = finals.filter((s) => s.status === "finished");
  for (const s of finished) addToCompare(s.id, s.result.label);
  if (finished.length < finals.length) {
    const why = finals.filter((s) => s.status !== "finished").map((s) => `${s.label ?? s.id.slice(0, 8)}: ${s.why}`);
    setProgress(`${finals.length - finished.length} of ${finals.length} solves did not finish` +
      `${finished.length ? "; the others were added to the comparison" : ""}. ${why.join("; ")}`, 1, 1);
    $("progress").classList.add("failed");
    $("progress").dataset.batch = "incomplete";
    return;
  }
  window.location.assign(compareUrl(finished.map((s) => s.id)));
}

// Follow one solve of a batch until it finishes, fails, or the service cannot tell: a 404 (unknown or expired), a
// refusal, or BATCH_TRANSIENT_RETRIES answers in a row that may pass (503, 429, 502, 504, no connection) end it
// with `why` (shown to the user) instead of polling for ever.
async function waitForSolve({ id, label }) {
  const transient = (status) => [429, 502, 503, 504].includes(status);
  let misses = 0;
  for (;;) {
    let r;
    try {
      r = await apiJson(`${API}/solves/${id}`);
    } catch (err) {
      r = { ok: false, status: 0, body: { detail: `the service cannot be reached (${err.message})` } };
    }
    if (r.ok && r.body.status === "finished") return r.body;
    if (r.ok && r.body.status === "failed") {
      return { ...r.body, label, why: `failed (${r.body.error?.kind ?? "error"}): ${r.body.error?.message ?? "no message"}` };
    }
    if (r.ok) misses = 0;
    else if (r.status !== 0 && !transient(r.status)) return { id, label, status: "error", why: problemText(r.body, r.status) };
    else if (++misses >= BATCH_TRANSIENT_RETRIES) {
      return { id, label, status: "error", why: `no answer after ${misses} tries: ${problemText(r.body, r.status)}` };
    }
    await new Promise((res) => setTimeout(res, POLL_MS.batch));
  }
}

// --- running a solve --------------------------------------------------------------------------------------------
function showRun() {
  resultListeners?.abort();
  $("run").hidden = false;
  $("result").hidden = true;
  $("result").replaceChildren();
  $("progress-facts").replaceChildren();
  $("progress").dataset.progressEvents = "0";
  resetProgress();
}

// The bar only moves forward during a solve (showRun resets it); `value` of `max`.
function setProgress(text, value, max) {
  $("progress-text").textContent = text;
  const bar = $("progress-bar");
  bar.max = 1;
  bar.value = Math.max(Number(bar.value) || 0, Math.min(1, (value || 0) / (max || 1)));
}

function resetProgress() {
  $("progress-bar").value = 0;
}

function showFacts(p) {
  const facts = [
    ["IPOPT iteration", p.iteration],
    ["Objective", p.objective === null || p.objective === undefined ? "–" : fmt(p.objective, 6)],
    ["Constraint violation", p.constraint_violation === null || p.constraint_violation === undefined ? "–" : Number(p.constraint_violation).toExponential(2)],
    ["Elapsed", `${Number(p.elapsed_s ?? 0).toFixed(1)} s`],
    ["Stage", p.stage ? `${p.stage} of ${p.stages}` : "–"],
  ];
  $("progress-facts").replaceChildren(...facts.flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, String(v))]));
}

function onProgress(p) {
  const box = $("progress");
  box.dataset.progressEvents = String(Number(box.dataset.progressEvents) + 1);
  // in human terms (worker/progress.py words them); the IPOPT details sit behind the disclosure
  const fraction = typeof p.fraction === "number" ? p.fraction : (p.stage ? (p.stage - 1) / (p.stages || 1) : 0);
  setProgress(`${p.text ?? "Solving"}…`, fraction, 1);
  showFacts(p);
}

function stopFollowing() {
  if (!current) return;
  current.events?.close();
  clearTimeout(current.pollTimer);
  current = null;
}

function follow(solve) {
  stopFollowing();
  const me = { id: solve.id };
  current = me;
  setProgress(solve.status === "started" ? "Solving…" : "Queued: waiting for a worker…", 0, 1);
  // EventSource cannot send X-API-Key: with a key, follow the solve by polling instead.
  if (!window.EventSource || apiKey()) { poll(me); return; }
  const es = new EventSource(solve.links.events);
  me.events = es;
  es.addEventListener("progress", (e) => { if (current === me) onProgress(JSON.parse(e.data)); });
  es.addEventListener("status", (e) => {
    if (current !== me) return;
    const s = JSON.parse(e.data);
    if (s.status === "queued") setProgress("Queued: waiting for a worker…", 0, 1);
    else if (s.status === "started" && !s.progress) setProgress("Solving: preparing…", 0, 1);
    if (s.status === "finished" || s.status === "failed") { es.close(); fetchFinal(me); }
  });
  es.addEventListener("timeout", () => { es.close(); if (current === me) follow({ ...solve, status: "started" }); });
  es.addEventListener("error", (e) => {
    if (current !== me) return;
    es.close();
    if (e.data) setProgress(`The service is unavailable: ${JSON.parse(e.data).detail}; retrying…`, 0, 1);
    me.pollTimer = setTimeout(() => poll(me), POLL_MS.afterStreamError); // the stream broke: poll instead
  });
}

async function poll(me) {
  if (current !== me) return;
  const r = await apiJson(`${API}/solves/${me.id}`);
  if (current !== me) return;
  if (r.ok && (r.body.status === "finished" || r.body.status === "failed")) { showFinal(r.body); return; }
  if (r.ok && r.body.progress) onProgress(r.body.progress);
  me.pollTimer = setTimeout(() => poll(me), POLL_MS.solve);
}

async function fetchFinal(me) {
  const r = await apiJson(`${API}/solves/${me.id}`);
  if (current !== me) return;
  if (!r.ok) { setProgress(`Could not read the result: ${problemText(r.body, r.status)}`, 0, 1); return; }
  showFinal(r.body);
}

function showFinal(solve) {
  stopFollowing();
  $("submit").disabled = false;
  if (solve.status === "failed") {
    const e = solve.error ?? {};
    setProgress(`Failed (${e.kind ?? "error"}): ${e.message ?? "no message"}`, 0, 1);
    $("progress").classList.add("failed");
    if (e.solver_status) $("progress-facts").replaceChildren(el("dt", {}, "Solver status"), el("dd", {}, e.solver_status));
    return;
  }
  const res = solve.result;
  const s = res.solver;
  const total = s.iterations_total ?? s.iterations_all_starts ?? s.iterations;
  setProgress(`Finished in ${Number(s.wall_time_s).toFixed(2)} s: ${total} IPOPT iterations in all`, 1, 1);
  const facts = [["IPOPT iterations (all starts and stages)", total],
    ["IPOPT iterations (the chosen start)", s.iterations_chosen ?? s.iterations], ["Objective", fmt(s.objective, 6)],
    ["Max dynamics residual", `${Number(s.max_dynamics_residual_Nm).toExponential(2)} N·m`],
    ["Wall time", `${Number(s.wall_time_s).toFixed(2)} s`], ["Solver status", s.status]];
  $("progress-facts").replaceChildren(...facts.flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, String(v))]));
  renderResult(solve);
}

async function submit(ev) {
  ev.preventDefault();
  const { body, errors } = collect();
  $("form-errors").replaceChildren();
  if (errors.length) {
    $("form-errors").replaceChildren(el("p", {}, "Please correct the highlighted fields:"),
      el("ul", {}, ...errors.map((e) => el("li", {}, e.error))));
    errors[0].input.focus();
    return;
  }
  showRun();
  $("progress").classList.remove("failed");
  setProgress("Submitting…", 0, 1);
  $("submit").disabled = true;
  let r;
  try {
    r = await apiJson(`${API}/solves`, { method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify(body) });
  } catch (err) {
    $("submit").disabled = false;
    setProgress(`The service cannot be reached: ${err.message}`, 0, 1);
    return;
  }
  if (r.status === 422) {
    $("submit").disabled = false;
    $("run").hidden = true;
    showServerErrors(r.body, r.status);
    return;
  }
  if (!r.ok) {
    $("submit").disabled = false;
    setProgress(`The service refused: ${problemText(r.body, r.status)}`, 0, 1);
    return;
  }
  if (r.status === 200 && r.body.status === "finished") {
    setProgress("Already solved: the cached result.", 1, 1);
    showFinal(r.body);
    return;
  }
  follow(r.body);
}

// --- the result -------------------------------------------------------------------------------------------------
function renderResult(solve) {
  const res = solve.result;
  const box = $("result");
  box.hidden = false;
  const name = displayLabel(res.label, res.scenario_id);
  const inSet = () => getCompareSet().some((x) => x.id === solve.id);
  const addBtn = el("button", { type: "button", id: "add-compare", class: "primary" });
  const refresh = () => {
    addBtn.textContent = inSet() ? "In the comparison set ✓ (remove)" : "Add to comparison";
    addBtn.setAttribute("aria-pressed", inSet() ? "true" : "false");
  };
  addBtn.addEventListener("click", () => {
    if (inSet()) removeFromCompare(solve.id);
    else addToCompare(solve.id, res.label);
    refresh();
  });
  refresh();
  resultListeners?.abort(); // the previous result's listener goes with it
  resultListeners = new AbortController();
  window.addEventListener("comparechange", refresh, { signal: resultListeners.signal });
  const phases = el("ul", { class: "phases" }, ...Object.entries(PHASE_NAMES).map(([k, n]) => {
    const p = res.phases[k];
    return el("li", {}, el("strong", {}, `${n}: `), p?.pct === null || p?.pct === undefined ? "not reached"
      : `${p.pct.toFixed(0)} % (${p.t_s.toFixed(2)} s)`);
  }));
  const plot = el("div", { class: "plot", id: "result-plot", role: "img",
    "aria-label": "Joint torques per body mass over the movement" });
  const stick = el("div", { class: "stick", id: "result-stick" });
  const time = el("div", { class: "time", id: "result-time" });
  const summary = el("div", { id: "result-summary" });
  const summaryBox = el("details", { class: "summary-box" }, el("summary", {}, "All peaks and phase timings (table)"), summary);
  const plain = el("section", { class: "plain-summary", id: "result-plain", "aria-labelledby": "result-plain-h", hidden: true },
    el("h4", { id: "result-plain-h" }, "In plain words"), el("div", { id: "result-plain-summary" }));
  box.replaceChildren(
    el("h3", { class: "result-title" }, "Result: ", el("span", { class: "solve-label", text: name })),
    el("p", { class: "hint" }, `Solve ${solve.id.slice(0, 12)}…; ${res.scenario.num_nodes} nodes.`),
    plain,
    el("div", { class: "actions" }, addBtn,
      el("a", { class: "button", href: solve.links.csv, download: "" }, "Download CSV"),
      el("a", { class: "button", href: solve.links.self }, "Result JSON"),
      el("a", { class: "button", id: "result-report", href: `/report?ids=${encodeURIComponent(solve.id)}` }, "Report (print or PDF)"),
      el("a", { class: "button", id: "result-open-compare", href: compareUrl(getCompareSet().map((x) => x.id)) }, "Open comparison")),
    phases,
    el("div", { class: "result-grid" }, el("div", { class: "stick-panel" }, stick, time), plot),
    el("ul", { class: "phases peaks", id: "result-peaks" }), summaryBox);
  showPlainWords(solve.id, res);
  renderSummaryTable(summary, [res], "Peaks and phase timings");
  const stickFig = new StickFigure(stick, [res]);
  const tc = new TimeControl(time, [res]);
  tc.onChange((p) => stickFig.setPct(p));
  drawResultPlot(plot, res, () => tc.pct).then(({ marker, pct }) => {
    const move = frameThrottle((p) => moveTimeMarkers(plot, marker, p));
    tc.onChange(move, { now: tc.pct !== pct }); // drawn with its marker at pct: no relayout unless it moved since
    plot.on?.("plotly_click", (d) => { const x = d.points?.[0]?.x; if (Number.isFinite(x)) tc.set(x); }); // a point, not a fill
  }).catch((err) => {
    plot.replaceChildren(el("p", { class: "error" }, `The plot cannot be drawn: ${err.message}`));
  });
  box.querySelector("#add-compare").focus({ preventScroll: true });
  box.scrollIntoView({ behavior: "smooth", block: "start" });
}

// The plain-words summary and the peaks with their direction, per leg and per kg: both from the compare API's
// summary (app/summary.py), the one place that words them.
async function showPlainWords(id, res) {
  const r = await apiJson(`${API}/compare?ids=${encodeURIComponent(id)}`);
  if (!r.ok || !r.body.summary) return;
  renderPlainSummary($("result-plain-summary"), r.body.summary);
  const peaks = r.body.summary.solves[0].peaks;
  const items = Object.entries(peaks).map(([j, p]) => el("li", {}, el("strong", {}, `Peak ${(JOINT_NAMES[j] ?? j).toLowerCase()} torque: `),
    `${fmt(p.both, 3)} N·m ${p.direction} (both legs), ${fmt(p.per_kg_leg, 3)} N·m/kg per leg, at ${Number(p.pct).toFixed(0)} %`));
  items.push(el("li", {}, el("strong", {}, "Vertical GRF max: "), `${fmt(res.peaks.grf_vertical_max_bw, 3)} BW (body weights)`));
  $("result-peaks").replaceChildren(...items);
}

// The literature's ranges (app/literature.py through GET /literature: the one source of the numbers and their
// sources); asked once per page, drawn on every result.
let literaturePromise = null;
function literature() {
  literaturePromise ??= apiJson(`${API}/literature`).then((r) => (r.ok ? r.body : null)).catch(() => null);
  return literaturePromise;
}

const BAND_ALPHA = 0.14; // a joint's band: its curve's colour, this opaque
const SEAT_OFF_FILL = "rgba(120, 120, 120, 0.13)"; // the seat-off band: grey, as on the comparison's plots
const HOVER_LINE_CHARS = 48; // a hover label's lines wrapped to fit the plot (Plotly does not wrap them)

// The API's hover lines as one label: each escaped (text, never HTML) and wrapped at spaces.
function hoverLabel(lines) {
  const wrap = (line) => line.split(" ").reduce((rows, word) => {
    const last = rows[rows.length - 1];
    if (last && `${last} ${word}`.length <= HOVER_LINE_CHARS) rows[rows.length - 1] = `${last} ${word}`;
    else rows.push(word);
    return rows;
  }, []);
  return lines.flatMap(wrap).map(escapeHtml).join("<br>");
}
const rgba = (hex, a) => `rgba(${[1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)).join(", ")}, ${a})`;

// Grey (seat-off) and tinted (a joint's colour: knee, hip) bands behind the curves; hovering one names its range
// and source. The torques are both legs summed, so the peak bands are drawn doubled (the API's `both_legs`).
function literatureBands(lit, joints, data) {
  if (!lit) return [];
  const band = (name, xs, ys, fill, lines) => ({ type: "scatter", mode: "lines", x: xs, y: ys, fill: "toself",
    fillcolor: fill, line: { width: 0 }, hoveron: "fills", hoverinfo: "text", text: hoverLabel(lines),
    name: escapeHtml(name), legendrank: 1100, meta: "literature band" }); // listed after the curves
  const out = [];
  for (const [joint, b] of Object.entries(lit.peak_extensor_torque_per_leg)) {
    const i = joints.indexOf(joint);
    if (i < 0 || !b.both_legs) continue;
    const { low, high, hover_lines: lines } = b.both_legs;
    out.push(band(`literature: ${(JOINT_NAMES[joint] ?? joint).toLowerCase()} peak`, [0, 100, 100, 0, 0],
      [low, low, high, high, low], rgba(color(i), BAND_ALPHA), lines));
  }
  const ys = data.flatMap((t) => t.y).filter((y) => Number.isFinite(y));
  const s = lit.seat_off_pct;
  if (ys.length) {
    const pad = 0.02 * (Math.max(...ys) - Math.min(...ys) || 1);
    const [lo, hi] = [Math.min(...ys) - pad, Math.max(...ys) + pad];
    out.push(band("literature: seat-off", [s.low, s.high, s.high, s.low, s.low], [lo, lo, hi, hi, lo],
      SEAT_OFF_FILL, s.hover_lines));
  }
  return out;
}

// Draws the torques with the time marker at at(), the literature's bands behind them; returns the marker's shape
// indices and the % it was drawn at.
async function drawResultPlot(div, res, at) {
  const [, lit] = await Promise.all([plotlyReady(), literature()]);
  const joints = res.joints;
  const curves = joints.map((j, i) => ({ type: "scatter", mode: "lines", x: res.time_pct, y: res.torque_Nm_per_kg[j],
    name: escapeHtml(JOINT_NAMES[j] ?? j), line: { color: color(i) } }));
  const data = [...literatureBands(lit, joints, curves), ...curves];
  const shapes = [];
  const dash = { seat_off: "dot", max_dorsiflexion: "dash", end_of_extension: "dashdot" };
  for (const [k, d] of Object.entries(dash)) {
    const p = res.phases[k]?.pct;
    if (p !== null && p !== undefined) {
      shapes.push({ type: "line", xref: "x", yref: "y domain", x0: p, x1: p, y0: 0, y1: 1, line: { dash: d, color: "#666", width: 1 } });
    }
  }
  const layout = { title: { text: "Joint torques per kg, both legs (extensor +)<br><sup>dotted: seat-off, dashed: max dorsiflexion, dash-dot: end of extension</sup>" },
    xaxis: { title: { text: "% of movement" }, range: [0, 100] }, yaxis: { title: { text: "N·m/kg" } },
    template: undefined, margin: { t: 70, r: 10, l: 60, b: 180 }, shapes, legend: { orientation: "h", yanchor: "top", y: -0.28, font: { size: 14 } },
    font: { size: 14 },
    height: 480 };
  const pct = at();
  const marker = addTimeMarkers(layout, pct);
  await window.Plotly.newPlot(div, data, layout, PLOT_CONFIG);
  div.dataset.drawn = "true";
  return { marker, pct };
}

// --- the comparison set panel -----------------------------------------------------------------------------------
function renderSet() {
  const items = getCompareSet();
  const list = $("set-list");
  list.replaceChildren(...items.map((x, i) => el("li", {},
    el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
    el("span", { class: "solve-label", text: displayLabel(x.label, x.id) }),
    el("button", { type: "button", class: "small", "aria-label": `Remove ${displayLabel(x.label, x.id)} from the comparison`,
      onclick: () => removeFromCompare(x.id) }, "Remove"))));
  if (!items.length) list.append(el("li", { class: "hint" }, `Empty. Add finished solves (up to ${COMPARE_MAX}).`));
  const link = $("open-compare");
  link.href = compareUrl(items.map((x) => x.id));
  link.classList.toggle("disabled", items.length === 0);
  link.setAttribute("aria-disabled", items.length === 0 ? "true" : "false");
  link.textContent = `Open comparison (${items.length})`;
  const inResult = $("result-open-compare");
  if (inResult) inResult.href = link.href;
  $("nav-compare").href = items.length ? link.href : "/compare";
}

async function main() {
  renderSet();
  window.addEventListener("comparechange", renderSet);
  $("clear-set").addEventListener("click", () => clearCompare());
  $("open-compare").addEventListener("click", (e) => { if (!getCompareSet().length) e.preventDefault(); });
  let table;
  try {
    table = await loadFields();
  } catch (err) {
    $("field-groups").replaceChildren(el("p", { class: "error" }, String(err.message)));
    return;
  }
  await loadNames();
  GROUPS_UI = new FieldGroups($("field-groups"), table, { prefix: "f" });
  $("scenario-form").addEventListener("submit", submit);
  $("reset").addEventListener("click", () => fill({}));
  mountCapabilityPanel($("capability"), collect);
  document.body.dataset.ready = "form";
  await buildPresets();
  document.body.dataset.presets = "ready";
}

main();
