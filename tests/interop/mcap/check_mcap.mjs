// Reads the files mcap_sample_writer wrote with the reference TypeScript reader (@mcap/core) and
// compares them with expected.json: header, every schema and channel, the message count and every
// message (payload bytes, log and publish time, sequence, channel). Files with a summary are read
// twice: with McapIndexedReader (footer, summary, chunk indexes: the seeking path) and with
// McapStreamReader (front to back); files without one only with McapStreamReader.
//
// expected.json's top level holds what every file has (mcap_sample_writer OUT_DIR: the samples
// share header, schemas, channels and messages); a file's entry overrides any of them
// (mcap_sample_writer --describe: recordings, each as pfsd::mcap::Reader read it, with its
// statistics and chunk indexes, checked field for field when present). A file marked "truncated"
// (a killed recorder) must be refused by McapIndexedReader (no footer) and read by
// McapStreamReader up to where it ends, yielding exactly the messages pfsd's reader read.
//
// Usage: node check_mcap.mjs DIR      (exits 0 when every check passes, 1 otherwise)
import { crc32 } from "@foxglove/crc";
import * as zstd from "@foxglove/wasm-zstd";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { readFile } from "node:fs/promises";
import path from "node:path";

const dir = process.argv[2];
const expected = JSON.parse(await readFile(path.join(dir, "expected.json"), "utf8"));
await zstd.isLoaded;
const decompressHandlers = {
  zstd: (buffer, size) => new Uint8Array(zstd.decompress(buffer, Number(size))),
};

let failures = 0;
function check(ok, what) {
  if (!ok) {
    failures += 1;
    console.error(`FAIL ${what}`);
  }
}
const text = (bytes) => Buffer.from(bytes).toString("utf8");
const hex = (bytes) => Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).toString("hex");

// Log times are not unique in a recording (several DDS readers, one clock): a log-time reader
// must yield them in non-decreasing order, and equal times in any order.
const cmpBig = (a, b) => (a < b ? -1 : a > b ? 1 : 0);
function byLogTimeThenId(messages) {
  return [...messages].sort(
    (a, b) =>
      cmpBig(BigInt(a.logTime), BigInt(b.logTime)) ||
      a.channelId - b.channelId ||
      a.sequence - b.sequence,
  );
}
function checkLogTimeOrder(where, got, want) {
  let unordered = 0;
  for (let i = 1; i < got.length; ++i) if (got[i].logTime < got[i - 1].logTime) unordered += 1;
  check(unordered === 0, `${where}: ${unordered} messages before one with a later log time`);
  checkMessages(where, byLogTimeThenId(got), byLogTimeThenId(want));
}

// Every field of `want` (strings for 64-bit values, objects for maps) against @mcap/core's record.
function checkFields(where, got, want) {
  for (const [key, w] of Object.entries(want)) {
    let g = got?.[key];
    if (g instanceof Map) g = Object.fromEntries([...g].map(([k, v]) => [String(k), String(v)]));
    const same = typeof w === "object" ? JSON.stringify(g) === JSON.stringify(w) : String(g) === String(w);
    check(same, `${where}: ${key} ${typeof g === "object" ? JSON.stringify(g) : g}, expected ${typeof w === "object" ? JSON.stringify(w) : w}`);
  }
}

function checkSchemasAndChannels(where, want, schemasById, channelsById) {
  check(schemasById.size === want.schemas.length, `${where}: ${schemasById.size} schemas`);
  for (const s of want.schemas) {
    const got = schemasById.get(s.id);
    check(got !== undefined, `${where}: schema ${s.id} missing`);
    if (!got) continue;
    check(got.name === s.name, `${where}: schema ${s.id} name ${got.name}`);
    check(got.encoding === s.encoding, `${where}: schema ${s.id} encoding ${got.encoding}`);
    if (s.dataHex !== undefined) check(hex(got.data) === s.dataHex, `${where}: schema ${s.id} data`);
    else check(text(got.data) === s.data, `${where}: schema ${s.id} data`);
  }
  check(channelsById.size === want.channels.length, `${where}: ${channelsById.size} channels`);
  for (const c of want.channels) {
    const got = channelsById.get(c.id);
    check(got !== undefined, `${where}: channel ${c.id} missing`);
    if (!got) continue;
    check(got.topic === c.topic, `${where}: channel ${c.id} topic ${got.topic}`);
    check(got.schemaId === c.schemaId, `${where}: channel ${c.id} schema ${got.schemaId}`);
    check(got.messageEncoding === c.messageEncoding, `${where}: channel ${c.id} encoding`);
    const metadata = Object.fromEntries(got.metadata);
    check(JSON.stringify(metadata) === JSON.stringify(c.metadata), `${where}: channel ${c.id} metadata`);
  }
}

function checkMessages(where, got, want) {
  check(got.length === want.length, `${where}: ${got.length} messages, expected ${want.length}`);
  let bad = 0;
  for (let i = 0; i < Math.min(got.length, want.length); ++i) {
    const g = got[i];
    const w = want[i];
    const same =
      g.channelId === w.channelId &&
      g.sequence === w.sequence &&
      g.logTime === BigInt(w.logTime) &&
      g.publishTime === BigInt(w.publishTime) &&
      hex(g.data) === w.data;
    if (!same && bad++ < 5) {
      check(false, `${where}: message ${i} differs (channel ${g.channelId}, log time ${g.logTime})`);
    }
  }
  if (bad > 5) check(false, `${where}: ${bad} messages differ in all`);
}

const shared = {
  profile: expected.profile,
  library: expected.library,
  schemas: expected.schemas,
  channels: expected.channels,
  messages: expected.messages,
};

