// Reads the files mcap_sample_writer wrote with the reference TypeScript reader (@mcap/core) and
// compares them with expected.json: header, every schema and channel, the message count and every
// message (payload bytes, log and publish time, sequence, channel). Files with a summary are read
// twice: with McapIndexedReader (footer, summary, chunk indexes: the seeking path) and with
// McapStreamReader (front to back); files without one only with McapStreamReader.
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

function checkSchemasAndChannels(where, schemasById, channelsById) {
  check(schemasById.size === expected.schemas.length, `${where}: ${schemasById.size} schemas`);
  for (const s of expected.schemas) {
    const got = schemasById.get(s.id);
    check(got !== undefined, `${where}: schema ${s.id} missing`);
    if (!got) continue;
    check(got.name === s.name, `${where}: schema ${s.id} name ${got.name}`);
    check(got.encoding === s.encoding, `${where}: schema ${s.id} encoding ${got.encoding}`);
    check(text(got.data) === s.data, `${where}: schema ${s.id} data`);
  }
  check(channelsById.size === expected.channels.length, `${where}: ${channelsById.size} channels`);
  for (const c of expected.channels) {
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

const byLogTime = [...expected.messages].sort((a, b) =>
  BigInt(a.logTime) < BigInt(b.logTime) ? -1 : BigInt(a.logTime) > BigInt(b.logTime) ? 1 : 0,
);

for (const file of expected.files) {
  const bytes = new Uint8Array(await readFile(path.join(dir, file.name)));
  let messagesRead = 0;

  if (file.summary) {
    const where = `${file.name} (McapIndexedReader)`;
    const readable = {
      size: async () => BigInt(bytes.length),
      read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
    };
    try {
      const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
      check(reader.header.profile === expected.profile, `${where}: profile ${reader.header.profile}`);
      check(reader.header.library === expected.library, `${where}: library ${reader.header.library}`);
      checkSchemasAndChannels(where, reader.schemasById, reader.channelsById);
      const stats = reader.statistics;
      check(stats !== undefined, `${where}: no statistics`);
      if (stats) {
        check(stats.messageCount === BigInt(expected.messages.length), `${where}: statistics count`);
        check(stats.chunkCount === reader.chunkIndexes.length, `${where}: statistics chunk count`);
        check(stats.messageStartTime === BigInt(byLogTime[0].logTime), `${where}: start time`);
        check(stats.messageEndTime === BigInt(byLogTime.at(-1).logTime), `${where}: end time`);
      }
      for (const ci of reader.chunkIndexes) {
        check(ci.compression === file.compression, `${where}: chunk compression "${ci.compression}"`);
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
      checkMessages(where, got, byLogTime);
      // One topic only, through the per-channel message indexes.
      const status = [];
      for await (const m of reader.readMessages({ topics: ["/pfs/status"] })) status.push(m);
      checkMessages(`${where} /pfs/status`, status, byLogTime.filter((m) => m.channelId === 2));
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
      check(reader.done(), `${where}: reader not done at the end of the file`);
      check(footer !== undefined, `${where}: no footer`);
      check(header?.profile === expected.profile, `${where}: profile ${header?.profile}`);
      check(header?.library === expected.library, `${where}: library ${header?.library}`);
      checkSchemasAndChannels(where, schemas, channels);
      checkMessages(where, got, expected.messages);  // file order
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
