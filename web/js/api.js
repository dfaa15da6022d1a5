// The woundsim API as the pages use it: JSON requests, problem+json errors, job following (SSE with a
// polling fallback), a few caches and formatters. Plain ES module, no dependencies.

const TOKEN_KEY = "woundsim.token";
const INPUTS_KEY = "woundsim.inputs.v1";
export const PROCESS_ID = "penetration";
export const TERMINAL = new Set(["successful", "failed", "dismissed"]);

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem?.detail || problem?.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem || {};
  }
}

export function token() {
  try { return localStorage.getItem(TOKEN_KEY) || ""; } catch { return ""; }
}

export function authHeaders() {
  const t = token();
  return t ? { Authorization: `Bearer ${t}` } : {};
}

/** fetch + JSON; throws ApiError carrying the problem+json body. */
export async function api(path, { method = "GET", body, headers = {}, signal } = {}) {
  const init = { method, headers: { Accept: "application/json", ...authHeaders(), ...headers }, signal };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    init.headers["Content-Type"] = "application/json";
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (err) {
    if (err.name === "AbortError") throw err;
    throw new ApiError(0, { title: "the service did not answer", detail: "Check that woundsim is running, then retry." });
  }
  if (res.status === 401) {
    askForToken();
  }
  const type = res.headers.get("content-type") || "";
  const data = type.includes("json") ? await res.json().catch(() => null) : null;
  if (!res.ok) throw new ApiError(res.status, data || { title: `HTTP ${res.status}` });
  return { data, res };
}

export const getJSON = async (path, opts) => (await api(path, opts)).data;

function askForToken() {
  if (document.getElementById("token-dialog")) return;
  const dlg = h("dialog", { id: "token-dialog", class: "card", "aria-labelledby": "token-title" },
    h("h2", { id: "token-title" }, "Sign in to woundsim"),
    h("p", {}, "This service needs an access token. Ask the person who runs it for one."),
    h("form", { method: "dialog", class: "stack" },
      h("div", { class: "field" }, h("label", { for: "token-input" }, "Access token"),
        h("input", { id: "token-input", type: "password", autocomplete: "current-password", required: true })),
      h("div", { class: "row end" }, h("button", { class: "btn primary", value: "ok" }, "Sign in"))));
  document.body.append(dlg);
  dlg.addEventListener("close", () => {
    const v = dlg.querySelector("input").value.trim();
    if (v) { localStorage.setItem(TOKEN_KEY, v); location.reload(); }
  });
  dlg.showModal();
}

/** A URL the browser may load directly (img src, a href); with a token, a blob: URL fetched with it. */
export async function fileUrl(href) {
  if (!token()) return href;
  const res = await fetch(href, { headers: authHeaders() });
  if (!res.ok) throw new ApiError(res.status, null);
  return URL.createObjectURL(await res.blob());
}

export async function fetchBytes(href, signal) {
  const res = await fetch(href, { headers: authHeaders(), signal });
  if (!res.ok) throw new ApiError(res.status, null);
  return res.arrayBuffer();
}

// ---- problem+json → per-field messages ------------------------------------------------------------

/** Field path of the form (dots, no leading "inputs.") for an API error's field. */
export function formField(field) {
  if (!field) return "";
  let f = String(field).replace(/^inputs\.?/, "").replace(/^body\.?/, "");
  if (f === "(scene)" || f === "inputs") return "";
  return f;
}

/**
 * Split a problem's `errors` list by form field. Errors on the whole scene whose message names fields
 * ("block.width_mm and block.height_mm must be …") are attached to each field named.
 * Returns {byField: Map(field → [messages]), general: [messages]}.
 */
export function splitErrors(problem, knownFields) {
  const byField = new Map();
  const general = [];
  const add = (f, m) => { if (!byField.has(f)) byField.set(f, []); if (!byField.get(f).includes(m)) byField.get(f).push(m); };
  const errors = Array.isArray(problem?.errors) ? problem.errors : [];
  for (const e of errors) {
    const msg = cleanMessage(e.message || "invalid value");
    let f = formField(e.field);
    // pydantic names a union member or a list index; keep the most specific known prefix
    while (f && knownFields && !knownFields.has(f) && f.includes(".")) f = f.slice(0, f.lastIndexOf("."));
    if (f && (!knownFields || knownFields.has(f))) { add(f, msg); continue; }
    const named = knownFields ? [...knownFields].filter((k) => k.includes("_") && msg.includes(k)) : [];
    if (named.length) named.forEach((k) => add(k, msg));
    else general.push(f ? `${f}: ${msg}` : msg);
  }
  if (!errors.length && problem) general.push(problem.detail || problem.title || "The request was refused.");
  return { byField, general };
}

export function cleanMessage(msg) {
  return String(msg).replace(/^Value error, /, "").replace(/^Assertion failed, /, "")
    .replace(/^Input should be/, "Must be");
}