for (const file of expected.files) {
  const exp = { ...shared, ...file };
  const bytes = new Uint8Array(await readFile(path.join(dir, file.name)));
  const byLogTime = byLogTimeThenId(exp.messages);
  let messagesRead = 0;
  check(exp.messages.length > 0, `${file.name}: expected.json lists no messages`);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };

  if (file.truncated) {
    // No footer: the indexed reader has nothing to start from and must say so.
    const where = `${file.name} (McapIndexedReader, truncated file)`;
    let refused = false;
    try {
      await McapIndexedReader.Initialize({ readable, decompressHandlers });
    } catch (e) {
      refused = true;
      console.log(`${file.name}: McapIndexedReader refuses it as expected: ${e.message}`);
    }
    check(refused, `${where}: read a file without a footer`);
  }

  if (file.summary) {
    const where = `${file.name} (McapIndexedReader)`;
    try {
      const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
      check(reader.header.profile === exp.profile, `${where}: profile ${reader.header.profile}`);
      check(reader.header.library === exp.library, `${where}: library ${reader.header.library}`);
      checkSchemasAndChannels(where, exp, reader.schemasById, reader.channelsById);
      const stats = reader.statistics;
      check(stats !== undefined, `${where}: no statistics`);
      if (stats) {
        check(stats.messageCount === BigInt(exp.messages.length), `${where}: statistics count`);
        check(stats.chunkCount === reader.chunkIndexes.length, `${where}: statistics chunk count`);
        check(stats.messageStartTime === BigInt(byLogTime[0].logTime), `${where}: start time`);
        check(stats.messageEndTime === BigInt(byLogTime.at(-1).logTime), `${where}: end time`);
        if (exp.statistics) checkFields(`${where} statistics`, stats, exp.statistics);
      }
      if (exp.chunkIndexes) {
        // As pfsd's reader read them from the summary.
        check(reader.chunkIndexes.length === exp.chunkIndexes.length,
              `${where}: ${reader.chunkIndexes.length} chunk indexes, expected ${exp.chunkIndexes.length}`);
        const sorted = [...reader.chunkIndexes].sort((a, b) => cmpBig(a.chunkStartOffset, b.chunkStartOffset));
        exp.chunkIndexes.forEach((want, i) => checkFields(`${where} chunk index ${i}`, sorted[i], want));
      } else {
        for (const ci of reader.chunkIndexes) {
          check(ci.compression === file.compression, `${where}: chunk compression "${ci.compression}"`);
        }
      }
      // The DataEnd record's CRC of the data section, recomputed here.
      if (reader.dataSectionCrc !== undefined) {
        const dataEndOffset = Number(reader.dataEndOffset);
        check(crc32(bytes.subarray(0, dataEndOffset)) === reader.dataSectionCrc, `${where}: data section CRC`);
      } else {
        check(false, `${where}: no data section CRC`);
      }
      // readMessages() seeks chunk by chunk through the indexes and yields in log-time order.
      const got = [];
      for await (const m of reader.readMessages({ validateCrcs: true })) got.push(m);
      checkLogTimeOrder(where, got, byLogTime);
      // One topic at a time, through the per-channel message indexes.
      for (const topic of new Set(exp.channels.map((c) => c.topic))) {
        const ids = new Set(exp.channels.filter((c) => c.topic === topic).map((c) => c.id));
        const one = [];
        for await (const m of reader.readMessages({ topics: [topic] })) one.push(m);
        checkLogTimeOrder(`${where} ${topic}`, one, byLogTime.filter((m) => ids.has(m.channelId)));
      }
      messagesRead += got.length;
    } catch (e) {
      check(false, `${where}: ${e.message}`);
    }
  }

  {
    const where = `${file.name} (McapStreamReader)`;
    try {
      const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
      // Fed in pieces of odd size, as a stream would arrive.
      for (let at = 0; at < bytes.length; at += 65521) reader.append(bytes.subarray(at, at + 65521));
      const schemas = new Map();
      const channels = new Map();
      const got = [];
      let header;
      let footer;
      let record;
      while ((record = reader.nextRecord())) {
        if (record.type === "Header") header = record;
        if (record.type === "Schema" && !schemas.has(record.id)) schemas.set(record.id, record);
        if (record.type === "Channel" && !channels.has(record.id)) channels.set(record.id, record);
        if (record.type === "Message") got.push(record);
        if (record.type === "Footer") footer = record;
      }
      if (file.truncated) {
        // Up to the last complete record: the rest is waiting for bytes that never come.
        check(!reader.done(), `${where}: a truncated file read as complete`);
        check(footer === undefined, `${where}: a footer in a truncated file`);
      } else {
        check(reader.done(), `${where}: reader not done at the end of the file`);
        check(footer !== undefined, `${where}: no footer`);
      }
      check(header?.profile === exp.profile, `${where}: profile ${header?.profile}`);
      check(header?.library === exp.library, `${where}: library ${header?.library}`);
      checkSchemasAndChannels(where, exp, schemas, channels);
      checkMessages(where, got, exp.messages);  // file order
      messagesRead += got.length;
    } catch (e) {
      check(false, `${where}: ${e.message}`);
    }
  }
  console.log(`${file.name}: ${bytes.length} bytes, ${messagesRead} messages read`);
}

if (failures > 0) {
  console.error(`${failures} check(s) failed`);
  process.exit(1);
}
console.log(`all checks passed (@mcap/core ${JSON.parse(await readFile(new URL("./node_modules/@mcap/core/package.json", import.meta.url), "utf8").catch(() => "{}")).version ?? "?"})`);
