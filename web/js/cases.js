// Case list: GET /jobs with a status filter, live progress of active cases (SSE for a few, polling for the
// rest — a browser allows only ~6 connections per server over HTTP/1.1), cancel, selection for compare.
import {
  ApiError, TERMINAL, api, caseFacts, caseLabel, fmtDate, fmtDuration, followJob, getBullets, getJSON, h,
  jobInputs, progressBar, setProgress, statusBadge, toast,
} from "./api.js";

const PAGE = 25;
const MAX_STREAMS = 3;
const tbody = document.getElementById("cases");
const live = document.getElementById("live");
const fStatus = document.getElementById("f-status");
const fBullet = document.getElementById("f-bullet");
const fText = document.getElementById("f-text");
const compareLink = document.getElementById("compare-selected");
let offset = 0;
let bullets = [];
let rows = new Map();       // job id → {job, inputs, tr, bar, …}
let streams = new Map();    // job id → stop()
let pollTimer = null;
const selected = new Set(JSON.parse(sessionStorage.getItem("woundsim.selected") || "[]"));

function readUrl() {
  const q = new URLSearchParams(location.search);
  fStatus.value = q.get("status") || "";
  fBullet.value = q.get("bullet") || "";
  fText.value = q.get("q") || "";
  offset = Number(q.get("offset") || 0) || 0;
}

function writeUrl() {
  const q = new URLSearchParams();
  if (fStatus.value) q.set("status", fStatus.value);
  if (fBullet.value) q.set("bullet", fBullet.value);
  if (fText.value.trim()) q.set("q", fText.value.trim());
  if (offset) q.set("offset", String(offset));
  history.replaceState(null, "", `${location.pathname}${q.toString() ? `?${q}` : ""}`);
}

async function load() {
  writeUrl();
  const params = new URLSearchParams({ limit: String(PAGE), offset: String(offset) });
  if (fStatus.value === "active") { params.append("status", "accepted"); params.append("status", "running"); }
  else if (fStatus.value) params.append("status", fStatus.value);
  let list;
  try {
    list = await getJSON(`/jobs?${params}`);
  } catch (err) {
    tbody.replaceChildren(h("tr", {}, h("td", { colspan: 8, class: "empty" }, `The case list could not be loaded: ${err.message}`)));
    return;
  }
  const inputs = await Promise.all(list.jobs.map((j) => jobInputs(j.jobID).catch(() => ({}))));
  for (const stop of streams.values()) stop();
  streams = new Map();
  rows = new Map();
  const text = fText.value.trim().toLowerCase();
  const shown = [];
  list.jobs.forEach((j, i) => {
    const inp = inputs[i] || {};
    const pid = inp.projectile?.id ?? inp.projectile;
    if (fBullet.value && pid !== fBullet.value) return;
    const label = caseLabel(inp, bullets, j.jobID);
    const hay = `${label} ${caseFacts(inp)} ${j.jobID}`.toLowerCase();
    if (text && !hay.includes(text)) return;
    shown.push(renderRow(j, inp, label));
  });
  tbody.replaceChildren(...shown);
  if (!shown.length) {
    const filtered = fStatus.value || fBullet.value || text;
    tbody.append(h("tr", {}, h("td", { colspan: 8, class: "empty" },
      filtered ? "No cases match these filters." : h("span", {}, "No cases yet. ", h("a", { href: "index.html" }, "Start a new case.")))));
  }
  const end = Math.min(offset + list.numberReturned, list.numberMatched);
  document.getElementById("cases-count").textContent = list.numberMatched
    ? `${offset + 1}–${end} of ${list.numberMatched} case${list.numberMatched === 1 ? "" : "s"}${shown.length < list.jobs.length ? ` (${shown.length} shown by the filters)` : ""}`
    : "";
  document.getElementById("prev").disabled = offset === 0;
  document.getElementById("next").disabled = end >= list.numberMatched;
  follow();
  updateCompareLink();
}

