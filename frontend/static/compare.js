// The comparison dashboards: the compare API's Plotly figures, a summary table of peaks and phase timings, PNG and
// CSV downloads, and the stick figure whose time slider moves a marker on every plot.

import {
  API, apiJson, color, compareUrl, csvCell, displayLabel, downloadText, el, getCompareSet, plotlyReady, POLL_MS,
  problemText, removeFromCompare, slug,
} from "./common.js";
import { StickFigure, TimeControl } from "./stick.js";
import { renderPlainSummary } from "./summary.js";
import {
  addTimeMarkers, comMarkerTraces, frameThrottle, moveComMarkers, moveTimeMarkers, PLOT_CONFIG, renderSummaryTable,
  summaryCsv,
} from "./views.js";

const FIGURES = [
  ["torque_Nm_per_kg", "Joint torques per body mass (N·m/kg, both legs)"],
  ["torque_Nm", "Joint torques (N·m, both legs)"],
  ["angle_deg", "Joint angles (deg)"],
  ["grf_bw", "Ground reaction force (body weights)"],
  ["cop_x_m", "Centre of pressure (m forward of the ankle)"],
  ["com_m", "Centre of mass path (m)"],
  ["angular_velocity_deg_s", "Joint angular velocities (deg/s)"],
  ["grf_N", "Ground reaction force (N)"],
  ["seat_force_N", "Seat force (N)"],
];

const $ = (id) => document.getElementById(id);

function status(text, kind = "info", extra = null) {
  const box = $("status");
  box.hidden = false;
  box.className = `card status-${kind}`;
  box.replaceChildren(el("p", {}, text), extra);
}

function wantedIds() {
  const q = new URLSearchParams(window.location.search).get("ids");
  if (q) return [...new Set(q.split(",").map((s) => s.trim()).filter(Boolean))];
  return getCompareSet().map((x) => x.id);
}

function figureCsv(key, results) {
  const subs = Object.keys(results[0][key] ?? {});
  const lines = [["label", "solve_id", "time_pct", "time_s", ...subs.map((s) => `${key}_${s}`)].map(csvCell).join(",")];
  for (const r of results) {
    const block = r[key];
    r.time_pct.forEach((pct, k) => {
      lines.push([displayLabel(r.label, r.scenario_id), r.scenario_id, pct, r.time_s[k], ...subs.map((s) => block[s][k])]
        .map(csvCell).join(","));
    });
  }
  return lines.join("\n") + "\n";
}

function renderSolveList(ids, results) {
  $("solves").hidden = false;
  $("report-link").href = `/report?ids=${ids.map(encodeURIComponent).join(",")}`;
  $("solve-list").replaceChildren(...results.map((r, i) => el("li", {},
    el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
    el("span", { class: "solve-label", text: displayLabel(r.label, r.scenario_id) }),
    el("code", { class: "sid", title: r.scenario_id }, r.scenario_id.slice(0, 10)),
    el("a", { href: `${API}/solves/${r.scenario_id}/result.csv`, download: "" }, "CSV"),
    el("a", { href: `${API}/solves/${r.scenario_id}` }, "JSON"),
    el("a", { href: `/sensitivity?id=${encodeURIComponent(r.scenario_id)}` }, "Sensitivity"),
    el("a", { href: `/report?ids=${encodeURIComponent(r.scenario_id)}` }, "Report"),
    el("button", { type: "button", class: "small", "aria-label": `Remove ${displayLabel(r.label, r.scenario_id)} from the comparison`,
      onclick: () => {
        removeFromCompare(r.scenario_id);
        const rest = ids.filter((x) => x !== r.scenario_id);
        window.location.assign(rest.length ? compareUrl(rest) : "/compare");
      } }, "Remove"))));
}

async function drawFigure(section, key, fig, results, tc) {
  const div = section.querySelector(".plot");
  const layout = { ...fig.layout, autosize: true };
  delete layout.width;
  const data = [...fig.data];
  let move;
  if (key === "com_m") {
    const { traces, idx } = comMarkerTraces(results, data.length, tc.pct);
    data.push(...traces);
    move = (p) => moveComMarkers(div, results, idx, p);
  } else {
    const idx = addTimeMarkers(layout, tc.pct);
    move = (p) => moveTimeMarkers(div, idx, p);
    for (const k of Object.keys(layout).filter((x) => /^xaxis\d*$/.test(x))) layout[k] = { ...layout[k], range: [0, 100] };
  }
  await window.Plotly.newPlot(div, data, layout, PLOT_CONFIG);
  div.dataset.drawn = "true";
  tc.onChange(frameThrottle(move), { now: false }); // drawn with its marker at tc.pct
  if (key !== "com_m") div.on("plotly_click", (d) => { const x = d.points?.[0]?.x; if (Number.isFinite(x)) tc.set(x); });
  else div.on("plotly_click", (d) => { const p = d.points?.[0]?.customdata; if (typeof p === "number") tc.set(p); });
}

