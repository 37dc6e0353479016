// The live view against the Foxglove WebSocket protocol's own client
// library (@foxglove/ws-protocol's FoxgloveClient, the protocol's reference
// TypeScript implementation), offering only foxglove.websocket.v1. It
// subscribes to every channel as it is advertised, reads to the server's
// close, and exits non-zero with a reason if anything a viewer relies on is
// missing or malformed. Each payload is decoded as a viewer decodes it: with
// protobufjs, from the FileDescriptorSet its channel advertised (base64).
// Usage: node foxglove-client.js ws://HOST:PORT
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const ws = new WebSocket(process.argv[2], [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const problems = [];
const topicOf = new Map();
const counts = {};
const lastCycle = {};
let serverInfo = null;
const typeOf = new Map();

client.on("serverInfo", (info) => { serverInfo = info; });
client.on("error", (e) => problems.push(`client error: ${e}`));
client.on("status", (s) => problems.push(`status from the server: ${JSON.stringify(s)}`));
client.on("advertise", (channels) => {
  for (const c of channels) {
    if (c.encoding !== "protobuf" || c.schemaEncoding !== "protobuf" || !c.schema) {
      problems.push(`channel ${c.topic}: ${JSON.stringify(c).slice(0, 200)}`);
      continue;
    }
    try {
      const set = descriptor.FileDescriptorSet.decode(Buffer.from(c.schema, "base64"));
      typeOf.set(c.topic, protobuf.Root.fromDescriptor(set).lookupType(c.schemaName));
    } catch (e) {
      problems.push(`channel ${c.topic}: its schema does not define ${c.schemaName}: ${e}`);
      continue;
    }
    topicOf.set(client.subscribe(c.id), c.topic);
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const topic = topicOf.get(subscriptionId);
  if (topic === undefined) {
    problems.push(`a message for subscription ${subscriptionId}, never made`);
    return;
  }
  counts[topic] = (counts[topic] || 0) + 1;
  let payload;
  try {
    const type = typeOf.get(topic);
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    payload = type.toObject(type.decode(bytes), { longs: Number });
  } catch (e) {
    problems.push(`${topic}: a payload that does not decode: ${e}`);
    return;
  }
  if (typeof payload.cycle === "number") {
    if (lastCycle[topic] !== undefined && payload.cycle <= lastCycle[topic]) {
      problems.push(`${topic}: cycle ${payload.cycle} after ${lastCycle[topic]}`);
    }
    lastCycle[topic] = payload.cycle;
  }
});
client.on("close", () => {
  if (ws.protocol !== "foxglove.websocket.v1") problems.push(`subprotocol ${ws.protocol}`);
  if (!serverInfo || serverInfo.name !== "octohil") problems.push(`server info ${JSON.stringify(serverInfo)}`);
  for (const t of ["/octohil/run", "/octorotor"]) {
    if (counts[t] !== 1) problems.push(`${t}: ${counts[t] || 0} messages, not the one kept for a late joiner`);
  }
  for (const t of ["/octohil/cycle", "/tf"]) {
    if (!(counts[t] > 100)) problems.push(`${t}: ${counts[t] || 0} messages`);
  }
  console.log(JSON.stringify({ subprotocol: ws.protocol, counts, problems }));
  process.exit(problems.length === 0 ? 0 : 1);
});
setTimeout(() => { problems.push("no close from the server within 60 s"); client.close(); }, 60000);
