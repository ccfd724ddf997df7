"""rclpy side of the light-outputs test: the official Python client, from the same ROS prefix,
prints every message of the illumination node's outputs in namespace NS as one JSON line tagged
with its topic: the LightEstimate, the RViz Marker, the Illuminance, and the /tf transforms whose
child is CAMERA_FRAME (fusion's pose) or whose parent is CAMERA_FRAME (light_dominant).
Usage: echo_light_outputs.py TIMEOUT_S NS CAMERA_FRAME"""
import sys

from arlight_msgs.msg import LightEstimate
from rclpy_echo import echo
from sensor_msgs.msg import Illuminance
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker


def stamp(h):
    return {"frame_id": h.frame_id, "sec": h.stamp.sec, "nanosec": h.stamp.nanosec}


def xyz(v):
    return [v.x, v.y, v.z]


def main() -> int:
    timeout, ns, camera = float(sys.argv[1]), sys.argv[2], sys.argv[3]

    def light(m):
        return [{
            "topic": "light",
            **stamp(m.header),
            "camera_frame_id": m.camera_frame_id,
            "dir": xyz(m.dominant_direction),
            "dir_camera": xyz(m.dominant_direction_camera),
            "confidence": m.confidence,
        }]

    def marker(m):
        return [{
            "topic": "marker",
            **stamp(m.header),
            "ns": m.ns,
            "id": m.id,
            "type": m.type,
            "action": m.action,
            "points": [xyz(p) for p in m.points],
            "color": [m.color.r, m.color.g, m.color.b, m.color.a],
        }]

    def illuminance(m):
        return [{
            "topic": "illuminance",
            **stamp(m.header),
            "value": m.illuminance,
            "variance": m.variance,
        }]

    def tf(m):
        return [
            {
                "topic": "tf",
                **stamp(t.header),
                "child": t.child_frame_id,
                "translation": xyz(t.transform.translation),
                "rotation": [*xyz(t.transform.rotation), t.transform.rotation.w],
            }
            for t in m.transforms
            if camera in (t.child_frame_id, t.header.frame_id)
        ]

    return echo(
        "arlight_light_outputs_echo",
        [
            (LightEstimate, f"/{ns}/illumination/light", light),
            (Marker, f"/{ns}/illumination/marker", marker),
            (Illuminance, f"/{ns}/illumination/illuminance", illuminance),
            (TFMessage, "/tf", tf),
        ],
        timeout,
    )


if __name__ == "__main__":
    sys.exit(main())
