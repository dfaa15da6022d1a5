// New case: the form, live estimate (POST /estimates), effects with overrides, submission.
import {
  ApiError, PROCESS_ID, api, fmt, fmtDuration, fmtInt, getBullets, getJSON, h, param, rememberInputs,
  splitErrors, uuid,
} from "./api.js";
import { profileSvg } from "./profile.js";

const form = document.getElementById("case-form");
const problemBox = document.getElementById("form-problem");
const NUMBER_FIELDS = ["impact_velocity_m_s", "yaw_deg", "yaw_plane_deg", "obliquity_deg", "block.length_mm",
  "block.width_mm", "block.height_mm", "end_time_ms", "stressed_zone_threshold_mpa", "friction_coefficient",
  "twist_mm_per_turn"];
const NULLABLE = new Set(["end_time_ms", "twist_mm_per_turn"]);
const KNOWN_FIELDS = new Set([...NUMBER_FIELDS, "title", "projectile", "projectile.id", "gelatin", "preset", "spin",
  "impact_offset_mm", "effects", "block"]);

const PRESET_TEXT = {
  preview: ["Preview", "a coarse look: trends only"],
  standard: ["Standard", "the default, where the gelatin is calibrated (FBI BB shot: 85 mm here, 87 mm at Fine); " +
    "a tumbling bullet's exit speed is not mesh-converged (7N6: 229 m/s here, 356 m/s at Fine)"],
  fine: ["Fine", "a finer mesh for convergence checks, about 3x the cells and 4x the time of Standard"],
  reference: ["Reference", "convergence reference; expensive"],
};
const EFFECTS = {
  model_extent: ["Model extent", "Mirror symmetry lets the solver model half or a quarter of the block.",
    [["full", "Whole block"], ["half", "Half (mirror plane y = 0)"], ["quarter", "Quarter (two mirror planes)"]]],
  rigid_projectile: ["Rigid projectile", "Treat the bullet as undeformable (no expansion or fragmentation)."],
  shock_eos: ["Shock response of the gelatin", "Mie–Grüneisen equation of state for strong compression."],
  thermal_softening: ["Heating of the bullet", "Metal softens as it heats under fast deformation."],
  strain_rate: ["Rate-dependent strength", "Materials are stronger when deformed faster."],
  friction: ["Friction bullet–gelatin", "Coulomb friction on the bullet surface."],
  spin: ["Spin", "Gyroscopic spin from the barrel twist."],
  far_field_coarsening: ["Coarser cells far from the shot line",
    "Cells far from the wound channel are longer along the shot line: fewer elements, the same mesh near the bullet."],
  time_subcycling: ["Longer time steps away from the bullet",
    "Cells that are not being crushed are updated every 2nd or 4th step; cells near the bullet every step."],
};
const EXTENT_TEXT = { full: "whole block", half: "half block (mirror symmetry)", quarter: "quarter block (mirror symmetry)" };

let schema = null;
let bullets = [];
let lastEstimate = null;
let estimateCtl = null;
let estimateTimer = null;
let lastSubmit = { body: null, key: null };
const overrides = {};  // effect name → forced value

// ---- schema-driven help ------------------------------------------------------------------------------

function numericBranch(s) {
  if (!s) return {};
  if (s.anyOf) return s.anyOf.find((b) => b.type === "number" || b.type === "integer") || {};
  return s;
}

function fieldSchema(path) {
  const inputs = schema?.inputs || {};
  if (path.startsWith("block.")) {
    const b = inputs.block?.schema;
    return b?.properties?.[path.slice(6)];
  }
  return inputs[path]?.schema;
}

