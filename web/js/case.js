// Result page: status and live progress of one case, then its headline numbers, plots, cross-sections,
// 3D view, downloads, effects and inputs.
import {
  ApiError, STATUS_TEXT, TERMINAL, api, caseLabel, fetchBytes, fileUrl, fmt, fmtBytes, fmtDate, fmtDuration,
  followJob, getBullets, getJSON, h, param, progressBar, projectileName, rememberInputs, setProgress, statusBadge,
  toast,
} from "./api.js";
import { cssGradient, niceMax } from "./colormap.js";
import { renderPlots } from "./results.js";
import { headlineItems } from "./series.js";
import { sectionFigure, sectionGeometry } from "./sections.js";
import { Viewer3D, gelatinIds, parseVtp } from "./viewer3d.js";

const id = param("id");
const body = document.getElementById("case-body");
const actions = document.getElementById("case-actions");
let bullets = [];
let job = null;
let stopFollowing = null;
let resultsShown = false;
window.woundsim = { ready: false };  // the browser tests read this

const EFFECT_NAMES = {
  model_extent: "Model extent", rigid_projectile: "Rigid projectile", shock_eos: "Shock response of the gelatin",
  thermal_softening: "Heating of the bullet", strain_rate: "Rate-dependent strength", friction: "Friction bullet–gelatin",
  spin: "Spin", far_field_coarsening: "Coarser cells far from the shot line",
  time_subcycling: "Longer time steps away from the bullet",
};

async function start() {
  if (!id) {
    body.replaceChildren(h("div", { class: "notice dismissed" }, "No case given. ", h("a", { href: "cases.html" }, "Open the case list.")));
    return;
  }
  document.getElementById("crumb-id").textContent = id.slice(0, 8);
  try {
    [job, bullets] = await Promise.all([getJSON(`/jobs/${encodeURIComponent(id)}`), getBullets().catch(() => [])]);
  } catch (err) {
    body.replaceChildren(h("div", { class: "notice failed" }, h("h2", {}, err.status === 404 ? "No such case" : "Could not load the case"),
      err.message, " ", h("a", { href: "cases.html" }, "Back to the case list.")));
    return;
  }
  if (job.inputs) rememberInputs(id, job.inputs);
  renderHead(job);
  update(job);
  if (!TERMINAL.has(job.status)) stopFollowing = followJob(id, update);
}

function renderHead(j) {
  const inp = j.inputs || {};
  const label = caseLabel(inp, bullets, id);
  document.getElementById("case-title").textContent = label;
  document.title = `${label} · woundsim`;
  const b = inp.block || {};
  const facts = document.getElementById("case-facts");
  facts.replaceChildren(
    h("span", {}, statusBadge(j.status)),
    h("span", {}, "Projectile ", h("b", {}, projectileName(inp.projectile, bullets))),
    h("span", {}, "Impact ", h("b", {}, `${fmt(inp.impact_velocity_m_s, 4)} m/s`)),
    h("span", {}, "Yaw ", h("b", {}, `${fmt(inp.yaw_deg ?? 0, 3)}°`)),
    b.length_mm ? h("span", {}, "Block ", h("b", {}, `${fmt(b.length_mm, 4)} × ${fmt(b.width_mm, 4)} × ${fmt(b.height_mm, 4)} mm`)) : null,
    h("span", {}, "Accuracy ", h("b", {}, inp.preset || j.preset || "–")),
    h("span", {}, "Submitted ", h("b", {}, fmtDate(j.created))),
  );
  renderActions(j);
}

function renderActions(j) {
  const items = [];
  if (!TERMINAL.has(j.status)) {
    items.push(h("button", { class: "btn danger", type: "button", id: "cancel", onclick: cancel }, "Cancel case"));
  }
  items.push(h("a", { class: "btn", href: `index.html?from=${encodeURIComponent(id)}` }, "New case from these inputs"));
  if (j.status === "successful") items.push(h("a", { class: "btn", href: `compare.html?ids=${encodeURIComponent(id)}` }, "Compare…"));
  actions.replaceChildren(...items);
}

async function cancel() {
  if (!confirm("Cancel this case? A running simulation stops at its next checkpoint; its partial results are discarded.")) return;
  try {
    const { data } = await api(`/jobs/${encodeURIComponent(id)}`, { method: "DELETE" });
    toast(data.status === "dismissed" ? "Case cancelled." : "Cancellation requested; the solver stops shortly.");
    update(data);
  } catch (err) {
    toast(err instanceof ApiError ? err.message : "Could not cancel.");
  }
}

