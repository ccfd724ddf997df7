"""Writes a rosbag2 bag with the `rosbags` package (a writer nobody here wrote), so the test can
check that `arlight bag info` and `arlight replay` read what other tools write: N std_msgs/String
messages "hello I" on TOPIC, 50 ms apart, in an MCAP bag of metadata version VERSION (8 or 9).
Usage: write_bag.py BAG_DIR TOPIC N VERSION"""
import sys

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def main() -> int:
    bag, topic, n, version = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    store = get_typestore(Stores.ROS2_JAZZY)
    String = store.types["std_msgs/msg/String"]
    with Writer(bag, version=version, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(topic, "std_msgs/msg/String", typestore=store)
        for i in range(n):
            data = store.serialize_cdr(String(data=f"hello {i}"), "std_msgs/msg/String")
            w.write(conn, 1_700_000_000_000_000_000 + i * 50_000_000, data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