function rangeText(s, unit) {
  const n = numericBranch(s);
  const u = unit ? ` ${unit}` : "";
  const lo = n.exclusiveMinimum !== undefined ? `more than ${fmt(n.exclusiveMinimum, 6)}` : n.minimum !== undefined ? `${fmt(n.minimum, 6)}` : null;
  const hi = n.exclusiveMaximum !== undefined ? `less than ${fmt(n.exclusiveMaximum, 6)}` : n.maximum !== undefined ? `${fmt(n.maximum, 6)}` : null;
  if (lo !== null && hi !== null) {
    if (n.exclusiveMinimum === undefined && n.exclusiveMaximum === undefined) return `${lo} to ${hi}${u}`;
    return `${lo}${n.exclusiveMaximum === undefined ? "," : " and"} up to ${hi.replace("less than ", "below ")}${u}`;
  }
  if (lo !== null) return `${lo}${u} or more`;
  if (hi !== null) return `up to ${hi}${u}`;
  return "";
}

const UNITS = { impact_velocity_m_s: "m/s", yaw_deg: "°", yaw_plane_deg: "°", obliquity_deg: "°", "block.length_mm": "mm",
  "block.width_mm": "mm", "block.height_mm": "mm", end_time_ms: "ms", stressed_zone_threshold_mpa: "MPa",
  friction_coefficient: "", twist_mm_per_turn: "mm" };
const EXTRA_HELP = {
  impact_velocity_m_s: "The 7N6 leaves an AK-74 at about 900 m/s.",
  yaw_deg: "Angle between bullet axis and flight path as it strikes.",
  yaw_plane_deg: "Direction of that yaw about the shot line.",
  obliquity_deg: "Angle between the shot line and the face normal.",
  stressed_zone_threshold_mpa: "Gelatin above this equivalent stress counts as stressed; default its yield stress.",
  friction_coefficient: "0 = frictionless.",
  twist_mm_per_turn: "Empty: the bullet's standard barrel.",
};

function applySchema() {
  for (const path of NUMBER_FIELDS) {
    const s = fieldSchema(path);
    const input = document.getElementById(path);
    if (!s || !input) continue;
    const n = numericBranch(s);
    if (n.minimum !== undefined) input.min = n.minimum;
    if (n.maximum !== undefined) input.max = n.maximum;
    const help = document.getElementById(`${path}-help`);
    const range = rangeText(s, UNITS[path]);
    if (help) {
      const parts = [];
      if (range) parts.push(`Allowed: ${range}.`);
      if (EXTRA_HELP[path]) parts.push(EXTRA_HELP[path]);
      if (path === "end_time_ms") parts.push("Empty: until the bullet stops or leaves the block.");
      help.textContent = parts.join(" ");
      input.setAttribute("aria-describedby", `${path}-help`);
    }
  }
  const gel = document.getElementById("gelatin");
  const gelOptions = schema?.inputs?.gelatin?.schema?.enum || ["10pct-4C"];
  gel.replaceChildren(...gelOptions.map((g) => h("option", { value: g }, gelatinName(g))));
}

function gelatinName(g) {
  if (g === "10pct-4C") return "10 % at 4 °C (standard)";
  if (g === "10pct-4C-polynomial") return "10 % at 4 °C, polynomial EOS";
  if (g === "10pct-4C-card") return "10 % at 4 °C, published card (uncalibrated yield)";
  return g;
}

function defaults() {
  const inputs = schema?.inputs || {};
  const d = (name, fallback) => (inputs[name]?.schema?.default ?? fallback);
  const bp = inputs.block?.schema?.properties || {};
  return {
    title: "", projectile: "7n6", impact_velocity_m_s: d("impact_velocity_m_s", 918), yaw_deg: d("yaw_deg", 0),
    yaw_plane_deg: d("yaw_plane_deg", 0), obliquity_deg: d("obliquity_deg", 0), impact_offset_mm: d("impact_offset_mm", [0, 0]),
    block: { length_mm: bp.length_mm?.default ?? 300, width_mm: bp.width_mm?.default ?? 150, height_mm: bp.height_mm?.default ?? 150 },
    gelatin: d("gelatin", "10pct-4C"), preset: d("preset", "standard"), end_time_ms: null,
    stressed_zone_threshold_mpa: d("stressed_zone_threshold_mpa", 0.22), friction_coefficient: d("friction_coefficient", 0),
    twist_mm_per_turn: null, spin: d("spin", true), effects: {},
  };
}

