#!/usr/bin/env bash
# Sanitizer stages of CI (issues #9, #10), each in its own build folder with benchmarks, examples
# and the Python module off, -O1 -g1 (LVI_SANITIZE_DEBUG; assertions on) and warnings not fatal (stage 1's -Werror build
# checks them; gcc at -O1 with sanitizer instrumentation warns differently):
#   address  ASan + UBSan (-DLVI_SANITIZE=address; UBSan halts on the first error) on the unit
#            tests: the targets in LVI_ASAN_TARGETS (default: every lvi_add_test target except
#            those in LVI_ASAN_EXCLUDE), then ctest on what was built.
#   thread   ThreadSanitizer (-DLVI_SANITIZE=thread) on the tests labelled `threads`
#            (lvi_add_test(... LABELS threads)) plus LVI_TSAN_EXTRA_TARGETS.
# Usage: scripts/sanitize.sh [address|thread|all]   (default all)
#   LVI_ASAN_BUILD_DIR / LVI_TSAN_BUILD_DIR  build folders (default <repo>/build-asan, build-tsan)
#   LVI_TSAN_CXX / LVI_TSAN_CC  compilers of the TSan folder (default clang++-14 / clang-14 when
#                      installed, else CMake's default)
#   LVI_ASAN_TARGETS   space-separated test targets (overrides the default list)
#   LVI_ASAN_EXCLUDE   regex of targets left out of the default list (default: none)
#   LVI_SANITIZE_CTEST_ARGS  extra ctest arguments (e.g. "-E slow_case")
#   LVI_SANITIZE_DEBUG debug-info flag (default -g1: line tables, enough for the reports'
#                      stack traces; 16 % less compile CPU than -g, docs/reliability.md)
#   LVI_UNITY_BUILD    OFF (default, as in every build); ON: each library compiled in unity batches
#                      (cmake/LviHelpers.cmake); OFF for one translation unit per source file
#   LVI_JOBS           build and ctest parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${LVI_JOBS:-$(nproc)}"
stage="${1:-all}"
generator=()  # Ninja when installed, as scripts/build.sh
if command -v ninja >/dev/null; then generator=(-G Ninja); fi
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$here}"  # cache hits wherever the clone lives
  # These folders compile with line tables (-g1 / -gline-tables-only); ccache then hashes the
  # working directory unless told not to, and a clone elsewhere would miss every object.
  export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-true}"
fi
if [ -z "${LVI_DATA_DIR:-}" ] && [ -d "$here/../shared/data" ]; then
  export LVI_DATA_DIR="$(cd "$here/../shared/data" && pwd)"
fi
# -g1 (line tables only) is enough for the sanitizers' stack traces and compiles faster than -g.
debug="${LVI_SANITIZE_DEBUG:--g1}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}"