// ---- status and progress --------------------------------------------------------------------------

let runPanel = null;

function update(j) {
  job = { ...job, ...j, inputs: job?.inputs || j.inputs };
  (window.woundsim.progress ??= []).push(job.progress ?? 0);
  const facts = document.querySelector("#case-facts .badge");
  if (facts) facts.replaceWith(statusBadge(job.status));
  renderActions(job);
  if (job.status === "successful") {
    if (!resultsShown) { resultsShown = true; showResults(); }
    return;
  }
  if (job.status === "failed" || job.status === "dismissed") {
    body.replaceChildren(failureNotice(job));
    window.woundsim.ready = true;
    return;
  }
  if (!runPanel) {
    runPanel = buildRunPanel();
    body.replaceChildren(runPanel.el);
  }
  runPanel.set(job);
}

function buildRunPanel() {
  const bar = progressBar(0, "running", true);
  const pct = h("span", { class: "value", id: "progress-pct" }, "0 %");
  const state = h("p", { class: "muted", id: "run-state" }, "");
  const live = h("div", { class: "sr-only", "aria-live": "polite", id: "progress-live" });
  const stat = (label, idv) => h("div", { class: "stat" }, h("span", { class: "label" }, label), h("span", { class: "value", id: idv }, "–"));
  const el = h("section", { class: "card run-panel", "aria-labelledby": "run-title" },
    h("div", { class: "card-head" }, h("h2", { id: "run-title" }, "Simulation in progress"), pct),
    bar, state,
    h("div", { class: "row-stats" },
      stat("Simulated time [ms]", "run-time"), stat("Bullet depth [mm]", "run-depth"),
      stat("Bullet speed [m/s]", "run-speed"), stat("Time left", "run-eta")),
    live);
  let lastAnnounced = -10;
  return {
    el,
    set(j) {
      const p = j.progress ?? 0;
      setProgress(bar, p, j.status);
      pct.textContent = `${p} %`;
      el.querySelector("#run-title").textContent = j.status === "accepted" ? "Waiting in the queue" : "Simulation in progress";
      state.textContent = j.status === "accepted"
        ? (j.queue_position ? `${j.queue_position} case${j.queue_position > 1 ? "s" : ""} ahead of this one. ` : "Next in line. ")
          + (j.eta_s != null ? `Predicted run time ${fmtDuration(j.eta_s)}.` : "")
        : (j.cancel_requested ? "Cancelling…" : (j.message || "Running."));
      const r = j.run || {};
      el.querySelector("#run-time").textContent = r.sim_time_ms != null ? fmt(r.sim_time_ms, 3) : "–";
      el.querySelector("#run-depth").textContent = r.depth_mm != null ? fmt(r.depth_mm, 3) : "–";
      el.querySelector("#run-speed").textContent = r.speed_m_s != null ? fmt(r.speed_m_s, 3) : "–";
      el.querySelector("#run-eta").textContent = j.eta_s != null ? fmtDuration(j.eta_s) : "–";
      if (p - lastAnnounced >= 10 || p === 100) { live.textContent = `${STATUS_TEXT[j.status]}: ${p} percent`; lastAnnounced = p; }
    },
  };
}

function failureNotice(j) {
  if (j.status === "dismissed") {
    return h("div", { class: "notice dismissed", role: "status" }, h("h2", {}, "This case was cancelled"),
      h("p", {}, j.message || "It was cancelled before it finished; no results were kept."),
      h("a", { class: "btn", href: `index.html?from=${encodeURIComponent(id)}` }, "Submit it again"));
  }
  const kind = j.failure?.kind;
  return h("div", { class: "notice failed", role: "alert" },
    h("h2", {}, kind === "case" ? "This case could not be simulated" : "The service failed while running this case"),
    h("p", {}, j.failure?.message || j.message || "No reason was given."),
    h("p", { class: "small" }, kind === "case"
      ? "Running the same inputs again will fail the same way; change the inputs named above."
      : `This is not a problem with the inputs. It was tried ${j.attempts} of ${j.max_attempts} times; you can submit it again later.`),
    h("a", { class: "btn", href: `index.html?from=${encodeURIComponent(id)}` }, "Edit the inputs and resubmit"));
}

