#!/usr/bin/env bash
# Profiles a clean build: configures a fresh Release build folder (Ninja) whose compiler and
# linker launcher is tools/ci/tu_time.sh (CPU and wall time of every step), builds everything with
# -j2 under /usr/bin/time -v (CPU of the whole build), then prints the slowest steps, CPU per area
# and the simulated wall time on 2 idle cores (tools/ci/build_schedule.py).
#   tools/ci/profile_build.sh [BUILD_DIR] [extra cmake args...]   (default build-profile)
# Run it with ccache off (no CMAKE_CXX_COMPILER_LAUNCHER=ccache): a cache hit is not a build.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
dir="$(realpath -m "${1:-$here/build-profile}")"; shift || true
[ ! -e "$dir/CMakeCache.txt" ] || { echo "$dir is not a fresh folder" >&2; exit 1; }
mkdir -p "$dir"
export LVI_TU_TIMES="$dir/tu-times.log"
cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$here/tools/ci/tu_time.sh" \
  -DCMAKE_CXX_LINKER_LAUNCHER="$here/tools/ci/tu_time.sh" "$@" >"$dir/configure.log"
/usr/bin/time -v -o "$dir/build-time.txt" cmake --build "$dir" -j "${LVI_JOBS:-2}"
grep -E "User time|System time|Elapsed" "$dir/build-time.txt"
python3 "$here/tools/ci/build_schedule.py" "$dir" "$LVI_TU_TIMES" --cores "${LVI_JOBS:-2}"
