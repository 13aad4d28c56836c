// Drives headless Chromium (Debian's /usr/bin/chromium, through puppeteer-core)
// on the live page of formation_spy serve and checks the page's exposed state
// (window.formationView and the body's data- attributes) and the canvas's
// pixels at the robots' projected positions.
//
// node browser_check.js URL OUT_DIR [--robots N] [--obstacles M] [--lost ID]
//                       [--left ID] [--shot-at T] [--timeout S] [--late T]
//                       [--zoom] [--history] [--law NAME]
//   1. waits until the page shows N robots (default 4), all active, M
//      obstacles (default 1), r* > 0, and sim time advancing; then the
//      pixel at every robot's position, projected with the camera of the
//      redraw (x_px = w/2 + (x - cam.x) scale, y_px = h/2 - (y - cam.y) scale),
//      is inside the canvas and of its mode's colour (green forward, orange
//      reverse, blue heading); saves OUT_DIR/running.png;
//   --lost ID: then creates OUT_DIR/kill_now (the shell kills that robot's
//      process) and waits until the page marks robot ID lost (and no other);
//      saves OUT_DIR/lost.png;
//   --left ID: waits until the page marks robot ID left; saves OUT_DIR/left.png;
//   --shot-at T: waits until sim time >= T s and saves OUT_DIR/at_T.png;
//   --measure S: prints redraws, messages and sim time per wall second over S s.
//   --late T: the page is opened only once the bridge's sim time is >= T s
//      (read with a WebSocket client of its own: the time frames);
//   --history: then the page's series reach back to the run's start: the
//      first sample, every robot's trail and the plots begin within 1 s of
//      t = 0 (and the page received the bridge's history), while the page
//      was opened at t >= T;
//   --zoom: the robots drawn to scale: the footprint outline's radius in
//      pixels (found on the canvas) is footprint x scale within 2 px + 5 %,
//      and after a wheel zoom (x2 by the camera's scale) it changed by the
//      zoom's factor within 10 %; in fixed-size mode (key G) the dart's
//      length in pixels stays the same through a zoom (x0.5) within 1.5 px.
//   --law NAME: the panel shows the mission's centre law by that name;
// Always: the page never shows a sim time without robots while connected
// (checked after every WebSocket message the page handled and every 10 ms,
// from the page's first script on).
// Prints one JSON line of the final state; exit 0 on success, 1 on failure.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const puppeteer = require('puppeteer-core');

const args = process.argv.slice(2);
const url = args[0];
const outDir = args[1];
const opt = { robots: 4, obstacles: 1, measure: 0, lost: null, left: null, shotAt: null, timeout: 45,
  late: null, zoom: false, history: false, law: null };
for (let i = 2; i < args.length; i += 2) {
  const v = args[i + 1];
  if (args[i] === '--zoom' || args[i] === '--history') {  // flags
    opt[args[i].slice(2)] = true;
    i--;
    continue;
  }
  if (args[i] === '--robots') opt.robots = Number(v);
  else if (args[i] === '--obstacles') opt.obstacles = Number(v);
  else if (args[i] === '--measure') opt.measure = Number(v);
  else if (args[i] === '--lost') opt.lost = Number(v);
  else if (args[i] === '--left') opt.left = Number(v);
  else if (args[i] === '--shot-at') opt.shotAt = Number(v);
  else if (args[i] === '--timeout') opt.timeout = Number(v);
  else if (args[i] === '--late') opt.late = Number(v);
  else if (args[i] === '--law') opt.law = v;
  else { console.error(`unknown option ${args[i]}`); process.exit(2); }
}

const t0 = Date.now();

// The bridge's sim time (its time frames), once it is >= late_s: a
// WebSocket client of its own (npm ws), subscribed to view/state.
function lateJoinTime(pageUrl, lateS, deadlineMs) {
  const WebSocket = require('ws');
  const wsUrl = pageUrl.replace(/^http/, 'ws');
  return new Promise((resolve, reject) => {
    const tryOnce = () => {
      if (Date.now() > deadlineMs) { reject(new Error(`the bridge never reached t = ${lateS} s`)); return; }
      const ws = new WebSocket(wsUrl, ['foxglove.websocket.v1']);
      ws.on('error', () => setTimeout(tryOnce, 200));
      ws.on('message', (data, binary) => {
        if (!binary) {
          const m = JSON.parse(data.toString());
          if (m.op === 'advertise') {
            const ch = m.channels.find((c) => c.topic === 'view/state');
            ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 1, channelId: ch.id }] }));
          }
          return;
        }
        if (data[0] === 2) {
          const t = Number(data.readBigUInt64LE(1)) / 1e9;
          if (t >= lateS) { ws.close(); resolve(t); }
        }
      });
    };
    tryOnce();
  });
}
const log = (m) => console.log(`[${((Date.now() - t0) / 1000).toFixed(2)} s] ${m}`);

