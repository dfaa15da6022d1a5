// Line charts on uPlot (vendored, window.uPlot): units on both axes, a legend, resizing with the card,
// and "Save PNG" of exactly what is shown (title, plot, legend).
import { h } from "./api.js";

// Okabe–Ito: distinguishable with the common colour-vision deficiencies
export const PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"];

const AXIS = { stroke: "#4a5866", grid: { stroke: "#e6e9ed", width: 1 }, ticks: { stroke: "#c9d0d7", width: 1 },
  font: "12px system-ui, sans-serif", labelFont: "600 12px system-ui, sans-serif" };

/**
 * chart(container, {xLabel, yLabel, y2Label?, x: [...], series: [{label, data, color, dash, axis: 1|2}],
 *                   yMin0, xMin0, fileName, title, markers: [{x, label}]})
 * Series may have their own x arrays ({x, data}); they are joined on a common x.
 */
export function chart(container, spec) {
  const U = window.uPlot;
  container.replaceChildren();
  const series = spec.series.filter((s) => s.data && s.data.some((v) => Number.isFinite(v)));
  if (!U || !series.length) {
    container.append(h("div", { class: "plot-empty" }, spec.empty || "No data for this plot in the result."));
    return null;
  }
  let data;
  if (series.some((s) => s.x)) {
    const tables = series.map((s) => [s.x || spec.x, s.data]);
    data = U.join(tables);
  } else {
    data = [spec.x, ...series.map((s) => s.data)];
  }
  const width = Math.max(280, container.clientWidth || 480);
  const height = spec.height || 250;
  const y2 = series.some((s) => s.axis === 2);
  const opts = {
    width, height,
    padding: [8, y2 ? 8 : 16, 0, 0],
    cursor: { drag: { x: true, y: false }, points: { size: 6 } },
    legend: { live: false },
    scales: {
      x: { time: false, ...(spec.xMin0 !== false ? { range: (u, min, max) => [Math.min(0, min), max] } : {}) },
      y: { range: (u, min, max) => [spec.yMin0 === false ? min : Math.min(0, min), spec.yMax ?? (max > 0 ? max * 1.05 : 1)] },
      ...(y2 ? { y2: { range: spec.y2Range ? () => spec.y2Range : (u, min, max) => [Math.min(0, min), max * 1.05] } } : {}),
    },
    axes: [
      { ...AXIS, label: spec.xLabel, labelSize: 22, size: 40 },
      { ...AXIS, label: spec.yLabel, labelSize: 22, size: 56, scale: "y" },
      ...(y2 ? [{ ...AXIS, label: spec.y2Label, labelSize: 22, size: 56, side: 1, scale: "y2", grid: { show: false },
        ...(spec.y2Splits ? { splits: () => spec.y2Splits } : {}) }] : []),
    ],
    series: [
      { label: spec.xLabel, value: (u, v) => (v == null ? "–" : fmtAxis(v)) },
      ...series.map((s, i) => ({
        label: s.label, stroke: s.color || PALETTE[i % PALETTE.length], width: s.width || 2,
        dash: s.dash, scale: s.axis === 2 ? "y2" : "y", spanGaps: true, points: { show: false },
        value: (u, v) => (v == null ? "–" : `${fmtAxis(v)} ${s.unit || ""}`.trim()),
      })),
    ],
    hooks: spec.markers?.length ? { draw: [(u) => drawMarkers(u, spec.markers)] } : {},
  };
  const plot = new U(opts, data, container);
  plot.root.setAttribute("role", "img");
  plot.root.setAttribute("aria-label", `${spec.title || spec.yLabel} against ${spec.xLabel}`);
  const ro = new ResizeObserver(() => {
    const w = Math.max(280, container.clientWidth);
    if (Math.abs(w - plot.width) > 2) plot.setSize({ width: w, height });
  });
  ro.observe(container);
  plot._spec = spec;
  return plot;
}

