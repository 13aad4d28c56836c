// The page's run controls (tools/viewer/run_controls.js) in headless
// Chromium (puppeteer-core, Debian's /usr/bin/chromium).
//
// node control_browser_check.js live URL DT_S OUT_DIR
//   A paced lockstep run's page: clicks Pause; once the step has not moved
//   for 1 s, the sim time (window.formationView.simTime, from the page's
//   own connection) stays the same for 2 s of wall time; Step: the step
//   goes up by exactly 1 and the sim time by DT_S, and stays there for 1 s;
//   Resume: the run goes on. Screenshot OUT_DIR/paused.png.
// node control_browser_check.js recording URL TICKS_JSONL SEEK_S OUT_DIR
//   The page of `serve --recording`: Pause, then seek (the slider) to
//   SEEK_S: the page shows the last recorded tick at or before SEEK_S (its
//   step and time) and every robot at that tick's pose; Play: the time
//   moves on. Screenshot OUT_DIR/seek.png.
// Exit 0 on success, 1 on failure.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const puppeteer = require('puppeteer-core');

const [mode, url, ...rest] = process.argv.slice(2);
const t0 = Date.now();
const log = (m) => console.log(`[${((Date.now() - t0) / 1000).toFixed(2)} s] ${m}`);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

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
  let ok = false;
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: 1280, height: 800 });
    page.on('pageerror', (e) => errors.push(String(e)));
    log('browser ready');
    // The server may not be up yet (the browser starts first: it is the slow one).
    for (let tries = 0; ; ++tries) {
      try {
        await page.goto(url, { waitUntil: 'load', timeout: 20000 });
        break;
      } catch (e) {
        if (tries >= 300) throw e;
        await sleep(200);
      }
    }
    const state = () => page.evaluate(() => ({
      step: window.formationView.step,
      t: window.formationView.simTime,
      mode: document.body.dataset.controlMode,
      paused: document.body.dataset.paused,
      robots: window.formationView.robots.map((r) => ({ id: r.id, x: r.x, y: r.y, theta: r.theta })),
      errors: window.formationControls.errors.slice(),
    }));
    const until = async (what, pred, timeoutS) => {
      const end = Date.now() + timeoutS * 1000;
      for (;;) {
        const s = await state();
        if (pred(s)) return s;
        if (Date.now() > end) throw new Error(`timed out (${timeoutS} s) waiting for ${what}: ${JSON.stringify(s).slice(0, 300)}`);
        await sleep(25);
      }
    };
    const stillFor = async (ms) => {
      let s = await state(), since = Date.now();
      while (Date.now() - since < ms) {
        await sleep(25);
        const n = await state();
        if (n.step !== s.step) { s = n; since = Date.now(); }
      }
      return s;
    };
    if (mode === 'live') {
      const [dtArg, outDir] = rest;
      const dt = Number(dtArg);
      await until('live controls and sim time > 1 s', (s) => s.mode === 'live' && s.t > 1, 90);
      await page.click('#ctl-pause');
      await until('paused', (s) => s.paused === 'true', 10);
      const held = await stillFor(1000);
      log(`paused at step ${held.step}, t = ${held.t}`);
      const w0 = Date.now();
      while (Date.now() - w0 < 2000) {
        const s = await state();
        if (s.step !== held.step || s.t !== held.t) throw new Error(`moved while paused: ${held.t} -> ${s.t}`);
        await sleep(25);
      }
      log(`held for 2 s of wall time at t = ${held.t}`);
      await page.screenshot({ path: path.join(outDir, 'paused.png') });
      await page.click('#ctl-step');
      const stepped = await until('one step', (s) => s.step !== held.step, 10);
      await sleep(1000);
      const after = await state();
      if (stepped.step !== held.step + 1 || after.step !== held.step + 1) {
        throw new Error(`Step went from step ${held.step} to ${stepped.step}, then ${after.step}`);
      }
      if (Math.abs(after.t - held.t - dt) > 1e-9) throw new Error(`Step moved the time by ${after.t - held.t}, not ${dt}`);
      log(`step: ${held.step} -> ${after.step}, t + ${(after.t - held.t).toFixed(6)} s`);
      await page.click('#ctl-pause');  // Resume
      await until('running again', (s) => s.paused === 'false' && s.t > after.t + 0.5, 30);
      log('resumed');
    } else if (mode === 'recording') {
      const [ticksFile, seekArg, outDir] = rest;
      const seek = Number(seekArg);
      const ticks = fs.readFileSync(ticksFile, 'utf8').trim().split('\n').map((l) => JSON.parse(l))
        .filter((l) => l.sample).map((l) => l.sample);
      let want = null;
      for (const t of ticks) if (t.time_s <= seek && (!want || t.time_s >= want.time_s)) want = t;
      if (!want) throw new Error(`no tick at or before ${seek} s`);
      await until('recording controls', (s) => s.mode === 'recording', 60);
      const playing = await page.evaluate(() => window.formationControls.params['playback.playing']);
      if (playing) await page.click('#ctl-pause');
      await until('paused', (s) => s.paused === 'true', 10);
      await page.evaluate((v) => {
        const e = document.getElementById('ctl-seek');
        e.value = String(v);
        e.dispatchEvent(new Event('change'));
      }, seek);
      const s = await until(`the tick of step ${want.step}`, (x) => x.step === want.step, 20);
      if (Math.abs(s.t - want.time_s) > 1e-9) throw new Error(`time ${s.t}, not ${want.time_s}`);
      for (const p of want.robots) {
        const r = s.robots.find((q) => q.id === p.robot_id);
        if (!r) throw new Error(`robot ${p.robot_id} not shown`);
        if (Math.abs(r.x - p.x_m) > 1e-9 || Math.abs(r.y - p.y_m) > 1e-9 || Math.abs(r.theta - p.theta_rad) > 1e-9) {
          throw new Error(`robot ${p.robot_id} at (${r.x}, ${r.y}, ${r.theta}), recorded (${p.x_m}, ${p.y_m}, ${p.theta_rad})`);
        }
      }
      log(`seek ${seek} s: step ${s.step}, t = ${s.t}, ${want.robots.length} robots at the recorded poses`);
      await page.screenshot({ path: path.join(outDir, 'seek.png') });
      await page.click('#ctl-pause');  // Play
      await until('playing on', (x) => x.t > want.time_s + 0.2, 20);
      log('playing on');
    } else {
      throw new Error(`unknown mode ${mode}`);
    }
    if (errors.length) throw new Error(`page errors: ${errors.join('; ')}`);
    ok = true;
  } catch (e) {
    console.error(`control_browser_check: ${e.message}`);
  } finally {
    await browser.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  process.exit(ok ? 0 : 1);
}
main();
