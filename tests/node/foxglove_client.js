// A Foxglove WebSocket client written elsewhere (@foxglove/ws-protocol over the `ws` package),
// as Foxglove itself connects: it takes the server's advertisements, subscribes to the
// topics named, decodes each message with the schema that came with its channel (CDR through
// @foxglove/omgidl-serialization with the advertised OMG IDL; JSON as JSON), and prints one
// JSON object per topic: how many arrived, the first and last decoded, and their bytes (hex).
//   node foxglove_client.js URL SECONDS TOPIC[,TOPIC...] [--unsubscribe-after N]
// SECONDS count from the first message received (a flight may take a while to start: a
// sanitized build trains its model ten times slower), at most 150 s in all.
// With --unsubscribe-after N it unsubscribes from each topic after N messages, then asks for
// parameters (which this server does not offer: it answers with a status, in order after
// the unsubscribe), and counts what arrives on that subscription after that answer
// ("after_unsubscribe", which must stay 0).
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const { plain } = require("./plain");

const [url, seconds, topicList, flag, flagValue] = process.argv.slice(2);
const wanted = new Set(topicList.split(","));
const unsubscribeAfter = flag === "--unsubscribe-after" ? Number(flagValue) : Infinity;


const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const bySubscription = new Map();
const result = { server: null, advertised: {}, topics: {}, status: [] };

client.on("serverInfo", (info) => (result.server = info.name));
client.on("status", (s) => {
  result.status.push(s.message);
  // The answer to the getParameters sent right after an unsubscribe: from here on, nothing
  // may arrive on that subscription.
  if (s.message.includes("getParameters")) {
    for (const sub of bySubscription.values()) if (sub.subscribed === "leaving") sub.subscribed = false;
  }
});
client.on("advertise", (channels) => {
  for (const ch of channels) {
    result.advertised[ch.topic] = { encoding: ch.encoding, schemaName: ch.schemaName, schemaEncoding: ch.schemaEncoding };
    if (!wanted.has(ch.topic)) continue;
    let decode;
    if (ch.encoding === "cdr" && ch.schemaEncoding === "omgidl") {
      const reader = new MessageReader(ch.schemaName, parseIDL(ch.schema));
      decode = (bytes) => plain(reader.readMessage(bytes));
    } else if (ch.encoding === "json") {
      decode = (bytes) => JSON.parse(Buffer.from(bytes).toString("utf8"));
    } else {
      throw new Error(`cannot decode ${ch.topic}: ${ch.encoding}/${ch.schemaEncoding}`);
    }
    const id = client.subscribe(ch.id);
    bySubscription.set(id, { topic: ch.topic, decode, subscribed: true });
    result.topics[ch.topic] = { count: 0, after_unsubscribe: 0 };
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const sub = bySubscription.get(subscriptionId);
  const t = result.topics[sub.topic];
  if (!sub.subscribed) {
    t.after_unsubscribe += 1;
    return;
  }
  // Decoding is left for the first and the last, so the client keeps up with any rate.
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  if (t.count === 0) {
    t.first = sub.decode(bytes);
    t.first_hex = Buffer.from(bytes).toString("hex");  // the message's bytes as they came
  }
  sub.lastBytes = bytes.slice();
  t.last_timestamp_ns = Number(timestamp);
  t.count += 1;
  if (t.count >= unsubscribeAfter && sub.subscribed === true) {
    client.unsubscribe(subscriptionId);
    client.getParameters([]);  // frames sent before the unsubscribe was read may still come, up to its answer
    sub.subscribed = "leaving";
  }
});
client.on("error", (e) => {
  process.stderr.write(`foxglove_client: ${e.message || e}\n`);
  process.exit(1);
});
client.on("close", () => {
  result.closed = true;
});
function finish() {
  for (const sub of bySubscription.values()) {
    if (sub.lastBytes) {
      result.topics[sub.topic].last = sub.decode(sub.lastBytes);
      result.topics[sub.topic].last_hex = Buffer.from(sub.lastBytes).toString("hex");
    }
  }
  process.stdout.write(JSON.stringify(result) + "\n");
  client.close();
  process.exit(0);
}
let started = false;
client.on("message", () => {
  if (started) return;
  started = true;
  setTimeout(finish, Number(seconds) * 1000);
});
setTimeout(finish, 150000);
