"""A consumer of arlight's light estimate in Python (rclpy): a white-balance hint for a camera
driver. Subscribes to `illumination/light` (arlight_msgs/LightEstimate) and, for each VALID
estimate, publishes on `light_hints/white_balance` (geometry_msgs/Vector3Stamped) the R, G, B
gains that make the dominant light's colour (`intensity_rgb`) grey, green = 1 as cameras keep
it. Estimates that are not yet valid or came while tracking was lost are skipped.
Run it beside the graph: .ros/venv/bin/python examples/white_balance_hint.py --ros-args -r __ns:=/robot1"""
import sys

import rclpy
from arlight_msgs.msg import LightEstimate
from geometry_msgs.msg import Vector3Stamped


def main() -> int:
    rclpy.init(args=sys.argv)
    node = rclpy.create_node("white_balance_hint")
    hint = node.create_publisher(Vector3Stamped, "light_hints/white_balance", 10)

    def on_light(m: LightEstimate) -> None:
        # Python floats: rclpy keeps a numpy float32 set on a float64 field and publishes it garbled.
        r, g, b = (float(c) for c in m.intensity_rgb)
        if m.validity != LightEstimate.VALID or min(r, g, b) <= 0.0:
            return
        out = Vector3Stamped()
        out.header = m.header
        out.vector.x, out.vector.y, out.vector.z = g / r, 1.0, g / b
        hint.publish(out)

    node.create_subscription(LightEstimate, "illumination/light", on_light, 10)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
