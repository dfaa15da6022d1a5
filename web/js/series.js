// What the result numbers are called and measured in. Keys carry their unit in the name (the solver's
// convention: depth_mm, speed_m_s, yaw_deg ...); known keys get plain-words labels, unknown ones a label
// derived from the key so that a new history still shows up with its unit.

const UNIT_SUFFIXES = [
  ["_J_per_cm", "J/cm"], ["_J_per_mm", "J/mm"], ["_J_per_m", "J/m"], ["_m_s", "m/s"], ["_mm_ms", "mm/ms"],
  ["_MPa", "MPa"], ["_GPa", "GPa"], ["_kPa", "kPa"], ["_Pa", "Pa"], ["_deg", "°"], ["_mm", "mm"], ["_ms", "ms"],
  ["_us", "µs"], ["_kJ", "kJ"], ["_J", "J"], ["_kg", "kg"], ["_g", "g"], ["_s", "s"], ["_m", "m"], ["_pct", "%"],
];

export function unitOf(key) {
  for (const [suffix, unit] of UNIT_SUFFIXES) if (key.endsWith(suffix)) return unit;
  return "";
}

export function labelOf(key) {
  if (KNOWN[key]) return KNOWN[key].label;
  let base = key;
  for (const [suffix] of UNIT_SUFFIXES) if (base.endsWith(suffix)) { base = base.slice(0, -suffix.length); break; }
  base = base.replace(/_/g, " ");
  return base.charAt(0).toUpperCase() + base.slice(1);
}

export const KNOWN = {
  // headline numbers
  depth_of_penetration_mm: { label: "Depth of penetration", digits: 3 },
  exit_velocity_m_s: { label: "Exit velocity", digits: 3 },
  residual_velocity_m_s: { label: "Exit velocity", digits: 3 },
  impact_velocity_m_s: { label: "Impact velocity", digits: 4 },
  time_in_gelatin_ms: { label: "Time in the gelatin", digits: 3 },
  exit_time_ms: { label: "Time to exit", digits: 3 },
  stop_time_ms: { label: "Time to stop", digits: 3 },
  speed_at_end_m_s: { label: "Speed when the run ended", digits: 3,
    note: "the bullet had neither stopped nor left the block: its depth is a lower bound" },
  max_stressed_zone_diameter_mm: { label: "Widest stressed zone", digits: 3, note: "diameter of gelatin above the stress threshold" },
  max_channel_diameter_mm: { label: "Widest permanent channel", digits: 3 },
  energy_deposited_J: { label: "Energy left in the gelatin", digits: 3 },
  max_yaw_deg: { label: "Largest yaw", digits: 3, note: "angle between bullet axis and flight path" },
  neck_length_mm: { label: "Neck length", digits: 3, note: "depth where the yaw passes 10°" },
  fragment_count: { label: "Fragments broken away", digits: 3,
    note: "pieces that broke off the bullet; depth, speed and exit above are its heaviest piece's" },
  fragment_mass_fraction: { label: "Mass in fragments", digits: 3, note: "fraction of the bullet's mass" },
  // histories
  time_ms: { label: "Time since impact" },
  depth_mm: { label: "Depth of the bullet tip" },
  speed_m_s: { label: "Bullet speed" },
  velocity_m_s: { label: "Bullet speed" },
  yaw_deg: { label: "Yaw angle" },
  stressed_zone_diameter_mm: { label: "Widest point anywhere" },
  stressed_zone_max_diameter_mm: { label: "Widest point anywhere" },
  stressed_zone_section_diameter_mm: { label: "At mid-block depth" },
  stressed_zone_mid_diameter_mm: { label: "At mid-block depth" },
  kinetic_energy_J: { label: "Kinetic energy of the bullet" },
};

/** The first key of `obj` among `names` that holds an array (or value). */
export function pick(obj, names) {
  if (!obj) return undefined;
  for (const n of names) if (obj[n] !== undefined && obj[n] !== null) return n;
  return undefined;
}

export const H = {
  time: ["time_ms", "t_ms"],
  depth: ["depth_mm", "tip_depth_mm", "penetration_mm"],
  speed: ["speed_m_s", "velocity_m_s"],
  yaw: ["yaw_deg"],
  zoneMax: ["stressed_zone_diameter_mm", "stressed_zone_max_diameter_mm", "max_stressed_zone_diameter_mm"],
  zoneSection: ["stressed_zone_section_diameter_mm", "stressed_zone_mid_diameter_mm", "stressed_zone_diameter_mid_mm"],
};

