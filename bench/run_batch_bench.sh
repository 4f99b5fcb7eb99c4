#!/bin/sh
# Folder runs of intrinsic-image against the solve alone (bench/RESULTS.md, "Batch folders"):
# the rendered room's first FRAMES frames at 640x480 are copied to a scratch folder, then, ROUNDS
# times in turn:
#   solve alone   BUILD_DIR/bench/bench_intrinsic_speed (median ms a frame, the solver reused)
#   previews      BUILD_DIR/tools/intrinsic-image DIR -o OUT   (EXR + three PNG previews)
#   no previews   the same with --no-previews
# and each run's wall time, solving time and CPU time (perf stat, when installed) are printed.
#
#   bench/run_batch_bench.sh [BUILD_DIR]     (from the repository root)
# BUILD_DIR defaults to build/release (cmake --preset release -DINTRINSIC_BUILD_BENCH=ON).
# Environment:
#   DATA     required: a data folder holding synth-room/rgb/
#   FRAMES   default 20;  ROUNDS default 3;  THREADS default 2
set -eu
case ${1:-} in -h|--help) awk 'NR > 1 && /^#/ { print; next } NR > 1 { exit }' "$0"; exit 0 ;; esac
BUILD=${1:-build/release}
DATA=${DATA:-}
FRAMES=${FRAMES:-20}
ROUNDS=${ROUNDS:-3}
THREADS=${THREADS:-2}
if [ -z "$DATA" ] || [ ! -d "$DATA/synth-room/rgb" ]; then
  echo "$0: set DATA=DIR, a data folder holding synth-room/rgb/" >&2
  exit 2
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir "$scratch/in"
for frame in $(ls "$DATA/synth-room/rgb" | head -n "$FRAMES"); do cp "$DATA/synth-room/rgb/$frame" "$scratch/in/"; done

tool() {
  rm -rf "$scratch/out"
  if command -v perf > /dev/null 2>&1; then
    perf stat -x, -e task-clock -o "$scratch/cpu" "$BUILD/tools/intrinsic-image" "$scratch/in" -o "$scratch/out" \
      --threads "$THREADS" "$@" 2> /dev/null | tail -n 1
    echo "  CPU $(grep task-clock "$scratch/cpu" | cut -d, -f1) ms"
  else
    "$BUILD/tools/intrinsic-image" "$scratch/in" -o "$scratch/out" --threads "$THREADS" "$@" 2> /dev/null | tail -n 1
  fi
}

round=1
while [ "$round" -le "$ROUNDS" ]; do
  echo "round $round"
  printf 'solve alone: '
  "$BUILD/bench/bench_intrinsic_speed" --data "$DATA" --frames "$FRAMES" --sizes 640x480 --threads "$THREADS" |
    grep '^| 640x480'
  printf 'previews: '
  tool
  printf 'no previews: '
  tool --no-previews
  round=$((round + 1))
done
