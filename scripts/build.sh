#!/usr/bin/env bash
# Configures (once) and builds lvi_slam into ${LVI_BUILD_DIR:-build}. Incremental: a second run
# rebuilds only what changed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${LVI_BUILD_DIR:-$here/build}"
jobs="${LVI_JOBS:-$(nproc)}"
# Ninja when it is installed (scripts/install_deps.sh installs ninja-build): it starts a target's
# compilations before the libraries it links are finished and has no recursive-make overhead; on
# 2 cores the gain is small (docs/reliability.md, "Build time and the 30-minute budget").
# LVI_GENERATOR overrides; an existing build folder keeps the generator it was made with.
generator=()
if [ -n "${LVI_GENERATOR:-}" ]; then
  generator=(-G "$LVI_GENERATOR")
elif command -v ninja >/dev/null; then
  generator=(-G Ninja)
fi
# ccache when it is installed (LVI_CCACHE=0: off), as the sanitizer and fuzz stages: a CI machine
# that keeps its ccache folder between runs rebuilds only what changed. CCACHE_BASEDIR makes the
# cache entries independent of where the clone lives.
launcher=()
if [ "${LVI_CCACHE:-1}" = 1 ] && command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$here}"
fi
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="${LVI_BUILD_TYPE:-Release}" \
    "${launcher[@]}" ${LVI_CMAKE_ARGS:-}
fi
cmake --build "$build_dir" -j "$jobs" "$@"
