/* Small helpers shared by every module: element lookup, rounding, number formatting, interpolation. */
export const $ = (id) => document.getElementById(id);
export const round = (x, digits = 6) => Math.round(x * 10 ** digits) / 10 ** digits;
export const fmt = (x, digits = 2) => (x === null || x === undefined || Number.isNaN(x) ? "–" : Number(x).toFixed(digits));
export const sameValue = (a, b) => Math.abs(a - b) < 1e-6;

/** Linear interpolation of y(x) on sorted xs; null outside the samples. */
export function interp(xs, ys, x) {
  if (!xs.length || x < xs[0] - 1e-12 || x > xs[xs.length - 1] + 1e-12) return null;
  for (let i = 1; i < xs.length; i++) {
    if (x <= xs[i]) {
      const f = (x - xs[i - 1]) / (xs[i] - xs[i - 1] || 1);
      return ys[i - 1] + f * (ys[i] - ys[i - 1]);
    }
  }
  return ys[ys.length - 1];
}