// ---- reading and writing the form ----------------------------------------------------------------

function setValues(v) {
  const set = (id, val) => { const el = document.getElementById(id); if (el) el.value = val ?? ""; };
  set("title", v.title);
  set("impact_velocity_m_s", v.impact_velocity_m_s);
  set("yaw_deg", v.yaw_deg);
  set("yaw_plane_deg", v.yaw_plane_deg);
  set("obliquity_deg", v.obliquity_deg);
  set("impact_offset_x", v.impact_offset_mm?.[0] ?? 0);
  set("impact_offset_y", v.impact_offset_mm?.[1] ?? 0);
  set("block.length_mm", v.block?.length_mm);
  set("block.width_mm", v.block?.width_mm);
  set("block.height_mm", v.block?.height_mm);
  set("gelatin", v.gelatin);
  set("end_time_ms", v.end_time_ms);
  set("stressed_zone_threshold_mpa", v.stressed_zone_threshold_mpa);
  set("friction_coefficient", v.friction_coefficient);
  set("twist_mm_per_turn", v.twist_mm_per_turn);
  document.getElementById("spin").checked = v.spin !== false;
  const pid = typeof v.projectile === "string" ? v.projectile : v.projectile?.id;
  const radio = form.querySelector(`input[name="projectile"][value="${CSS.escape(pid || "")}"]`) || form.querySelector('input[name="projectile"]');
  if (radio) radio.checked = true;
  const preset = form.querySelector(`input[name="preset"][value="${CSS.escape(v.preset || "standard")}"]`);
  if (preset) preset.checked = true;
  for (const k of Object.keys(overrides)) delete overrides[k];
  Object.assign(overrides, v.effects || {});
  const adv = v.yaw_plane_deg || v.obliquity_deg || v.end_time_ms || v.twist_mm_per_turn || v.friction_coefficient
    || (v.impact_offset_mm && (v.impact_offset_mm[0] || v.impact_offset_mm[1]))
    || (v.stressed_zone_threshold_mpa && v.stressed_zone_threshold_mpa !== 0.22) || v.spin === false;
  document.getElementById("advanced").open = Boolean(adv);
}

function num(id) {
  const el = document.getElementById(id);
  if (!el) return undefined;
  if (el.value.trim() === "") return NULLABLE.has(id) ? null : (el.validity.badInput ? "not a number" : null);
  const x = Number(el.value);
  return Number.isFinite(x) ? x : el.value;
}

function scene() {
  const s = {
    title: document.getElementById("title").value.trim(),
    projectile: { type: "library", id: form.querySelector('input[name="projectile"]:checked')?.value || "" },
    impact_velocity_m_s: num("impact_velocity_m_s"),
    yaw_deg: num("yaw_deg") ?? 0,
    yaw_plane_deg: num("yaw_plane_deg") ?? 0,
    obliquity_deg: num("obliquity_deg") ?? 0,
    impact_offset_mm: [num("impact_offset_x") ?? 0, num("impact_offset_y") ?? 0],
    block: { length_mm: num("block.length_mm"), width_mm: num("block.width_mm"), height_mm: num("block.height_mm") },
    gelatin: document.getElementById("gelatin").value,
    preset: form.querySelector('input[name="preset"]:checked')?.value || "standard",
    end_time_ms: num("end_time_ms"),
    stressed_zone_threshold_mpa: num("stressed_zone_threshold_mpa"),
    friction_coefficient: num("friction_coefficient") ?? 0,
    twist_mm_per_turn: num("twist_mm_per_turn"),
    spin: document.getElementById("spin").checked,
    effects: { ...overrides },
  };
  return s;
}

// ---- errors next to fields ------------------------------------------------------------------------

