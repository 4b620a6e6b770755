#!/usr/bin/env bash
# The whole CI run (.ci/run calls this): the normal build, tests and benchmark smoke run
# (scripts/test.sh, unchanged), then the reliability stages of issues #9 and #10: ASan+UBSan and
# TSan builds of the tests (scripts/sanitize.sh) and every fuzzer for a bounded time
# (scripts/fuzz.sh). Each stage prints its wall and CPU (user+sys) time; the measured times and
# the 30-minute budget are in docs/reliability.md ("CI stages and budget").
#
#   By default: stage 1 only (the README's test command). LVI_CI_FULL=1 adds the sanitizer and
#   fuzz stages. Still opt-in (session 5): TSan (~9 min) and the fuzzers (~9 min) are clean on
#   this tree, but the ASan+UBSan stage has not been run over the whole suite yet, and the three
#   stages together (~33 min cold on 2 idle cores) do not fit beside stage 1 in the team's 30
#   minutes (docs/reliability.md, "Budget").
#   LVI_CI_FULL=1             all stages: ASan+UBSan, TSan, fuzzers
#   LVI_CI_TSAN=1             add the TSan stage;  LVI_CI_FUZZ=1  add the fuzzers
#   LVI_CI_ASAN=1             add the ASan+UBSan stage
#   LVI_CI_SKIP_SLOW=1        run only scripts/test.sh (for a quick local run)
#   LVI_CI_SKIP_SANITIZERS=1  skip the sanitizer stages (ASan and TSan)
#   LVI_CI_SKIP_FUZZ=1        skip the fuzzers
#   LVI_FUZZ_SECONDS          seconds per fuzz target in CI (default 10)
#   LVI_ASAN_EXCLUDE          regex of test targets left out of the ASan stage (default below)
#   LVI_TSAN_EXTRA_TARGETS    test targets added to the TSan stage (default test_slam_facade)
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
stage "build + tests + bench smoke" "$here/scripts/test.sh"
full="${LVI_CI_FULL:-0}"
if [ "${LVI_CI_SKIP_SLOW:-0}" = 1 ] || { [ "$full" != 1 ] && [ "${LVI_CI_ASAN:-0}" != 1 ] &&
     [ "${LVI_CI_TSAN:-0}" != 1 ] && [ "${LVI_CI_FUZZ:-0}" != 1 ]; }; then
  echo "[ci] sanitizer and fuzz stages skipped (LVI_CI_FULL=1 runs them: scripts/sanitize.sh, scripts/fuzz.sh)"
  finish
  exit 0
fi
if [ "${LVI_CI_SKIP_SANITIZERS:-0}" != 1 ]; then
  # The end-to-end runs on long sequences dominate the ASan stage (they run 5-20x slower under
  # ASan at -O1; the fault-injection suite is 37-53 s in Release); stage 1 covers them.
  export LVI_ASAN_EXCLUDE="${LVI_ASAN_EXCLUDE-^(test_lio_real_data|test_imu_euroc|test_eval_published|test_viewer|test_fault_injection)$}"
  if [ "${LVI_CI_FULL:-0}" = 1 ] || [ "${LVI_CI_ASAN:-0}" = 1 ]; then
    stage "ASan + UBSan tests" "$here/scripts/sanitize.sh" address
  else
    echo "[ci] ASan+UBSan stage not run (LVI_CI_FULL=1 or LVI_CI_ASAN=1 adds it; docs/reliability.md)"
  fi
  # TSan: the tests labelled `threads` (the facade's worker thread) plus the facade's own tests.
  if [ "$full" = 1 ] || [ "${LVI_CI_TSAN:-0}" = 1 ]; then
    export LVI_TSAN_EXTRA_TARGETS="${LVI_TSAN_EXTRA_TARGETS-test_slam_facade}"
    stage "TSan tests (label threads + facade)" "$here/scripts/sanitize.sh" thread
  fi
fi
if [ "${LVI_CI_SKIP_FUZZ:-0}" != 1 ] && { [ "$full" = 1 ] || [ "${LVI_CI_FUZZ:-0}" = 1 ]; }; then
  export LVI_FUZZ_SECONDS="${LVI_FUZZ_SECONDS:-10}"
  stage "fuzzers (${LVI_FUZZ_SECONDS} s each)" "$here/scripts/fuzz.sh"
fi
finish
