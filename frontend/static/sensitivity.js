// The sensitivity page: asks the API to compute a solve's sensitivities, waits, and draws the ranked bar chart.
import { API, apiJson, el, problemText } from "./common.js";

const $ = (id) => document.getElementById(id);
const sid = new URLSearchParams(location.search).get("id") || "";
let table = null;

function status(text) {
  $("sens-status").textContent = text;
}

async function draw() {
  const output = $("sens-output").value;
  const r = await apiJson(`${API}/solves/${encodeURIComponent(sid)}/sensitivity?output=${encodeURIComponent(output)}`);
  if (!r.ok || !r.body.figure) return;
  window.Plotly.react($("sens-chart"), r.body.figure.data, r.body.figure.layout, { responsive: true });
  const rows = table.ranking[output].slice(0, 15).map((row) =>
    el("tr", {},
      el("th", { scope: "row" }, row.parameter),
      el("td", {}, row.sensitivity === null ? "–" : row.sensitivity.toFixed(3)),
      el("td", {}, (table.differences[row.parameter][output] ?? NaN).toFixed(3))));
  $("sens-table").querySelector("tbody").replaceChildren(...rows);
  $("sens-table").hidden = false;
}

async function main() {
  if (!/^[0-9a-f]{64}$/.test(sid)) {
    status("Open this page from a comparison (Sensitivity link) or with ?id=<solve id>.");
    return;
  }
  const start = await apiJson(`${API}/solves/${sid}/sensitivity`, { method: "POST" });
  if (!start.ok) {
    status(`Cannot compute: ${problemText(start.body, start.status)}`);
    return;
  }
  let body = start.body;
  const t0 = Date.now();
  while (body.status !== "finished") {
    if (body.status === "failed") {
      status("The computation failed.");
      return;
    }
    status(`Computing (${body.status}, ${Math.round((Date.now() - t0) / 1000)} s)…`);
    await new Promise((resolve) => setTimeout(resolve, 500));
    body = (await apiJson(`${API}/solves/${sid}/sensitivity`)).body;
  }
  table = body.sensitivity;
  status(`Done. The two methods agree within ${(100 * table.max_relative_disagreement).toFixed(2)} %.`);
  await draw();
}

$("sens-output").addEventListener("change", () => table && draw());
main();
