// A small side view of a projectile, nose to the right (the direction of flight in every plot here).
// Uses the catalogue's outline when `GET /bullets` provides one (`profile`/`outline_mm`: [[z, r], ...]
// from the nose, or {regions: [{z_start_mm, z_end_mm, radius_start_mm, radius_end_mm, material}]});
// otherwise a schematic from calibre and length, labelled as such.
import { h } from "./api.js";

const MATERIAL_FILL = {
  "polymer-tip": "#c8372d", "lead": "#8c9097", "steel-1006": "#9aa3ad", "copper-ofhc": "#c98a52",
  "gilding-metal": "#c9a052", "steel-bb": "#9aa3ad",
};

function outline(b) {
  const raw = b.profile?.outline_mm || b.outline_mm || (Array.isArray(b.profile) ? b.profile : null);
  if (Array.isArray(raw) && raw.length > 2) return { pts: raw.map(([z, r]) => [Number(z), Number(r)]), schematic: false };
  const L = b.length_mm, R = b.diameter_mm / 2;
  const nose = b.id?.includes("vmax") ? 0.5 : 0.42;
  const pts = [];
  const ogiveLen = nose * L, tail = 0.12 * L;
  for (let i = 0; i <= 12; i++) { // tangent ogive-ish nose from the tip (z=0)
    const s = i / 12;
    pts.push([s * ogiveLen, R * Math.sqrt(1 - (1 - s) ** 2) * (0.12 + 0.88 * s ** 0.35) / 1.0]);
  }
  pts.push([L - tail, R]);
  pts.push([L, R * 0.78]);
  return { pts, schematic: true };
}

/** <svg> of the projectile at `mmPerUnit` scale so several drawings share one scale. */
export function profileSvg(b, { maxLengthMm = 30, width = 220, height = 58 } = {}) {
  const scale = (width - 24) / maxLengthMm;  // px per mm
  const cy = (height - 14) / 2 + 1;  // the scale bar sits below
  const svg = h("svg", { class: "profile", viewBox: `0 0 ${width} ${height}`, role: "img",
    "aria-label": `side view of ${b.name}: ${b.length_mm} mm long, ${b.diameter_mm} mm calibre` });
  if (b.kind === "sphere") {
    const r = (b.diameter_mm / 2) * scale;
    svg.append(h("circle", { svg: true, cx: 12 + r, cy, r, fill: MATERIAL_FILL["steel-bb"], stroke: "#4a5866", "stroke-width": 1 }));
    svg.append(scaleBar(scale, height, width));
    return svg;
  }
  const { pts, schematic } = outline(b);
  const L = Math.max(...pts.map((p) => p[0]));
  const x = (z) => 12 + (L - z) * scale; // nose (z=0) on the right
  const top = pts.map(([z, r]) => `${x(z).toFixed(1)},${(cy - r * scale).toFixed(1)}`);
  const bottom = pts.slice().reverse().map(([z, r]) => `${x(z).toFixed(1)},${(cy + r * scale).toFixed(1)}`);
  const jacket = (b.materials || []).find((m) => m.includes("copper") || m.includes("gilding")) || "copper-ofhc";
  svg.append(h("polygon", { svg: true, points: [...top, ...bottom].join(" "), fill: MATERIAL_FILL[jacket] || "#c98a52",
    stroke: "#5b4a3a", "stroke-width": 0.8 }));
  if ((b.materials || []).includes("polymer-tip")) { // the tip, to about 22 % of the length
    const tipEnd = 0.22 * L;
    const tipPts = pts.filter(([z]) => z <= tipEnd);
    const tt = tipPts.map(([z, r]) => `${x(z).toFixed(1)},${(cy - r * scale).toFixed(1)}`);
    const tb = tipPts.slice().reverse().map(([z, r]) => `${x(z).toFixed(1)},${(cy + r * scale).toFixed(1)}`);
    svg.append(h("polygon", { svg: true, points: [...tt, ...tb].join(" "), fill: MATERIAL_FILL["polymer-tip"], stroke: "none" }));
  }
  svg.append(scaleBar(scale, height, width));
  if (schematic) svg.append(h("title", { svg: true }, "schematic from calibre and length"));
  return svg;
}

function scaleBar(scale, height, width) {
  const g = h("g", { svg: true, "aria-hidden": "true" });
  const len = 10 * scale, x0 = 12, y = height - 2;
  g.append(h("line", { svg: true, x1: x0, y1: y, x2: x0 + len, y2: y, stroke: "#6b7885", "stroke-width": 1 }));
  g.append(h("line", { svg: true, x1: x0, y1: y - 3, x2: x0, y2: y, stroke: "#6b7885" }));
  g.append(h("line", { svg: true, x1: x0 + len, y1: y - 3, x2: x0 + len, y2: y, stroke: "#6b7885" }));
  g.append(h("text", { svg: true, x: x0 + len + 4, y: y, "font-size": 8, fill: "#6b7885" }, "10 mm"));
  return g;
}
