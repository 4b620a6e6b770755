#!/usr/bin/env bash
# The whole CI run (.ci/run calls this): four stages (docs/reliability.md), each printing its wall and CPU (user+sys)
# time (measured times and the budget: docs/reliability.md, "CI stages and budget"):
#   1. the README's test command (scripts/test.sh): Release build, every test, benchmark smoke run
#   2. the clang ASan+UBSan build (scripts/fuzz.sh): every libFuzzer target for a bounded time
#   3. the unit tests in that same build (scripts/sanitize.sh address): one sanitizer build of the
#      libraries serves both the fuzzers and the tests
#   4. ThreadSanitizer (gcc, scripts/sanitize.sh thread): the tests labelled `threads` and the
#      facade's tests
# Switches for local runs:
#   LVI_CI_SKIP_SLOW=1        stage 1 only
#   LVI_CI_SKIP_SANITIZERS=1  skip stages 3 and 4;  LVI_CI_SKIP_FUZZ=1  skip the fuzz runs (the
#                             clang build is still made when stage 3 runs)
#   LVI_FUZZ_SECONDS          seconds per fuzz target (default 10)
#   LVI_SAN_BUILD_DIR         the clang ASan+UBSan folder of stages 2-3 (default <repo>/build-asan)
#   LVI_ASAN_EXCLUDE          regex of test targets left out of stage 3 (default: the browser test)
#   LVI_TSAN_EXTRA_TARGETS    test targets added to stage 4 (default test_slam_facade)
#   LVI_SAN_UNITY_BUILD       ON (default): the libraries of the sanitizer folders (stages 2-4) in
#                             unity batches (stage 1 keeps the CMake default, OFF)
# Exits non-zero when a stage fails: a failing test, a sanitizer report (every sanitizer option
# used makes a report fatal, and scripts/sanitize.sh also greps the test logs), a fuzz crash,
# leak, timeout or sanitizer report (scripts/fuzz.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
t_all=$SECONDS
timing="$(mktemp)"
trap 'rm -f "$timing"' EXIT
summary=()
stage() {  # name command...
  local name="$1"; shift
  local t0=$SECONDS cpu="?"
  echo "[ci] === $name"
  local rc=0
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f "%U %S" -o "$timing" "$@" || rc=$?
    cpu="$(awk 'END { printf "%.0f", $1 + $2 }' "$timing")"
  else
    "$@" || rc=$?
  fi
  if [ "$rc" -ne 0 ]; then
    echo "[ci] === $name FAILED (exit $rc) after $((SECONDS - t0)) s"
    for s in "${summary[@]}"; do echo "[ci]   $s"; done
    exit "$rc"
  fi
  summary+=("$name: $((SECONDS - t0)) s wall, $cpu s CPU")
  echo "[ci] === $name: $((SECONDS - t0)) s wall, $cpu s CPU (user+sys)"
}
finish() {
  local s
  for s in "${summary[@]}"; do echo "[ci]   $s"; done
  echo "[ci] all stages passed in $((SECONDS - t_all)) s"
}
stage "1. build + tests + bench smoke" "$here/scripts/test.sh"
if [ "${LVI_CI_SKIP_SLOW:-0}" = 1 ]; then
  echo "[ci] sanitizer and fuzz stages skipped (LVI_CI_SKIP_SLOW=1)"
  finish
  exit 0
fi
san_dir="${LVI_SAN_BUILD_DIR:-$here/build-asan}"
export LVI_FUZZ_BUILD_DIR="$san_dir" LVI_ASAN_BUILD_DIR="$san_dir"
if [ "${LVI_CI_SKIP_FUZZ:-0}" != 1 ]; then
  export LVI_FUZZ_SECONDS="${LVI_FUZZ_SECONDS:-10}"
  # Unity batches cut the libraries' compile CPU by about a third (docs/reliability.md).
  LVI_UNITY_BUILD="${LVI_SAN_UNITY_BUILD:-ON}" \
    stage "2. clang ASan+UBSan build, fuzzers (${LVI_FUZZ_SECONDS} s each)" "$here/scripts/fuzz.sh"
fi
if [ "${LVI_CI_SKIP_SANITIZERS:-0}" != 1 ]; then
  # With stage 2 skipped, scripts/sanitize.sh configures its own gcc ASan+UBSan build there.
  export LVI_ASAN_EXCLUDE="${LVI_ASAN_EXCLUDE-^(test_viewer)$}"
  stage "3. ASan+UBSan unit tests (clang build of stage 2)" "$here/scripts/sanitize.sh" address
  export LVI_TSAN_EXTRA_TARGETS="${LVI_TSAN_EXTRA_TARGETS-test_slam_facade}"
  LVI_UNITY_BUILD="${LVI_SAN_UNITY_BUILD:-ON}" stage "4. TSan tests (label threads + facade)" "$here/scripts/sanitize.sh" thread
fi
finish
