"""Tabulates one run of bench/run_reconstruction_bench.sh (its output folder) as Markdown:
median ms per 640x480 frame with peer/ours ratios and bytes per voxel, ATE against Open3D's
RGB-D odometry, surface error, and what the compact TSDF storage costs.

    /usr/bin/python3 bench/reconstruction_table.py OUT_DIR
"""
import json
import os
import sys

# Bytes per voxel of the peers, from their voxel types: Open3D's legacy TSDFVoxel (int grid
# index, double colour, float tsdf and weight, padded to 48), the VoxelBlockGrid of the peer
# script (float tsdf, weight, 3 colour floats), OpenCV's TsdfVoxel (int8 tsdf, uchar weight).
PEER_BYTES = {"open3d_legacy": 48, "open3d_vbg": 20, "opencv": 2}


def load(folder, name):
    with open(os.path.join(folder, name)) as f:
        return json.load(f)


def ms(value):
    return "%.1f" % value


def ratio(peer, ours):
    return "%.2f" % (peer / ours) if ours > 0 else "-"


def main():
    folder = sys.argv[1]
    ours = load(folder, "ours.json")
    o3d = load(folder, "open3d_tsdf.json")
    cv_dense = load(folder, "opencv_tsdf.json")
    cv_hash = load(folder, "opencv_hash.json")
    speed = ours["speed_7scenes"]
    geometry = speed["geometry_int16"]
    with open(os.path.join(folder, "load.txt")) as f:
        load_lines = [line.strip() for line in f if line.strip()]

    out = []
    out.append("Run: %s; load averages through the run:" % load_lines[0])
    out.extend("    " + line for line in load_lines[1:])
    out.append("")
    out.append("Speed: 7-Scenes frames (%d frames x %d passes), 640x480, 1 cm voxels, 4 cm truncation, %s threads; "
               "median ms per frame; ratio = peer / ours (above 1: ours is faster)." %
               (geometry["frames"], geometry["repeat"], ours["threads"]))
    out.append("")
    out.append("| | integrate | ratio | ray-cast | ratio | ICP | ratio | bytes/voxel |")
    out.append("|---|---|---|---|---|---|---|---|")
    out.append("| ours, int16 TSDF + uint8 weight | %s | | %s | | %s | | %d |" %
               (ms(geometry["integrate_ms"]), ms(geometry["raycast_ms"]), ms(geometry["icp_ms"]),
                geometry["bytes_per_voxel"]))
    for key, label in (("geometry_float32", "ours, float32 TSDF"), ("with_attributes", "ours, with attribute channels")):
        s = speed[key]
        out.append("| %s | %s | | %s | | %s | | %d |" %
                   (label, ms(s["integrate_ms"]), ms(s["raycast_ms"]), ms(s["icp_ms"]), s["bytes_per_voxel"]))
    out.append("| Open3D ScalableTSDFVolume | %s | %s | | | | | %d |" %
               (ms(o3d["legacy_integrate_ms_median"]), ratio(o3d["legacy_integrate_ms_median"], geometry["integrate_ms"]),
                PEER_BYTES["open3d_legacy"]))
    out.append("| Open3D VoxelBlockGrid | %s | %s | %s | %s | | | %d |" %
               (ms(o3d["vbg_integrate_ms_median"]), ratio(o3d["vbg_integrate_ms_median"], geometry["integrate_ms"]),
                ms(o3d["vbg_raycast_ms_median"]), ratio(o3d["vbg_raycast_ms_median"], geometry["raycast_ms"]),
                PEER_BYTES["open3d_vbg"]))
    for peer, label in ((cv_dense, "OpenCV kinfu::Volume TSDF 512^3"), (cv_hash, "OpenCV kinfu::Volume HashTSDF")):
        out.append("| %s | %s | %s | %s | %s | | | %d |" %
                   (label, ms(peer["integrate_ms_median"]), ratio(peer["integrate_ms_median"], geometry["integrate_ms"]),
                    ms(peer["raycast_ms_median"]), ratio(peer["raycast_ms_median"], geometry["raycast_ms"]),
                    PEER_BYTES["opencv"]))
    out.append("| OpenCV rgbd::ICPOdometry (frame to frame) | | | | | %s | %s | |" %
               (ms(cv_dense["icp_odometry_ms_median"]), ratio(cv_dense["icp_odometry_ms_median"], geometry["icp_ms"])))
    out.append("")
    out.append("Ours also allocates: median %s ms of the integration is finding and allocating the band's blocks; "
               "%d blocks after the 30 frames (%.1f MB)." %
               (ms(geometry["allocate_ms"]), geometry["blocks"], geometry["bytes"] / 1e6))
    out.append("")

    out.append("Trajectory accuracy: ATE = RMSE of camera positions after aligning the first pose; ours tracks "
               "frame to model, Open3D's RGB-D odometry (hybrid term) frame to frame; both at depth <= 4 m.")
    out.append("")
    out.append("| sequence | ours ATE (mm) | ours max (mm) | lost frames | Open3D ATE (mm) | Open3D max (mm) | "
               "ours ICP ms | Open3D ms/pair |")
    out.append("|---|---|---|---|---|---|---|---|")
    for name, peer_file in (("room_clean", "open3d_odometry_room_clean.json"),
                            ("room_noisy", "open3d_odometry_room_noisy.json"),
                            ("7scenes", "open3d_odometry_7scenes.json")):
        a = ours["accuracy"][name]
        p = load(folder, peer_file)
        out.append("| %s (%d frames) | %.2f | %.2f | %d | %.2f | %.2f | %s | %s |" %
                   (name, a["frames"], 1000 * a["ate_rmse_m"], 1000 * a["ate_max_m"], a["lost_frames"],
                    1000 * p["ate_rmse_m"], 1000 * p["ate_max_m"], ms(a["icp_ms"]), ms(p["ms_per_pair_median"])))
    a = ours["accuracy"]["room_noisy_3m"]
    out.append("| room_noisy, depth <= 3 m (ours only) | %.2f | %.2f | %d | | | %s | |" %
               (1000 * a["ate_rmse_m"], 1000 * a["ate_max_m"], a["lost_frames"], ms(a["icp_ms"])))
    out.append("")

    out.append("Surface error: distance of mesh vertices to the rendered room's ground-truth surface (its clean "
               "depth maps with the true poses), 1 cm voxels.")
    out.append("")
    out.append("| mesh | vertices | median (mm) | median (voxels) | 90% (mm) | 99% (mm) |")
    out.append("|---|---|---|---|---|---|")
    rows = [("tracked, clean depth", ours["accuracy"]["room_clean"]["surface"]),
            ("tracked, noisy depth", ours["accuracy"]["room_noisy"]["surface"]),
            ("tracked, noisy depth, depth <= 3 m", ours["accuracy"]["room_noisy_3m"]["surface"])]
    for key, label in (("room_clean_int16", "true poses, clean depth, int16"),
                       ("room_clean_float32", "true poses, clean depth, float32"),
                       ("room_noisy_int16", "true poses, noisy depth, int16"),
                       ("room_noisy_float32", "true poses, noisy depth, float32")):
        rows.append((label, ours["storage"][key]))
    for label, s in rows:
        out.append("| %s | %d | %.3f | %.3f | %.2f | %.2f |" %
                   (label, s["vertices"], 1000 * s["median_m"], s["median_voxels"], 1000 * s["p90_m"], 1000 * s["p99_m"]))
    print("\n".join(out))


main()
