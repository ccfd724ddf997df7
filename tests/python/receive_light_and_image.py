"""rclpy side of the interop test: the official Python client, from the same ROS prefix, receives
an arlight_msgs/LightEstimate and a sensor_msgs/Image published by an r2r node and prints what it
got as one JSON line. Usage: receive_light_and_image.py LIGHT_TOPIC IMAGE_TOPIC TIMEOUT_S"""
import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from arlight_msgs.msg import LightEstimate
from sensor_msgs.msg import Image


def main() -> int:
    light_topic, image_topic, timeout = sys.argv[1], sys.argv[2], float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("arlight_rclpy_receiver")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=5,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    got = {}

    def on_light(m):
        got["light"] = {
            "frame_id": m.header.frame_id,
            "sec": m.header.stamp.sec,
            "nanosec": m.header.stamp.nanosec,
            "sh_bands": m.sh_bands,
            "sh": [float(x) for x in m.sh_coefficients],
            "ambient": [float(x) for x in m.ambient_sh_rgb],
            "ambient_sh": [float(x) for x in m.ambient_sh_coefficients],
            "intensity_rgb": [float(x) for x in m.intensity_rgb],
            "dir": [m.dominant_direction.x, m.dominant_direction.y, m.dominant_direction.z],
            "confidence": m.confidence,
            "validity": m.validity,
            "lost_tracking_code": type(m).LOST_TRACKING,
            "samples": m.sample_count,
        }

    def on_image(m):
        data = bytes(m.data)
        got["image"] = {
            "width": m.width,
            "height": m.height,
            "encoding": m.encoding,
            "step": m.step,
            "len": len(data),
            "first_pixels": list(data[:9]),
            "checksum": sum(data) % 1000003,
        }

    node.create_subscription(LightEstimate, light_topic, on_light, qos)
    node.create_subscription(Image, image_topic, on_image, qos)
    deadline = time.monotonic() + timeout
    while len(got) < 2 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(got), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if len(got) == 2 else 1


if __name__ == "__main__":
    sys.exit(main())