function renderRow(j, inp, label) {
  const bar = progressBar(j.progress, j.status);
  const pct = h("span", { class: "pct" }, `${j.progress ?? 0} %`);
  const status = h("td", {}, statusBadge(j.status));
  const eta = h("td", { class: "num" }, etaText(j));
  const check = h("input", { type: "checkbox", "aria-label": `select ${label} for comparison`, checked: selected.has(j.jobID),
    disabled: j.status !== "successful", onchange: (ev) => {
      if (ev.target.checked) selected.add(j.jobID); else selected.delete(j.jobID);
      sessionStorage.setItem("woundsim.selected", JSON.stringify([...selected]));
      updateCompareLink();
    } });
  const actions = h("td", { class: "nowrap" });
  const tr = h("tr", { "data-job": j.jobID },
    h("td", {}, check),
    h("td", { class: "case-name" }, h("a", { href: `case.html?id=${encodeURIComponent(j.jobID)}` }, label),
      h("span", { class: "sub" }, caseFacts(inp))),
    status,
    h("td", {}, h("div", { class: "progress-cell" }, bar, pct)),
    h("td", {}, inp.preset || j.preset || "–"),
    h("td", { class: "nowrap" }, fmtDate(j.created)),
    eta, actions);
  const row = { job: j, inputs: inp, label, tr, bar, pct, status, eta, check, actions };
  rows.set(j.jobID, row);
  renderActions(row);
  return tr;
}

function etaText(j) {
  if (j.status === "running" || j.status === "accepted") return j.eta_s != null ? fmtDuration(j.eta_s) : "–";
  if (j.status === "failed") return j.failure?.kind === "case" ? "case error" : "service error";
  return "";
}

function renderActions(row) {
  const j = row.job;
  row.actions.replaceChildren();
  if (!TERMINAL.has(j.status)) {
    row.actions.append(h("button", { class: "btn small danger", type: "button", "aria-label": `cancel ${row.label}`,
      onclick: () => cancel(row) }, j.cancel_requested ? "Cancelling…" : "Cancel"));
  } else if (j.status === "successful") {
    row.actions.append(h("a", { class: "btn small", href: `case.html?id=${encodeURIComponent(j.jobID)}` }, "Results"));
  }
}

function apply(id, info) {
  const row = rows.get(id);
  if (!row) return;
  const before = row.job.status;
  row.job = { ...row.job, ...info };
  const j = row.job;
  setProgress(row.bar, j.progress, j.status);
  row.pct.textContent = `${j.progress ?? 0} %`;
  row.status.replaceChildren(statusBadge(j.status));
  row.eta.textContent = etaText(j);
  row.check.disabled = j.status !== "successful";
  renderActions(row);
  if (before !== j.status) live.textContent = `${row.label}: ${statusBadge(j.status).textContent}`;
}

async function cancel(row) {
  if (!confirm(`Cancel “${row.label}”? A running simulation stops at its next checkpoint.`)) return;
  try {
    const { data } = await api(`/jobs/${encodeURIComponent(row.job.jobID)}`, { method: "DELETE" });
    apply(row.job.jobID, data);
    toast(data.status === "dismissed" ? "Case cancelled." : "Cancellation requested.");
  } catch (err) {
    toast(err instanceof ApiError ? err.message : "Could not cancel.");
  }
}

/** SSE for the first few active cases, polling of the list for the others. */
function follow() {
  clearTimeout(pollTimer);
  const active = [...rows.values()].filter((r) => !TERMINAL.has(r.job.status));
  active.slice(0, MAX_STREAMS).forEach((r) => {
    streams.set(r.job.jobID, followJob(r.job.jobID, (info) => apply(r.job.jobID, info)));
  });
  if (active.length > MAX_STREAMS) pollTimer = setTimeout(pollRest, 3000);
}

async function pollRest() {
  const rest = [...rows.values()].filter((r) => !TERMINAL.has(r.job.status) && !streams.has(r.job.jobID));
  await Promise.all(rest.map(async (r) => { try { apply(r.job.jobID, await getJSON(`/jobs/${r.job.jobID}`)); } catch { /* next time */ } }));
  if (rest.some((r) => !TERMINAL.has(r.job.status))) pollTimer = setTimeout(pollRest, 3000);
}

function updateCompareLink() {
  const ids = [...selected];
  compareLink.href = ids.length ? `compare.html?ids=${ids.map(encodeURIComponent).join(",")}` : "compare.html";
  compareLink.textContent = ids.length ? `Compare selected (${ids.length})` : "Compare";
}

async function start() {
  bullets = await getBullets().catch(() => []);
  fBullet.append(...bullets.map((b) => h("option", { value: b.id }, b.name)));
  readUrl();
  fStatus.addEventListener("change", () => { offset = 0; load(); });
  fBullet.addEventListener("change", () => { offset = 0; load(); });
  let t = null;
  fText.addEventListener("input", () => { clearTimeout(t); t = setTimeout(() => { offset = 0; load(); }, 250); });
  document.getElementById("filters").addEventListener("submit", (ev) => ev.preventDefault());
  document.getElementById("prev").addEventListener("click", () => { offset = Math.max(0, offset - PAGE); load(); });
  document.getElementById("next").addEventListener("click", () => { offset += PAGE; load(); });
  load();
}

start();
