"""Peer for the trajectory accuracy: Open3D's RGB-D odometry (legacy hybrid photometric +
geometric term, frame to frame) on a TUM-layout or 7-Scenes-layout folder with ground truth.

    /usr/bin/python3 bench/open3d_odometry.py FOLDER [--depth-folder depth_noisy] [--depth-max 4]

Prints JSON: ATE (RMSE of camera positions after aligning the first pose, the definition
bench/reconstruction_bench.cpp uses), failed pairs and the median milliseconds per frame pair.
Run with OMP_NUM_THREADS set to the thread count the comparison uses.
"""
import argparse
import glob
import json
import os
import time

import numpy as np
import open3d as o3d


def quaternion_matrix(tx, ty, tz, qx, qy, qz, qw):
    q = np.array([qw, qx, qy, qz]) / np.linalg.norm([qw, qx, qy, qz])
    w, x, y, z = q
    m = np.identity(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m[:3, 3] = [tx, ty, tz]
    return m


def load_tum(folder, depth_folder):
    """Frames of associations.txt with the ground-truth pose at each colour time stamp (the
    rendered sequences sample the trajectory at the frame times exactly)."""
    truth = {}
    for line in open(os.path.join(folder, "groundtruth.txt")):
        if line.startswith("#") or not line.strip():
            continue
        v = line.split()
        truth[round(float(v[0]), 6)] = quaternion_matrix(*map(float, v[1:8]))
    camera = json.load(open(os.path.join(folder, "camera.json")))
    frames = []
    for line in open(os.path.join(folder, "associations.txt")):
        if line.startswith("#") or not line.strip():
            continue
        t_rgb, rgb, _, depth = line.split()[:4]
        if depth_folder:
            depth = os.path.join(depth_folder, os.path.basename(depth))
        frames.append((os.path.join(folder, rgb), os.path.join(folder, depth), truth[round(float(t_rgb), 6)]))
    intrinsic = (camera["width"], camera["height"], camera["fx"], camera["fy"], camera["cx"], camera["cy"])
    return frames, intrinsic, camera.get("depth_scale", 5000.0)


def load_7scenes(folder):
    frames = []
    for color in sorted(glob.glob(os.path.join(folder, "frame-*.color.png"))):
        stem = color[: -len(".color.png")]
        frames.append((color, stem + ".depth.png", np.loadtxt(stem + ".pose.txt")))
    k = np.loadtxt(os.path.join(os.path.dirname(os.path.abspath(folder)), "camera-intrinsics.txt"))
    return frames, (640, 480, k[0, 0], k[1, 1], k[0, 2], k[1, 2]), 1000.0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("folder", help="an RGB-D sequence: a TUM-layout folder with associations.txt (DATA/synth-room) "
                        "or 7-Scenes frames with camera-intrinsics.txt beside them (DATA/7scenes-tsdf-fusion/rgbd-frames), "
                        "DATA being a data folder as bench/run_reconstruction_bench.sh describes")
    parser.add_argument("--depth-folder", default="")
    parser.add_argument("--depth-max", type=float, default=4.0)
    args = parser.parse_args()
    if not os.path.isdir(args.folder):
        parser.error(f"{args.folder} is not a folder: pass an RGB-D sequence folder (see --help)")
    if os.path.exists(os.path.join(args.folder, "associations.txt")):
        frames, intrinsic, depth_scale = load_tum(args.folder, args.depth_folder)
    else:
        frames, intrinsic, depth_scale = load_7scenes(args.folder)
    camera = o3d.camera.PinholeCameraIntrinsic(*intrinsic)
    images = []
    for color, depth, _ in frames:
        images.append(o3d.geometry.RGBDImage.create_from_color_and_depth(
            o3d.io.read_image(color), o3d.io.read_image(depth), depth_scale=depth_scale,
            depth_trunc=args.depth_max, convert_rgb_to_intensity=True))
    option = o3d.pipelines.odometry.OdometryOption()
    option.depth_max = args.depth_max
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()
    poses = [frames[0][2]]
    times, failures = [], 0
    for k in range(1, len(images)):
        start = time.perf_counter()
        # The transform maps the source (frame k) camera frame into the target (frame k-1) one.
        success, transform, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
            images[k], images[k - 1], camera, np.identity(4), jacobian, option)
        times.append(1000.0 * (time.perf_counter() - start))
        if not success:
            failures += 1
            transform = np.identity(4)
        poses.append(poses[-1] @ transform)
    truth = [f[2] for f in frames]
    align = truth[0] @ np.linalg.inv(poses[0])
    errors = [np.linalg.norm((align @ p)[:3, 3] - t[:3, 3]) for p, t in zip(poses, truth)]
    print(json.dumps({
        "peer": "open3d-rgbd-odometry-hybrid",
        "folder": args.folder,
        "depth_folder": args.depth_folder,
        "frames": len(frames),
        "threads": os.environ.get("OMP_NUM_THREADS", "all"),
        "ate_rmse_m": float(np.sqrt(np.mean(np.square(errors)))),
        "ate_max_m": float(np.max(errors)),
        "failed_pairs": failures,
        "ms_per_pair_median": float(np.median(times)),
    }))


main()
