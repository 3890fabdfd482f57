// Views shared by the form's result and the comparison: the summary table of peaks and phase timings, and the time
// marker drawn on Plotly figures (a vertical line per subplot, a dot per solve on the centre-of-mass path).

import { color, csvCell, displayLabel, el, fmt, fmtFixed, interp, JOINT_NAMES, PHASE_NAMES } from "./common.js";

export function summaryRows(results) {
  const rows = [];
  const add = (group, name, unit, f, digits = 3) => rows.push({ group, name, unit, values: results.map(f), digits });
  add("Scenario", "Duration", "s", (r) => r.scenario.duration_s);
  add("Scenario", "Seat height", "% of knee height", (r) => r.scenario.seat_height_pct);
  add("Scenario", "Knee effort weight", "", (r) => r.scenario.knee_effort_weight);
  add("Scenario", "Knee strength", "%", (r) => r.scenario.knee_strength_pct);
  add("Scenario", "Initial trunk flexion", "deg", (r) => r.scenario.trunk_flexion_deg);
  add("Scenario", "Body mass", "kg", (r) => r.body?.total_mass_kg ?? r.scenario.body_mass_kg);
  for (const [key, name] of Object.entries(PHASE_NAMES)) {
    add("Phases", name, "% of movement", (r) => r.phases[key]?.pct, 3);
    add("Phases", name, "s", (r) => r.phases[key]?.t_s, 3);
  }
  const joints = results[0].joints;
  for (const j of joints) add("Peak |torque|", JOINT_NAMES[j] ?? j, "N·m", (r) => r.peaks.joints[j]?.peak_abs_torque_Nm);
  for (const j of joints) {
    add("Peak |torque| per body mass", JOINT_NAMES[j] ?? j, "N·m/kg", (r) => r.peaks.joints[j]?.peak_abs_torque_Nm_per_kg);
  }
  for (const j of joints) add("Range of motion", JOINT_NAMES[j] ?? j, "deg", (r) => r.peaks.joints[j]?.range_of_motion_deg);
  add("Forces", "Vertical GRF max", "N", (r) => r.peaks.grf_vertical_max_N);
  add("Forces", "Vertical GRF max", "BW", (r) => r.peaks.grf_vertical_max_bw);
  add("Forces", "Seat force max", "N", (r) => r.peaks.seat_force_max_N);
  add("Trunk", "Trunk flexion max", "deg", (r) => r.peaks.trunk_flexion_max_deg);
  add("Solver", "IPOPT iterations", "", (r) => r.solver.iterations);
  add("Solver", "Wall time", "s", (r) => r.solver.wall_time_s);
  return rows;
}

// Quantities down, solves across: readable on a tablet for the few solves one compares.
export function renderSummaryTable(container, results, caption) {
  const head = el("tr", {}, el("th", { scope: "col" }, "Quantity"),
    ...results.map((r, i) => el("th", { scope: "col" },
      el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
      el("span", { class: "solve-label", text: displayLabel(r.label, r.scenario_id) }))));
  const body = el("tbody");
  let group = null;
  for (const row of summaryRows(results)) {
    if (row.group !== group) {
      group = row.group;
      body.append(el("tr", { class: "group" }, el("th", { scope: "rowgroup", colspan: results.length + 1 }, group)));
    }
    body.append(el("tr", {},
      el("th", { scope: "row" }, row.name, row.unit ? el("span", { class: "unit" }, ` (${row.unit})`) : null),
      ...row.values.map((v) => el("td", {}, typeof v === "number" ? (Number.isInteger(v) ? String(v) : fmt(v, row.digits)) : "–"))));
  }
  const table = el("table", { class: "summary" }, el("caption", {}, caption), el("thead", {}, head), body);
  container.replaceChildren(el("div", { class: "table-scroll", tabindex: 0, role: "region", "aria-label": caption }, table));
}

export function summaryCsv(results) {
  const lines = [["group", "quantity", "unit", ...results.map((r) => displayLabel(r.label, r.scenario_id))].map(csvCell).join(",")];
  lines.push(["", "solve_id", "", ...results.map((r) => r.scenario_id)].map(csvCell).join(","));
  for (const row of summaryRows(results)) lines.push([row.group, row.name, row.unit, ...row.values].map(csvCell).join(","));
  return lines.join("\n") + "\n";
}

// --- time markers on Plotly figures -----------------------------------------------------------------------------
const MARKER = { color: "#111", width: 2 };

// Add one vertical line per x axis of a %-of-movement figure, at `pct`; returns the shape indices.
export function addTimeMarkers(layout, pct = 0) {
  layout.shapes = layout.shapes ?? [];
  const idx = [];
  for (const key of Object.keys(layout).filter((k) => /^xaxis\d*$/.test(k)).sort()) {
    const n = key.slice(5);
    const yaxis = layout[key].anchor && layout[key].anchor !== "free" ? layout[key].anchor : `y${n}`;
    idx.push(layout.shapes.length);
    layout.shapes.push({ type: "line", xref: `x${n}`, yref: `${yaxis} domain`, x0: pct, x1: pct, y0: 0, y1: 1,
      line: MARKER, layer: "above", name: "time marker" });
  }
  if (!idx.length) {
    idx.push(layout.shapes.length);
    layout.shapes.push({ type: "line", xref: "x", yref: "paper", x0: pct, x1: pct, y0: 0, y1: 1, line: MARKER, name: "time marker" });
  }
  return idx;
}

export function moveTimeMarkers(gd, idx, pct) {
  if (!gd || !gd.layout) return;
  const update = {};
  for (const k of idx) { update[`shapes[${k}].x0`] = pct; update[`shapes[${k}].x1`] = pct; }
  window.Plotly.relayout(gd, update);
}

// Dots on the centre-of-mass path at `pct`, one per solve; returns the trace indices.
export function comMarkerTraces(results, traceCount, pct = 0) {
  const traces = results.map((r, i) => ({ type: "scatter", mode: "markers",
    x: [interp(r.time_pct, r.com_m.x, pct)], y: [interp(r.time_pct, r.com_m.y, pct)],
    marker: { color: color(i), size: 14, line: { color: "#111", width: 2 } }, showlegend: false, hoverinfo: "skip",
    name: "now" }));
  return { traces, idx: traces.map((_, i) => traceCount + i) };
}

export function moveComMarkers(gd, results, idx, pct) {
  if (!gd || !gd.data) return;
  const x = results.map((r) => [interp(r.time_pct, r.com_m.x, pct)]);
  const y = results.map((r) => [interp(r.time_pct, r.com_m.y, pct)]);
  window.Plotly.restyle(gd, { x, y }, idx);
}

// Throttle plot updates to one per animation frame (relayout is not free); the last value always wins.
export function frameThrottle(fn) {
  let pending = null;
  let scheduled = false;
  return (v) => {
    pending = v;
    if (scheduled) return;
    scheduled = true;
    requestAnimationFrame(() => { scheduled = false; fn(pending); });
  };
}

export const PLOT_CONFIG = { responsive: true, displaylogo: false, toImageButtonOptions: { format: "png", scale: 2 } };

export const fmtPct = (p) => (p === null || p === undefined ? "–" : `${fmtFixed(p, 0)} %`);
