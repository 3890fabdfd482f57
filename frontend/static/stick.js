// The stick figure: the six links (shank, thigh, pelvis, lumbar trunk, thoracic trunk, head) rising from the chair,
// one figure per solve, drawn in SVG from result.joint_positions_m, and the time control (slider, play) that drives it
// and any other listener (the plots' time marker). Time runs in % of the movement, like the plots' x axis.

import { color, displayLabel, el, fmtFixed, interp } from "./common.js";

const SVG = "http://www.w3.org/2000/svg";
const svg = (tag, attrs = {}) => {
  const n = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, String(v));
  return n;
};

// Foot and floor, schematic: the ankle pin is the origin; heel behind, toes ahead, floor below (m).
const HEEL = [-0.06, -0.075];
const TOE = [0.19, -0.075];

export class StickFigure {
  constructor(container, results) {
    this.results = results;
    this.container = container;
    const pad = 0.08;
    let xmin = Math.min(HEEL[0], -0.1);
    let xmax = TOE[0];
    let ymin = HEEL[1];
    let ymax = 0;
    for (const r of results) {
      for (const row of r.joint_positions_m.x) for (const v of row) { xmin = Math.min(xmin, v); xmax = Math.max(xmax, v); }
      for (const row of r.joint_positions_m.y) for (const v of row) { ymax = Math.max(ymax, v); }
      xmin = Math.min(xmin, r.joint_positions_m.x[0][2] - 0.3);
    }
    this.box = { xmin: xmin - pad, xmax: xmax + pad, ymin: ymin - 0.03, ymax: ymax + pad };
    const w = this.box.xmax - this.box.xmin;
    const h = this.box.ymax - this.box.ymin;
    this.svg = svg("svg", { viewBox: `${this.box.xmin} ${-this.box.ymax} ${w} ${h}`, class: "stick-svg",
      role: "img", preserveAspectRatio: "xMidYMax meet" });
    const title = svg("title");
    title.textContent = "Stick figure of the rise: shank, thigh, pelvis, lumbar and thoracic trunk, head";
    this.svg.append(title);
    // y up: draw in metres with y negated.
    const floorY = -HEEL[1];
    this.svg.append(svg("line", { x1: this.box.xmin, x2: this.box.xmax, y1: floorY, y2: floorY, class: "floor" }));
    this.figures = results.map((r, i) => {
      const c = color(i);
      const g = svg("g", { class: "solve", "data-index": i });
      const hip0 = [r.joint_positions_m.x[0][2], r.joint_positions_m.y[0][2]];
      // The seat: its surface at the seated hip height (the model's hip contact), drawn behind the hip.
      g.append(svg("rect", { x: hip0[0] - 0.32, y: -hip0[1], width: 0.36, height: Math.max(hip0[1] - HEEL[1], 0.01),
        class: "seat", stroke: c }));
      g.append(svg("polygon", { points: `0,0 ${HEEL[0]},${-HEEL[1]} ${TOE[0]},${-TOE[1]}`, class: "foot", fill: c }));
      const line = svg("polyline", { class: "links", stroke: c });
      const dots = r.joint_positions_m.points.map(() => svg("circle", { r: 0.014, class: "joint", fill: c }));
      const com = svg("circle", { r: 0.022, class: "com", stroke: c });
      g.append(line, ...dots, com);
      this.svg.append(g);
      return { line, dots, com };
    });
    container.replaceChildren(this.svg);
    this.setPct(0);
  }

  setPct(pct) {
    this.results.forEach((r, i) => {
      const P = r.joint_positions_m;
      const t = r.time_pct;
      const pts = P.points.map((_, k) => [interp(t, P.x.map((row) => row[k]), pct), interp(t, P.y.map((row) => row[k]), pct)]);
      const f = this.figures[i];
      f.line.setAttribute("points", pts.map(([x, y]) => `${x},${-y}`).join(" "));
      pts.forEach(([x, y], k) => { f.dots[k].setAttribute("cx", x); f.dots[k].setAttribute("cy", -y); });
      f.com.setAttribute("cx", interp(t, r.com_m.x, pct));
      f.com.setAttribute("cy", -interp(t, r.com_m.y, pct));
    });
  }
}

// Slider + play/pause + readout; calls every listener with the % of the movement.
export class TimeControl {
  constructor(container, results) {
    this.results = results;
    this.listeners = [];
    this.pct = 0;
    this.playing = false;
    this.speed = 1;
    this.longest = Math.max(...results.map((r) => r.time_s[r.time_s.length - 1]));
    const id = `time-${Math.random().toString(36).slice(2, 8)}`;
    this.slider = el("input", { type: "range", id, min: 0, max: 100, step: 0.5, value: 0, class: "time-slider",
      "aria-describedby": `${id}-readout` });
    this.slider.addEventListener("input", () => { this.stop(); this.set(Number(this.slider.value)); });
    this.playBtn = el("button", { type: "button", class: "play", "aria-pressed": "false", onclick: () => this.toggle() }, "Play");
    this.speedSel = el("select", { id: `${id}-speed`, onchange: () => { this.speed = Number(this.speedSel.value); } },
      ...[0.25, 0.5, 1].map((s) => el("option", { value: s, selected: s === 1 }, `${s}×`)));
    this.readout = el("output", { id: `${id}-readout`, for: id, class: "readout", "aria-live": "off" });
    container.replaceChildren(
      el("div", { class: "time-row" },
        el("label", { for: id }, "Time (% of the movement)"), this.slider),
      el("div", { class: "time-row controls" }, this.playBtn,
        el("label", { for: `${id}-speed` }, "Speed"), this.speedSel, this.readout));
    this.set(0);
  }

  // fn(pct) on every change; at once too unless `now` is false (a plot drawn with its marker at this.pct already:
  // a relayout per figure at load was a third of the comparison page's drawing time, bench/RESULTS.md)
  onChange(fn, { now = true } = {}) {
    this.listeners.push(fn);
    if (now) fn(this.pct);
  }

  set(pct) {
    this.pct = Math.min(100, Math.max(0, pct));
    this.slider.value = String(this.pct);
    const times = this.results.map((r) => {
      const dur = r.time_s[r.time_s.length - 1];
      return `${displayLabel(r.label, r.scenario_id)}: ${fmtFixed((this.pct / 100) * dur, 2)} s of ${fmtFixed(dur, 2)} s`;
    });
    this.readout.textContent = `${fmtFixed(this.pct, 1)} % — ${times.join("; ")}`;
    this.slider.setAttribute("aria-valuetext", `${fmtFixed(this.pct, 1)} % of the movement`);
    for (const fn of this.listeners) fn(this.pct);
  }

  toggle() {
    if (this.playing) this.stop();
    else this.play();
  }

  play() {
    if (this.pct >= 100) this.set(0);
    this.playing = true;
    this.playBtn.textContent = "Pause";
    this.playBtn.setAttribute("aria-pressed", "true");
    let last = performance.now();
    const step = (now) => {
      if (!this.playing) return;
      const dt = (now - last) / 1000;
      last = now;
      const next = this.pct + (100 * dt * this.speed) / this.longest; // real time for the longest solve at 1×
      this.set(next);
      if (next >= 100) { this.stop(); return; }
      this.raf = requestAnimationFrame(step);
    };
    this.raf = requestAnimationFrame(step);
  }

  stop() {
    this.playing = false;
    if (this.raf) cancelAnimationFrame(this.raf);
    this.playBtn.textContent = "Play";
    this.playBtn.setAttribute("aria-pressed", "false");
  }
}
