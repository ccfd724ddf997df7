"""rclpy side of the diagnostics test: the official Python client, from the same ROS prefix,
subscribes to /diagnostics (diagnostic_msgs/DiagnosticArray) and prints every status whose name
starts with one of PREFIXES as one JSON line, as it arrives, until TIMEOUT_S.
Usage: echo_diagnostics.py TIMEOUT_S PREFIX..."""
import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def main() -> int:
    timeout, prefixes = float(sys.argv[1]), tuple(sys.argv[2:])
    rclpy.init()
    node = rclpy.create_node("arlight_diagnostics_echo")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=50,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )

    def on_array(m):
        for s in m.status:
            if s.name.startswith(prefixes):
                line = {
                    "name": s.name,
                    # A msg `byte` is a one-byte bytes object in rclpy.
                    "level": ord(s.level),
                    "message": s.message,
                    "hardware_id": s.hardware_id,
                    "values": {kv.key: kv.value for kv in s.values},
                }
                print(json.dumps(line), flush=True)

    node.create_subscription(DiagnosticArray, "/diagnostics", on_array, qos)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