// ---- results ---------------------------------------------------------------------------------------

// A rigid projectile checks itself after the run (solver/case_recorder.rigid_assumption_check): the
// peak mean pressure |m dv/dt| / presented area against the yield of the softest material the gel
// touches. When it reached that yield the rigid result may be wrong, and the page says so first.
function rigidCheckNotice(check) {
  if (!check || check.holds !== false) return null;
  const pct = check.ratio != null ? `${fmt(check.ratio, 3)}×` : "more than";
  return h("div", { class: "notice caution", role: "alert", id: "rigid-check" },
    h("h2", {}, "The rigid-projectile assumption did not hold"),
    h("p", {}, `The bullet was simulated as rigid, but the peak mean pressure on its presented area, `
      + `${fmt(check.peak_mean_pressure_MPa, 3)} MPa`
      + (check.peak_time_ms != null ? ` at t = ${fmt(check.peak_time_ms, 2)} ms` : "")
      + `, reached ${pct} the yield of its ${check.material} `
      + `(${fmt(check.yield_MPa, 3)} MPa): it may have deformed, which can change the depth, the yaw and the exit velocity `
      + `(a peak in the first microseconds is the entry's shock, brief and mesh-dependent).`),
    h("p", { class: "small" }, "Run the case again with the effect \u201cRigid projectile\u201d forced off "
      + "(effects.rigid_projectile = false) to simulate its deformation."),
    h("a", { class: "btn", href: `index.html?from=${encodeURIComponent(id)}` }, "Edit the inputs and resubmit"));
}

function fragmentsNotice(headline) {
  // pieces that broke away from the bullet (solver/analysis/fragments.py): the headline is the remnant's
  const frags = headline?.fragments;
  if (!Array.isArray(frags) || !frags.length) return null;
  const n = headline.fragment_count ?? frags.length;
  return h("div", { class: "notice", id: "fragments" },
    h("h2", {}, `The bullet broke up: ${n} piece${n === 1 ? "" : "s"} broke away`),
    h("p", {}, `Together ${fmt(100 * (headline.fragment_mass_fraction ?? 0), 3)} % of the bullet's mass. `
      + "The depth, speed, yaw and exit above are those of its heaviest piece. "
      + (n > frags.length ? `The ${frags.length} heaviest:` : "")),
    h("ul", {}, ...frags.map((f) => h("li", {}, `${fmt(f.mass_g, 3)} g at ${fmt(f.speed_m_s, 3)} m/s, `
      + (!f.exited ? `reached ${fmt(f.depth_mm, 3)} mm`
        : f.exit_face === "side" ? "left the block through a side face" : "left the block")))));
}

function accuracyNotice(cautions) {
  // what this preset's result cannot be trusted for (solver/presets.py accuracy_cautions)
  if (!Array.isArray(cautions) || !cautions.length) return null;
  return h("div", { class: "notice caution", id: "accuracy-cautions" },
    h("h2", {}, "What this accuracy setting can and cannot tell"),
    ...cautions.map((c) => h("p", { "data-code": c.code }, c.message)),
    h("p", { class: "small" }, "The measured studies behind these figures are in the README (\u201cWhat accuracy costs\u201d)."));
}

