// The stress colour map: matplotlib's "turbo", as solver/plots.py uses for the report figures, so the
// browser's 3D view, section maps and the PDF/PNG figures read the same. 17 stops, linear in between.
export const TURBO = [
  [0.0, 0.19, 0.0718, 0.2322], [0.0625, 0.2511, 0.2524, 0.6337], [0.125, 0.2763, 0.4212, 0.8912],
  [0.1875, 0.2586, 0.5796, 0.9988], [0.25, 0.1584, 0.7355, 0.923], [0.3125, 0.0927, 0.8655, 0.7623],
  [0.375, 0.1966, 0.949, 0.5947], [0.4375, 0.4278, 0.9942, 0.3858], [0.5, 0.6436, 0.99, 0.2336],
  [0.5625, 0.8047, 0.9245, 0.2046], [0.625, 0.933, 0.8124, 0.2267], [0.6875, 0.9931, 0.6741, 0.2035],
  [0.75, 0.9836, 0.4929, 0.1285], [0.8125, 0.921, 0.3149, 0.0548], [0.875, 0.8161, 0.1846, 0.0181],
  [0.9375, 0.6645, 0.0844, 0.0042], [1.0, 0.4796, 0.0158, 0.0106],
];
export const BULLET_RGB = [0.42, 0.43, 0.46];

/** [r, g, b] in 0..1 for t in 0..1 (clamped). */
export function turbo(t) {
  if (!(t > 0)) t = 0;
  if (t > 1) t = 1;
  for (let i = 1; i < TURBO.length; i++) {
    if (t <= TURBO[i][0]) {
      const [t0, r0, g0, b0] = TURBO[i - 1], [t1, r1, g1, b1] = TURBO[i];
      const f = (t - t0) / (t1 - t0);
      return [r0 + f * (r1 - r0), g0 + f * (g1 - g0), b0 + f * (b1 - b0)];
    }
  }
  return TURBO[TURBO.length - 1].slice(1);
}

export function cssGradient() {
  const stops = TURBO.map(([t, r, g, b]) => `rgb(${Math.round(r * 255)} ${Math.round(g * 255)} ${Math.round(b * 255)}) ${(t * 100).toFixed(1)}%`);
  return `linear-gradient(to right, ${stops.join(", ")})`;
}

/** A "nice" upper bound for a colour scale (1, 2, 2.5, 5 × 10^n). */
export function niceMax(v) {
  if (!(v > 0)) return 1;
  const p = 10 ** Math.floor(Math.log10(v));
  for (const m of [1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10]) if (v <= m * p * 1.0001) return m * p;
  return 10 * p;
}
