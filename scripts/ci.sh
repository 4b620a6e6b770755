#!/usr/bin/env bash
# The whole CI run (.ci/run calls this): the normal build, tests and benchmark smoke run
# (scripts/test.sh, unchanged), then the reliability stages of issues #9 and #10: ASan+UBSan and
# TSan builds of the tests (scripts/sanitize.sh) and every fuzzer for a bounded time
# (scripts/fuzz.sh). Each stage prints its wall and CPU (user+sys) time; the measured times and
# the 30-minute budget are in docs/reliability.md ("CI stages and budget").
#
#   LVI_CI_FULL=1             also run the sanitizer and fuzz stages. Still off by default: on a
#                             2-core machine without ccache their estimated time does not fit
#                             next to stage 1 in 30 minutes (docs/reliability.md).
#   LVI_CI_SKIP_SLOW=1        run only scripts/test.sh (for a quick local run)
#   LVI_CI_SKIP_SANITIZERS=1  skip the sanitizer stages
#   LVI_CI_SKIP_FUZZ=1        skip the fuzzers
#   LVI_FUZZ_SECONDS          seconds per fuzz target in CI (default 10)
#   LVI_ASAN_EXCLUDE          regex of test targets left out of the ASan stage (default below)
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
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f "%U %S" -o "$timing" "$@"
    cpu="$(awk 'END { printf "%.0f", $1 + $2 }' "$timing")"
  else
    "$@"
  fi
  summary+=("$name: $((SECONDS - t0)) s wall, $cpu s CPU")
  echo "[ci] === $name: $((SECONDS - t0)) s wall, $cpu s CPU (user+sys)"
}
finish() {
  local s
  for s in "${summary[@]}"; do echo "[ci]   $s"; done
  echo "[ci] all stages passed in $((SECONDS - t_all)) s"
}
stage "build + tests + bench smoke" "$here/scripts/test.sh"
if [ "${LVI_CI_FULL:-0}" != 1 ] || [ "${LVI_CI_SKIP_SLOW:-0}" = 1 ]; then
  echo "[ci] sanitizer and fuzz stages skipped (LVI_CI_FULL=1 runs them: scripts/sanitize.sh, scripts/fuzz.sh)"
  finish
  exit 0
fi
if [ "${LVI_CI_SKIP_SANITIZERS:-0}" != 1 ]; then
  # The end-to-end runs on long sequences dominate the ASan stage (they run 5-20x slower under
  # ASan at -O1; the fault-injection suite is 37-53 s in Release); stage 1 covers them.
  export LVI_ASAN_EXCLUDE="${LVI_ASAN_EXCLUDE-^(test_lio_real_data|test_imu_euroc|test_eval_published|test_viewer|test_fault_injection)$}"
  stage "ASan + UBSan tests" "$here/scripts/sanitize.sh" address
  stage "TSan tests (label threads)" "$here/scripts/sanitize.sh" thread
fi
if [ "${LVI_CI_SKIP_FUZZ:-0}" != 1 ]; then
  export LVI_FUZZ_SECONDS="${LVI_FUZZ_SECONDS:-10}"
  stage "fuzzers (${LVI_FUZZ_SECONDS} s each)" "$here/scripts/fuzz.sh"
fi
finish