async function showResults() {
  let res;
  try {
    res = await getJSON(`/jobs/${encodeURIComponent(id)}/results`);
  } catch (err) {
    body.replaceChildren(h("div", { class: "notice failed" }, "The results could not be loaded: ", err.message));
    return;
  }
  const inp = job.inputs || {};
  const bullet = bullets.find((b) => b.id === (inp.projectile?.id ?? inp.projectile));
  const files = res.files || [];
  const manifestFile = files.find((f) => f.role === "manifest" || f.name.endsWith("manifest.json"));

  const headline = h("div", { class: "headline", id: "headline" },
    headlineItems(res.headline, res.histories).map((it) => h("div", { class: `metric${it.primary ? " primary" : ""}` },
      h("span", { class: "label" }, it.label),
      h("span", { class: "value" }, typeof it.value === "number" ? fmt(it.value, it.digits) : String(it.value),
        it.unit ? h("span", { class: "unit" }, it.unit) : null),
      it.note ? h("span", { class: "note" }, it.note) : null)));

  const grid = h("div", { class: "grid-2", id: "plots" });
  const viewerCard = h("section", { class: "card", id: "viewer-card", "aria-labelledby": "viewer-title" },
    h("div", { class: "card-head" }, h("h2", { id: "viewer-title" }, "3D view: stress in the gelatin"),
      h("span", { class: "hint" }, "drag to rotate · right-drag or ctrl-drag to pan · wheel to zoom")),
    h("p", { class: "muted" }, manifestFile ? "Loading…" : "This result has no 3D surfaces."));
  const sectionsCard = h("section", { class: "card", id: "sections-card", "aria-labelledby": "sections-title" },
    h("div", { class: "card-head" }, h("h2", { id: "sections-title" }, "Cross-sections along the shot line"),
      h("span", { class: "hint" }, "von Mises stress on the cut through the wound track; same colour scale as the 3D view")),
    h("div", { id: "sections", class: "sections" }, h("p", { class: "muted" }, manifestFile ? "Loading…" : "No sections in this result.")));

  const caution = rigidCheckNotice(res.headline?.rigid_check);
  const accuracy = accuracyNotice(res.headline?.accuracy_cautions);
  const fragments = fragmentsNotice(res.headline);
  body.replaceChildren(...[caution, accuracy, headline, fragments, grid, viewerCard, sectionsCard, downloadsCard(files), detailsCard(res, inp)]
    .filter(Boolean));
  renderPlots(grid, [{
    label: caseLabel(inp, bullets, id), summary: res, blockLengthMm: inp.block?.length_mm, massG: bullet?.mass_g,
    thresholdMPa: res.stressed_zone?.threshold_MPa ?? inp.stressed_zone_threshold_mpa,
    sectionDepthMm: res.stressed_zone?.section_depth_mm,
  }]);
  window.woundsim.plots = true;
  if (manifestFile) await show3D(manifestFile, viewerCard, inp, res);
  window.woundsim.ready = true;
}