// ---- following a job -------------------------------------------------------------------------------

/**
 * Call onUpdate(statusInfo) on every change of the job until it ends. Uses the SSE stream
 * (GET /jobs/{id}/events) and falls back to polling GET /jobs/{id} when SSE is unavailable
 * (a token is set, or the stream keeps failing). Returns stop().
 */
export function followJob(id, onUpdate, { pollMs = 2000 } = {}) {
  let stopped = false, es = null, timer = null, failures = 0;
  const stop = () => { stopped = true; if (es) es.close(); if (timer) clearTimeout(timer); };
  const deliver = (info) => { if (stopped) return; onUpdate(info); if (TERMINAL.has(info.status)) stop(); };
  const poll = async () => {
    if (stopped) return;
    try { deliver(await getJSON(`/jobs/${id}`)); } catch { /* keep trying */ }
    if (!stopped) timer = setTimeout(poll, pollMs);
  };
  if (!token() && "EventSource" in window) {
    es = new EventSource(`/jobs/${id}/events`);
    es.addEventListener("status", (ev) => { failures = 0; try { deliver(JSON.parse(ev.data)); } catch { /* ignore */ } });
    es.onerror = () => {
      if (stopped) return;
      failures += 1;
      if (es.readyState === EventSource.CLOSED || failures > 3) { es.close(); es = null; poll(); }
    };
  } else {
    poll();
  }
  return stop;
}

// ---- caches ----------------------------------------------------------------------------------------

let bulletsPromise = null;
export function getBullets() {
  bulletsPromise ??= getJSON("/bullets").then((d) => d.bullets || []).catch((e) => { bulletsPromise = null; throw e; });
  return bulletsPromise;
}

function readInputsCache() {
  try { return JSON.parse(sessionStorage.getItem(INPUTS_KEY) || "{}"); } catch { return {}; }
}

/** A job's inputs (they never change, so they are cached for the session). */
export async function jobInputs(id) {
  const cache = readInputsCache();
  if (cache[id]) return cache[id];
  const job = await getJSON(`/jobs/${id}`);
  if (job.inputs) rememberInputs(id, job.inputs);
  return job.inputs || {};
}

export function rememberInputs(id, inputs) {
  const cache = readInputsCache();
  cache[id] = inputs;
  const keys = Object.keys(cache);
  if (keys.length > 300) keys.slice(0, keys.length - 300).forEach((k) => delete cache[k]);
  try { sessionStorage.setItem(INPUTS_KEY, JSON.stringify(cache)); } catch { /* full: fine */ }
}

// ---- naming and formatting --------------------------------------------------------------------------

export function projectileName(p, bullets) {
  if (!p) return "projectile";
  if (typeof p === "string") p = { type: "library", id: p };
  if (p.type === "sphere") return `Sphere Ø${fmt(p.diameter_mm, 3)} mm (${p.material || "steel"})`;
  if (p.type === "revolved") return p.name || "custom profile";
  const b = (bullets || []).find((x) => x.id === p.id);
  return b ? shortBulletName(b) : p.id || "projectile";
}

export function shortBulletName(b) {
  return b.name || b.id;
}

/** "5.45×39 mm 7N6 (steel core)" → "7N6", for legends where space is short. */
export function tinyBulletName(b) {
  const s = String(b.name || b.id).replace(/^[\d.,]+(\s*[×x]\s*[\d.,]+)?\s*mm\s*/, "").replace(/\s*\(.*\)\s*$/, "").replace(/\s+type$/, "");
  return s || b.id;
}

/** Short label of a case for plot legends. */
export function shortCaseLabel(inputs, bullets, id) {
  if (!inputs) return id ? id.slice(0, 8) : "case";
  if (inputs.title && !/\b\w+=\S+/.test(inputs.title)) return inputs.title;
  const p = typeof inputs.projectile === "string" ? { id: inputs.projectile } : inputs.projectile || {};
  const b = (bullets || []).find((x) => x.id === p.id);
  return `${b ? tinyBulletName(b) : projectileName(p, bullets)} · ${fmt(inputs.impact_velocity_m_s, 4)} m/s`;
}

/** "7N6 · 918 m/s" style label of a case, from its inputs. */
export function caseLabel(inputs, bullets, id) {
  if (!inputs) return id ? `Case ${id.slice(0, 8)}` : "Case";
  if (inputs.title && !/\b\w+=\S+/.test(inputs.title)) return inputs.title;
  return `${projectileName(inputs.projectile, bullets)} at ${fmt(inputs.impact_velocity_m_s, 4)} m/s`;
}

