// The report to print or save as PDF, for one solve or a comparison: the plain-words summary, the stick figure at
// the phase events, the key plots with the literature bands, the scenario and the provenance. The figures and the
// words are the compare API's (one source); the page only lays them out for A4.

import { API, apiJson, color, displayLabel, el, PHASE_NAMES, plotlyReady, problemText } from "./common.js";
import { StickFigure } from "./stick.js";
import { renderPlainSummary } from "./summary.js";
import { renderSummaryTable } from "./views.js";

const $ = (id) => document.getElementById(id);
const PLOTS = ["torque_Nm_per_kg", "angle_deg", "grf_bw", "cop_x_m"];
const WIDTH_PX = 680; // about 180 mm at 96 dpi: the A4 page inside its margins

function sticks(results) {
  const first = results[0];
  const frames = [["Seated (start)", 0], ...Object.entries(PHASE_NAMES).map(([k, name]) => [name, first.phases[k]?.pct]),
    ["Standing (end)", 100]];
  return frames.filter(([, pct]) => pct !== null && pct !== undefined).map(([name, pct]) => {
    const box = el("div", { class: "stick" });
    const fig = el("figure", {}, box, el("figcaption", {}, `${name}: ${Number(pct).toFixed(0)} %`));
    new StickFigure(box, results).setPct(pct);
    return fig;
  });
}

function provenance(results) {
  const rows = [["Solve id", (r) => r.scenario_id], ["Model version", (r) => r.solver.model_version],
    ["Package version", (r) => r.solver.package_version], ["CasADi", (r) => r.solver.casadi_version],
    ["IPOPT", (r) => r.solver.ipopt_version], ["Solver status", (r) => r.solver.status],
    ["IPOPT iterations (all)", (r) => r.solver.iterations_total ?? r.solver.iterations_all_starts],
    ["Wall time (s)", (r) => Number(r.solver.wall_time_s).toFixed(2)], ["Time steps", (r) => r.scenario.num_nodes]];
  return el("table", { class: "summary provenance" },
    el("thead", {}, el("tr", {}, el("th", { scope: "col" }, ""), ...results.map((r) => el("th", { scope: "col" },
      el("span", { class: "solve-label", text: displayLabel(r.label, r.scenario_id) }))))),
    el("tbody", {}, ...rows.map(([name, f]) => el("tr", {}, el("th", { scope: "row" }, name),
      ...results.map((r) => el("td", {}, String(f(r) ?? "–")))))));
}

async function main() {
  $("print").addEventListener("click", () => window.print());
  const ids = [...new Set((new URLSearchParams(location.search).get("ids") || "").split(",").map((s) => s.trim()).filter(Boolean))];
  if (!ids.length) {
    $("status").replaceChildren(el("p", {}, "Open the report from a result or a comparison (Report links)."));
    document.body.dataset.ready = "empty";
    return;
  }
  $("report-compare").href = `/compare?ids=${ids.map(encodeURIComponent).join(",")}`;
  const [cmp, ...solves] = await Promise.all([apiJson(`${API}/compare?ids=${ids.map(encodeURIComponent).join(",")}`),
    ...ids.map((id) => apiJson(`${API}/solves/${encodeURIComponent(id)}`))]);
  if (!cmp.ok) {
    $("status").replaceChildren(el("p", {}, `The report cannot be made: ${problemText(cmp.body, cmp.status)}`));
    document.body.dataset.ready = "error";
    return;
  }
  const results = solves.map((s) => s.body.result);
  $("status").hidden = true;
  $("report").hidden = false;
  $("report-meta").textContent = `${results.length} solve${results.length > 1 ? "s" : ""}; made ${new Date().toISOString().slice(0, 16).replace("T", " ")} UTC from the STS Optimizer service.`;
  $("report-solves").replaceChildren(...results.map((r, i) => el("li", {},
    el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
    el("span", { class: "solve-label", text: displayLabel(r.label, r.scenario_id) }))));
  renderPlainSummary($("report-plain"), cmp.body.summary);
  for (const d of $("report-plain").querySelectorAll("details")) d.open = true; // on paper, everything shows
  $("report-sticks").replaceChildren(...sticks(results));
  renderSummaryTable($("report-table"), results, "Peaks and phase timings, one column per solve");
  $("report-provenance").replaceChildren(provenance(results));
  await plotlyReady();
  for (const key of PLOTS) {
    const fig = cmp.body.figures[key];
    if (!fig) continue;
    const div = el("div", { class: "report-plot", "data-figure": key });
    $("report-plots").append(div);
    const layout = { ...fig.layout, width: WIDTH_PX, height: (fig.layout.height ?? 500) > 600 ? 450 : 330, autosize: false,
      margin: { ...fig.layout.margin, t: 70, b: 90 } };
    await window.Plotly.newPlot(div, fig.data, layout, { staticPlot: true, displaylogo: false });
  }
  document.body.dataset.ready = "report";
}

main().catch((err) => {
  $("status").replaceChildren(el("p", {}, `The page failed: ${err.message}`));
  document.body.dataset.ready = "error";
});
