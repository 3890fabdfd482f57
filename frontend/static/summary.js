// The result in plain words: the sentences app/summary.py made from the numbers, shown as text (never HTML).
import { color, el } from "./common.js";

function sentences(list, cls) {
  return el("ul", { class: cls }, ...list.map((s) => el("li", {}, s)));
}

// `summary` is the compare API's `summary`: {across: [...], solves: [{label, sentences, ...}]}.
export function renderPlainSummary(container, summary) {
  if (!container || !summary) return;
  const card = container.closest(".plain-summary");
  const solves = summary.solves ?? [];
  const parts = [];
  if (solves.length === 1) {
    parts.push(sentences(solves[0].sentences, "plain-sentences"));
  } else {
    if (summary.across?.length) {
      parts.push(el("h3", {}, "How the solves differ"), sentences(summary.across, "plain-sentences across"));
    }
    parts.push(...solves.map((s, i) => el("details", { class: "plain-solve" },
      el("summary", {}, el("span", { class: "swatch", style: `background:${color(i)}`, "aria-hidden": "true" }),
        el("span", { class: "solve-label", text: s.label })),
      sentences(s.sentences, "plain-sentences"))));
  }
  container.replaceChildren(...parts);
  if (card) card.hidden = false;
}