async function show3D(manifestFile, card, inp, res) {
  const base = manifestFile.href.slice(0, manifestFile.href.lastIndexOf("/") + 1);
  const url = (name) => base + name.split("/").map(encodeURIComponent).join("/");
  let manifest;
  try {
    manifest = JSON.parse(new TextDecoder().decode(await fetchBytes(manifestFile.href)));
  } catch (err) {
    card.querySelector("p").textContent = `The 3D manifest could not be read (${err.message}).`;
    return;
  }
  const snaps = manifest.snapshots || [];
  if (!snaps.length) { card.querySelector("p").textContent = "The result has no snapshots."; return; }
  if (!window.vtk) { card.querySelector("p").textContent = "The 3D library (vtk.js) did not load."; return; }
  const threshold = res.stressed_zone?.threshold_MPa ?? inp.stressed_zone_threshold_mpa ?? null;

  // sections first: small files; their gelatin peak sets the shared colour scale
  const sections = await Promise.all(snaps.map(async (s) => {
    if (!s.section) return null;
    try { return parseVtp(await fetchBytes(url(s.section))); } catch (err) { console.warn(`section ${s.section}:`, err); return null; }
  }));
  const firstMat = sections.find(Boolean)?.getCellData().getArrayByName("material_id")?.getData();
  const gelIds = gelatinIds(manifest, firstMat);
  const geoms = sections.map((pd) => (pd ? sectionGeometry(pd, gelIds) : null));
  const peak = Math.max(0, ...geoms.filter(Boolean).map((g) => g.gelMax));
  let max = niceMax(peak || manifest.cell_arrays?.von_mises_MPa?.max || 1);

  // ---- the 3D card
  const wrap = h("div", { class: "viewer-wrap" });
  const canvasHost = h("div", { class: "viewer", id: "viewer" });
  const status = h("div", { class: "viewer-status", "aria-live": "polite" }, "");
  wrap.append(canvasHost, status, h("div", { class: "viewer-axes" }, "z: shot line (depth) · mm"));
  const slider = h("input", { type: "range", min: 0, max: snaps.length - 1, step: 1, value: 0, id: "time-slider",
    "aria-label": "snapshot time", "aria-valuetext": `${snaps[0].time_ms.toFixed(3)} ms` });
  const out = h("output", { for: "time-slider", id: "time-out" }, `t = ${snaps[0].time_ms.toFixed(3)} ms`);
  const play = h("button", { class: "btn small", type: "button", "aria-pressed": "false" }, "▶ Play");
  const barEl = h("div", { class: "bar", style: `background:${cssGradient()}` });
  const ticks = h("div", { class: "ticks" });
  const maxInput = h("input", { type: "number", id: "colour-max", min: 0, step: "any", value: max, "aria-describedby": "colour-max-help" });
  const modeSel = h("select", { id: "view-mode" },
    h("option", { value: "cut" }, "Cut open along the shot line"),
    h("option", { value: "whole" }, "Whole block, see-through"),
    h("option", { value: "section" }, "Cut plane only"));
  const opacity = h("input", { type: "range", id: "opacity", min: 0.05, max: 1, step: 0.05, value: 0.3, disabled: true });
  const controls = h("div", { class: "viewer-controls" },
    h("div", { class: "field" }, h("label", { for: "view-mode" }, "Show"), modeSel),
    h("div", { class: "field" }, h("label", { for: "opacity" }, "Gelatin opacity ", h("span", { class: "unit" }, "(see-through view)")), opacity),
    h("div", { class: "field" }, h("label", { for: "colour-max" }, "Colour scale top ", h("span", { class: "unit" }, "[MPa]")),
      h("div", { class: "input-unit" }, maxInput, h("span", { class: "suffix" }, "MPa")),
      h("div", { class: "help", id: "colour-max-help" }, `Peak in the gelatin ${fmt(peak, 3)} MPa; higher values show in the top colour.`)),
    h("div", { class: "field" }, h("button", { class: "btn small", type: "button", id: "reset-view" }, "Reset view")),
    h("p", { class: "small muted", style: "margin-top:1rem" },
      h("span", { class: "legend-swatch", style: "background:rgb(107,110,117)" }), "bullet",
      manifest.symmetry && manifest.symmetry !== "full" ? ` · computed as a ${manifest.symmetry} model, mirrored for display` : ""));
  const colourbar = h("div", { class: "colorbar", id: "colorbar" },
    h("div", { class: "caption" }, "Equivalent (von Mises) stress in the gelatin [MPa]"), barEl, ticks);
  card.replaceChildren(card.querySelector(".card-head"),
    h("div", { class: "viewer-layout" }, h("div", {}, wrap, h("div", { class: "time-row" }, play, slider, out), colourbar), controls));

  const drawTicks = () => {
    ticks.replaceChildren(...[0, 0.25, 0.5, 0.75, 1].map((f) => h("span", {}, `${fmt(f * max, 3)}${f === 1 ? "+" : ""}`)));
    barEl.querySelectorAll(".marker").forEach((m) => m.remove());
    if (threshold && threshold < max) {
      const left = (100 * threshold) / max;
      barEl.append(h("span", { class: "marker", style: `left:${left}%`, title: `stressed-zone threshold ${fmt(threshold, 3)} MPa` }));
      ticks.setAttribute("title", `black mark: stressed-zone threshold ${fmt(threshold, 3)} MPa`);
    }
  };
  drawTicks();
  colourbar.append(threshold ? h("div", { class: "small muted" }, `Black mark: stressed-zone threshold, ${fmt(threshold, 3)} MPa.`) : "");

  let viewer = null;
  try {
    viewer = new Viewer3D(canvasHost, manifest, url, { onStatus: (t) => { status.textContent = t; } });
    viewer.threshold = threshold;
    viewer.setRange(max);
    window.woundsim.viewer = viewer;
    const first = Math.floor((snaps.length - 1) / 2);  // mid-run: the channel is forming
    slider.value = first;
    out.textContent = `t = ${snaps[first].time_ms.toFixed(3)} ms`;
    await viewer.show(first);
  } catch (err) {
    status.textContent = `The 3D view could not start: ${err.message || err}`;
  }
  const go = async (i) => {
    slider.value = i;
    const t = `${snaps[i].time_ms.toFixed(3)} ms`;
    out.textContent = `t = ${t}`;
    slider.setAttribute("aria-valuetext", t);
    if (viewer) await viewer.show(i).catch(() => {});
  };
  slider.addEventListener("input", () => go(Number(slider.value)));
  let timer = null;
  play.addEventListener("click", () => {
    if (timer) { clearInterval(timer); timer = null; play.textContent = "▶ Play"; play.setAttribute("aria-pressed", "false"); return; }
    play.textContent = "❚❚ Pause"; play.setAttribute("aria-pressed", "true");
    let busy = false;
    timer = setInterval(async () => {
      if (busy) return;
      busy = true;
      await go((Number(slider.value) + 1) % snaps.length);
      busy = false;
    }, 700);
  });
  modeSel.addEventListener("change", () => { viewer?.setMode(modeSel.value); opacity.disabled = modeSel.value !== "whole"; });
  opacity.addEventListener("input", () => viewer?.setOpacity(Number(opacity.value)));
  card.querySelector("#reset-view").addEventListener("click", () => viewer?.resetCamera());
  maxInput.addEventListener("change", () => {
    const v = Number(maxInput.value);
    if (!(v > 0)) { maxInput.value = max; return; }
    max = v;
    viewer?.setRange(max);
    drawTicks();
    drawSections();
  });

  // ---- the sections card
  const block = { length_mm: inp.block?.length_mm || 300, width_mm: inp.block?.width_mm || 150 };
  const chosen = pickEvenly(snaps.map((s, i) => i).filter((i) => geoms[i]), 12);
  const host = document.getElementById("sections");
  const drawSections = () => {
    const width = Math.max(280, Math.min(420, (host.clientWidth - 30) / 3));
    host.replaceChildren(...chosen.map((i) => sectionFigure(geoms[i], { timeMs: snaps[i].time_ms, block, max,
      mirrorX: manifest.symmetry === "quarter", width })));
    if (chosen.length < snaps.length) host.append(h("p", { class: "small muted" }, `${chosen.length} of ${snaps.length} snapshots shown; the 3D view has all of them.`));
  };
  if (chosen.length) drawSections();
  else host.replaceChildren(h("p", { class: "muted" }, "No sections in this result."));
}

