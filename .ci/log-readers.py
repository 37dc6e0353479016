"""Decodes every message of an octohil log with the python mcap reader and
mcap-protobuf-support, from the descriptors in the file, and checks it
against the run's JSON: one message a cycle on each per-cycle channel, the
one-off messages once, every message and every chunk's index inside the
run's span.

Usage: python log-readers.py LOG.mcap RUN.json"""
import collections
import json
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

log, report = sys.argv[1], json.load(open(sys.argv[2]))
cycles = report["cycles"]
per_cycle = ["/octohil/cycle", "/tf"] + (["/octohil/timing"] if "timing" in report else [])
counts = collections.Counter()
times = collections.defaultdict(list)
problems = []
with open(log, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        if channel.message_encoding != "protobuf":
            problems.append(f"{channel.topic}: encoded as {channel.message_encoding}")
        counts[channel.topic] += 1
        times[channel.topic].append((message.log_time, message.publish_time))
        if channel.topic == "/octohil/cycle" and decoded.cycle != message.sequence:
            problems.append(f"cycle {decoded.cycle} in message {message.sequence}")
        if channel.topic == "/tf" and [t.child_frame_id for t in decoded.transforms] != ["body", "desired", "vehicle"]:
            problems.append(f"/tf {message.sequence}: {len(decoded.transforms)} transforms")
        if channel.topic == "/octohil/cycle" and len(decoded.measured.position) != 3:
            problems.append(f"cycle {message.sequence}: no measured state")
for topic in per_cycle:
    if counts[topic] != cycles:
        problems.append(f"{topic}: {counts[topic]} messages for {cycles} cycles")
for topic in ["/octohil/run", "/octorotor"]:
    if counts[topic] != 1:
        problems.append(f"{topic}: {counts[topic]} messages")
releases = [t for t, _ in times["/octohil/cycle"]]
first, last = min(releases), max(releases)
last_publish = max(p for _, p in times["/octohil/cycle"])
for topic, ts in times.items():
    for t, p in ts:
        if not (first <= t <= last and first <= p <= last_publish):
            problems.append(f"{topic}: a message at {t} (published {p}) outside [{first}, {last}]")
            break
# A viewer sizes its timeline from the summary: every chunk's index too.
with open(log, "rb") as f:
    summary = make_reader(f).get_summary()
for c in summary.chunk_indexes:
    if not (first <= c.message_start_time <= c.message_end_time <= last):
        problems.append(f"a chunk indexed at [{c.message_start_time}, {c.message_end_time}]")
        break
print(json.dumps({"log": log, "counts": counts, "chunks": len(summary.chunk_indexes), "problems": problems}))
sys.exit(1 if problems else 0)
