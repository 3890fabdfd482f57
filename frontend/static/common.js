// Shared by the pages: the field table, validation with the API's own messages, the comparison set, small helpers.
// User data (labels, server messages) is always inserted as text (textContent), never as HTML.

export const API = "/api/v1";
// The server's figure palette (plotly.colors.qualitative.Plotly), so that colours match the dashboards.
export const PALETTE = ["#636EFA", "#EF553B", "#00CC96", "#AB63FA", "#FFA15A", "#19D3F3", "#FF6692", "#B6E880",
  "#FF97FF", "#FECB52"];
export const color = (i) => PALETTE[i % PALETTE.length];

// How long the pages wait before asking the service again (ms): named once, here.
export const POLL_MS = {
  solve: 500, // a solve's state, when the progress stream is not used (or broke)
  afterStreamError: 1000, // a broken progress stream: the first poll after it
  batch: 400, // each solve of a "Run all" preset
  study: 1000, // a study's points
  capability: 1000, // a capability question's probes
  sensitivity: 500, // a solve's sensitivities
  compareBusy: 3000, // a comparison whose solves are not finished yet: the page reloads
};
// A "Run all" batch gives up on a solve after this many failed answers in a row that may pass (503, network).
export const BATCH_TRANSIENT_RETRIES = 10;

// plotly.js is a classic script (async or defer) beside the pages' modules: resolves once it has run; rejects when
// it did not load, so that the page says so instead of waiting for ever.
export function plotlyReady() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  return new Promise((resolve, reject) => {
    const script = document.querySelector("script[src*='plotly']");
    const fail = () => reject(new Error("plotly.js, which draws the plots, did not load"));
    const done = () => (window.Plotly ? resolve(window.Plotly) : fail());
    if (!script || document.readyState === "complete") { done(); return; }
    script.addEventListener("load", done, { once: true });
    script.addEventListener("error", fail, { once: true });
    window.addEventListener("load", done, { once: true }); // the script's own event may have passed already
  });
}

// --- DOM helpers -----------------------------------------------------------------------------------------------
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "text") node.textContent = v;
    else if (k === "class") node.className = v;
    else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

