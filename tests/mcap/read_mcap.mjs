// Independent check of an MCAP file with the @mcap/core package (Foxglove's
// TypeScript implementation), not with formation_spy's own reader.
// Usage: node read_mcap.mjs FILE.mcap
// Reads the file twice:
//   - indexed (McapIndexedReader): footer, summary (its CRC is checked),
//     schemas, channels, statistics, chunk indexes, then every message
//     through the indexes, in log-time order;
//   - streamed (McapStreamReader, CRCs validated): every record from the
//     first byte to the last.
// Both must see the same messages per channel. Every message must be a JSON
// object whose keys include the "required" list of its channel's JSON
// Schema. Prints one JSON object:
//   {"library", "channels": [{"id", "topic", "message_encoding",
//     "schema_name", "schema_encoding", "messages", "statistics_count"}],
//    "message_count", "chunk_count", "metadata": [names],
//    "log_time_ordered": bool, "first_publish_ns": {topic: ns}}
// Exits 1 with a message on stderr if the file cannot be read or the checks fail.
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";

function fail(msg) {
  process.stderr.write(`read_mcap: ${msg}\n`);
  process.exit(1);
}

const path = process.argv[2];
if (!path) fail("usage: node read_mcap.mjs FILE.mcap");

let bytes;
try {
  bytes = new Uint8Array(await readFile(path));
} catch (e) {
  fail(`cannot read ${path}: ${e.message}`);
}

const readable = {
  size: async () => BigInt(bytes.byteLength),
  read: async (offset, length) => {
    const start = Number(offset);
    const end = start + Number(length);
    if (end > bytes.byteLength) throw new Error(`read past the end (${end} > ${bytes.byteLength})`);
    return bytes.subarray(start, end);
  },
};

const decoder = new TextDecoder("utf-8", { fatal: true });
const requiredKeys = new Map(); // schema id -> required keys

function checkMessage(channel, schemaId, data, where) {
  let obj;
  try {
    obj = JSON.parse(decoder.decode(data));
  } catch (e) {
    fail(`${where}: a message on ${channel.topic} is not JSON: ${e.message}`);
  }
  if (obj === null || typeof obj !== "object" || Array.isArray(obj))
    fail(`${where}: a message on ${channel.topic} is not a JSON object`);
  for (const key of requiredKeys.get(schemaId) ?? []) {
    if (!(key in obj)) fail(`${where}: a message on ${channel.topic} lacks the required "${key}"`);
  }
  return obj;
}

// --- indexed ---------------------------------------------------------------
let reader;
try {
  reader = await McapIndexedReader.Initialize({ readable });
} catch (e) {
  fail(`indexed reader: ${e.message}`);
}
for (const [id, schema] of reader.schemasById) {
  if (schema.encoding === "jsonschema") {
    let s;
    try {
      s = JSON.parse(decoder.decode(schema.data));
    } catch (e) {
      fail(`schema ${schema.name} is not JSON: ${e.message}`);
    }
    requiredKeys.set(id, Array.isArray(s.required) ? s.required : []);
  }
}
const indexedCounts = new Map();
const firstPublish = {};
let lastLog = -1n;
let ordered = true;
try {
  for await (const m of reader.readMessages()) {
    const ch = reader.channelsById.get(m.channelId);
    if (!ch) fail(`indexed reader: a message on unknown channel ${m.channelId}`);
    checkMessage(ch, ch.schemaId, m.data, "indexed");
    indexedCounts.set(m.channelId, (indexedCounts.get(m.channelId) ?? 0) + 1);
    if (!(ch.topic in firstPublish)) firstPublish[ch.topic] = m.publishTime.toString();
    if (m.logTime < lastLog) ordered = false;
    lastLog = m.logTime;
  }
} catch (e) {
  fail(`indexed reader, messages: ${e.message}`);
}

// --- streamed --------------------------------------------------------------
const streamCounts = new Map();
const streamChannels = new Map();
let sawFooter = false;
let streamed = 0;
try {
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Channel") streamChannels.set(rec.id, rec);
    if (rec.type === "Message") {
      const ch = streamChannels.get(rec.channelId);
      if (!ch) fail(`stream reader: a message before its channel ${rec.channelId}`);
      checkMessage(ch, ch.schemaId, rec.data, "stream");
      streamCounts.set(rec.channelId, (streamCounts.get(rec.channelId) ?? 0) + 1);
      ++streamed;
    }
    if (rec.type === "Footer") sawFooter = true;
  }
  if (!stream.done()) fail("stream reader: the file ends before its end");
} catch (e) {
  fail(`stream reader: ${e.message}`);
}
if (!sawFooter) fail("stream reader: no footer");

const stats = reader.statistics;
const channels = [];
for (const [id, ch] of [...reader.channelsById].sort((a, b) => a[0] - b[0])) {
  const schema = reader.schemasById.get(ch.schemaId);
  const n = indexedCounts.get(id) ?? 0;
  if ((streamCounts.get(id) ?? 0) !== n)
    fail(`channel ${ch.topic}: ${n} messages through the index, ${streamCounts.get(id) ?? 0} streamed`);
  channels.push({
    id,
    topic: ch.topic,
    message_encoding: ch.messageEncoding,
    schema_name: schema ? schema.name : null,
    schema_encoding: schema ? schema.encoding : null,
    messages: n,
    statistics_count: stats ? Number(stats.channelMessageCounts.get(id) ?? 0n) : null,
  });
}
const metadata = [];
for (const idx of reader.metadataIndexes) metadata.push(idx.name);
console.log(
  JSON.stringify({
    library: reader.header.library,
    channels,
    message_count: streamed,
    statistics_message_count: stats ? Number(stats.messageCount) : null,
    chunk_count: reader.chunkIndexes.length,
    metadata,
    log_time_ordered: ordered,
    first_publish_ns: firstPublish,
  }),
);
