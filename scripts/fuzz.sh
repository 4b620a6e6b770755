#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang with ASan + UBSan) in their own build folder and
# runs each for a bounded time on a copy of its seed corpus. Fails on any crash, leak, timeout or
# sanitizer report; the reproducer is left in <build>/fuzz-artifacts/.
#
#   LVI_FUZZ_SECONDS   seconds per target (default 20)
#   LVI_FUZZ_BUILD_DIR build folder (default <repo>/build-fuzz)
#   LVI_FUZZ_FILTER    regex: run only the targets whose name matches (default: all)
#   LVI_FUZZ_CXX / LVI_FUZZ_CC   compilers (default clang++-14 / clang-14)
#   LVI_FUZZ_NO_BUILD  1: do not build, run what is in the build folder (a longer campaign, a rerun)
#   LVI_UNITY_BUILD    ON/OFF: unity batches for the libraries (default OFF; CI sets it)
#   LVI_SANITIZE_DEBUG debug-info flag (default -gline-tables-only)
#   LVI_JOBS           build parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${LVI_FUZZ_BUILD_DIR:-$here/build-fuzz}"
seconds="${LVI_FUZZ_SECONDS:-20}"
jobs="${LVI_JOBS:-$(nproc)}"
cxx="${LVI_FUZZ_CXX:-clang++-14}"
cc="${LVI_FUZZ_CC:-clang-14}"
if ! command -v "$cxx" >/dev/null; then
  echo "[fuzz] $cxx not found (apt-get install clang-14): fuzzing skipped" >&2
  exit 1
fi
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
# Line tables only (enough for the reports' stack traces, cheaper to compile than -g); assertions
# stay on (no NDEBUG), as in scripts/sanitize.sh. The unit tests of the ASan stage are built in
# this same folder by scripts/ci.sh (one sanitizer build of the libraries for both).
debug="${LVI_SANITIZE_DEBUG:--gline-tables-only}"
# ASan + UBSan everywhere (UBSan's object-size check off, as in cmake/LviSanitizers.cmake). The
# fuzzers' coverage instrumentation (-fsanitize=fuzzer-no-link) goes only on the code they fuzz:
# the harnesses and lvi::io (tests/fuzz/CMakeLists.txt). On every file it slowed the unit tests
# of stage 3, built in this folder, about 7x (docs/reliability.md, "Sanitizer flags").
san="-fsanitize=address,undefined -fno-sanitize=object-size -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
mkdir -p "$build_dir"
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc" "${launcher[@]}" \
    -DCMAKE_CXX_FLAGS="$san" -DCMAKE_C_FLAGS="$san" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 $debug" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 $debug" \
    -DLVI_UNITY_BUILD="${LVI_UNITY_BUILD:-OFF}" -DLVI_BUILD_PYTHON=OFF \
    -DLVI_BUILD_FUZZERS=ON -DLVI_BUILD_TESTS=ON -DLVI_BUILD_BENCHMARKS=OFF -DLVI_BUILD_EXAMPLES=OFF \
    -DLVI_WERROR=OFF >"$build_dir/lvi-configure.log" 2>&1 || { cat "$build_dir/lvi-configure.log"; exit 1; }
fi
if [ "${LVI_FUZZ_NO_BUILD:-0}" = 1 ]; then
  echo "[fuzz] LVI_FUZZ_NO_BUILD=1: running the fuzzers already built in $build_dir"
elif [ -n "${LVI_FUZZ_FILTER:-}" ]; then
  targets=()
  help="$(cmake --build "$build_dir" --target help)"
  for src in "$here"/tests/fuzz/fuzz_*.cpp; do
    t="$(basename "$src" .cpp)"
    if [[ "$t" =~ $LVI_FUZZ_FILTER ]] && grep -qE "^(\.\.\. )?$t(:| |$)" <<<"$help"; then
      targets+=("$t")
    fi
  done
  [ "${#targets[@]}" -gt 0 ] || { echo "[fuzz] no target matches LVI_FUZZ_FILTER=$LVI_FUZZ_FILTER"; exit 1; }
  cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"
else
  cmake --build "$build_dir" -j "$jobs" --target lvi_fuzzers
fi

corpus_src="$here/tests/fuzz/corpus"
work="$build_dir/fuzz-work"
artifacts="$build_dir/fuzz-artifacts"
mkdir -p "$work" "$artifacts"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
failed=()
n=0
for bin in "$build_dir"/tests/fuzz/fuzz_*; do
  [ -x "$bin" ] || continue
  name="$(basename "$bin")"
  short="${name#fuzz_}"
  if [ -n "${LVI_FUZZ_FILTER:-}" ] && ! [[ "$name" =~ $LVI_FUZZ_FILTER ]]; then continue; fi
  seeds="$corpus_src/$short"
  mkdir -p "$work/$short"
  extra=()
  # A MulRan scan is exactly 1 MiB: let the fuzzer reach the point loop.
  if [ "$short" = mulran_bin ]; then extra=(-max_len=1048600); fi
  echo "[fuzz] $name for ${seconds}s (seeds: $(ls "$seeds" 2>/dev/null | wc -l))"
  if ! "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
       -artifact_prefix="$artifacts/$short-" "${extra[@]}" "$work/$short" "$seeds" \
       >"$work/$short.log" 2>&1; then
    echo "[fuzz] $name FAILED; last lines of $work/$short.log:"
    tail -40 "$work/$short.log"
    failed+=("$name")
  else
    grep -E '^stat::number_of_executed_units|^stat::new_units_added' "$work/$short.log" | tr '\n' ' '
    echo
  fi
  n=$((n + 1))
done
echo "[fuzz] $n targets ran, ${#failed[@]} failed ${failed[*]:-}"
[ "${#failed[@]}" -eq 0 ]