// Plotly renders a subset of HTML in trace names and titles: escape what we put there ourselves.
export function escapeHtml(s) {
  return String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;")
    .replace(/"/g, "&quot;").replace(/'/g, "&#x27;");
}

// --- number formatting as Python's f"{x:g}" and repr() (the API's messages use them) ----------------------------
export function fmtG(x) {
  if (!Number.isFinite(x)) return Number.isNaN(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  if (x === 0) return Object.is(x, -0) ? "-0" : "0";
  const exp = Math.floor(Math.log10(Math.abs(Number(x.toPrecision(6)))));
  if (exp < -4 || exp >= 6) {
    let [m, e] = x.toExponential(5).split("e");
    m = m.includes(".") ? m.replace(/0+$/, "").replace(/\.$/, "") : m;
    const n = Number(e);
    return `${m}e${n < 0 ? "-" : "+"}${String(Math.abs(n)).padStart(2, "0")}`;
  }
  return String(Number(x.toPrecision(6)));
}

function pyRepr(x) {
  if (!Number.isFinite(x)) return Number.isNaN(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  return Number.isInteger(x) ? `${x}.0` : String(x);
}

export function fmt(x, digits = 3) {
  if (x === null || x === undefined || Number.isNaN(x)) return "–";
  return Number(x).toPrecision(digits).replace(/\.?0+$/, (m) => (m.startsWith(".") ? "" : m));
}

export const fmtFixed = (x, d = 0) => (x === null || x === undefined ? "–" : Number(x).toFixed(d));

// --- the field table (from the server: solver.scenario's RANGES) ------------------------------------------------
let fieldsPromise = null;
export function loadFields() {
  fieldsPromise ??= fetch("/static/fields.json").then((r) => {
    if (!r.ok) throw new Error(`the field table did not load (HTTP ${r.status})`);
    return r.json();
  });
  return fieldsPromise;
}

export function rangeText(f) {
  return `${fmtG(f.minimum)} to ${fmtG(f.maximum)}` + (f.unit ? ` ${f.unit}` : "");
}

// Validate one input's raw text as the API would; returns {value, error}. Empty means "not sent" (the default).
// "1,5" -> "1.5" when the comma is a decimal separator (a number typed as text: never read as 15); anything else
// is left for the validation to judge.
export function normalizeNumber(text) {
  const t = String(text).trim();
  return /^[+-]?\d+,\d+$/.test(t) ? t.replace(",", ".") : t;
}

export function validateField(f, raw, badInput = false) {
  // a choice at its default is left out, as an empty number field is: the server fills in the same default
  if (f.type === "choice") {
    if (!Object.hasOwn(f.choices, raw)) return { value: raw, error: `${f.name} = '${raw}' is not allowed` };
    return { value: raw === f.default ? undefined : raw, error: null };
  }
  if (f.type === "text") {
    if (raw === "") return { value: undefined, error: null };
    const n = [...raw].length; // code points, as Python's len()
    if (n > f.max_length) return { value: raw, error: `label has ${n} characters; at most ${f.max_length} are allowed` };
    return { value: raw, error: null };
  }
  const text = raw.trim();
  if (text === "" && !badInput) return { value: undefined, error: null };
  if (badInput) return { value: null, error: `${f.name} must be a number (${rangeText(f)})` };
  const pyStr = `'${text.replace(/\\/g, "\\\\").replace(/'/g, "\\'")}'`;
  if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(inf|infinity|nan)$/i.test(text)) {
    return { value: text, error: `${f.name} must be a number (${rangeText(f)}), got str ${pyStr}` };
  }
  const v = /nan/i.test(text) ? NaN : /inf/i.test(text) ? (text.startsWith("-") ? -Infinity : Infinity) : Number(text);
  if (!Number.isFinite(v)) return { value: v, error: `${f.name} = ${pyRepr(v)} is not a finite number; allowed ${rangeText(f)}` };
  if (f.integer && !Number.isInteger(v)) {
    return { value: v, error: `${f.name} = ${pyRepr(v)} must be a whole number; allowed ${rangeText(f)}` };
  }
  if (v < f.minimum || v > f.maximum) {
    return { value: v, error: `${f.name} = ${fmtG(v)} is outside the allowed range ${rangeText(f)}` };
  }
  return { value: v, error: null };
}

// --- the comparison set, kept in localStorage so it survives a reload -------------------------------------------
const STORE_KEY = "sts.compare.v1";
export const COMPARE_MAX = 8;

export function getCompareSet() {
  try {
    const items = JSON.parse(localStorage.getItem(STORE_KEY) || "[]");
    return Array.isArray(items) ? items.filter((x) => x && typeof x.id === "string" && /^[0-9a-f]{64}$/.test(x.id)) : [];
  } catch {
    return [];
  }
}

function saveCompareSet(items) {
  localStorage.setItem(STORE_KEY, JSON.stringify(items));
  window.dispatchEvent(new CustomEvent("comparechange"));
}

export function addToCompare(id, label) {
  const items = getCompareSet().filter((x) => x.id !== id);
  items.push({ id, label: label ?? null, added: new Date().toISOString() });
  saveCompareSet(items.slice(-COMPARE_MAX));
}

export function removeFromCompare(id) {
  saveCompareSet(getCompareSet().filter((x) => x.id !== id));
}

export function clearCompare() {
  saveCompareSet([]);
}

window.addEventListener("storage", (e) => {
  if (e.key === STORE_KEY) window.dispatchEvent(new CustomEvent("comparechange"));
});

export const compareUrl = (ids) => `/compare?ids=${ids.map(encodeURIComponent).join(",")}`;

export const displayLabel = (label, id) => (label ? String(label) : `solve ${String(id).slice(0, 8)}`);

// --- API --------------------------------------------------------------------------------------------------------
// --- API key: when the service asks for one (STS_API_KEYS), it is kept in this browser and sent as X-API-Key ------
const KEY_STORE = "sts_api_key";
export const apiKey = () => localStorage.getItem(KEY_STORE) || "";

function withKey(options) {
  const headers = { Accept: "application/json", ...(options.headers || {}) };
  if (apiKey()) headers["X-API-Key"] = apiKey();
  return { ...options, headers };
}

export async function apiJson(url, options = {}, retried = false) {
  const r = await fetch(url, withKey(options));
  if (r.status === 401 && !retried) {
    const key = window.prompt("This service needs an API key (X-API-Key). Enter it to continue:");
    if (key) {
      localStorage.setItem(KEY_STORE, key.trim());
      return apiJson(url, options, true);
    }
  }
  let body = null;
  try {
    body = await r.json();
  } catch {
    body = null;
  }
  return { status: r.status, ok: r.ok, body, headers: r.headers };
}

export function problemText(body, status) {
  if (body && typeof body === "object") return body.detail || body.title || `HTTP ${status}`;
  return `HTTP ${status}`;
}

// --- CSV --------------------------------------------------------------------------------------------------------
export function csvCell(v) {
  if (v === null || v === undefined) return "";
  if (typeof v === "number") return Number.isFinite(v) ? String(v) : "";
  let s = String(v);
  if (/^[=+\-@\t\r]/.test(s)) s = `'${s}`; // no formulas when opened in a spreadsheet
  return /[",\n\r]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

const REVOKE_AFTER_MS = 1000; // a download's blob URL outlives the click that starts it
export function downloadText(text, filename, type = "text/csv;charset=utf-8") {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = el("a", { href: url, download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), REVOKE_AFTER_MS);
}

export function slug(s) {
  return String(s).toLowerCase().replace(/[^a-z0-9]+/g, "-").replace(/^-|-$/g, "").slice(0, 60) || "figure";
}

// Linear interpolation of series ys (over xs, increasing) at x.
export function interp(xs, ys, x) {
  const n = xs.length;
  if (x <= xs[0]) return ys[0];
  if (x >= xs[n - 1]) return ys[n - 1];
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] <= x) lo = mid;
    else hi = mid;
  }
  const t = (x - xs[lo]) / (xs[hi] - xs[lo]);
  const a = ys[lo];
  const b = ys[hi];
  if (a === null || b === null) return t < 0.5 ? a : b;
  return a + t * (b - a);
}

export const JOINT_NAMES = { ankle: "Ankle", knee: "Knee", hip: "Hip", lumbar: "Lumbar", thoracic: "Thoracic", neck: "Neck" };
export const PHASE_NAMES = { seat_off: "Seat-off", max_dorsiflexion: "Max dorsiflexion", end_of_extension: "End of extension" };
