"""The peer of `arlight bench --peer open3d`: Open3D's TSDF fusion (tensor VoxelBlockGrid, CPU)
integrates and ray casts the bench's frames at the bench's voxel size and truncation, each frame
from its ground-truth pose, and prints the per-frame times as one JSON object. Usage:
peer_open3d.py FOLDER VOXEL_M TRUNC_VOXELS MAX_DEPTH_M [FRAMES]"""
import json
import sys
import time

import numpy as np
import open3d as o3d
import open3d.core as o3c


def calibration(folder):
    values = {}
    for line in open(f"{folder}/calibration.yaml"):
        key, _, rest = line.partition(":")
        try:
            values[key.strip()] = float(rest.split("#")[0])
        except ValueError:
            pass
    return values


def poses(folder):
    out = {}
    for line in open(f"{folder}/groundtruth.txt"):
        if line.startswith("#") or not line.strip():
            continue
        t, tx, ty, tz, qx, qy, qz, qw = map(float, line.split())
        x, y, z, w = qx, qy, qz, qw
        r = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        world_camera = np.eye(4)
        world_camera[:3, :3], world_camera[:3, 3] = r, (tx, ty, tz)
        out[round(t, 6)] = np.linalg.inv(world_camera)
    return out


def main() -> int:
    folder, voxel, trunc, max_depth = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    limit = int(sys.argv[5]) if len(sys.argv) > 5 else None
    cal, extrinsics = calibration(folder), poses(folder)
    device = o3c.Device("CPU:0")
    k = o3c.Tensor([[cal["fx"], 0, cal["cx"]], [0, cal["fy"], cal["cy"]], [0, 0, 1]], o3c.float64)
    grid = o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight"), attr_dtypes=(o3c.float32, o3c.float32),
        attr_channels=((1), (1)), voxel_size=voxel, block_resolution=16,
        block_count=40000, device=device)
    integrate, ray_cast = [], []
    frames = [l.split() for l in open(f"{folder}/associations.txt") if l.strip() and not l.startswith("#")]
    for row in frames[:limit]:
        stamp, depth_path = round(float(row[2]), 6), row[3]
        ext = o3c.Tensor(extrinsics[stamp], o3c.float64)
        depth = o3d.t.io.read_image(f"{folder}/{depth_path}").to(device)
        t0 = time.perf_counter()
        blocks = grid.compute_unique_block_coordinates(depth, k, ext, cal["depth_scale"], max_depth)
        grid.integrate(blocks, depth, k, ext, cal["depth_scale"], max_depth, trunc)
        t1 = time.perf_counter()
        cast = grid.ray_cast(blocks, k, ext, int(cal["width"]), int(cal["height"]),
                      render_attributes=["depth", "normal"], depth_scale=cal["depth_scale"],
                      depth_min=0.1, depth_max=max_depth, weight_threshold=1,
                      trunc_voxel_multiplier=trunc, range_map_down_factor=8)
        t2 = time.perf_counter()
        integrate.append((t1 - t0) * 1e3)
        ray_cast.append((t2 - t1) * 1e3)
        # The share of pixels the cast found a surface for: a wrong pose would cast nothing, fast.
        hits = float((cast["depth"].numpy() > 0).mean())
    print(json.dumps({"open3d": o3d.__version__, "integrate_ms": integrate,
                      "ray_cast_ms": ray_cast, "hit_share_last_frame": hits}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
