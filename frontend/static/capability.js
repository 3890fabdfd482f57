// "What can this person do?": the capability questions (POST /api/v1/capabilities) for the form's scenario, with
// the answer in plain words and a plot of the probes (each a solve: green can rise, red proved infeasible, grey not
// found within the budget).

import { API, apiJson, el, fmtG, problemText } from "./common.js";

const QUESTIONS = {
  lowest_seat: { label: "The lowest seat they can rise from", key: "lowest_seat_height_pct", axis: "seat height, % of knee height" },
  least_assistance: { label: "The least help that lets them rise", key: "least_assist_pct", axis: "device share, %" },
  best_duration: { label: "The fastest rise within their strength", key: "best_duration_s", axis: "duration, s" },
};
const VERDICT_COLOR = { can_rise: "#1a7f37", proved_infeasible: "#cf222e", not_found_in_budget: "#8c959f" };

function plainWords(result) {
  const first = result.answer_text.charAt(0).toUpperCase() + result.answer_text.slice(1);
  const parts = [first + "."];
  if (result.certain === false) parts.push("Not certain: a probe was not solved within its budget, or the search ran out of probes.");
  const used = result.strength_used_pct;
  if (used && used.knee !== undefined) parts.push(`At the answer the knee uses ${fmtG(used.knee)} % of its strength (Hughes et al. 1996 measured 97 % at the lowest seat).`);
  for (const [joint, spec] of Object.entries(result.actuator ?? {})) {
    parts.push(`The device at the ${joint}: peak ${fmtG(spec.peak_torque_Nm)} N m, ${fmtG(spec.peak_power_W)} W, ${fmtG(spec.peak_speed_deg_s)} deg/s.`);
  }
  if (result.evidence?.text) parts.push(`Just below it: ${result.evidence.text}.`);
  return parts.join(" ");
}

function plotProbes(box, result, question) {
  const probes = result.probes ?? [];
  if (!window.Plotly || !probes.length) return;
  const trace = {
    type: "scatter", mode: "markers+text",
    x: probes.map((p) => p.value), y: probes.map((_, i) => i + 1),
    text: probes.map((p) => p.verdict_text), textposition: "middle right",
    marker: { size: 12, color: probes.map((p) => VERDICT_COLOR[p.verdict]) },
    hovertemplate: "%{x}: %{text}<extra></extra>",
  };
  const layout = {
    title: { text: "Probes, in the order solved" }, height: 260, margin: { l: 50, r: 20, t: 40, b: 45 },
    xaxis: { title: { text: QUESTIONS[question].axis } }, yaxis: { title: { text: "probe" }, dtick: 1 },
    font: { size: 14 }, showlegend: false,
  };
  window.Plotly.newPlot(box, [trace], layout, { displaylogo: false, responsive: true });
}

export function mountCapabilityPanel(root, collect) {
  const select = el("select", { id: "cap-question", "aria-label": "Question" },
    ...Object.entries(QUESTIONS).map(([v, q]) => el("option", { value: v }, q.label)));
  const joints = el("select", { id: "cap-joints", "aria-label": "Where the device helps" },
    el("option", { value: "knee" }, "knee"), el("option", { value: "hip" }, "hip"), el("option", { value: "both" }, "knee and hip"));
  const ask = el("button", { type: "button", id: "cap-ask", class: "primary" }, "Ask");
  const status = el("p", { id: "cap-status", role: "status", "aria-live": "polite" });
  const words = el("p", { id: "cap-answer", class: "answer" });
  const plot = el("div", { id: "cap-plot" });
  root.replaceChildren(
    el("h2", { id: "cap-h" }, "What can this person do?"),
    el("p", { class: "hint" }, "For the scenario in the form: a search over solves (each probe an ordinary solve)."),
    el("div", { class: "actions" }, el("label", {}, "Question ", select), el("label", {}, "device at ", joints), ask),
    status, words, plot);
  let timer = null;
  ask.addEventListener("click", async () => {
    clearTimeout(timer);
    root.dataset.state = "asking";
    const { body, errors } = collect();
    if (errors.length) { status.textContent = "Please correct the form's highlighted fields first."; return; }
    const question = select.value;
    const payload = { question, base: body };
    if (question === "least_assistance") payload.joints = joints.value;
    if (question === "best_duration") payload.goal = "fastest";
    words.textContent = "";
    status.textContent = "Submitting…";
    const r = await apiJson(`${API}/capabilities`, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(payload) });
    if (!r.ok) { status.textContent = `The service refused the question: ${problemText(r.body, r.status)}`; return; }
    const follow = async () => {
      const g = await apiJson(`${API}/capabilities/${r.body.id}`);
      const state = g.body;
      if (!g.ok) { status.textContent = problemText(state, g.status); return; }
      const done = state.progress?.probes_done ?? 0;
      if (state.status === "finished") {
        const n = state.result.solves;
        status.textContent = `Answered with ${n} solve${n === 1 ? "" : "s"} in ${fmtG(state.result.wall_s)} s.`;
        words.textContent = plainWords(state.result);
        plotProbes(plot, state.result, question);
        root.dataset.state = "finished";
        return;
      }
      if (state.status === "failed") { status.textContent = `The search failed: ${state.error?.message ?? "unknown"}`; return; }
      status.textContent = `Searching… ${done} solve${done === 1 ? "" : "s"} so far (at most ${state.progress?.probes_max ?? payload.max_probes ?? 20}).`;
      timer = setTimeout(follow, 1000);
    };
    follow();
  });
}
