// "What can this person do?": the capability questions (POST /api/v1/capabilities) for the form's scenario (the
// lowest seat; the least help, as a share or as a scale of the form's torque profile; the fastest or the least
// effortful duration), with the answer in plain words and a plot of the probes (each a solve: green can rise, red
// proved infeasible, grey not found within the budget).

import { API, apiJson, el, fmtG, POLL_MS, problemText } from "./common.js";

// Each choice: the API's question (and goal), the answer's key in the result and the plot's axis.
const QUESTIONS = {
  lowest_seat: { question: "lowest_seat", label: "The lowest seat they can rise from", key: "lowest_seat_height_pct",
    axis: "seat height, % of knee height" },
  least_assistance: { question: "least_assistance", label: "The least help that lets them rise", key: "least_assist_pct",
    axis: "device share, %", device: true },
  fastest: { question: "best_duration", goal: "fastest", label: "The fastest rise within their strength",
    key: "best_duration_s", axis: "duration, s" },
  least_effort: { question: "best_duration", goal: "least_effort", label: "The least effortful duration",
    key: "best_duration_s", axis: "duration, s", effort: true },
};
// Where the device helps: a constant share at a joint, or the form's torque profile scaled (`profile`).
const DEVICES = { knee: "a share at the knee", hip: "a share at the hip", both: "a share at the knee and hip",
  profile: "the form's torque profile, scaled" };
const VERDICT_COLOR = { can_rise: "#1a7f37", proved_infeasible: "#cf222e", not_found_in_budget: "#8c959f" };
// the plot's labels (the verdict's full words are in the hover text)
const VERDICT_SHORT = { can_rise: "can rise", proved_infeasible: "cannot (proved)", not_found_in_budget: "not found" };

function answerOf(result) {
  if (result.kind === "profile") return result.least_profile_scale;
  return { lowest_seat: result.lowest_seat_height_pct, least_assistance: result.least_assist_pct,
    best_duration: result.best_duration_s }[result.question];
}

function plainWords(result) {
  const first = result.answer_text.charAt(0).toUpperCase() + result.answer_text.slice(1);
  const parts = [first + "."];
  if (result.certain === false) parts.push("Not certain: a probe was not solved within its budget, or the search ran out of probes.");
  const used = result.strength_used_pct;
  if (used && used.knee !== undefined) {
    const hughes = result.question === "lowest_seat" ? " (Hughes et al. 1996 measured 97 % at the lowest seat)" : "";
    parts.push(`At the answer the knee uses ${fmtG(used.knee)} % of its strength${hughes}.`);
  }
  for (const [joint, spec] of Object.entries(result.actuator ?? {})) {
    parts.push(`The device at the ${joint}: peak ${fmtG(spec.peak_torque_Nm)} N m, ${fmtG(spec.peak_power_W)} W, ${fmtG(spec.peak_speed_deg_s)} deg/s.`);
  }
  // the evidence is of the bracket's failing end: just below the answer, or the last value tried when none rose
  const where = answerOf(result) === null || answerOf(result) === undefined ? "What stops the rise" : "Just below it";
  if (result.evidence?.text) parts.push(`${where}: ${result.evidence.text}.`);
  return parts.join(" ");
}

function plotProbes(box, result, choice) {
  const probes = result.probes ?? [];
  if (!window.Plotly || !probes.length) return;
  const q = QUESTIONS[choice];
  // the least effort: each probe's effort over its duration (a failing duration at the top, where effort is
  // infinite); otherwise the probes in the order solved
  const effort = q.effort ? probes.map((p) => p.person_effort_N2m2s ?? null) : null;
  const top = effort ? Math.max(...effort.filter((v) => v !== null), 0) * 1.1 || 1 : 0;
  const trace = {
    type: "scatter", mode: "markers+text",
    x: probes.map((p) => p.value),
    y: effort ? effort.map((v) => v ?? top) : probes.map((_, i) => i + 1),
    text: probes.map((p) => VERDICT_SHORT[p.verdict]), customdata: probes.map((p) => p.verdict_text),
    textposition: "top center", cliponaxis: false,
    marker: { size: 12, color: probes.map((p) => VERDICT_COLOR[p.verdict]) },
    hovertemplate: "%{x}: %{customdata}<extra></extra>",
  };
  const xaxis = result.kind === "profile" ? "profile scale (x the given torques)" : q.axis;
  const layout = {
    title: { text: effort ? "Probes: the person's effort at each duration" : "Probes, in the order solved" },
    height: 280, margin: { l: 70, r: 60, t: 50, b: 45 },
    xaxis: { title: { text: xaxis } },
    yaxis: effort ? { title: { text: "effort, N² m² s" } } : { title: { text: "probe" }, dtick: 1 },
    font: { size: 14 }, showlegend: false,
  };
  window.Plotly.newPlot(box, [trace], layout, { displaylogo: false, responsive: true });
}