export function caseFacts(inputs) {
  if (!inputs) return "";
  const b = inputs.block || {};
  const parts = [`${fmt(inputs.impact_velocity_m_s, 4)} m/s`];
  if (inputs.yaw_deg) parts.push(`yaw ${fmt(inputs.yaw_deg, 3)}°`);
  if (b.length_mm) parts.push(`block ${fmt(b.length_mm, 4)} × ${fmt(b.width_mm, 4)} × ${fmt(b.height_mm, 4)} mm`);
  if (inputs.preset) parts.push(inputs.preset);
  return parts.join(" · ");
}

/** Number with a sensible number of significant digits, no exponent for everyday sizes. */
export function fmt(v, sig = 3) {
  if (v === null || v === undefined || v === "" || Number.isNaN(Number(v))) return "–";
  const x = Number(v);
  if (x === 0) return "0";
  const a = Math.abs(x);
  if (a >= 1e6 || a < 1e-3) return x.toExponential(Math.max(0, sig - 1)).replace("e+", "e");
  const digits = Math.max(0, sig - 1 - Math.floor(Math.log10(a)));
  return x.toLocaleString("en-GB", { maximumFractionDigits: Math.min(digits, 6), minimumFractionDigits: 0 });
}

export function fmtInt(v) {
  return v === null || v === undefined ? "–" : Math.round(Number(v)).toLocaleString("en-GB");
}

export function fmtDuration(s) {
  if (s === null || s === undefined || !Number.isFinite(Number(s))) return "–";
  s = Math.max(0, Number(s));
  if (s < 1) return "under 1 s";
  if (s < 90) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.round(s / 60)} min`;
  const hours = Math.floor(s / 3600), min = Math.round((s % 3600) / 60);
  if (s < 86400) return min ? `${hours} h ${min} min` : `${hours} h`;
  return `${fmt(s / 86400, 2)} days`;
}

export function fmtBytes(n) {
  if (!Number.isFinite(n)) return "";
  if (n < 1024) return `${n} B`;
  if (n < 1024 ** 2) return `${fmt(n / 1024, 3)} kB`;
  if (n < 1024 ** 3) return `${fmt(n / 1024 ** 2, 3)} MB`;
  return `${fmt(n / 1024 ** 3, 3)} GB`;
}

export function fmtDate(iso) {
  if (!iso) return "–";
  const d = new Date(iso);
  const now = new Date();
  const sameDay = d.toDateString() === now.toDateString();
  const time = d.toLocaleTimeString("en-GB", { hour: "2-digit", minute: "2-digit" });
  return sameDay ? `today ${time}` : `${d.toLocaleDateString("en-GB", { day: "numeric", month: "short", year: "numeric" })} ${time}`;
}

export const STATUS_TEXT = {
  accepted: "Queued", running: "Running", successful: "Finished", failed: "Failed", dismissed: "Cancelled",
};

export function statusBadge(status) {
  return h("span", { class: `badge ${status}` }, STATUS_TEXT[status] || status);
}

export function progressBar(pct, status, big = false) {
  const cls = ["progress", big ? "big" : "", status === "successful" ? "done" : "", status === "failed" ? "failed" : ""].join(" ");
  const bar = h("div", { class: cls, role: "progressbar", "aria-valuemin": "0", "aria-valuemax": "100",
    "aria-valuenow": String(pct ?? 0), "aria-label": "progress" }, h("span", { style: `width:${pct ?? 0}%` }));
  return bar;
}

export function setProgress(bar, pct, status) {
  bar.setAttribute("aria-valuenow", String(pct ?? 0));
  bar.firstElementChild.style.width = `${pct ?? 0}%`;
  bar.classList.toggle("done", status === "successful");
  bar.classList.toggle("failed", status === "failed");
}

// ---- DOM ---------------------------------------------------------------------------------------------

/** h("a", {href, class}, "text", child, …) */
export function h(tag, attrs = {}, ...children) {
  const el = tag === "svg" || attrs?.svg ? document.createElementNS("http://www.w3.org/2000/svg", tag) : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false || k === "svg") continue;
    if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (k === "text") el.textContent = v;
    else el.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export function toast(message, ms = 3500) {
  let t = document.getElementById("toast");
  if (!t) { t = h("div", { id: "toast", class: "toast", role: "status", "aria-live": "polite" }); document.body.append(t); }
  t.textContent = message;
  clearTimeout(t._timer);
  t._timer = setTimeout(() => { t.textContent = ""; }, ms);
}

export function uuid() {
  if (crypto.randomUUID) return crypto.randomUUID();
  const b = crypto.getRandomValues(new Uint8Array(16));
  b[6] = (b[6] & 0x0f) | 0x40; b[8] = (b[8] & 0x3f) | 0x80;
  const x = [...b].map((v) => v.toString(16).padStart(2, "0")).join("");
  return `${x.slice(0, 8)}-${x.slice(8, 12)}-${x.slice(12, 16)}-${x.slice(16, 20)}-${x.slice(20)}`;
}

export function param(name) {
  return new URLSearchParams(location.search).get(name);
}
