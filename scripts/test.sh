#!/usr/bin/env bash
# The project's test command: installs missing packages, builds and runs every test
# twice — a warnings-as-errors g++ build, then a clang build under AddressSanitizer
# and UndefinedBehaviorSanitizer that also builds the libFuzzer targets (all but the
# realistic-walk accuracy tests) — and exits
# non-zero on any failure. Prints how long each phase took.
set -euo pipefail
cd "$(dirname "$0")/.."

phase_start=$SECONDS
phase_times=()
end_phase() {  # end_phase NAME: record how long the phase that just ended took
  phase_times+=("$(printf '%-22s %4d s' "$1" $((SECONDS - phase_start)))")
  phase_start=$SECONDS
}
report_phases() {
  echo "== phase times"
  printf '   %s\n' "${phase_times[@]}"
  printf '   %-22s %4d s\n' "total" "$SECONDS"
}
trap report_phases EXIT

./scripts/setup-deps.sh
end_phase "packages"

jobs=$(nproc)
export CTEST_OUTPUT_ON_FAILURE=1
# ccache (installed by setup-deps.sh, used by CMakeLists.txt when found): paths below
# the checkout are hashed relative to it, so a fresh clone in another folder still hits
# the cache; the precompiled headers need the two sloppiness settings to be cacheable.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1 CCACHE_SLOPPINESS=pch_defines,time_macros

echo "== g++ build (-Werror)"
# -O2 without debug info: the same code as RelWithDebInfo, compiled ~40 % faster (debug
# info of Eigen/Asio templates is most of a compile); rebuild with -g to debug.
./scripts/build.sh build/ci -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DSTEPCAL_WERROR=ON
end_phase "g++ build"
ctest --test-dir build/ci --output-on-failure -j"$jobs"
end_phase "g++ tests"

echo "== clang build with ASan + UBSan and fuzz targets"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# -O1: the usual optimisation for sanitizer runs (asserts stay on); unoptimised Eigen
# code would make the simulation tests minutes long. Line tables are all a sanitizer
# report needs for file:line stacks, and far cheaper to build than full debug info.
./scripts/build.sh build/asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-gline-tables-only -O1" -DCMAKE_CXX_COMPILER=clang++ \
  -DSTEPCAL_WERROR=ON -DSTEPCAL_SANITIZE=ON -DSTEPCAL_FUZZ=ON -DSTEPCAL_BUILD_BENCH=OFF
end_phase "clang+sanitizer build"
# The realistic walks (label realistic) assert accuracy figures, which the g++ run above
# checks on the whole matrix; their code paths run under the sanitizers in the unit, cli
# and hil tests too. Left out here they save minutes of the 15-minute budget (run them with
# `ctest --test-dir build/asan -L realistic`).
ctest --test-dir build/asan --output-on-failure -j"$jobs" -LE realistic
end_phase "clang+sanitizer tests"

echo "== all tests passed"
