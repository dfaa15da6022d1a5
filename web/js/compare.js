// Compare: pick finished cases, overlay their curves and list their headline numbers side by side.
import { caseFacts, caseLabel, fmt, fmtDate, getBullets, getJSON, h, jobInputs, param, shortCaseLabel } from "./api.js";
import { PALETTE } from "./charts.js";
import { renderPlots } from "./results.js";
import { headlineItems } from "./series.js";

const picker = document.getElementById("picker");
const out = document.getElementById("compare-body");
let bullets = [];
let jobs = [];
const inputs = new Map();
const results = new Map();
let ids = (param("ids") || "").split(",").map((s) => s.trim()).filter(Boolean);
window.woundsim = { ready: false };

async function start() {
  bullets = await getBullets().catch(() => []);
  try {
    jobs = (await getJSON("/jobs?status=successful&limit=200")).jobs;
  } catch (err) {
    picker.replaceChildren(h("p", { class: "muted" }, `Could not load the cases: ${err.message}`));
    return;
  }
  await Promise.all(jobs.map(async (j) => inputs.set(j.jobID, await jobInputs(j.jobID).catch(() => ({})))));
  ids = ids.filter((id) => jobs.some((j) => j.jobID === id));
  renderPicker();
  await renderComparison();
}

function renderPicker() {
  if (!jobs.length) {
    picker.replaceChildren(h("p", { class: "muted" }, "No finished cases yet. ", h("a", { href: "index.html" }, "Start one.")));
    return;
  }
  picker.replaceChildren(...jobs.map((j) => {
    const inp = inputs.get(j.jobID);
    const i = ids.indexOf(j.jobID);
    const cb = h("input", { type: "checkbox", value: j.jobID, checked: i >= 0, id: `pick-${j.jobID}` });
    cb.addEventListener("change", () => {
      if (cb.checked) ids.push(j.jobID); else ids = ids.filter((x) => x !== j.jobID);
      history.replaceState(null, "", ids.length ? `?ids=${ids.map(encodeURIComponent).join(",")}` : location.pathname);
      renderPicker();
      renderComparison();
      document.getElementById(`pick-${j.jobID}`)?.focus();
    });
    return h("label", { for: `pick-${j.jobID}` }, cb,
      h("span", {}, i >= 0 ? h("span", { class: "swatch", style: `background:${PALETTE[i % PALETTE.length]}` }) : null,
        h("b", {}, caseLabel(inp, bullets, j.jobID)), h("span", { class: "sub" }, `${caseFacts(inp)} · ${fmtDate(j.finished || j.created)}`)));
  }));
}

async function renderComparison() {
  window.woundsim.ready = false;
  if (ids.length < 2) {
    out.replaceChildren(h("section", { class: "card" }, h("p", { class: "muted", style: "margin:0" },
      ids.length ? "Pick at least one more case to compare." : "Pick two or more cases on the left, for example a 7N6 and a V-MAX case at the same velocity.")));
    window.woundsim.ready = true;
    return;
  }
  out.replaceChildren(h("p", { class: "muted" }, "Loading results…"));
  await Promise.all(ids.filter((id) => !results.has(id)).map(async (id) => {
    try { results.set(id, await getJSON(`/jobs/${encodeURIComponent(id)}/results`)); } catch { results.set(id, null); }
  }));
  const cases = ids.filter((id) => results.get(id)).map((id, i) => {
    const inp = inputs.get(id) || {};
    const res = results.get(id);
    const bullet = bullets.find((b) => b.id === (inp.projectile?.id ?? inp.projectile));
    return { id, label: shortCaseLabel(inp, bullets, id), full: caseLabel(inp, bullets, id), color: PALETTE[i % PALETTE.length], summary: res, inputs: inp,
      blockLengthMm: inp.block?.length_mm, massG: bullet?.mass_g,
      thresholdMPa: res.stressed_zone?.threshold_MPa ?? inp.stressed_zone_threshold_mpa };
  });
  const grid = h("div", { class: "grid-2", id: "plots" });
  out.replaceChildren(headlineTable(cases), grid);
  renderPlots(grid, cases, { single: false });
  const thresholds = [...new Set(cases.map((c) => c.thresholdMPa))];
  if (thresholds.length > 1) {
    out.prepend(h("div", { class: "notice dismissed" }, "These cases use different stressed-zone thresholds (",
      thresholds.map((t) => `${fmt(t, 3)} MPa`).join(", "), "); their stressed-zone diameters are not directly comparable."));
  }
  window.woundsim.ready = true;
}

function headlineTable(cases) {
  const items = cases.map((c) => headlineItems(c.summary.headline, c.summary.histories));
  const keys = [];
  for (const list of items) for (const it of list) if (!keys.some((k) => k.key === it.key)) keys.push(it);
  const value = (list, key) => { const it = list.find((x) => x.key === key); return it ? `${fmt(it.value, it.digits)} ${it.unit}`.trim() : "–"; };
  return h("section", { class: "card", "aria-labelledby": "cmp-title" },
    h("h2", { id: "cmp-title" }, "Headline numbers"),
    h("div", { style: "overflow-x:auto" }, h("table", { id: "cmp-table" },
      h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Case"), h("th", { scope: "col" }, "Inputs"),
        ...keys.map((k) => h("th", { scope: "col", class: "num" }, `${k.label}${k.unit ? ` [${k.unit}]` : ""}`)))),
      h("tbody", {}, cases.map((c, i) => h("tr", {},
        h("th", { scope: "row" }, h("span", { class: "swatch", style: `background:${c.color}` }),
          h("a", { href: `case.html?id=${encodeURIComponent(c.id)}` }, c.full)),
        h("td", { class: "small" }, caseFacts(c.inputs)),
        ...keys.map((k) => h("td", { class: "num" }, value(items[i], k.key).replace(/ \S+$/, (u) => (k.unit ? "" : u))))))))));
}

start();