async function main() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'formation_view_chromium.'));
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    userDataDir: profile,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--no-first-run',
      '--disable-component-update', '--disable-sync', '--window-size=1280,800'],
  });
  const errors = [];
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: 1280, height: 800 });
    page.on('pageerror', (e) => errors.push(String(e)));
    // Uncaught exceptions fail the check; console errors are only logged (a
    // WebSocket that cannot reconnect after the run has ended logs one).
    let consoleLines = 0;
    page.on('console', (m) => {
      if (m.type() === 'error' && consoleLines++ < 5) log(`console: ${m.text()}`);
    });
    const external = [];
    // Anything fetched over the network from elsewhere than the bridge (data:
    // URLs, e.g. of screenshots, are not fetched from anywhere).
    page.on('request', (r) => {
      const u = r.url();
      if (/^(https?|wss?|ftp):/.test(u) && !u.startsWith(new URL(url).origin)) external.push(u);
    });
    // The browser starts first (it is slow to start on a loaded machine); the
    // run and its bridge start when it says so, and the page is loaded as
    // soon as the bridge answers.
    // Watch for a sim time shown without robots (a page that has the time
    // but not the state), from the page's first script on.
    // After every WebSocket message the page has handled (its onmessage
    // wrapped), and every 10 ms.
    await page.evaluateOnNewDocument(() => {
      window.__emptyShown = [];
      const check = (what) => {
        const v = window.formationView;
        if (v && v.connected && v.simTime > 0 && v.robots.length === 0 && window.__emptyShown.length < 5)
          window.__emptyShown.push({ what, simTime: v.simTime, world: v.world, messages: v.messages });
      };
      class Watched extends window.WebSocket {
        set onmessage(f) { super.onmessage = (ev) => { f(ev); check('after a message'); }; }
        get onmessage() { return super.onmessage; }
      }
      window.WebSocket = Watched;
      setInterval(() => check('poll'), 10);
    });
    console.log('browser ready');
    if (opt.late !== null) {
      const bridgeTime = await lateJoinTime(url, opt.late, t0 + opt.timeout * 1000);
      log(`bridge at sim time ${bridgeTime.toFixed(2)} s: opening the page now`);
    }
    for (let tries = 0; ; tries++) {
      try {
        await page.goto(url, { waitUntil: 'load', timeout: 5000 });
        break;
      } catch (e) {
        if (Date.now() - t0 > 30000) throw e;
        await new Promise((r) => setTimeout(r, 100));
      }
    }
    log(`page loaded from ${url}`);

    // A goto that timed out on a loaded machine can still complete later,
    // destroying the context an evaluate runs in: such an evaluate is
    // repeated on the new page (bounded by the check's deadline).
    const navigated = (e) =>
      /Execution context was destroyed|Cannot find context|view not ready yet/.test(String(e));
    const state = async () => {
      for (;;) {
        try {
          return await evaluateState();
        } catch (e) {
          if (!navigated(e) || Date.now() > deadline) throw e;
          log('the page navigated during a check: checking again');
          await new Promise((r) => setTimeout(r, 100));
        }
      }
    };
    const evaluateState = () => page.evaluate(() => {
      const v = window.formationView;
      if (!v) throw new Error('view not ready yet');  // a new page whose script has not run
      return {
        connected: v.connected, simTime: v.simTime, step: v.step, world: v.world,
        rStar: v.rStar, obstacles: v.obstacles.length, framesDrawn: v.framesDrawn,
        messages: v.messages, lastDrawMs: v.lastDrawMs,
        robots: v.robots.map((r) => ({ id: r.id, status: r.status, mode: r.mode })),
        data: { ...document.body.dataset },
        series: v.series, plots: v.plots, glyph: v.glyph, footprint: v.footprint, centreLaw: v.centreLaw,
        lawShown: document.getElementById('s-law').textContent,
        emptyShown: window.__emptyShown || [],
      };
    });
    const deadline = Date.now() + opt.timeout * 1000;
    async function until(what, pred) {
      let s;
      for (;;) {
        s = await state();
        if (errors.length) throw new Error(`page error: ${errors.join('; ')}`);
        if (s.emptyShown.length) {
          throw new Error(`the page showed a sim time without robots: ${JSON.stringify(s.emptyShown)}`);
        }
        if (pred(s)) return s;
        if (Date.now() > deadline) throw new Error(`timeout waiting for ${what}; last state ${JSON.stringify(s)}`);
        await new Promise((r) => setTimeout(r, 150));
      }
    }
    const shot = async (name) => {
      const file = path.join(outDir, name);
      await page.screenshot({ path: file });
      log(`screenshot ${file}`);
    };

    // The robots' drawn size in canvas pixels, found on the canvas in an
    // animation-frame callback after the page's redraw: to scale, the
    // outline's radius (the middle of the first run of the robot's colour
    // after a gap, scanning out from its centre; median over 32 directions
    // and the robots); fixed, the dart's extent along the heading (robot's
    // colour without a gap from the centre).
    const measure = () => page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => {
      const v = window.formationView;
      const canvas = document.getElementById('view');
      const ctx = canvas.getContext('2d');
      const img = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      const hue = (x, y) => {
        if (x < 0 || y < 0 || x >= canvas.width || y >= canvas.height) return 'out';
        const k = 4 * (y * canvas.width + x);
        const [r, g, b, a] = [img[k], img[k + 1], img[k + 2], img[k + 3]];
        if (a < 200) return 'none';
        if (g > r + 40 && g > b + 40) return 0;
        if (r > g + 40 && g > b + 40) return 1;
        if (b > r + 40 && b > g + 40) return 2;
        return 'other';
      };
      const dpr = window.devicePixelRatio || 1;
      const cam = v.camera;
      const median = (a) => { const b = [...a].sort((p, q) => p - q); return b.length ? b[Math.floor(b.length / 2)] : null; };
      const radii = [], extents = [];
      for (const r of v.robots) {
        if (r.status !== 'active') continue;
        const cx = canvas.width / 2 + (r.x - cam.x) * cam.scale;
        const cy = canvas.height / 2 - (r.y - cam.y) * cam.scale;
        const want = r.mode;
        const found = [];
        for (let k = 0; k < 32; k++) {
          const a = (2 * Math.PI * (k + 0.5)) / 32;
          let gap = false, start = null;
          for (let d = 4 * dpr; d < 600; d += 0.25) {
            const h = hue(Math.round(cx + d * Math.cos(a)), Math.round(cy - d * Math.sin(a)));
            if (h === 'out') break;
            if (start !== null && h !== want) { found.push((start + d - 0.25) / 2); break; }  // the run's middle
            if (h !== want) { gap = true; continue; }
            if (gap && start === null) start = d;
          }
        }
        if (found.length >= 8) radii.push(median(found));
        let d = 0;  // along the heading, from the centre
        while (d < 600 && hue(Math.round(cx + (d + 0.5) * Math.cos(r.theta)),
          Math.round(cy - (d + 0.5) * Math.sin(r.theta))) === want) d += 0.5;
        extents.push(d);
      }
      resolve({ scale: cam.scale, glyph: v.glyph, glyphRadiusPx: v.glyphRadiusPx, footprint: v.footprint,
        radius: median(radii), extent: median(extents), robots: radii.length, dpr });
    })));
    // Zooms by `factor` about robot 1 (the world point under the pointer stays put).
    const zoom = async (factor) => {
      const at = await page.evaluate(() => {
        const v = window.formationView, canvas = document.getElementById('view');
        const r = v.robots[0], cam = v.camera, dpr = window.devicePixelRatio || 1;
        const rect = canvas.getBoundingClientRect();
        return { x: rect.left + (canvas.width / 2 + (r.x - cam.x) * cam.scale) / dpr,
          y: rect.top + (canvas.height / 2 - (r.y - cam.y) * cam.scale) / dpr };
      });
      await page.mouse.move(at.x, at.y);
      await page.mouse.wheel({ deltaY: -Math.log(factor) / 0.0015 });
      await new Promise((r) => setTimeout(r, 300));
    };
    async function zoomChecks() {
      const a = await measure();
      if (a.glyph !== 'scale' || !(a.footprint > 0)) throw new Error(`robots not drawn to scale: ${JSON.stringify(a)}`);
      await zoom(2);
      const b = await measure();
      const k = b.scale / a.scale;
      if (a.radius === null || b.radius === null) throw new Error(`no footprint outline found: ${JSON.stringify([a, b])}`);
      for (const m of [a, b]) {
        const want = m.footprint * m.scale;
        if (Math.abs(m.radius - want) > 2 * m.dpr + 0.05 * want) {
          throw new Error(`outline radius ${m.radius} px, footprint x scale = ${want.toFixed(1)} px`);
        }
      }
      if (!(k > 1.5) || Math.abs(b.radius / a.radius - k) > 0.1 * k) {
        throw new Error(`zoom x${k.toFixed(3)}: the outline went from ${a.radius} to ${b.radius} px`);
      }
      log(`to scale: outline ${a.radius} px at ${a.scale.toFixed(2)} px/m, ${b.radius} px at ` +
        `${b.scale.toFixed(2)} px/m (zoom x${k.toFixed(3)}, radius x${(b.radius / a.radius).toFixed(3)}; ` +
        `footprint ${a.footprint} m)`);
      await page.keyboard.press('g');
      await new Promise((r) => setTimeout(r, 300));
      const c = await measure();
      await zoom(0.5);
      const d = await measure();
      if (c.glyph !== 'fixed' || d.glyph !== 'fixed') throw new Error(`key G did not switch to fixed glyphs: ${c.glyph}`);
      const kd = d.scale / c.scale;
      if (!(kd < 0.7) || !(c.extent > 3) || Math.abs(d.extent - c.extent) > 1.5 * c.dpr) {
        throw new Error(`fixed glyphs: dart ${c.extent} px at ${c.scale} px/m, ${d.extent} px at ${d.scale} px/m`);
      }
      log(`fixed size: dart ${c.extent} px at ${c.scale.toFixed(2)} px/m and ${d.extent} px at ${d.scale.toFixed(2)} px/m`);
      await shot('zoom_fixed.png');
      await page.keyboard.press('g');
    }

    const first = await until(`${opt.robots} active robots, ${opt.obstacles} obstacles and r*`, (s) =>
      s.connected && s.robots.length === opt.robots && s.robots.every((r) => r.status === 'active') &&
      s.obstacles === opt.obstacles && s.rStar > 0 && Number(s.data.robots) === opt.robots);
    log(`page shows ${opt.robots} robots at t = ${first.simTime} s (r* = ${first.rStar.toFixed(3)} m)`);
    const moving = await until('sim time advancing', (s) => s.simTime >= first.simTime + 0.5 &&
      s.step > first.step && Number(s.data.simTime) > first.simTime && s.framesDrawn > first.framesDrawn);
    log(`sim time advanced to ${moving.simTime} s; ${moving.framesDrawn} frames drawn, ${moving.messages} messages`);
    // The pixels: read in an animation-frame callback that runs after the
    // page's own (registered first), so the canvas shows exactly the state
    // read with it.
    const pixels = await (async () => {
      for (;;) {
        try {
          return await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => {
            const v = window.formationView;
            const canvas = document.getElementById('view');
            const ctx = canvas.getContext('2d');
            const cam = v.camera;
            const out = { w: canvas.width, h: canvas.height, cam, robots: [] };
            for (const r of v.robots) {
              const px = Math.round(canvas.width / 2 + (r.x - cam.x) * cam.scale);
              const py = Math.round(canvas.height / 2 - (r.y - cam.y) * cam.scale);
              const inside = px >= 0 && py >= 0 && px < canvas.width && py < canvas.height;
              const rgba = inside ? Array.from(ctx.getImageData(px, py, 1, 1).data) : null;
              out.robots.push({ id: r.id, mode: r.mode, status: r.status, px, py, rgba });
            }
            resolve(out);
          })));
        } catch (e) {
          if (!navigated(e) || Date.now() > deadline) throw e;
          await new Promise((r) => setTimeout(r, 100));
        }
      }
    })();
    // The mode's colour by its dominant channels (the page's palette is
    // green, orange and blue; an empty canvas is transparent black, the grid
    // and axes grey, the obstacles blue-grey with R, G and B within 60).
    const hue = ([r, g, b, a]) => {
      if (a < 200) return 'none';
      if (g > r + 40 && g > b + 40) return 'forward';
      if (r > g + 40 && g > b + 40) return 'reverse';
      if (b > r + 40 && b > g + 40) return 'heading';
      return 'other';
    };
    const modeName = ['forward', 'reverse', 'heading'];
    for (const r of pixels.robots) {
      if (r.rgba === null) {
        throw new Error(`robot ${r.id} projected to (${r.px}, ${r.py}), outside the ${pixels.w}x${pixels.h} canvas`);
      }
      const want = modeName[r.mode] || 'heading';
      if (hue(r.rgba) !== want) {
        throw new Error(`robot ${r.id} (${want}): pixel (${r.px}, ${r.py}) is rgba(${r.rgba}), not its colour`);
      }
    }
    log(`pixels: every robot's projected position has its mode's colour (${pixels.robots.map((r) =>
      `${r.id}@${r.px},${r.py}=rgba(${r.rgba})`).join(' ')})`);
    await shot('running.png');

    const openedAt = first.simTime;
    if (opt.history) {
      // The whole run so far: the series start near t = 0 although the page
      // was opened at t >= --late.
      const h = await until('the series of the whole run (history)', (s) => s.series && s.series.histories >= 1 &&
        s.series.t0 !== null && s.series.t0 <= 1.0 && s.plots.rho_e && s.plots.radius);
      const sr = h.series;
      if (!(openedAt >= opt.late)) throw new Error(`opened at t = ${openedAt} s, not after ${opt.late} s`);
      for (const [id, t] of Object.entries(sr.trailStart)) {
        if (!(t <= 1.0)) throw new Error(`robot ${id}'s trail starts at t = ${t} s, not near 0`);
      }
      if (Object.keys(sr.trailStart).length !== opt.robots) {
        throw new Error(`trails of ${Object.keys(sr.trailStart).length} robots, not ${opt.robots}`);
      }
      for (const id of ['rho_e', 'speed', 'torque', 'radius', 'gap']) {
        const pl = h.plots[id];
        if (!pl || !(pl.t0 <= 1.0) || !(pl.t1 >= openedAt - 1.0)) {
          throw new Error(`plot ${id} spans ${pl ? `${pl.t0}..${pl.t1}` : 'nothing'} s, not 0..${openedAt} s`);
        }
      }
      log(`history: page opened at t = ${openedAt} s; series from t = ${sr.t0} s (${sr.points} samples, ` +
        `${sr.fromHistory} from the bridge's history), every trail from t <= 1 s, plots from ${h.plots.rho_e.t0} s`);
    }
    if (opt.law !== null) {
      const l = await until(`centre law '${opt.law}' by name`, (s) => s.centreLaw === opt.law && s.lawShown === opt.law);
      log(`centre law shown by name: ${l.lawShown}`);
    }
    if (opt.zoom) await zoomChecks();

    let last = moving;
    if (opt.measure > 0) {  // figures for the 1000-agent benchmark (bench_page.sh)
      const a = await state();
      const ta = Date.now();
      let maxDraw = 0;
      while (Date.now() - ta < opt.measure * 1000) {
        await new Promise((r) => setTimeout(r, 100));
        maxDraw = Math.max(maxDraw, (await state()).lastDrawMs);
      }
      const b = await state();
      const dt = (Date.now() - ta) / 1000;
      console.log(`figures: ${b.robots.length} robots over ${dt.toFixed(1)} s wall: ` +
        `${((b.framesDrawn - a.framesDrawn) / dt).toFixed(1)} canvas redraws/s, ` +
        `${((b.messages - a.messages) / dt).toFixed(1)} messages/s taken in, ` +
        `sim time ${((b.simTime - a.simTime) / dt).toFixed(2)} s per s, ` +
        `draw time up to ${maxDraw.toFixed(1)} ms (last ${b.lastDrawMs.toFixed(1)} ms)`);
      last = b;
    }
    if (opt.lost !== null) {
      fs.writeFileSync(path.join(outDir, 'kill_now'), '');
      last = await until(`robot ${opt.lost} marked lost`, (s) =>
        s.robots.some((r) => r.id === opt.lost && r.status === 'lost') && s.data.lost === String(opt.lost));
      const others = last.robots.filter((r) => r.id !== opt.lost && r.status !== 'active');
      if (others.length) throw new Error(`other robots not active: ${JSON.stringify(others)}`);
      log(`robot ${opt.lost} marked lost at t = ${last.simTime} s; the others active`);
      await shot('lost.png');
    }
    if (opt.left !== null) {
      last = await until(`robot ${opt.left} marked left`, (s) =>
        s.robots.some((r) => r.id === opt.left && r.status === 'left') && s.data.left === String(opt.left));
      if (last.data.lost !== '') throw new Error(`robots marked lost: ${last.data.lost}`);
      log(`robot ${opt.left} marked left at t = ${last.simTime} s`);
      await shot('left.png');
    }
    if (opt.shotAt !== null) {
      last = await until(`sim time ${opt.shotAt} s`, (s) => s.simTime >= opt.shotAt);
      await shot(`at_${opt.shotAt}.png`);
    }
    if (external.length) throw new Error(`the page fetched from elsewhere: ${external.join(', ')}`);
    if (last.robots.length > 16) last.robots = `${last.robots.length} robots`;
    console.log(JSON.stringify(last));
  } finally {
    await browser.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
}

main().catch((e) => {
  console.error(`FAIL: ${e.message}`);
  process.exit(1);
});
