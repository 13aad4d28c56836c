// Time-series plots of the live page (docs/viewer.md): a small canvas
// plotter, no library. window.formationPlots.draw(canvas, spec) draws the
// series of `spec` against time; each series is drawn by keeping the lowest
// and highest value of every pixel column, so spikes and chattering stay
// visible however many samples there are.
'use strict';
window.formationPlots = (() => {
  const fmt = (v) => {
    const a = Math.abs(v);
    if (a === 0) return '0';
    if (a >= 1000 || a < 0.01) return v.toExponential(1);
    return String(+v.toPrecision(3));
  };

  // The y range of the series over the samples from index i0 on (finite values only).
  function range(series, i0) {
    let lo = Infinity, hi = -Infinity;
    for (const s of series) {
      const y = s.y;
      for (let i = i0; i < y.length; i++) {
        const v = y[i];
        if (v === null || !Number.isFinite(v)) continue;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
    if (!Number.isFinite(lo)) return null;
    if (hi - lo < 1e-9) { const m = Math.max(Math.abs(hi) * 0.1, 1e-3); lo -= m; hi += m; }
    const pad = 0.05 * (hi - lo);
    return [lo >= 0 ? Math.max(0, lo - pad) : lo - pad, hi + pad];  // non-negative data: from 0 at most
  }

  // spec: {title, unit, t: [...], series: [{y: [...], colour, dash}], t0, t1}
  // Returns what was drawn: {t0, t1, y0, y1, points} (null if nothing).
  function draw(canvas, spec) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    const ctx = canvas.getContext('2d');
    ctx.clearRect(0, 0, w, h);
    const left = 44 * dpr, right = 6 * dpr, top = 14 * dpr, bottom = 14 * dpr;
    const pw = w - left - right, ph = h - top - bottom;
    ctx.font = `${10 * dpr}px sans-serif`;
    ctx.fillStyle = '#333';
    ctx.fillText(`${spec.title} [${spec.unit}]`, left, 10 * dpr);
    ctx.strokeStyle = '#ccc';
    ctx.lineWidth = 1;
    ctx.strokeRect(left, top, pw, ph);
    const t = spec.t;
    if (t.length < 1 || pw < 10 || ph < 10) return null;
    const t0 = spec.t0, t1 = Math.max(spec.t1, t0 + 1e-6);
    const yr = range(spec.series, 0);
    if (!yr) return null;
    const [y0, y1] = yr;
    const X = (tt) => left + ((tt - t0) / (t1 - t0)) * pw;
    const Y = (v) => top + ph - ((v - y0) / (y1 - y0)) * ph;
    // axes labels: y extremes, zero line, time extremes
    ctx.fillStyle = '#666';
    ctx.fillText(fmt(y1), 2 * dpr, top + 8 * dpr);
    ctx.fillText(fmt(y0), 2 * dpr, top + ph);
    ctx.fillText(`${t0.toFixed(1)} s`, left, h - 2 * dpr);
    const tl = `${t1.toFixed(1)} s`;
    ctx.fillText(tl, left + pw - ctx.measureText(tl).width, h - 2 * dpr);
    if (y0 < 0 && y1 > 0) {
      ctx.strokeStyle = '#ddd';
      ctx.beginPath(); ctx.moveTo(left, Y(0)); ctx.lineTo(left + pw, Y(0)); ctx.stroke();
    }
    ctx.save();
    ctx.beginPath(); ctx.rect(left, top, pw, ph); ctx.clip();
    ctx.lineWidth = 1.2 * dpr;
    for (const s of spec.series) {
      ctx.strokeStyle = s.colour;
      ctx.setLineDash(s.dash ? [4 * dpr, 3 * dpr] : []);
      ctx.beginPath();
      // per pixel column: first, lowest, highest and last value
      let col = -1, lo = 0, hi = 0, last = 0, open = false;
      const flush = () => {
        if (col < 0) return;
        if (!open) { ctx.moveTo(col, Y(lo)); open = true; }
        ctx.lineTo(col, Y(lo)); ctx.lineTo(col, Y(hi)); ctx.lineTo(col, Y(last));
      };
      for (let i = 0; i < t.length; i++) {
        const v = s.y[i];
        if (v === null || v === undefined || !Number.isFinite(v)) {  // a gap
          flush(); col = -1; open = false;
          continue;
        }
        const c = Math.round(X(t[i]));
        if (c !== col) { flush(); col = c; lo = hi = last = v; continue; }
        if (v < lo) lo = v;
        if (v > hi) hi = v;
        last = v;
      }
      flush();
      ctx.stroke();
    }
    ctx.restore();
    ctx.setLineDash([]);
    return { t0, t1, y0, y1, points: t.length };
  }

  return { draw };
})();
