// Decode every message of an MCAP file with Foxglove's own readers: @mcap/core's stream reader
// (chunks, CRCs validated, decompressed by @mcap/support's handlers), each schema parsed as
// ROS 2 by @foxglove/rosmsg and each message read by @foxglove/rosmsg2-serialization.
// Prints one JSON line: the messages per schema, the failures (at most 5), the channels without
// offered_qos_profiles; exits 1 if any message failed or the file did not end cleanly.
// Run: node tests/node/decode_mcap.mjs run.mcap
import { readFileSync } from "node:fs";
import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const file = process.argv[2];
const reader = new McapStreamReader({ decompressHandlers: await loadDecompressHandlers(), validateCrcs: true });
reader.append(new Uint8Array(readFileSync(file)));
const schemas = new Map();
const channels = new Map();
const readers = new Map();
const counts = {};
const failures = [];
const noQos = [];
let ended = false;
for (let record; (record = reader.nextRecord()); ) {
  if (record.type === "Schema") {
    schemas.set(record.id, record);
  } else if (record.type === "Channel") {
    channels.set(record.id, record);
    if (!record.metadata.has("offered_qos_profiles")) noQos.push(record.topic);
  } else if (record.type === "Message") {
    const channel = channels.get(record.channelId);
    const schema = schemas.get(channel.schemaId);
    try {
      if (!readers.has(schema.id)) {
        const text = new TextDecoder().decode(schema.data);
        readers.set(schema.id, new MessageReader(parse(text, { ros2: true })));
      }
      readers.get(schema.id).readMessage(record.data);
      counts[schema.name] = (counts[schema.name] ?? 0) + 1;
    } catch (err) {
      if (failures.length < 5) failures.push(`${channel.topic} (${schema.name}): ${err}`);
      else failures.push("...");
    }
  } else if (record.type === "Footer") {
    ended = true;
  }
}
console.log(JSON.stringify({ counts, failures, noQos, ended, done: reader.done() }));
process.exit(failures.length === 0 && ended ? 0 : 1);
