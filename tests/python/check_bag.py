"""Opens a bag written by `arlight record` with two readers nobody here wrote, the `rosbags`
package (metadata.yaml + its own MCAP parser, messages decoded by its Jazzy type store) and the
`mcap` package (messages decoded by `mcap_ros2` from the schema text in the file alone), and
prints one JSON line with what each sees: topics, types, counts, and for sensor_msgs/Image
messages their stamps, sizes and pixel checksums (and arlight_msgs/LightEstimate's sample
counts, decoded by mcap_ros2 from our schema text).
Usage: check_bag.py BAG_DIR"""
import json
import sys
from pathlib import Path

import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore


def image_summary(m):
    data = bytes(m.data)
    return {
        "sec": m.header.stamp.sec,
        "nanosec": m.header.stamp.nanosec,
        "frame_id": m.header.frame_id,
        "width": m.width,
        "height": m.height,
        "encoding": m.encoding,
        "step": m.step,
        "len": len(data),
        "first": list(data[:9]),
        "checksum": sum(data) % 1000003,
    }


def with_rosbags(bag):
    store = get_typestore(Stores.ROS2_JAZZY)
    out = {"topics": {}, "images": [], "qos": {}}
    with Reader(bag) as reader:
        out["message_count"] = reader.message_count
        out["duration"] = reader.duration
        for c in reader.connections:
            out["topics"][c.topic] = {"type": c.msgtype, "count": c.msgcount}
            out["qos"][c.topic] = [
                {"reliability": str(q.reliability), "durability": str(q.durability),
                 "history": str(q.history), "depth": q.depth}
                for q in c.ext.offered_qos_profiles
            ]
        seen = {}
        for c, _t, raw in reader.messages():
            seen[c.topic] = seen.get(c.topic, 0) + 1
            if c.msgtype == "sensor_msgs/msg/Image":
                out["images"].append(image_summary(store.deserialize_cdr(raw, c.msgtype)))
        out["read"] = seen
    return out


def with_mcap(bag):
    meta = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())
    files = meta["rosbag2_bagfile_information"]["relative_file_paths"]
    out = {"topics": {}, "images": [], "files": len(files), "schemas": {}, "light_samples": []}
    for name in files:
        with open(Path(bag) / name, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            header = reader.get_header()
            out["profile"] = header.profile
            summary = reader.get_summary()
            for cid, ch in summary.channels.items():
                schema = summary.schemas[ch.schema_id]
                t = out["topics"].setdefault(ch.topic, {"type": schema.name, "count": 0})
                t["count"] += summary.statistics.channel_message_counts.get(cid, 0)
                out["schemas"][schema.name] = {
                    "encoding": schema.encoding,
                    "message_encoding": ch.message_encoding,
                    "has_qos": "offered_qos_profiles" in ch.metadata,
                }
            out["chunks"] = out.get("chunks", 0) + len(summary.chunk_indexes)
            out["compression"] = sorted({c.compression for c in summary.chunk_indexes})
            for schema, _ch, _msg, decoded in reader.iter_decoded_messages():
                if schema.name == "sensor_msgs/msg/Image":
                    out["images"].append(image_summary(decoded))
                elif schema.name == "arlight_msgs/msg/LightEstimate":
                    out["light_samples"].append(decoded.sample_count)
    return out


def main() -> int:
    bag = sys.argv[1]
    print(json.dumps({"rosbags": with_rosbags(bag), "mcap": with_mcap(bag)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
