// The sensitivity page: asks the API to compute a solve's sensitivities, waits, and draws the ranked bar chart.
import { API, apiJson, el, POLL_MS, problemText } from "./common.js";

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
  const num = (v) => (v === null || v === undefined ? "–" : v.toFixed(3));
  const rows = r.body.rows.map((row) => {
    const bad = row.mark && !row.mark.agree;
    return el("tr", { class: bad ? "disagree" : "" },
      el("th", { scope: "row", title: row.parameter }, `${bad ? "⚠ " : ""}${row.name}`),
      el("td", {}, num(row.nlp)), el("td", {}, num(row.differences)),
      el("td", {}, !row.mark ? "not compared" : bad ? `disagree: ${row.mark.reason}` : "agree"));
  });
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
    await new Promise((resolve) => setTimeout(resolve, POLL_MS.sensitivity));
    body = (await apiJson(`${API}/solves/${sid}/sensitivity`)).body;
  }
  table = body.sensitivity;
  const first = await apiJson(`${API}/solves/${sid}/sensitivity?output=${encodeURIComponent($("sens-output").value)}`);
  status(`Done. ${first.body.agreement}`);
  await draw();
}

$("sens-output").addEventListener("change", () => table && draw());
main();
