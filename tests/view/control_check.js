// Run control through Foxglove's own client library (@foxglove/ws-protocol):
// the parameters run.paused, run.step and run.pace of formation_spy serve
// (docs/viewer.md#run-control) against a paced lockstep run.
//
// node control_check.js WS_URL DT_S HOLD_S [REMOTE_WS_URL]
//   1. waits until the sim time (the server's time frames: the latest
//      tick's time) passes 1 s; sets run.paused = true; once the time has
//      not moved for 1 s (the sample in flight is done), it must not move
//      for HOLD_S more seconds (the robots stay in the run: a pause longer
//      than their world time-out);
//   2. run.step = 1: the time becomes exactly t + DT_S and stays there for
//      1 s; run.step = 3: t + 4 DT_S;
//   3. REMOTE_WS_URL (the same server through a non-loopback address):
//      setting run.paused = false from there gets an error status and
//      changes nothing (the time stays, run.paused reads back true);
//   4. run.pace = 0.5 and run.paused = false: the sim time runs at 0.2 to
//      0.6 sim s per wall s (before the pause, at the run's own --pace 2, it
//      ran at more than 1); then run.pace = 0 for the rest.
// Exit 0 on success, 1 on failure (the reason on stderr).
'use strict';
const { FoxgloveClient } = require('@foxglove/ws-protocol');
const WebSocket = require('ws');

