"""rclpy side of the compressed-input test: publishes a camera as a robot's bag carries it, the
images encoded by Pillow (not by arlight): colour on `camera/color/image_raw/compressed` (JPEG,
image_transport's `compressed` format string), depth on `camera/depth/image/compressedDepth`
(16UC1 millimetres in a 16-bit PNG behind compressedDepth's 12-byte header) and both
camera_info topics, FRAMES frames at RATE Hz in namespace NS. The scene: a wall at WALL_MM with
a box at BOX_MM in the middle. The first frame waits until WAIT nodes listen to the depth.
Usage: publish_compressed.py NS FRAMES RATE WAIT"""
import io
import struct
import sys
import time

import numpy as np
import rclpy
from PIL import Image
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, CompressedImage

W, H, F = 640, 480, 525.0
WALL_MM, BOX_MM = 1500, 1200


def frames():
    depth = np.full((H, W), WALL_MM, dtype=np.uint16)
    depth[160:320, 240:400] = BOX_MM
    depth[:8, :] = 0  # no measurement along the top rows, as a sensor's border
    png = io.BytesIO()
    Image.fromarray(depth).save(png, format="PNG")
    ys, xs = np.mgrid[0:H, 0:W]
    color = np.stack([(xs * 255 // W), (ys * 255 // H), np.full_like(xs, 128)], axis=-1)
    color[160:320, 240:400] = (200, 60, 40)
    jpeg = io.BytesIO()
    Image.fromarray(color.astype(np.uint8)).save(jpeg, format="JPEG", quality=90)
    return jpeg.getvalue(), struct.pack("<iff", 0, 0.0, 0.0) + png.getvalue()


def main() -> int:
    ns, n, rate, wait = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    rclpy.init()
    node = rclpy.create_node("compressed_camera", namespace=ns)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {
        "color": node.create_publisher(CompressedImage, "camera/color/image_raw/compressed", qos),
        "depth": node.create_publisher(CompressedImage, "camera/depth/image/compressedDepth", qos),
        "color_info": node.create_publisher(CameraInfo, "camera/color/camera_info", qos),
        "depth_info": node.create_publisher(CameraInfo, "camera/depth/camera_info", qos),
    }
    deadline = time.monotonic() + 60
    while node.count_subscribers(f"/{ns}/camera/depth/image/compressedDepth") < wait:
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(f"only {node.count_subscribers(f'/{ns}/camera/depth/image/compressedDepth')} of {wait} listeners", file=sys.stderr)
            return 1
    jpeg, depth = frames()
    for i in range(n):
        stamp = rclpy.time.Time(seconds=1_700_000_000 + i / rate).to_msg()
        frame = "camera_color_optical_frame"
        info = CameraInfo(width=W, height=H, distortion_model="plumb_bob", d=[0.0] * 5,
                          k=[F, 0.0, (W - 1) / 2, 0.0, F, (H - 1) / 2, 0.0, 0.0, 1.0])
        info.header.stamp, info.header.frame_id = stamp, frame
        color = CompressedImage(format="rgb8; jpeg compressed bgr8", data=jpeg)
        color.header = info.header
        depth_msg = CompressedImage(format="16UC1; compressedDepth png", data=depth)
        depth_msg.header = info.header
        pubs["color_info"].publish(info)
        pubs["depth_info"].publish(info)
        pubs["color"].publish(color)
        pubs["depth"].publish(depth_msg)
        time.sleep(1.0 / rate)
    # Reliable readers may still be taking the last frames.
    end = time.monotonic() + 5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