/**
 * dE/dx along the depth: the solver's own profile when the summary has one, else derived from the
 * speed and depth histories and the bullet mass (kinetic energy lost per cm of depth).
 * Returns {depth: [...mm], dedx: [...J/cm], derived: bool} or null.
 */
export function energyDeposit(summary, massG) {
  const prof = summary.energy_deposit || summary.profiles?.energy_deposit || summary.histories?.energy_deposit;
  if (prof) {
    const dk = pick(prof, ["depth_mm", "depth_bins_mm", "depth_centres_mm"]);
    const ek = pick(prof, ["dE_dx_J_per_cm", "dedx_J_per_cm", "energy_J_per_cm"]);
    if (dk && ek) return { depth: prof[dk], dedx: prof[ek], derived: false };
    const em = pick(prof, ["dE_dx_J_per_m", "dedx_J_per_m"]);
    if (dk && em) return { depth: prof[dk], dedx: prof[em].map((v) => v / 100), derived: false };
  }
  const hst = summary.histories || {};
  const dk = pick(hst, H.depth), sk = pick(hst, H.speed);
  if (!dk || !sk || !massG) return null;
  const z = hst[dk], v = hst[sk], m = massG / 1000;
  const zmax = Math.max(...z.filter(Number.isFinite));
  if (!(zmax > 0)) return null;
  const bins = 30, edges = Array.from({ length: bins + 1 }, (_, i) => (zmax * i) / bins);
  const ke = (zz) => { // kinetic energy at depth zz: first time the tip reaches it
    for (let i = 1; i < z.length; i++) if (z[i] >= zz) {
      const f = (zz - z[i - 1]) / ((z[i] - z[i - 1]) || 1);
      const vv = v[i - 1] + f * (v[i] - v[i - 1]);
      return 0.5 * m * vv * vv;
    }
    return 0.5 * m * v[v.length - 1] ** 2;
  };
  const depth = [], dedx = [];
  for (let i = 0; i < bins; i++) {
    depth.push(0.5 * (edges[i] + edges[i + 1]));
    dedx.push(Math.max(0, (ke(edges[i]) - ke(edges[i + 1])) / ((edges[i + 1] - edges[i]) / 10)));
  }
  return { depth, dedx, derived: true };
}

/** The headline cards: [{key, label, value, unit, note, primary}] in reading order. */
export function headlineItems(headline, histories) {
  const hl = { ...(headline || {}) };
  const out = [];
  const exited = hl.exited === true || (hl.exited === undefined && hl.exit_velocity_m_s != null);
  const add = (key, extra = {}) => {
    if (hl[key] === undefined || hl[key] === null || typeof hl[key] === "object") { delete hl[key]; return; }
    const k = KNOWN[key] || {};
    out.push({ key, label: k.label || labelOf(key), value: hl[key], unit: unitOf(key), note: k.note, digits: k.digits || 3, ...extra });
    delete hl[key];
  };
  if (exited) {
    const through = hl.exit_face === "side" ? "the bullet left the block through a side face"
      : "the bullet passed through the block";
    add("exit_velocity_m_s", { primary: true, note: through });
    add("residual_velocity_m_s", { primary: true, note: through });
    delete hl.depth_of_penetration_mm;
  } else {
    add("depth_of_penetration_mm", { primary: true, note: hl.speed_at_end_m_s != null
      ? "reached when the run ended, the bullet still moving: a lower bound" : "the bullet stayed in the block" });
    add("speed_at_end_m_s");
    delete hl.exit_velocity_m_s;
  }
  add("time_in_gelatin_ms", { note: exited ? "until the bullet left the block" : "simulated time" });
  add("exit_time_ms"); add("stop_time_ms");
  if (!("max_stressed_zone_diameter_mm" in hl) && histories) {
    const zk = pick(histories, H.zoneMax);
    if (zk) hl.max_stressed_zone_diameter_mm = Math.max(...histories[zk].filter(Number.isFinite));
  }
  add("max_stressed_zone_diameter_mm");
  add("energy_deposited_J");
  add("max_yaw_deg");
  delete hl.exited;
  delete hl.impact_velocity_m_s;  // shown with the inputs
  for (const key of Object.keys(hl)) if (typeof hl[key] === "number") add(key);
  return out;
}
