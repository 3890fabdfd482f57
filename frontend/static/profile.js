// The torque-profile device editor: a small table of (% of the movement, N·m) points for the knee or the hip, the
// device's limit, and a live preview of what it plays (linear between points, clipped to the limit), as the API's
// `assist_profile` describes it: {"knee": {"points": [[0, 0], [20, 40], ...], "limit_Nm": 30}}.

import { el, normalizeNumber } from "./common.js";

const START = [[0, 0], [20, 40], [60, 40], [100, 0]];

export class ProfileEditor {
  constructor(prefix) {
    this.prefix = prefix;
    this.enabled = el("input", { type: "checkbox", id: `${prefix}-on` });
    this.joint = el("select", { id: `${prefix}-joint` }, el("option", { value: "knee" }, "Knee"), el("option", { value: "hip" }, "Hip"));
    this.limit = el("input", { type: "text", inputmode: "decimal", id: `${prefix}-limit`, value: "30", autocomplete: "off" });
    this.rows = el("tbody");
    this.plot = el("div", { class: "plot profile-plot", id: `${prefix}-plot`, role: "img",
      "aria-label": "Preview of the device's torque over the movement" });
    this.error = el("p", { class: "field-error", id: `${prefix}-error`, "aria-live": "polite" });
    const add = el("button", { type: "button", class: "small", id: `${prefix}-add`, onclick: () => this.addRow() }, "Add a point");
    this.body = el("div", { class: "profile-body", hidden: true },
      el("div", { class: "field" }, el("label", { for: `${prefix}-joint` }, "Joint"), this.joint),
      el("div", { class: "field" }, el("label", { for: `${prefix}-limit` }, "Device limit ", el("code", { class: "fname" }, "limit_Nm")),
        el("div", { class: "input-row" }, this.limit, el("span", { class: "unit" }, "N·m")),
        el("p", { class: "hint" }, "The most the device gives, either way; the profile is clipped to it.")),
      el("table", { class: "profile-table" },
        el("caption", {}, "Device torque over the movement (extensor +), linear between the points"),
        el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "% of the movement"), el("th", { scope: "col" }, "N·m"),
          el("th", { scope: "col" }, el("span", { class: "visually-hidden" }, "Remove")))),
        this.rows),
      add, this.plot, this.error);
    this.node = el("div", { class: "profile-editor", id: prefix },
      el("label", {}, this.enabled, " A device that plays a torque profile ", el("code", { class: "fname" }, "assist_profile")),
      this.body);
    this.enabled.addEventListener("change", () => { this.body.hidden = !this.enabled.checked; this.preview(); });
    for (const x of [this.joint, this.limit]) x.addEventListener("input", () => this.preview());
    START.forEach(([p, t]) => this.addRow(p, t, false));
  }

  addRow(pct = 100, nm = 0, redraw = true) {
    const i = this.rows.children.length;
    this.serial = (this.serial ?? 0) + 1;
    const cell = (v, what, key) => {
      const id = `${this.prefix}-${this.serial}-${key}`;
      return [el("label", { for: id, class: "visually-hidden" }, `point ${i + 1}: ${what}`),
        el("input", { type: "text", inputmode: "decimal", value: String(v), autocomplete: "off", id,
          class: `profile-cell profile-${key}`, oninput: () => this.preview() })];
    };
    const row = el("tr", {}, el("td", {}, ...cell(pct, "% of the movement", "pct")), el("td", {}, ...cell(nm, "N·m", "nm")),
      el("td", {}, el("button", { type: "button", class: "small", "aria-label": `Remove point ${i + 1}`,
        onclick: () => { row.remove(); this.preview(); } }, "×")));
    this.rows.append(row);
    if (redraw) this.preview();
  }

  points() {
    return [...this.rows.children].map((tr) => [...tr.querySelectorAll("input")].map((x) => Number(normalizeNumber(x.value))));
  }

  value() {
    if (!this.enabled.checked) return null;
    return { [this.joint.value]: { points: this.points(), limit_Nm: Number(normalizeNumber(this.limit.value)) } };
  }

  set(profile) {
    const [joint, spec] = Object.entries(profile ?? {})[0] ?? [];
    this.enabled.checked = Boolean(spec);
    this.body.hidden = !spec;
    if (!spec) return;
    this.joint.value = joint;
    this.limit.value = String(spec.limit_Nm);
    this.rows.replaceChildren();
    spec.points.forEach(([p, t]) => this.addRow(p, t, false));
    this.preview();
  }

  showError(field, message) {
    this.enabled.closest("details")?.setAttribute("open", "");
    this.error.textContent = message;
    const m = /points\.(\d+)/.exec(field);
    const row = m ? this.rows.children[Number(m[1])] : null;
    row?.classList.add("invalid");
    return row?.querySelector("input") ?? this.limit;
  }

  // What the device plays: the points, linear between them, clipped to +-limit (1 % steps, as a preview).
  played() {
    const pts = this.points().filter(([p, t]) => Number.isFinite(p) && Number.isFinite(t)).sort((a, b) => a[0] - b[0]);
    const limit = Math.abs(Number(normalizeNumber(this.limit.value)));
    const x = [];
    const y = [];
    if (!pts.length) return { x, y, limit };
    for (let p = 0; p <= 100; p += 1) {
      let v = pts[0][1];
      for (let k = 1; k < pts.length; k += 1) {
        const [p0, t0] = pts[k - 1];
        const [p1, t1] = pts[k];
        if (p >= p0 && p <= p1) { v = p1 === p0 ? t1 : t0 + ((p - p0) / (p1 - p0)) * (t1 - t0); break; }
        if (p > p1) v = t1;
      }
      x.push(p);
      y.push(Number.isFinite(limit) ? Math.max(-limit, Math.min(limit, v)) : v);
    }
    return { x, y, limit };
  }

  preview() {
    this.error.textContent = "";
    for (const tr of this.rows.children) tr.classList.remove("invalid");
    if (!this.enabled.checked || !window.Plotly) return;
    const { x, y, limit } = this.played();
    const pts = this.points();
    const data = [
      { type: "scatter", mode: "markers", x: pts.map((p) => p[0]), y: pts.map((p) => p[1]), name: "the points you gave",
        marker: { size: 9, color: "#888" } },
      { type: "scatter", mode: "lines", x, y, name: "what the device plays", line: { color: "#1f5fbf", width: 3 } },
    ];
    const shapes = Number.isFinite(limit) ? [limit, -limit].map((v) => ({ type: "line", xref: "paper", x0: 0, x1: 1,
      y0: v, y1: v, line: { dash: "dot", color: "#b00020", width: 1 } })) : [];
    window.Plotly.react(this.plot, data, {
      title: { text: `${this.joint.value === "knee" ? "Knee" : "Hip"} device (N·m)<br><sup>dotted: the limit</sup>` },
      xaxis: { title: { text: "% of the movement" }, range: [0, 100] }, yaxis: { title: { text: "N·m" } },
      shapes, height: 340, margin: { t: 60, r: 10, l: 55, b: 95 }, font: { size: 13 },
      legend: { orientation: "h", y: -0.45 } }, { responsive: true, displaylogo: false });
    this.plot.dataset.drawn = "true";
  }
}
