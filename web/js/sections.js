// Stress cross-sections: the shot-plane cut (section_NNNN.vtp) of each snapshot drawn flat, depth left to
// right, sideways distance up — the view of the seed paper's Fig. 3/4 and of solver/plots.py's section maps.
import { fmt, h } from "./api.js";
import { BULLET_RGB, turbo } from "./colormap.js";

/** {quads: [[x,z]...], vm, bullet} from a section polydata (points in mm, plane y = 0). */
export function sectionGeometry(pd, gelIds) {
  const pts = pd.getPoints().getData();
  const polys = pd.getPolys().getData();
  const cd = pd.getCellData();
  const vm = cd.getArrayByName("von_mises_MPa")?.getData() || [];
  const mat = cd.getArrayByName("material_id")?.getData();
  const cells = [];
  let cell = 0, gelMax = 0;
  for (let i = 0; i < polys.length; cell++) {
    const n = polys[i];
    const poly = [];
    for (let j = 1; j <= n; j++) { const p = polys[i + j] * 3; poly.push([pts[p], pts[p + 2]]); }
    const bullet = mat ? !gelIds.has(mat[cell]) : false;
    if (!bullet && vm[cell] > gelMax) gelMax = vm[cell];
    cells.push({ poly, vm: vm[cell] || 0, bullet });
    i += n + 1;
  }
  return { cells, gelMax };
}

function niceStep(span, target = 6) {
  const raw = span / target, p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 2.5, 5, 10]) if (raw <= m * p) return m * p;
  return 10 * p;
}

/**
 * Draw one section map into a new <figure>. block: {length_mm, width_mm}; mirrorX for quarter models.
 * Returns the figure element (its canvas is drawn at the device pixel ratio).
 */
export function sectionFigure(geom, { timeMs, block, max, mirrorX = false, width = 340 }) {
  const L = block.length_mm, W = block.width_mm;
  let zmin = -0.03 * L, zmax = 1.03 * L, xmax = 0.55 * W;
  for (const c of geom.cells) for (const [x, z] of c.poly) {
    if (z < zmin) zmin = z; if (z > zmax) zmax = z; if (Math.abs(x) > xmax) xmax = Math.abs(x);
  }
  const padL = 40, padB = 30, padT = 6, padR = 8;
  const plotW = width - padL - padR;
  const scale = plotW / (zmax - zmin);
  const plotH = Math.max(60, 2 * xmax * scale);
  const height = plotH + padB + padT;
  const dpr = window.devicePixelRatio || 1;
  const canvas = h("canvas", { width: Math.round(width * dpr), height: Math.round(height * dpr), role: "img",
    "aria-label": `von Mises stress on the cut along the shot line at ${fmt(timeMs, 3)} ms` });
  canvas.style.aspectRatio = `${width} / ${height}`;
  const ctx = canvas.getContext("2d");
  ctx.scale(dpr, dpr);
  const X = (z) => padL + (z - zmin) * scale;
  const Y = (x) => padT + plotH / 2 - x * scale;
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, width, height);
  const draw = (flip) => {
    for (const c of geom.cells) {
      const rgb = c.bullet ? BULLET_RGB : turbo(c.vm / max);
      ctx.fillStyle = `rgb(${rgb.map((v) => Math.round(v * 255)).join(",")})`;
      ctx.strokeStyle = ctx.fillStyle;
      ctx.lineWidth = 0.6;
      ctx.beginPath();
      c.poly.forEach(([x, z], k) => (k ? ctx.lineTo(X(z), Y(flip * x)) : ctx.moveTo(X(z), Y(flip * x))));
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
  };
  draw(1);
  if (mirrorX) draw(-1);
  // the block before the shot, dashed
  ctx.setLineDash([4, 3]);
  ctx.strokeStyle = "#1b2733";
  ctx.lineWidth = 1;
  ctx.strokeRect(X(0), Y(W / 2), L * scale, W * scale);
  ctx.setLineDash([]);
  // axes
  ctx.fillStyle = "#4a5866";
  ctx.strokeStyle = "#9aa5b1";
  ctx.font = "10px system-ui, sans-serif";
  ctx.textAlign = "center";
  const step = niceStep(L, 6);
  for (let z = 0; z <= zmax + 1e-9; z += step) {
    ctx.beginPath(); ctx.moveTo(X(z), padT + plotH); ctx.lineTo(X(z), padT + plotH + 4); ctx.stroke();
    ctx.fillText(fmt(z, 3), X(z), padT + plotH + 14);
  }
  ctx.fillText("depth along the shot line [mm] →", padL + plotW / 2, height - 3);
  ctx.textAlign = "right";
  for (const x of [-W / 2, 0, W / 2]) {
    ctx.beginPath(); ctx.moveTo(padL - 4, Y(x)); ctx.lineTo(padL, Y(x)); ctx.stroke();
    ctx.fillText(fmt(x, 3), padL - 6, Y(x) + 3);
  }
  ctx.save();
  ctx.translate(10, padT + plotH / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textAlign = "center";
  ctx.fillText("sideways [mm]", 0, 0);
  ctx.restore();
  return h("figure", { class: "section-fig" }, canvas,
    h("figcaption", {}, h("span", {}, h("b", {}, `t = ${fmt(timeMs, 3)} ms`), " after impact"),
      h("span", { class: "muted" }, `peak in gelatin ${fmt(geom.gelMax, 3)} MPa`)));
}
