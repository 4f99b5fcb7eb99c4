#!/bin/sh
# Runs the reconstruction benchmark beside its peers in one go, then tabulates medians, ratios
# and bytes per voxel (bench/RESULTS.md, issue 4):
#   ours    BUILD_DIR/bench/reconstruction_bench (7-Scenes timings, ATE, surface error)
#   Open3D  PEERS/open3d_tsdf.py (ScalableTSDFVolume, VoxelBlockGrid) and
#           bench/open3d_odometry.py (RGB-D odometry ATE), Debian python3-open3d
#   OpenCV  PEERS/cvvolume_bench.cpp (rgbd kinfu::Volume dense and hash, ICPOdometry)
#
#   bench/run_reconstruction_bench.sh [BUILD_DIR] [OUT_DIR]     (from the repository root)
# BUILD_DIR defaults to build/release (cmake --preset release -DINTRINSIC_BUILD_BENCH=ON).
# Environment (neither folder is part of the repository):
#   DATA     required: a data folder holding 7scenes-tsdf-fusion/rgbd-frames/ and synth-room/
#            (the layout reconstruction_bench --help describes)
#   PEERS    required: a folder holding the peer programs open3d_tsdf.py and cvvolume_bench.cpp
#   THREADS  default 2
set -eu
case ${1:-} in -h|--help) awk 'NR > 1 && /^#/ { print; next } NR > 1 { exit }' "$0"; exit 0 ;; esac
BUILD=${1:-build/release}
OUT=${2:-$BUILD/bench/reconstruction}
DATA=${DATA:-}
PEERS=${PEERS:-}
THREADS=${THREADS:-2}
for need in "$DATA/7scenes-tsdf-fusion/rgbd-frames" "$DATA/synth-room"; do
  if [ -z "$DATA" ] || [ ! -d "$need" ]; then
    echo "$0: set DATA=DIR, a data folder holding 7scenes-tsdf-fusion/rgbd-frames/ and synth-room/${DATA:+ ($need is not a folder)}" >&2
    exit 2
  fi
done
if [ -z "$PEERS" ] || [ ! -f "$PEERS/open3d_tsdf.py" ] || [ ! -f "$PEERS/cvvolume_bench.cpp" ]; then
  echo "$0: set PEERS=DIR, a folder holding open3d_tsdf.py and cvvolume_bench.cpp${PEERS:+ (not both in $PEERS)}" >&2
  exit 2
fi
SCENES=$DATA/7scenes-tsdf-fusion/rgbd-frames
mkdir -p "$OUT"
export OMP_NUM_THREADS=$THREADS

if [ ! -x "$OUT/cvvolume_bench" ]; then
  # shellcheck disable=SC2046
  g++ -O2 -std=c++17 "$PEERS/cvvolume_bench.cpp" -o "$OUT/cvvolume_bench" $(pkg-config --cflags --libs opencv4)
fi

{ date -u '+%Y-%m-%d %H:%M UTC'; uptime; } > "$OUT/load.txt"
echo "ours..." >&2
"$BUILD/bench/reconstruction_bench" --data "$DATA" --threads "$THREADS" --json "$OUT/ours.json" > /dev/null
uptime >> "$OUT/load.txt"
echo "Open3D TSDF..." >&2
/usr/bin/python3 "$PEERS/open3d_tsdf.py" "$SCENES" 585,585,320,240 1000 0.01 2> /dev/null | sed -n '/^{/,$p' > "$OUT/open3d_tsdf.json"
echo "OpenCV volumes..." >&2
"$OUT/cvvolume_bench" "$SCENES" 585,585,320,240 1000 0.01 tsdf > "$OUT/opencv_tsdf.json"
"$OUT/cvvolume_bench" "$SCENES" 585,585,320,240 1000 0.01 hash > "$OUT/opencv_hash.json"
uptime >> "$OUT/load.txt"
echo "Open3D odometry..." >&2
/usr/bin/python3 bench/open3d_odometry.py "$DATA/synth-room" > "$OUT/open3d_odometry_room_clean.json"
/usr/bin/python3 bench/open3d_odometry.py "$DATA/synth-room" --depth-folder depth_noisy > "$OUT/open3d_odometry_room_noisy.json"
/usr/bin/python3 bench/open3d_odometry.py "$SCENES" > "$OUT/open3d_odometry_7scenes.json"
uptime >> "$OUT/load.txt"
/usr/bin/python3 bench/reconstruction_table.py "$OUT" | tee "$OUT/table.md"