function clearErrors() {
  form.querySelectorAll(".error").forEach((e) => { e.textContent = ""; });
  form.querySelectorAll(".field.invalid").forEach((f) => f.classList.remove("invalid"));
  form.querySelectorAll("[aria-invalid]").forEach((el) => el.removeAttribute("aria-invalid"));
  problemBox.replaceChildren();
}

function showProblem(problem, { focus = false } = {}) {
  clearErrors();
  const { byField, general } = splitErrors(problem, KNOWN_FIELDS);
  const links = [];
  for (const [field, messages] of byField) {
    const target = field === "projectile.id" ? "projectile" : field;
    const slot = form.querySelector(`[data-error-for="${CSS.escape(target)}"]`)
      || (target.startsWith("block") ? form.querySelector('[data-error-for="block.width_mm"]') : null);
    if (slot) {
      slot.textContent = messages.join(" ");
      const wrap = slot.closest(".field");
      wrap?.classList.add("invalid");
      const input = wrap?.querySelector("input, select");
      if (input) { input.setAttribute("aria-invalid", "true"); slot.id ||= `${target}-error`; input.setAttribute("aria-errormessage", slot.id); }
      links.push([target, messages.join(" ")]);
    } else {
      general.push(`${field}: ${messages.join(" ")}`);
    }
  }
  if (links.length || general.length) {
    const title = problem.title === "case too large" ? "This case is too large for the service" : "Please check these values";
    problemBox.append(h("strong", {}, title));
    const ul = h("ul");
    for (const [field, msg] of links) {
      const labelEl = form.querySelector(`label[for="${CSS.escape(field)}"]`) || form.querySelector(`[data-field="${CSS.escape(field)}"] legend`);
      const name = labelEl ? labelEl.textContent.replace(/\s+/g, " ").trim() : field;
      ul.append(h("li", {}, h("a", { href: `#${field}`, onclick: (ev) => { ev.preventDefault(); focusField(field); } }, name), ": ", msg));
    }
    for (const g of general) ul.append(h("li", {}, g));
    problemBox.append(ul);
    if (focus) problemBox.focus();
  }
}

function focusField(field) {
  const el = document.getElementById(field) || form.querySelector(`[data-field="${CSS.escape(field)}"] input`);
  if (el) { if (el.closest("details")) el.closest("details").open = true; el.focus(); }
}

// ---- projectiles and presets ----------------------------------------------------------------------

function renderBullets() {
  const box = document.getElementById("bullets");
  const maxLen = Math.max(...bullets.map((b) => b.length_mm || 0), 10);
  box.replaceChildren(...bullets.map((b, i) => {
    const id = `bullet-${b.id}`;
    return h("label", { class: "choice", for: id },
      h("input", { type: "radio", name: "projectile", id, value: b.id, checked: i === 0, "aria-describedby": `${id}-meta` }),
      h("span", { class: "box" },
        h("span", { class: "title" }, b.name),
        profileSvg(b, { maxLengthMm: maxLen * 1.05 }),
        h("span", { class: "meta", id: `${id}-meta` },
          `${fmt(b.mass_g, 3)} g · Ø ${fmt(b.diameter_mm, 3)} mm · ${fmt(b.length_mm, 3)} mm long`),
        b.description ? h("span", { class: "desc" }, b.description) : null));
  }));
}

function renderPresets() {
  const names = schema?.inputs?.preset?.schema?.enum || Object.keys(PRESET_TEXT);
  const box = document.getElementById("presets");
  box.replaceChildren(...names.map((name) => {
    const [title, desc] = PRESET_TEXT[name] || [name, ""];
    const id = `preset-${name}`;
    return h("label", { class: "choice", for: id },
      h("input", { type: "radio", name: "preset", id, value: name, "aria-describedby": `${id}-est` }),
      h("span", { class: "box" },
        h("span", { class: "title" }, title),
        h("span", { class: "desc" }, desc),
        h("span", { class: "figure", id: `${id}-est` }, "–"),
        h("span", { class: "desc", id: `${id}-elements` }, "")));
  }));
}

// ---- estimate -------------------------------------------------------------------------------------