const [url, dtArg, holdArg, remoteUrl] = process.argv.slice(2);
const dt = Number(dtArg);
const holdS = Number(holdArg);
const t0 = Date.now();
const log = (m) => console.log(`[${((Date.now() - t0) / 1000).toFixed(2)} s] ${m}`);
const fail = (m) => { console.error(`control_check: ${m}`); process.exit(1); };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function open(u) {
  const client = new FoxgloveClient({ ws: new WebSocket(u, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const c = { client, time: null, timeChanges: [], info: null, statuses: [], replies: new Map() };
  client.on('serverInfo', (i) => { c.info = i; });
  // The server sends time frames only to a client that has subscribed to a
  // channel: subscribe to one (the page's state, else the first advertised).
  client.on('advertise', (channels) => {
    if (c.subscription !== undefined || channels.length === 0) return;
    const ch = channels.find((x) => x.topic === 'view/state') || channels[0];
    c.subscription = client.subscribe(ch.id);
  });
  client.on('time', (t) => {
    const s = Number(t.timestamp) / 1e9;
    if (c.time !== s) c.timeChanges.push({ wall: Date.now(), s });
    c.time = s;
  });
  client.on('status', (s) => c.statuses.push(s));
  client.on('parameterValues', (p) => { if (p.id) c.replies.set(p.id, p.parameters); });
  client.on('error', (e) => fail(`${u}: ${e.message || e}`));
  return c;
}

async function until(what, pred, timeoutS) {
  const end = Date.now() + timeoutS * 1000;
  while (Date.now() < end) {
    if (pred()) return;
    await sleep(20);
  }
  fail(`timed out (${timeoutS} s) waiting for ${what}`);
}

let nextId = 0;
async function set(c, name, value) {
  const id = `set-${++nextId}`;
  c.client.setParameters([{ name, value }], id);
  await until(`the reply to ${name} = ${value}`, () => c.replies.has(id), 10);
  const got = c.replies.get(id).find((p) => p.name === name);
  return got ? got.value : undefined;
}
async function get(c, name) {
  const id = `get-${++nextId}`;
  c.client.getParameters([name], id);
  await until(`the value of ${name}`, () => c.replies.has(id), 10);
  return c.replies.get(id).find((p) => p.name === name).value;
}
const close = (a, b) => Math.abs(a - b) < 1e-6;

async function main() {
  const a = open(url);
  await until('serverInfo', () => a.info, 20);
  for (const cap of ['parameters', 'parametersSubscribe']) {
    if (!a.info.capabilities.includes(cap)) fail(`serverInfo lacks capability ${cap}`);
  }
  await until('sim time > 1.5 s', () => a.time !== null && a.time > 1.5, 60);
  log(`running, t = ${a.time} s`);

  if ((await set(a, 'run.paused', true)) !== true) fail('run.paused did not read back true');
  // The sample in flight (and the pace's wait for it) finishes: wait for 1 s of stillness.
  let still = Date.now(), last = a.time;
  await until('the time to stand still for 1 s', () => {
    if (a.time !== last) { last = a.time; still = Date.now(); }
    return Date.now() - still > 1000;
  }, 20);
  const held = a.time;
  const changesBefore = a.timeChanges.length;
  log(`paused at t = ${held} s; holding ${holdS} s`);
  await sleep(holdS * 1000);
  if (a.time !== held || a.timeChanges.length !== changesBefore) {
    fail(`the sim time moved during the pause: ${held} -> ${a.time}`);
  }
  log(`held: t = ${a.time} s after ${holdS} s`);

  if ((await set(a, 'run.step', 1)) !== 1) fail('run.step did not read back 1 step requested');
  await until(`t = ${held} + dt`, () => close(a.time, held + dt), 10);
  await sleep(1000);
  if (!close(a.time, held + dt)) fail(`one step went to ${a.time}, not ${held + dt}`);
  log(`step: t = ${a.time} s (+${(a.time - held).toFixed(6)})`);
  await set(a, 'run.step', 3);
  await until(`t = ${held} + 4 dt`, () => close(a.time, held + 4 * dt), 10);
  await sleep(1000);
  if (!close(a.time, held + 4 * dt)) fail(`three steps went to ${a.time}, not ${held + 4 * dt}`);
  log(`3 steps: t = ${a.time} s`);

  if (remoteUrl) {
    const r = open(remoteUrl);
    await until('serverInfo (remote)', () => r.info, 20);
    r.client.setParameters([{ name: 'run.paused', value: false }], 'remote-1');
    await until('an error status for the remote client', () =>
      r.statuses.some((s) => s.level === 2 && /refused/.test(s.message)), 10);
    if (r.replies.has('remote-1')) fail('the refused set got parameter values back');
    await sleep(1000);
    if (!close(a.time, held + 4 * dt)) fail(`the refused resume moved the run to ${a.time}`);
    if ((await get(a, 'run.paused')) !== true) fail('the refused resume changed run.paused');
    log(`remote control refused: "${r.statuses.find((s) => s.level === 2).message}"`);
    r.client.close();
  }

  // A pace below the run's own --pace 2 (which this machine keeps up with:
  // checked before the pause): an upper bound that no load can break.
  const from = a.timeChanges.find((c) => c.s > 0.5);
  const runRate = (held - from.s) / ((a.timeChanges[changesBefore - 1].wall - from.wall) / 1000);
  log(`before the pause: ${runRate.toFixed(2)} sim s per wall s at the own pace 2`);
  if (!(runRate > 1.0)) fail(`the run went only ${runRate} sim s/s at pace 2: too slow to tell pace 0.5 apart`);
  await set(a, 'run.pace', 0.5);
  if ((await set(a, 'run.paused', false)) !== false) fail('run.paused did not read back false');
  await until('the run to move again', () => a.time > held + 4 * dt, 20);
  const w0 = Date.now(), s0 = a.time;
  await sleep(3000);
  const rate = (a.time - s0) / ((Date.now() - w0) / 1000);
  log(`resumed at pace 0.5: ${rate.toFixed(3)} sim s per wall s`);
  if (!(rate > 0.2 && rate < 0.6)) fail(`after run.pace = 0.5 the run went ${rate} sim s/s`);
  await set(a, 'run.pace', 0);  // the rest as fast as it goes
  a.client.close();
  console.log(JSON.stringify({ held, dt, holdS, rate }));
  process.exit(0);
}
main().catch((e) => fail(e.stack || String(e)));
