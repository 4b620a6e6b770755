#!/usr/bin/env bash
# What each sanitizer flag set costs on a small Eigen kernel (3-vector ray-box tests, the shape of
# the simulator's ray casting): compiles the kernel below once per flag set and prints its run
# time. The choice of flags in cmake/LviSanitizers.cmake, scripts/fuzz.sh and scripts/sanitize.sh
# rests on these numbers (docs/reliability.md, "Sanitizer flags").
#   scripts/sanitizer_cost.sh            clang-14 and gcc, the flag sets used or considered
set -euo pipefail
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat >"$work/kernel.cpp" <<'CPP'
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>
static double rayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = 1e9;
  for (int i = 0; i < 3; ++i) {
    const double inv = 1.0 / d[i];
    double a = (lo[i] - o[i]) * inv, b = (hi[i] - o[i]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 ? t0 : -1;
}
int main() {
  std::vector<Eigen::Vector3d> lo(1000), hi(1000);
  for (int i = 0; i < 1000; ++i) {
    lo[i] = Eigen::Vector3d(i, i * 0.5, -1);
    hi[i] = lo[i] + Eigen::Vector3d(1, 2, 3);
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto t = std::chrono::steady_clock::now();
  double s = 0;
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector3d o(0.01 * k, 0, 0), d = R * Eigen::Vector3d(1, 0.1 * (k % 7), 0.05).normalized();
    for (int i = 0; i < 1000; ++i) s += rayBox(o, d, lo[i], hi[i]);
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
  std::printf("%8.1f ms  (checksum %g)", ms, s);
}
CPP
run() {  # compiler flags...
  local cxx="$1"; shift
  command -v "$cxx" >/dev/null || { echo "$cxx not installed: skipped"; return 0; }
  "$cxx" -std=c++17 -isystem /usr/include/eigen3 -fno-omit-frame-pointer "$@" "$work/kernel.cpp" -o "$work/k"
  printf '%-10s %-70s ' "$cxx" "$*"
  "$work/k"
  echo
}
for cxx in clang++-14; do
  run $cxx -O2
  run $cxx -O2 -fsanitize=address
  run $cxx -O2 -fsanitize=address,undefined
  run $cxx -O2 -fsanitize=address,object-size
  run $cxx -O2 -fsanitize=address,alignment
  run $cxx -O2 -fsanitize=address,undefined -fno-sanitize=object-size
  run $cxx -O2 -fsanitize=fuzzer-no-link,address,undefined
  run $cxx -O2 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=object-size
  run $cxx -O1 -fsanitize=thread
done
run g++ -O1
run g++ -O1 -fsanitize=address,undefined
run g++ -O1 -fsanitize=address,undefined -fno-sanitize=object-size
run g++ -O1 -fsanitize=thread