function drawMarkers(u, markers) {
  const ctx = u.ctx;
  ctx.save();
  for (const m of markers) {
    if (m.y !== undefined) {
      const y = Math.round(u.valToPos(m.y, "y", true));
      if (y < u.bbox.top || y > u.bbox.top + u.bbox.height) continue;
      ctx.strokeStyle = "#59646f"; ctx.setLineDash([5, 4]); ctx.lineWidth = 1 * devicePixelRatio;
      ctx.beginPath(); ctx.moveTo(u.bbox.left, y); ctx.lineTo(u.bbox.left + u.bbox.width, y); ctx.stroke();
      ctx.setLineDash([]); ctx.fillStyle = "#3b4651"; ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
      ctx.textAlign = "left";
      ctx.fillText(m.label, u.bbox.left + 6 * devicePixelRatio, y - 4 * devicePixelRatio);
    } else {
      const x = Math.round(u.valToPos(m.x, "x", true));
      if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
      ctx.strokeStyle = "#59646f"; ctx.setLineDash([5, 4]); ctx.lineWidth = 1 * devicePixelRatio;
      ctx.beginPath(); ctx.moveTo(x, u.bbox.top); ctx.lineTo(x, u.bbox.top + u.bbox.height); ctx.stroke();
      ctx.setLineDash([]); ctx.fillStyle = "#3b4651"; ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
      ctx.textAlign = "right";
      ctx.fillText(m.label, x - 4 * devicePixelRatio, u.bbox.top + 14 * devicePixelRatio);
    }
  }
  ctx.restore();
}

function fmtAxis(v) {
  const a = Math.abs(v);
  if (a === 0) return "0";
  if (a >= 100) return v.toFixed(0);
  if (a >= 10) return v.toFixed(1);
  if (a >= 1) return v.toFixed(2);
  return v.toPrecision(3);
}

/** PNG of a chart: the card title, the plot canvas and a legend line, on white. */
export function chartPng(plot, title) {
  const src = plot.ctx.canvas;
  const dpr = src.width / plot.width;
  const pad = 12 * dpr, titleH = 26 * dpr, legendH = 24 * dpr;
  const out = document.createElement("canvas");
  out.width = src.width + 2 * pad;
  out.height = src.height + titleH + legendH + 2 * pad;
  const ctx = out.getContext("2d");
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, out.width, out.height);
  ctx.fillStyle = "#1b2733"; ctx.font = `600 ${14 * dpr}px system-ui, sans-serif`;
  ctx.fillText(title, pad, pad + 16 * dpr);
  ctx.drawImage(src, pad, pad + titleH);
  let x = pad;
  const y = pad + titleH + src.height + 16 * dpr;
  ctx.font = `${12 * dpr}px system-ui, sans-serif`;
  plot.series.slice(1).forEach((s) => {
    ctx.fillStyle = typeof s.stroke === "function" ? s.stroke(plot, 1) : s.stroke;
    ctx.fillRect(x, y - 9 * dpr, 14 * dpr, 4 * dpr);
    x += 20 * dpr;
    ctx.fillStyle = "#1b2733";
    ctx.fillText(s.label, x, y - 3 * dpr);
    x += ctx.measureText(s.label).width + 18 * dpr;
  });
  return out.toDataURL("image/png");
}

/** A plot card: heading, subtitle, the plot element and a "Save PNG" button. Returns {card, body, setPlot}. */
export function plotCard(title, sub, fileName) {
  const body = h("div", { class: "plot" });
  let plot = null;
  const save = h("button", { class: "btn small", type: "button", title: "Save this plot as a PNG image",
    onclick: () => {
      if (!plot) return;
      const a = h("a", { href: chartPng(plot, title), download: `${fileName}.png` });
      document.body.append(a); a.click(); a.remove();
    } }, "Save PNG");
  const card = h("section", { class: "card plot-card", "aria-label": title },
    h("div", { class: "card-head" }, h("div", {}, h("h3", {}, title), sub ? h("div", { class: "sub" }, sub) : null), save),
    body);
  return { card, body, setPlot: (p) => { plot = p; save.disabled = !p; } };
}