function scheduleEstimate() {
  clearTimeout(estimateTimer);
  document.getElementById("est-status").textContent = "Updating…";
  estimateTimer = setTimeout(runEstimate, 300);
}

async function runEstimate() {
  if (estimateCtl) estimateCtl.abort();
  estimateCtl = new AbortController();
  const body = scene();
  try {
    const { data } = await api("/estimates", { method: "POST", body, signal: estimateCtl.signal });
    lastEstimate = data;
    clearErrors();
    showEstimate(data, body);
    document.getElementById("est-status").textContent = "";
  } catch (err) {
    if (err.name === "AbortError") return;
    if (err instanceof ApiError && (err.status === 422 || err.status === 400)) {
      showProblem(err.problem);
      showEstimate(null, body);
      document.getElementById("est-status").textContent = "Fix the highlighted values to see the estimate.";
    } else {
      document.getElementById("est-status").textContent = err.status === 503
        ? "The estimator is not available on this service; the case can still be run."
        : `Estimate unavailable: ${err.message}`;
    }
  }
}

function showEstimate(est, body) {
  const presets = est?.presets || {};
  for (const input of form.querySelectorAll('input[name="preset"]')) {
    const p = presets[input.value];
    document.getElementById(`preset-${input.value}-est`).textContent = p ? fmtDuration(p.predicted_wall_s) : "–";
    document.getElementById(`preset-${input.value}-elements`).textContent = p ? `${fmtInt(p.elements)} elements` : "";
  }
  const chosen = presets[body.preset];
  document.getElementById("est-time").textContent = chosen ? fmtDuration(chosen.predicted_wall_s) : "–";
  // the run goes on past the estimated end time while the bullet still moves (solver/estimate.py END_TIME_CAP)
  document.getElementById("est-cap").textContent = chosen?.predicted_wall_s_at_end_time_cap != null
    ? `${fmtDuration(chosen.predicted_wall_s_at_end_time_cap)} if the bullet goes on longer` : "–";
  document.getElementById("est-preset").textContent = (PRESET_TEXT[body.preset] || [body.preset])[0];
  document.getElementById("est-elements").textContent = chosen ? fmtInt(chosen.elements) : "–";
  document.getElementById("est-steps").textContent = chosen ? fmtInt(chosen.steps) : "–";
  document.getElementById("est-size").textContent = chosen?.element_size_mm ? `${fmt(chosen.element_size_mm, 2)} mm` : "–";
  // what a result at the chosen preset will not be trustworthy for (solver/presets.py accuracy_cautions)
  document.getElementById("est-cautions").replaceChildren(...(chosen?.cautions || []).map((c) =>
    h("p", { class: "notice caution", "data-code": c.code, style: "margin:.6rem 0 0" }, c.message)));
  const effects = normaliseEffects(est?.effects);
  const extent = effects.find((e) => e.name === "model_extent");
  document.getElementById("est-extent").textContent = extent ? EXTENT_TEXT[extent.value] || String(extent.value) : "–";
  renderEffects(effects);
}

/** Effects as [{name, on, value, reason, forced}], from a list or a mapping. */
export function normaliseEffects(effects) {
  if (!effects) return [];
  const list = Array.isArray(effects) ? effects : Object.entries(effects).map(([name, v]) =>
    (v && typeof v === "object" ? { name, ...v } : { name, value: v, on: v !== false }));
  return list.map((e) => ({ ...e, value: e.value ?? e.on, on: e.on ?? (e.value !== false && e.value !== "off") }));
}

