#!/bin/bash
# Compiler launcher that appends "user sys wall maxrss_kB output" of each compilation to
# $LVI_TU_TIMES (default build-tu-times.log in the current folder). Used by
# tools/ci/profile_build.sh; CPU time (user+sys) is what other jobs on the machine do not inflate.
out=""; prev=""
for a in "$@"; do [ "$prev" = "-o" ] && out="$a"; prev="$a"; done
exec /usr/bin/time -f "%U %S %e %M $out" -a -o "${LVI_TU_TIMES:-build-tu-times.log}" "$@"