export function mountCapabilityPanel(root, collect) {
  const select = el("select", { id: "cap-question", "aria-label": "Question" },
    ...Object.entries(QUESTIONS).map(([v, q]) => el("option", { value: v }, q.label)));
  const joints = el("select", { id: "cap-joints", "aria-label": "Where the device helps" },
    ...Object.entries(DEVICES).map(([v, text]) => el("option", { value: v }, text)));
  const device = el("label", { id: "cap-device" }, "device: ", joints);
  // the search's budget: the API's max_probes (3 to 20 solves); fewer answers sooner, maybe less certainly
  const budget = el("input", { type: "number", id: "cap-max-probes", min: "3", max: "20", step: "1", value: "20",
    inputmode: "numeric", "aria-label": "At most this many solves", style: "width: 5em" });
  const ask = el("button", { type: "button", id: "cap-ask", class: "primary" }, "Ask");
  const status = el("p", { id: "cap-status", role: "status", "aria-live": "polite" });
  const words = el("p", { id: "cap-answer", class: "answer" });
  const plot = el("div", { id: "cap-plot" });
  const showDevice = () => { device.hidden = !QUESTIONS[select.value].device; };
  select.addEventListener("change", showDevice);
  showDevice();
  root.replaceChildren(
    el("h2", { id: "cap-h" }, "What can this person do?"),
    el("p", { class: "hint" }, "For the scenario in the form: a search over solves (each probe an ordinary solve). "
      + "A scaled profile is the one set in the form's Assistive device group."),
    el("div", { class: "actions" }, el("label", {}, "Question ", select), device,
      el("label", {}, "at most ", budget, " solves"), ask),
    status, words, plot);
  let timer = null;
  ask.addEventListener("click", async () => {
    clearTimeout(timer);
    root.dataset.state = "asking";
    const { body, errors } = collect();
    if (errors.length) { status.textContent = "Please correct the form's highlighted fields first."; return; }
    const choice = select.value;
    const q = QUESTIONS[choice];
    const payload = { question: q.question, base: body };
    if (q.device && joints.value === "profile") {
      if (!body.assist_profile) {
        status.textContent = "Set a torque profile in the form's Assistive device group first: its torques are what the search scales.";
        return;
      }
      payload.profile = body.assist_profile;
      delete body.assist_profile; // the search sets the device itself
    } else if (q.device) {
      payload.joints = joints.value;
    }
    if (q.goal) payload.goal = q.goal;
    const most = Number(budget.value);
    if (budget.value !== "" && most !== 20) payload.max_probes = most; // out of range: the API's 422 says so
    words.textContent = "";
    status.textContent = "Submitting…";
    const r = await apiJson(`${API}/capabilities`, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(payload) });
    if (!r.ok) {
      // a 422 names each field, its value and the allowed range: show the API's own messages
      const why = r.body?.errors?.length ? r.body.errors.map((e) => e.message).join("; ") : problemText(r.body, r.status);
      status.textContent = `The service refused the question: ${why}`;
      return;
    }
    const follow = async () => {
      const g = await apiJson(`${API}/capabilities/${r.body.id}`);
      const state = g.body;
      if (!g.ok) { status.textContent = problemText(state, g.status); return; }
      const done = state.progress?.probes_done ?? 0;
      if (state.status === "finished") {
        const n = state.result.solves;
        status.textContent = `Answered with ${n} solve${n === 1 ? "" : "s"} in ${fmtG(state.result.wall_s)} s.`;
        words.textContent = plainWords(state.result);
        plotProbes(plot, state.result, choice);
        root.dataset.state = "finished";
        return;
      }
      if (state.status === "failed") { status.textContent = `The search failed: ${state.error?.message ?? "unknown"}`; return; }
      status.textContent = `Searching… ${done} solve${done === 1 ? "" : "s"} so far (at most ${state.progress?.probes_max ?? payload.max_probes ?? 20}).`;
      timer = setTimeout(follow, POLL_MS.capability);
    };
    follow();
  });
}
