// The scene channels of an MCAP recording (record --format mcap --scene,
// convert --scene), read with Foxglove's own MCAP library (@mcap/core, from
// tests/mcap/node_modules) and checked against Foxglove's published schemas
// (@foxglove/schemas/jsonschema, ajv).
//
// node mcap_scene_check.js FILE.mcap RATE_HZ
//   - channels scene/robots, scene/agents, scene/formation, scene/obstacles
//     (schema foxglove.SceneUpdate) and tf (foxglove.FrameTransforms), json
//     messages, jsonschema schemas; the project topics' channels as before;
//   - every scene message valid against Foxglove's schema of its type and
//     against the schema embedded in the file (draft 2020-12);
//   - a scene per 1 / RATE_HZ of sim time: the first at the first tick, the
//     others at the first tick at or past each multiple of 1 / RATE_HZ
//     (the ticks here fall on them: consecutive scenes exactly 1 / RATE_HZ
//     apart), one per multiple up to the last tick;
//   - each scene/robots message shows every robot of the world_tick of the
//     same sim time at that tick's pose (cube position x, y), and each tf
//     message the same poses as translations of world -> robot_<id>.
// Prints a JSON summary; exit 1 with the reason on stderr.
'use strict';
const fs = require('fs');
const path = require('path');
const { McapIndexedReader } = require(path.join(__dirname, '../mcap/node_modules/@mcap/core'));
const Ajv2020 = require('ajv/dist/2020');
const Ajv = require('ajv');
const foxgloveSchemas = require('@foxglove/schemas/jsonschema');

const fail = (m) => { console.error(`mcap_scene_check: ${m}`); process.exit(1); };
const [file, rateArg] = process.argv.slice(2);
const period = 1 / Number(rateArg);

async function main() {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (o, n) => bytes.subarray(Number(o), Number(o) + Number(n)),
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const byTopic = new Map();
  for (const [id, ch] of reader.channelsById) byTopic.set(ch.topic, { id, ch, schema: reader.schemasById.get(ch.schemaId) });
  const want = { 'scene/robots': 'foxglove.SceneUpdate', 'scene/agents': 'foxglove.SceneUpdate',
    'scene/formation': 'foxglove.SceneUpdate', 'scene/obstacles': 'foxglove.SceneUpdate',
    tf: 'foxglove.FrameTransforms' };
  const ajvFox = new Ajv({ strict: false, allErrors: false });
  const ajvOwn = new Ajv2020({ strict: false });
  const validators = new Map();
  for (const [topic, type] of Object.entries(want)) {
    const c = byTopic.get(topic);
    if (!c) fail(`no channel ${topic}`);
    if (c.ch.messageEncoding !== 'json') fail(`${topic}: encoding ${c.ch.messageEncoding}`);
    if (!c.schema || c.schema.name !== type || c.schema.encoding !== 'jsonschema') {
      fail(`${topic}: schema ${c.schema && c.schema.name} / ${c.schema && c.schema.encoding}, not ${type} / jsonschema`);
    }
    const fox = foxgloveSchemas[type.replace('foxglove.', '')];
    if (!fox) fail(`@foxglove/schemas has no ${type}`);
    validators.set(c.id, { topic, fox: ajvFox.compile(fox),
      own: ajvOwn.compile(JSON.parse(new TextDecoder().decode(c.schema.data))) });
  }
  const tickCh = byTopic.get('formation/world_tick');
  if (!tickCh) fail('no formation/world_tick channel');
  const ticks = new Map();  // publish ns -> tick
  const scenes = { robots: [], tf: [] };
  const counts = {};
  for await (const m of reader.readMessages()) {
    const obj = JSON.parse(new TextDecoder().decode(m.data));
    if (m.channelId === tickCh.id) { ticks.set(m.publishTime, obj); continue; }
    const v = validators.get(m.channelId);
    if (!v) continue;
    counts[v.topic] = (counts[v.topic] || 0) + 1;
    if (!v.fox(obj)) fail(`${v.topic}: not a valid ${want[v.topic]} (Foxglove's schema): ${JSON.stringify(v.fox.errors).slice(0, 400)}`);
    if (!v.own(obj)) fail(`${v.topic}: not valid against its own schema: ${JSON.stringify(v.own.errors).slice(0, 400)}`);
    if (v.topic === 'scene/robots') scenes.robots.push({ t: m.publishTime, obj });
    if (v.topic === 'tf') scenes.tf.push({ t: m.publishTime, obj });
  }
  if (scenes.robots.length < 2) fail(`only ${scenes.robots.length} scene/robots messages`);
  const tickTimes = [...ticks.keys()].sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
  if (scenes.robots[0].t !== tickTimes[0]) fail(`the first scene at ${scenes.robots[0].t}, the first tick at ${tickTimes[0]}`);
  const tickPeriod = Number(tickTimes[1] - tickTimes[0]) / 1e9;
  const periodNs = BigInt(Math.round(period * 1e9));
  for (let i = 1; i < scenes.robots.length; ++i) {
    const gap = scenes.robots[i].t - scenes.robots[i - 1].t;
    if (gap !== periodNs) fail(`scenes ${i - 1} and ${i}: ${gap} ns apart, not ${periodNs} (period ${period} s, ticks every ${tickPeriod} s)`);
  }
  const last = tickTimes[tickTimes.length - 1];
  const expected = Number((last - tickTimes[0]) / periodNs) + 1;
  if (scenes.robots.length !== expected) fail(`${scenes.robots.length} scenes for ticks up to ${last} ns: ${expected} expected`);
  const close = (a, b) => Math.abs(a - b) <= 1e-9 * Math.max(1, Math.abs(b));
  for (const { t, obj } of scenes.robots) {
    const tick = ticks.get(t);
    if (!tick) fail(`scene/robots at ${t} ns: no world_tick of that sim time`);
    for (const p of tick.robots) {
      const e = obj.entities.find((x) => x.id === `robot_${p.robot_id}`);
      if (!e) fail(`scene/robots at ${t}: no entity robot_${p.robot_id}`);
      const pos = e.cubes[0].pose.position;
      if (!close(pos.x, p.x_m) || !close(pos.y, p.y_m)) fail(`robot_${p.robot_id} at (${pos.x}, ${pos.y}), tick (${p.x_m}, ${p.y_m})`);
    }
  }
  for (const { t, obj } of scenes.tf) {
    const tick = ticks.get(t);
    if (!tick) fail(`tf at ${t} ns: no world_tick of that sim time`);
    for (const p of tick.robots) {
      const tr = obj.transforms.find((x) => x.child_frame_id === `robot_${p.robot_id}`);
      if (!tr || tr.parent_frame_id !== 'world') fail(`tf at ${t}: no world -> robot_${p.robot_id}`);
      if (!close(tr.translation.x, p.x_m) || !close(tr.translation.y, p.y_m)) fail(`tf robot_${p.robot_id} off its tick pose`);
    }
  }
  console.log(JSON.stringify({ counts, ticks: ticks.size, scenes: scenes.robots.length }));
}
main().catch((e) => fail(e.stack || String(e)));