function pickEvenly(list, n) {
  if (list.length <= n) return list;
  return [...new Set(Array.from({ length: n }, (_, k) => list[Math.round((k * (list.length - 1)) / (n - 1))]))];
}

// ---- downloads, effects, inputs -------------------------------------------------------------------

const PLOT_NAMES = {
  depth_vs_time: "Depth of penetration over time", stressed_zone: "Stressed-zone diameter over time",
  velocity_and_yaw: "Speed and yaw over time", energy_deposit: "Energy deposited along the track",
  section_maps: "Stress cross-sections",
};

function downloadsCard(files) {
  const rows = [];
  const link = (f, text) => h("a", { class: "btn small", href: f.href, download: f.name.split("/").pop(),
    onclick: (ev) => tokenDownload(ev, f) }, text);
  for (const f of files.filter((x) => x.role === "result")) {
    rows.push(h("div", { class: "download" }, h("div", {}, h("span", { class: "name" }, "Full result for ParaView"),
      h("span", { class: "what" }, `${f.name} · VTKHDF, opens in ParaView 5.12 or newer · ${fmtBytes(f.size)}`)),
    h("div", { class: "links" }, link(f, "Download"))));
  }
  const plots = new Map();
  for (const f of files.filter((x) => x.role === "plot" || x.name.startsWith("plots/"))) {
    const stem = f.name.replace(/^plots\//, "").replace(/\.(png|svg|pdf)$/i, "");
    if (!plots.has(stem)) plots.set(stem, []);
    plots.get(stem).push(f);
  }
  for (const [stem, list] of plots) {
    rows.push(h("div", { class: "download" }, h("div", {}, h("span", { class: "name" }, PLOT_NAMES[stem] || stem.replace(/_/g, " ")),
      h("span", { class: "what" }, `plot for reports · ${list.map((f) => f.name.split(".").pop().toUpperCase()).join(", ")}`)),
    h("div", { class: "links" }, ...list.map((f) => link(f, f.name.split(".").pop().toUpperCase())))));
  }
  const vtps = files.filter((x) => x.name.endsWith(".vtp"));
  const manifest = files.find((x) => x.role === "manifest");
  if (manifest) {
    rows.push(h("div", { class: "download" }, h("div", {}, h("span", { class: "name" }, "Surfaces and sections"),
      h("span", { class: "what" }, `${vtps.length} .vtp files (ParaView, vtk.js) · ${fmtBytes(vtps.reduce((a, f) => a + f.size, 0))}; list in manifest.json`)),
    h("div", { class: "links" }, link(manifest, "manifest.json"))));
  }
  const summary = files.find((x) => x.role === "summary");
  if (summary) {
    rows.push(h("div", { class: "download" }, h("div", {}, h("span", { class: "name" }, "Numbers and histories"),
      h("span", { class: "what" }, `summary.json · ${fmtBytes(summary.size)}`)), h("div", { class: "links" }, link(summary, "JSON"))));
  }
  const known = new Set([...files.filter((x) => x.role === "result" || x.role === "summary" || x.role === "manifest" || x.name.endsWith(".vtp") || x.name.startsWith("plots/"))]);
  for (const f of files.filter((x) => !known.has(x))) {
    rows.push(h("div", { class: "download" }, h("div", {}, h("span", { class: "name" }, f.name), h("span", { class: "what" }, `${f.type} · ${fmtBytes(f.size)}`)),
      h("div", { class: "links" }, link(f, "Download"))));
  }
  const figures = [...plots.values()].map((l) => l.find((f) => f.name.endsWith(".png"))).filter(Boolean);
  const gallery = figures.length ? h("details", { class: "advanced", id: "report-figures" },
    h("summary", {}, `Report figures (${figures.length}, as rendered by the solver)`),
    h("div", { class: "stack" }, ...figures.map((f) => {
      const img = h("img", { alt: PLOT_NAMES[f.name.replace(/^plots\//, "").replace(/\.png$/, "")] || f.name, loading: "lazy" });
      fileUrl(f.href).then((u) => { img.src = u; }).catch(() => {});
      return h("figure", { class: "server-fig" }, img);
    }))) : null;
  return h("section", { class: "card", id: "downloads", "aria-labelledby": "dl-title" },
    h("div", { class: "card-head" }, h("h2", { id: "dl-title" }, "Downloads")),
    rows.length ? h("div", { class: "downloads" }, rows) : h("p", { class: "muted" }, "No files."), gallery);
}

async function tokenDownload(ev, f) {
  // with a bearer token the browser cannot send it on a plain link: fetch, then save the blob
  const { token } = await import("./api.js");
  if (!token()) return;
  ev.preventDefault();
  const u = await fileUrl(f.href);
  const a = h("a", { href: u, download: f.name.split("/").pop() });
  document.body.append(a); a.click(); a.remove();
}

function detailsCard(res, inp) {
  const effects = Array.isArray(res.effects) ? res.effects : Object.entries(res.effects || {}).map(([name, v]) => ({ name, ...(typeof v === "object" ? v : { on: v }) }));
  const table = effects.length ? h("table", {},
    h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Effect"), h("th", { scope: "col" }, "Used"), h("th", { scope: "col" }, "Why"))),
    h("tbody", {}, effects.map((e) => h("tr", {},
      h("td", {}, EFFECT_NAMES[e.name] || e.name),
      h("td", {}, h("span", { class: `tag ${e.forced ? "forced" : e.on === false ? "off" : "on"}` },
        typeof e.value === "string" ? e.value : e.on === false ? "off" : "on"), e.forced ? h("span", { class: "small muted" }, " set by the user") : null),
      h("td", { class: "small" }, e.reason || ""))))) : h("p", { class: "muted" }, "Not reported.");
  const timings = res.timings || {};
  const kv = Object.entries(timings).map(([k, v]) => [k.replace(/_/g, " ").replace(/ s$/, " [s]"), typeof v === "number" ? fmt(v, 4) : String(v)]);
  return h("div", { class: "grid-2" },
    h("section", { class: "card", "aria-labelledby": "eff-title" }, h("h2", { id: "eff-title" }, "Physics included"), table),
    h("section", { class: "card", "aria-labelledby": "inp-title" }, h("h2", { id: "inp-title" }, "Inputs and run"),
      h("dl", { class: "kv" }, ...kv.flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, v)]),
        h("dt", {}, "case id"), h("dd", { class: "mono" }, id)),
      h("details", { class: "advanced" }, h("summary", {}, "Exact inputs (scene JSON)"),
        h("pre", { class: "mono small", style: "white-space:pre-wrap;max-height:360px;overflow:auto" }, JSON.stringify(inp, null, 2)))));
}

window.addEventListener("beforeunload", () => stopFollowing?.());
start();