# Test targets declared in tests/*/CMakeLists.txt (lvi_add_test, and tests/core's lvi_core_test
# wrapper), optionally only those with a given label. A call
# may span lines (`lvi_add_test(NAME x SOURCES ...\n  DEPS ... LABELS slam threads)`), so each
# file is read whole and every call is flattened to one line first.
test_targets() {
  local label="${1:-}"
  perl -0777 -ne 'while (/lvi_add_test\((NAME\s+\w+[^)]*)\)/g) { (my $c = $1) =~ s/\s+/ /g; print "$c\n"; }
                  while (/lvi_core_test\((\w+)/g) { print "NAME $1\n" unless $1 eq "name"; }' \
      "$here"/tests/*/CMakeLists.txt |
    { if [ -n "$label" ]; then grep -E "LABELS( [^ ]+)* $label( |$)"; else cat; fi; } |
    sed -E 's/^NAME ([A-Za-z0-9_]+).*/\1/' | sort -u
}

configure() {  # dir sanitizer [cmake args...]
  local dir="$1" san="$2"
  shift 2
  mkdir -p "$dir"
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S "$here" -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 $debug" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 $debug" \
      "${launcher[@]}" -DLVI_SANITIZE="$san" -DLVI_BUILD_TESTS=ON \
      -DLVI_UNITY_BUILD="${LVI_UNITY_BUILD:-OFF}" \
      -DLVI_BUILD_BENCHMARKS=OFF -DLVI_BUILD_EXAMPLES=OFF -DLVI_BUILD_PYTHON=OFF \
      -DLVI_WERROR=OFF >"$dir/lvi-configure.log" 2>&1 ||
      { cat "$dir/lvi-configure.log"; return 1; }
  fi
}

# Builds the targets that exist in this configuration and runs their tests.
build_and_test() {  # dir targets...
  local dir="$1"; shift
  local have=() t help
  help="$(cmake --build "$dir" --target help 2>/dev/null)"
  for t in "$@"; do
    if grep -qE "^(\.\.\. )?$t(:| |$)" <<<"$help"; then have+=("$t"); fi
  done
  if [ "${#have[@]}" -eq 0 ]; then echo "[sanitize] no test targets to build in $dir"; return 0; fi
  echo "[sanitize] building ${#have[@]} targets: ${have[*]}"
  cmake --build "$dir" -j "$jobs" --target "${have[@]}"
  # Only the built targets' tests were discovered; unbuilt targets appear as <target>_NOT_BUILT
  # and are excluded, as are the install and viewer tests (they need examples or a browser).
  (cd "$dir" && ctest --output-on-failure -j "$jobs" -E '_NOT_BUILT|install_and_consume|viewer_' \
     ${LVI_SANITIZE_CTEST_ARGS:-})
  # The options above make every report fatal (abort_on_error, halt_on_error,
  # -fno-sanitize-recover), so a report already fails its test; this also catches one printed by a
  # test that passed anyway (a report in a child process, or options overridden by the caller).
  local log="$dir/Testing/Temporary/LastTest.log"
  if [ -f "$log" ] && grep -m 20 -nE 'ERROR: (Address|Leak)Sanitizer|WARNING: ThreadSanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer' "$log"; then
    echo "[sanitize] sanitizer report(s) in $log (above): stage FAILED"
    return 1
  fi
}

run_address() {
  local dir="${LVI_ASAN_BUILD_DIR:-$here/build-asan}"
  local targets
  if [ -n "${LVI_ASAN_TARGETS:-}" ]; then
    targets="$LVI_ASAN_TARGETS"
  else
    targets="$(test_targets | { if [ -n "${LVI_ASAN_EXCLUDE:-}" ]; then grep -Ev "$LVI_ASAN_EXCLUDE"; else cat; fi; } | tr '\n' ' ')"
  fi
  echo "[sanitize] address (ASan+UBSan) in $dir"
  local t0=$SECONDS
  configure "$dir" address
  # shellcheck disable=SC2086
  build_and_test "$dir" $targets
  echo "[sanitize] address stage: $((SECONDS - t0)) s"
}

run_thread() {
  local dir="${LVI_TSAN_BUILD_DIR:-$here/build-tsan}"
  local targets
  targets="$(test_targets threads | tr '\n' ' ') ${LVI_TSAN_EXTRA_TARGETS:-}"
  if [ -z "${targets// /}" ]; then
    echo "[sanitize] thread: no test target is labelled 'threads': stage skipped"
    return 0
  fi
  # clang's TSan: on a 3-vector Eigen kernel 37 ms against gcc 12's 182 ms at -O1 (the same
  # kernel uninstrumented: 13 ms), so the threaded tests run several times faster
  # (docs/reliability.md, "Sanitizer flags"). gcc when clang is not installed.
  local cxx="${LVI_TSAN_CXX:-clang++-14}" cc="${LVI_TSAN_CC:-clang-14}" compilers=()
  if command -v "$cxx" >/dev/null && command -v "$cc" >/dev/null; then
    compilers=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc")
  else
    cxx="the default compiler"
  fi
  echo "[sanitize] thread (TSan, $cxx) in $dir"
  local t0=$SECONDS
  configure "$dir" thread "${compilers[@]}"
  # shellcheck disable=SC2086
  build_and_test "$dir" $targets
  echo "[sanitize] thread stage: $((SECONDS - t0)) s"
}

case "$stage" in
  address) run_address ;;
  thread) run_thread ;;
  all) run_address; run_thread ;;
  *) echo "usage: $0 [address|thread|all]" >&2; exit 2 ;;
esac
