// The result plots, for one case (case page) or several overlaid (compare page).
import { fmt, h } from "./api.js";
import { PALETTE, chart, plotCard } from "./charts.js";
import { H, energyDeposit, pick } from "./series.js";

const T = "Time since impact [ms]";

/**
 * cases: [{label, color, summary, blockLengthMm, massG, thresholdMPa, sectionDepthMm}]
 * Renders plot cards into `grid` (a .grid-2). Returns the uPlot instances by name.
 */
export function renderPlots(grid, cases, { single = cases.length === 1 } = {}) {
  grid.replaceChildren();
  const plots = {};
  const add = (name, title, sub, build) => {
    const { card, body, setPlot } = plotCard(title, sub, name);
    card.dataset.plot = name;
    grid.append(card);
    const p = build(body);
    setPlot(p);
    plots[name] = p;
  };
  const hist = (c) => c.summary.histories || {};
  const series = (c, keys) => { const hh = hist(c); const k = pick(hh, keys); return k ? hh[k] : null; };
  const colour = (c, i) => c.color || PALETTE[i % PALETTE.length];
  const backFace = single && cases[0].blockLengthMm ? cases[0].blockLengthMm : null;
  const lengths = [...new Set(cases.map((c) => c.blockLengthMm).filter(Boolean))];

  add("depth", "Depth of penetration over time", "How deep the bullet tip is in the gelatin (seed paper Fig. 5)", (el) => chart(el, {
    title: "Depth of the bullet tip", xLabel: T, yLabel: "Depth of the bullet tip [mm]",
    series: cases.map((c, i) => ({ label: single ? "bullet tip" : c.label, x: series(c, H.time), data: series(c, H.depth),
      color: colour(c, i), unit: "mm" })),
    markers: lengths.length === 1 ? [{ y: lengths[0], label: `back of the block (${fmt(lengths[0], 4)} mm)` }] : [],
  }));

  const thr = cases[0].thresholdMPa;
  add("stressed_zone", "Stressed-zone diameter over time",
    `Widest diameter of gelatin above ${thr ? `${fmt(thr, 3)} MPa` : "the threshold"} equivalent stress (seed paper Fig. 6)`,
    (el) => chart(el, {
      title: "Stressed-zone diameter", xLabel: T, yLabel: "Stressed-zone diameter [mm]",
      series: cases.flatMap((c, i) => [
        { label: single ? "widest point anywhere" : `${c.label} — widest anywhere`, x: series(c, H.time), data: series(c, H.zoneMax), color: colour(c, i), unit: "mm" },
        { label: single ? `at mid-block depth${c.sectionDepthMm ? ` (${fmt(c.sectionDepthMm, 3)} mm)` : ""}` : `${c.label} — mid-block`,
          x: series(c, H.time), data: series(c, H.zoneSection), color: single ? PALETTE[1] : colour(c, i), dash: [6, 4], unit: "mm" },
      ]),
    }));

  if (single) {
    const c = cases[0];
    const exitT = c.summary.headline?.exited ? c.summary.headline.time_in_gelatin_ms ?? c.summary.headline.exit_time_ms : null;
    add("velocity_yaw", "Bullet speed and yaw over time", "Yaw: angle between the bullet axis and its flight path — tumbling shows as a rise towards 180°", (el) => chart(el, {
      title: "Speed and yaw", xLabel: T, yLabel: "Bullet speed [m/s]", y2Label: "Yaw angle [°]",
      y2Range: [0, 180], y2Splits: [0, 30, 60, 90, 120, 150, 180],
      series: [
        { label: "speed", x: series(c, H.time), data: series(c, H.speed), color: PALETTE[0], unit: "m/s" },
        { label: "yaw", x: series(c, H.time), data: series(c, H.yaw), color: PALETTE[1], unit: "°", axis: 2 },
      ],
      markers: exitT ? [{ x: exitT, label: "leaves the block" }] : [],
    }));
  } else {
    add("speed", "Bullet speed over time", "", (el) => chart(el, {
      title: "Bullet speed", xLabel: T, yLabel: "Bullet speed [m/s]",
      series: cases.map((c, i) => ({ label: c.label, x: series(c, H.time), data: series(c, H.speed), color: colour(c, i), unit: "m/s" })),
    }));
    add("yaw", "Yaw over time", "Angle between the bullet axis and its flight path", (el) => chart(el, {
      title: "Yaw", xLabel: T, yLabel: "Yaw angle [°]", yMax: 180,
      series: cases.map((c, i) => ({ label: c.label, x: series(c, H.time), data: series(c, H.yaw), color: colour(c, i), unit: "°" })),
    }));
  }

  const deposits = cases.map((c) => energyDeposit(c.summary, c.massG));
  const derived = deposits.some((d) => d?.derived);
  add("energy_deposit", "Energy deposited along the track (dE/dx)",
    derived ? "Kinetic energy the bullet loses per cm of depth (derived from the speed history)" : "Energy the bullet hands to the gelatin per cm of depth",
    (el) => chart(el, {
      title: "dE/dx", xLabel: "Depth in the gelatin [mm]", yLabel: "Energy deposited [J/cm]",
      series: cases.map((c, i) => ({ label: single ? "dE/dx" : c.label, x: deposits[i]?.depth, data: deposits[i]?.dedx, color: colour(c, i), unit: "J/cm" })),
      markers: backFace ? [{ x: backFace, label: "back of the block" }] : [],
    }));
  return plots;
}