function figureSection(key, title, results, height) {
  const name = slug(`sts-${key}`);
  const section = el("section", { class: "card figure", id: `fig-${key}`, "aria-labelledby": `fig-${key}-h` },
    el("h2", { id: `fig-${key}-h` }, title),
    el("div", { class: "plot", "data-figure": key, role: "img", "aria-label": `${title}, one line per solve`,
      style: height ? `min-height:${height}px` : "" }));
  const png = el("button", { type: "button", class: "png", onclick: () =>
    window.Plotly.downloadImage(section.querySelector(".plot"), { format: "png", filename: name, scale: 2 }) },
  "Download PNG");
  const csv = el("button", { type: "button", class: "csv", onclick: () => downloadText(figureCsv(key, results), `${name}.csv`) },
    "Download data (CSV)");
  section.append(el("div", { class: "actions" }, png, csv));
  return section;
}

async function main() {
  const ids = wantedIds();
  if (!ids.length) {
    status("Nothing to compare yet. Solve scenarios on the form and add them to the comparison set.", "info",
      el("p", {}, el("a", { href: "/", class: "button primary" }, "Go to the form")));
    document.body.dataset.ready = "empty";
    return;
  }
  const [cmp, ...solves] = await Promise.all([
    apiJson(`${API}/compare?ids=${ids.map(encodeURIComponent).join(",")}`),
    ...ids.map((id) => apiJson(`${API}/solves/${encodeURIComponent(id)}`)),
  ]);
  if (!cmp.ok) {
    const extra = el("div");
    solves.forEach((s, i) => {
      if (s.status === 404) {
        extra.append(el("p", {}, `Solve ${ids[i].slice(0, 12)}… is unknown to the service (expired or never made). `,
          el("button", { type: "button", onclick: () => { removeFromCompare(ids[i]);
            const rest = ids.filter((x) => x !== ids[i]); window.location.assign(rest.length ? compareUrl(rest) : "/compare"); } },
          "Remove it")));
      }
    });
    if (cmp.status === 409) {
      status(`${problemText(cmp.body, cmp.status)}; this page reloads when it is done.`, "info", extra);
      setTimeout(() => window.location.reload(), POLL_MS.compareBusy);
    } else {
      status(`The comparison cannot be shown: ${problemText(cmp.body, cmp.status)}`, "error", extra);
    }
    document.body.dataset.ready = "error";
    return;
  }
  const results = solves.map((s) => s.body.result);
  $("status").hidden = true;
  renderSolveList(ids, results);
  $("dash").hidden = false;
  renderSummaryTable($("summary"), results, "Peaks and phase timings, one column per solve");
  $("summary-csv").addEventListener("click", () => downloadText(summaryCsv(results), "sts-summary.csv"));

  const stick = new StickFigure($("stick"), results);
  const tc = new TimeControl($("time"), results);
  tc.onChange((p) => stick.setPct(p));
  $("stick-legend").replaceChildren(...results.map((r, i) => el("li", {},
    el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
    el("span", { class: "solve-label", text: displayLabel(r.label, r.scenario_id) }))));

  renderPlainSummary($("plain-summary"), cmp.body.summary);
  const figs = cmp.body.figures;
  const order = [...FIGURES, ...Object.keys(figs).filter((k) => !FIGURES.some(([f]) => f === k)).map((k) => [k, k])];
  const box = $("figures");
  const sections = order.filter(([key]) => figs[key]).map(([key, title]) => {
    const section = figureSection(key, title, results, Number(figs[key].layout?.height) || 0);
    box.append(section);
    return [section, key];
  });
  await plotlyReady();
  await drawProgressively(sections, (section, key) => drawFigure(section, key, figs[key], results, tc));
  document.body.dataset.ready = "compare";
}

// The figures on (or near) the screen first, then the others, yielding to the browser between two figures so that
// each shows as soon as it is drawn (Plotly draws on the main thread; bench/compare.py measures both times).
// requestIdleCallback was tried and cost up to its 200 ms timeout per figure on a busy page.
async function drawProgressively(sections, draw) {
  const near = (s) => s.getBoundingClientRect().top < window.innerHeight * 1.5;
  const yieldToBrowser = () => new Promise((resolve) => setTimeout(resolve, 0));
  const ordered = [...sections.filter(([s]) => near(s)), ...sections.filter(([s]) => !near(s))];
  for (const [i, [section, key]] of ordered.entries()) {
    if (i > 0) await yieldToBrowser();
    await draw(section, key);
    if (i === 0) document.body.dataset.firstFigure = "drawn";
  }
}

main().catch((err) => {
  status(`The page failed: ${err.message}`, "error");
  document.body.dataset.ready = "error";
});
