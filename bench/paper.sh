#!/usr/bin/env bash
# Regenerates docs/results.md and docs/figures/paper_cdf_e_d*.svg: the paper
# reproduction on simulated walks and the foot INS on the real recordings
# (bench/bench_paper.cpp, bench/paper/). Deterministic: same files on every run.
#   bench/paper.sh [BUILD_DIR]   (default build/bench; configured Release if new)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build/bench}

./scripts/setup-deps.sh
if [ ! -f "$dir/build.ninja" ]; then
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTEPCAL_BUILD_TESTS=OFF >/dev/null
fi
cmake --build "$dir" --target bench_paper -- --quiet
"$dir/bench/bench_paper" .
