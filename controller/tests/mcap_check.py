"""Reads a vpt recording's run.mcap with the Python mcap package (an independent reader).

Prints, per channel, its topic, schema name and message count (sorted by topic), then how many
images decode as PNG and their size. Used by controller/tests/record.rs.
"""
import json
import struct
import sys
import base64

from mcap.reader import make_reader

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    counts = summary.statistics.channel_message_counts
    for cid, channel in sorted(summary.channels.items(), key=lambda kv: kv[1].topic):
        print(channel.topic, summary.schemas[channel.schema_id].name, counts[cid])
    images, sizes = 0, set()
    for _schema, channel, message in reader.iter_messages(topics=["/camera/image"]):
        value = json.loads(message.data)
        png = base64.b64decode(value["data"])
        assert png[:8] == b"\x89PNG\r\n\x1a\n", "a PNG"
        width, height = struct.unpack(">II", png[16:24])
        images += 1
        sizes.add(f"{width}x{height}")
    print("images", images, "png", ",".join(sorted(sizes)))