function renderEffects(effects) {
  const box = document.getElementById("effects");
  const focused = box.contains(document.activeElement) ? document.activeElement.id : null;
  if (!effects.length) {
    box.replaceChildren(h("p", { class: "muted small" }, "The estimate did not list the physics effects."));
    return;
  }
  const table = h("table", { class: "effects" },
    h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Effect"), h("th", { scope: "col" }, "Planned"),
      h("th", { scope: "col" }, "Why"), h("th", { scope: "col" }, "Your choice"))));
  const tbody = h("tbody");
  for (const e of effects) {
    const [label, desc, choices] = EFFECTS[e.name] || [e.name, ""];
    const forced = e.name in overrides;
    const planned = e.name === "model_extent" ? (EXTENT_TEXT[e.value] || String(e.value)) : (e.on ? "on" : "off");
    const selId = `effect-${e.name}`;
    const options = [h("option", { value: "" }, "Automatic")];
    if (choices) for (const [v, t] of choices) options.push(h("option", { value: v, selected: overrides[e.name] === v }, t));
    else options.push(h("option", { value: "true", selected: overrides[e.name] === true }, "Always on"),
      h("option", { value: "false", selected: overrides[e.name] === false }, "Always off"));
    const select = h("select", { id: selId, "aria-label": `${label}: your choice`, onchange: (ev) => {
      const v = ev.target.value;
      if (v === "") delete overrides[e.name];
      else overrides[e.name] = choices ? v : v === "true";
      scheduleEstimate();
    } }, options);
    tbody.append(h("tr", {},
      h("td", {}, h("div", { style: "font-weight:550" }, label), desc ? h("div", { class: "small muted" }, desc) : null),
      h("td", { class: "nowrap" }, h("span", { class: `tag ${forced ? "forced" : e.on ? "on" : "off"}` }, planned),
        forced ? h("div", { class: "small muted" }, "set by you") : null),
      h("td", { class: "small" }, e.reason || ""),
      h("td", {}, select)));
  }
  table.append(tbody);
  box.replaceChildren(table);
  if (focused) document.getElementById(focused)?.focus();  // keyboard users keep their place
}

// ---- submit ---------------------------------------------------------------------------------------

async function submit(ev) {
  ev.preventDefault();
  const button = document.getElementById("submit");
  const body = { inputs: scene() };
  const text = JSON.stringify(body);
  if (lastSubmit.body !== text) lastSubmit = { body: text, key: uuid() };
  button.disabled = true;
  button.textContent = "Submitting…";
  try {
    const { data, res } = await api(`/processes/${PROCESS_ID}/execution`, { method: "POST", body,
      headers: { "Idempotency-Key": lastSubmit.key, Prefer: "respond-async" } });
    const id = data?.jobID || (res.headers.get("Location") || "").split("/").pop();
    rememberInputs(id, body.inputs);
    location.href = `case.html?id=${encodeURIComponent(id)}`;
  } catch (err) {
    button.disabled = false;
    button.textContent = "Run simulation";
    if (err instanceof ApiError) showProblem(err.problem, { focus: true });
    else showProblem({ title: "Could not submit", detail: String(err) }, { focus: true });
  }
}

// ---- start -----------------------------------------------------------------------------------------

async function start() {
  try {
    [schema, bullets] = await Promise.all([getJSON(`/processes/${PROCESS_ID}`), getBullets()]);
  } catch (err) {
    problemBox.replaceChildren(h("strong", {}, "The service is not answering. "), err.message || "");
    return;
  }
  bullets = bullets.filter((b) => b.id);
  applySchema();
  renderBullets();
  renderPresets();
  let initial = defaults();
  const from = param("from");
  if (from) {
    try {
      const job = await getJSON(`/jobs/${encodeURIComponent(from)}`);
      if (job.inputs) initial = { ...initial, ...job.inputs, title: job.inputs.title ? `${job.inputs.title} (copy)` : "" };
    } catch { /* keep defaults */ }
  }
  setValues(initial);
  form.addEventListener("input", (ev) => { if (ev.target.name !== "title") scheduleEstimate(); });
  form.addEventListener("change", (ev) => { if (ev.target.type === "radio" || ev.target.tagName === "SELECT" || ev.target.type === "checkbox") scheduleEstimate(); });
  form.addEventListener("submit", submit);
  document.getElementById("reset").addEventListener("click", () => { setValues(defaults()); clearErrors(); scheduleEstimate(); });
  runEstimate();
}

start();
